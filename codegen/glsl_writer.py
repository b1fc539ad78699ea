"""The line writer of the GLSL generator: a shader's lines, each with the node it came from.

:class:`Writer` collects the text of one stage line by line and records the
:class:`codegen.linemap.LineOrigin` of every line, so a compiler error can be
shown on the node and the line of its own code; the helpers beside it lay out
user code, comments and aligned declarations the way docs/generated-glsl.md
shows them.

Pure text: it knows nothing of passes, targets or bindings (the generator,
:mod:`codegen.glsl`, decides what is written), and no OpenGL, no files, no GUI.
"""

from __future__ import annotations

import textwrap

from codegen import glsl_types
from codegen.code_cache import code_cache
from codegen.functions import parse_function, signature_line
from codegen.linemap import LineOrigin, ShaderSource

__all__ = ["Writer", "aligned", "code_lines", "comment_text", "function_prototype", "origin_at", "zero"]


class Writer:
    """Lines of one shader with the origin of each."""

    def __init__(self, stage: str) -> None:
        self.stage = stage
        self.lines: list[str] = []
        self.origins: list[LineOrigin | None] = []

    def line(self, text: str = "", origin: LineOrigin | None = None) -> None:
        self.lines.append(text.rstrip())
        self.origins.append(origin)

    def section(self, title: str) -> None:
        if self.lines and self.lines[-1]:
            self.line()
        self.line(f"// ---- {title} ----")

    def block(self, text: str, origin: LineOrigin | None = None) -> None:
        for raw in text.split("\n"):
            self.line(raw, origin)

    def code(self, code: str, node: str | None, part: str = "", indent: str = "") -> None:
        """User code, dedented and re-indented, each line mapped to its line in the node's code."""
        lines, origins = _placed_code(code, node, part, indent)
        self.lines.extend(lines)
        self.origins.extend(origins)

    def result(self) -> ShaderSource:
        return ShaderSource(self.stage, "\n".join(self.lines) + "\n", tuple(self.origins))


@code_cache
def code_lines(code: str) -> tuple[tuple[int, str], ...]:
    """(line in ``code``, text) of a snippet's lines: blank lines around it dropped, dedented,
    right-stripped, blank lines inside empty.

    Cached by the code itself: the same function is written into the shaders of
    many passes, and into both stages of one.
    """
    lines = code.replace("\r\n", "\n").split("\n")
    first = 0
    while first < len(lines) and not lines[first].strip():
        first += 1
    last = len(lines)
    while last > first and not lines[last - 1].strip():
        last -= 1
    body = lines[first:last]
    # A line starting at column 0 leaves no common margin to take off; only then is dedent needed.
    if body and not any(line and line[0] not in " \t" for line in body):
        body = textwrap.dedent("\n".join(body)).split("\n")
    return tuple((first + offset + 1, text.rstrip() if text.strip() else "") for offset, text in enumerate(body))


@code_cache
def _placed_code(code: str, node: str | None, part: str, indent: str) -> tuple[tuple[str, ...], tuple]:
    """:meth:`Writer.code`'s lines and their origins, worked out once for each place a snippet is written
    (a function goes into both stages of a pass, an output's code into its pass): one origin object
    for each of its lines was a good part of writing a shader."""
    numbered = code_lines(code)
    return (tuple(f"{indent}{text}" if text else "" for _, text in numbered),
            tuple(origin_at(node, number, part) for number, _ in numbered))


@code_cache
def function_prototype(code: str, node: str) -> tuple[str, int]:
    """The prototype of a user function and the line of its code holding the name."""
    return parse_function(code, node).prototype, signature_line(code)


def comment_text(text: str) -> str:
    """Text safe inside a ``//`` comment on one line (GLSL 3.30 allows ASCII only)."""
    flat = " ".join(text.split())
    return "".join(ch if 32 <= ord(ch) < 127 else "?" for ch in flat)


def aligned(w: Writer, rows: list[tuple[str, str, LineOrigin | None]]) -> None:
    """Declarations with their trailing comments lined up in one column."""
    width = max(len(decl) for decl, _, _ in rows)
    for decl, note, origin in rows:
        w.line(f"{decl:<{width}}  // {note}" if note else decl, origin)


def zero(type_name: str) -> str:
    """A constant zero of a value type; globals start from it so no driver warns they are read unset."""
    return f"{type_name}(0)" if glsl_types.is_integer_type(type_name) else f"{type_name}(0.0)"


@code_cache
def origin_at(node: str | None, line: int | None = None, part: str = "") -> LineOrigin | None:
    """The origin of a line written for ``node`` (at ``line`` of its code), or None for a line of no node.

    One object for each place (origins are frozen, so the lines of one node share them): making a
    new one for every generated line cost more than the rest of writing most lines.
    """
    return LineOrigin(node, line, part) if node else None

