"""The project's exception tree and the diagnostic record every layer reports with.

No OpenGL and no GUI here: this module is imported by every layer.

``PassgraphError`` carries a list of :class:`Diagnostic`; the command line
prints each one as ``FILE: node 'ID' (TYPE): error: MESSAGE`` and never shows
a traceback for these errors.
"""

from __future__ import annotations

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
        """Return the one-line form ``FILE: node 'ID' (TYPE): error: MESSAGE``."""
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
        return " ".join(parts)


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


class GraphFormatError(PassgraphError):
    """The graph file or document is malformed (JSON, keys, params, node types, pins)."""


class ParamValueError(GraphFormatError):
    """A parameter's value does not have the shape it needs: a texture size, a GLSL type, a value of a GLSL type.

    Raised where the value is read (``nodes.params.parse_size``,
    ``nodes.glsl_types``), without a node: a caller that knows the node
    either turns the message into a diagnostic of its own or adds the node.
    """


class GraphCycleError(PassgraphError):
    """The pass dependencies contain a cycle; ``cycle`` lists the node ids in order."""

    def __init__(self, message: str, cycle: list[str], diagnostics=None):
        super().__init__(message, diagnostics, node=cycle[0] if cycle else None)
        self.cycle = list(cycle)


class PinTypeError(PassgraphError):
    """A link joins pins whose types do not fit."""


class CodegenError(PassgraphError):
    """The pass IR cannot be turned into GLSL (collisions, reserved names, bad code)."""


class ShaderCompileError(PassgraphError):
    """A driver or glslangValidator rejected generated GLSL."""


class RenderError(PassgraphError):
    """The renderer cannot run an effect: no OpenGL context, a model or image that cannot be read, a framebuffer that is not complete."""
