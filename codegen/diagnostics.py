"""The diagnostic record every layer reports with, the base of the project's errors, and code generation's own.

``Diagnostic`` and ``PassgraphError`` are shared by every layer; each layer
keeps its own errors beside its code: ``CodegenError`` and
``ShaderCompileError`` here (GLSL that cannot be made or does not compile),
``nodes.errors`` for errors in a graph (format, parameter values, pin types,
cycles), ``renderer.errors`` for what the renderer cannot run. No OpenGL and
no GUI here: this module is imported by every layer.

``PassgraphError`` carries a list of :class:`Diagnostic`; the command line
prints each one as ``FILE: node 'ID' (TYPE): error: MESSAGE`` and never shows
a traceback for these errors.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a graph, pointing back at the node it came from.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    node : str or None
        Id of the node the problem belongs to (None for the whole graph).
    severity : str
        ``"error"`` or ``"warning"``.
    node_type : str or None
        The node's type, filled in by the layer that knows it.
    pin : str or None
        The pin involved, when there is one.
    line : int or None
        1-based line inside the node's own code, when the problem is in code.
    owner : str or None
        Id of the node of the user's document the problem belongs to: ``node``
        itself, or the macro node that ``node`` was expanded from; filled in
        by the graph layer, None when not known.
    """

    message: str
    node: str | None = None
    severity: str = "error"
    node_type: str | None = None
    pin: str | None = None
    line: int | None = None
    owner: str | None = None

    def format(self, file: str | None = None) -> str:
        """Return the one-line form ``FILE: node 'ID' (TYPE): error: MESSAGE``.

        A line break or a lone surrogate inside the message (user text a
        message quotes: a key, a name) is written as its escape, so the form
        stays one printable line whatever the graph holds.
        """
        parts = []
        if file:
            parts.append(f"{file}:")
        if self.node is not None:
            where = f"node '{self.node}'"
            if self.node_type:
                where += f" ({self.node_type})"
            if self.line is not None:
                where += f" line {self.line}"
            parts.append(f"{where}:")
        parts.append(f"{self.severity}: {self.message}")
        return _one_line(" ".join(parts))


# Characters str.splitlines breaks at, and the UTF-16 surrogates no UTF-8 terminal can print.
_BREAKS = re.compile("[\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029\ud800-\udfff]")


def _one_line(text: str) -> str:
    return _BREAKS.sub(lambda m: m.group().encode("unicode_escape", "backslashreplace").decode("ascii"), text)


class PassgraphError(Exception):
    """Base of every error caused by the user's input.

    Parameters
    ----------
    message : str
        Summary; also the text of the single diagnostic when none are given.
    diagnostics : list of Diagnostic, optional
        The individual problems.
    node : str, optional
        Node id for the single diagnostic made from ``message``.
    """

    def __init__(self, message: str, diagnostics=None, node: str | None = None, pin: str | None = None):
        super().__init__(message)
        self.message = message
        if diagnostics:
            self.diagnostics = list(diagnostics)
        else:
            self.diagnostics = [Diagnostic(message, node=node, pin=pin)]


class CodegenError(PassgraphError):
    """The pass IR cannot be turned into GLSL (collisions, reserved names, bad code)."""


class ShaderCompileError(PassgraphError):
    """A driver or glslangValidator rejected generated GLSL."""
