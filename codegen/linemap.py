"""The line map of generated shaders, and reading compiler logs through it.

Every line the generator writes carries a :class:`LineOrigin`: the node it came
from and, for a line of user code, the line inside that node's own code. A
compile log from a driver or from glslangValidator is parsed into
``(line, message)`` entries (the formats differ: Mesa ``0:12(5): error: ...``,
NVIDIA ``0(12) : error C0000: ...``, AMD, Intel and Apple ``ERROR: 0:12: ...``,
glslang ``ERROR: 0:12: 'x' : ...``), and each entry becomes a
:class:`~codegen.diagnostics.Diagnostic` naming the node, the line in its code, the
message and the offending source line.

Text processing only: this module never compiles anything and imports no
OpenGL.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property

from codegen.bindings import Bindings
from codegen.diagnostics import Diagnostic
from codegen.names import IDENTIFIER_PATTERN


@dataclass(frozen=True)
class LineOrigin:
    """Where one generated line came from.

    ``node`` is the id of the node; ``line`` the 1-based line inside that
    node's own code, or None for a line the generator wrote on the node's
    behalf (a declaration, a call). ``part`` names which code of the node
    when it has several (a varying's ``"vertex"`` or ``"fragment"`` code).
    """

    node: str
    line: int | None = None
    part: str = ""

    def __init__(self, node: str, line: int | None = None, part: str = "") -> None:
        # Written straight into the instance, not field by field through object.__setattr__ as the
        # generated __init__ of a frozen dataclass does: a compile makes one for every line of user code.
        d = self.__dict__
        d["node"], d["line"], d["part"] = node, line, part


@dataclass(frozen=True)
class ShaderSource:
    """One generated shader: its stage, its text and one origin per line of text."""

    stage: str
    text: str
    origins: tuple[LineOrigin | None, ...]

    def origin_of(self, line: int) -> LineOrigin | None:
        """The origin of 1-based ``line`` of :attr:`text` (None: generated, or out of range)."""
        if 1 <= line <= len(self.origins):
            return self.origins[line - 1]
        return None

    @cached_property
    def lines(self) -> tuple[str, ...]:
        """The lines of :attr:`text`, split once (a log of many errors asks for many lines)."""
        return tuple(self.text.split("\n"))

    def line_text(self, line: int) -> str:
        """The text of 1-based ``line`` ("" when out of range)."""
        lines = self.lines
        return lines[line - 1] if 1 <= line <= len(lines) else ""

    def lines_of(self, node: str) -> list[int]:
        """The 1-based lines that came from ``node``, in order."""
        return [i for i, o in enumerate(self.origins, start=1) if o is not None and o.node == node]


@dataclass(frozen=True)
class PassSource:
    """The two shaders of one pass and the binding table the generator gave them.

    ``bindings`` holds the texture units, block bindings and locations of
    the program (:class:`codegen.bindings.Bindings`); a source made by hand
    has an empty table. ``target`` is the name of the GLSL target it was
    generated for (:data:`codegen.targets.TARGETS`), None for a source made
    by hand: a renderer that cannot draw a target tells by it whether the
    sources it is given are ones it can draw.
    """

    name: str
    vertex: ShaderSource
    fragment: ShaderSource
    bindings: Bindings = field(default_factory=Bindings)
    target: str | None = None

    def stage(self, stage: str) -> ShaderSource:
        """The shader of ``stage`` (``"vertex"`` or ``"fragment"``)."""
        if stage == "vertex":
            return self.vertex
        if stage == "fragment":
            return self.fragment
        raise ValueError(f"unknown shader stage {stage!r}: expected 'vertex' or 'fragment'")


@dataclass(frozen=True)
class LogEntry:
    """One message of a compiler log; ``line`` and ``column`` are None when the log gives none."""

    line: int | None
    message: str
    severity: str = "error"
    column: int | None = None


_MESA = re.compile(
    r"^\s*\d+:(?P<line>\d+)\((?P<col>\d+)\):\s*(?P<sev>preprocessor error|error|warning)\s*:\s*(?P<msg>.*)$"
)
# Mesa lists the overloads of a call it cannot match on lines of their own,
# indented after "error:"; they repeat the line's first error and are dropped
_MESA_CANDIDATE = re.compile(r"^\s*\d+:\d+\(\d+\):\s*error:\s{2,}\S")
_NVIDIA = re.compile(r"^\s*\d+\((?P<line>\d+)\)\s*:\s*(?P<sev>error|warning)\s*(?P<msg>.*)$", re.IGNORECASE)
_COLON = re.compile(r"^\s*(?P<sev>ERROR|WARNING)\s*:\s*(?:\d+|[^:\s][^:]*?):(?P<line>\d+):\s*(?P<msg>.*)$")
_NO_LINE = re.compile(r"^\s*(?P<sev>error|warning)\s*:\s*(?P<msg>.*)$", re.IGNORECASE)
# lines that only summarise or repeat: glslang's counters, its "compilation
# terminated" note after the first error, headers of moderngl's exceptions
_NOISE = re.compile(
    r"(^\s*(ERROR|WARNING):\s*\d+ compilation errors?\.|compilation terminated|^\s*GLSL (Compiler|Linker) failed"
    r"|^\s*=+\s*$|^\s*(vertex_shader|fragment_shader|geometry_shader|Program)\s*$)",
    re.IGNORECASE,
)


def parse_log_entries(log: str) -> list[LogEntry]:
    """Parse a compiler log into entries, in order, without duplicates.

    Lines in none of the known formats but containing the word "error" are
    kept with ``line`` None; other lines (file names, summaries) are dropped.
    """
    entries: list[LogEntry] = []
    seen = set()
    for raw in log.replace("\r\n", "\n").split("\n"):
        if not raw.strip() or _NOISE.search(raw) or _MESA_CANDIDATE.match(raw):
            continue
        entry = None
        for pattern in (_MESA, _NVIDIA, _COLON):
            m = pattern.match(raw)
            if m:
                sev = "warning" if m.group("sev").lower() == "warning" else "error"
                col = int(m.group("col")) if "col" in m.groupdict() and m.group("col") else None
                message = re.sub(r";\s*candidates are:\s*$", "", m.group("msg").strip())
                entry = LogEntry(int(m.group("line")), message, sev, col)
                break
        if entry is None:
            m = _NO_LINE.match(raw)
            if m:
                sev = "warning" if m.group("sev").lower() == "warning" else "error"
                entry = LogEntry(None, m.group("msg").strip(), sev)
            elif "error" in raw.lower():
                entry = LogEntry(None, raw.strip())
        if entry is not None and (entry.line, entry.message) not in seen:
            seen.add((entry.line, entry.message))
            entries.append(entry)
    return entries


def parse_log(log: str) -> list[tuple[int | None, str]]:
    """Parse a compiler log into ``(line, message)`` pairs.

    Examples
    --------
    >>> parse_log("0:12(5): error: `foo' undeclared")
    [(12, "`foo' undeclared")]
    >>> parse_log("0(7) : error C0000: syntax error")
    [(7, 'C0000: syntax error')]
    >>> parse_log("ERROR: 0:3: 'x' : undeclared identifier")
    [(3, "'x' : undeclared identifier")]
    """
    return [(e.line, e.message) for e in parse_log_entries(log)]


def _describe(origin: LineOrigin) -> str:
    if origin.line is None:
        return ""
    part = f"its {origin.part} code" if origin.part else "its code"
    return f"line {origin.line} of {part}"


def _diagnostic(entry: LogEntry, source: ShaderSource) -> Diagnostic:
    where = f"{source.stage} shader"
    if entry.line is None:
        return Diagnostic(f"{where}: {entry.message}", severity=entry.severity)
    text = source.line_text(entry.line).strip()
    origin = source.origin_of(entry.line)
    shown = f" in `{text}`" if text else ""
    if origin is None:
        return Diagnostic(
            f"{where} line {entry.line} (generated code): {entry.message}{shown}", severity=entry.severity
        )
    place = _describe(origin)
    place = f", {place}" if place else ""
    return Diagnostic(
        f"{where} line {entry.line}{place}: {entry.message}{shown}",
        node=origin.node,
        severity=entry.severity,
        line=origin.line,
    )


def map_log(log: str, source: ShaderSource) -> list[Diagnostic]:
    """Turn a compile log of ``source`` into diagnostics pointing at nodes.

    Parameters
    ----------
    log : str
        The driver's or glslangValidator's log for this one shader.
    source : ShaderSource
        The shader that was compiled.

    Returns
    -------
    list of Diagnostic
        One per log entry: ``node`` and ``line`` (inside the node's own code)
        from the line map; the message names the stage, the shader line, the
        compiler's message and the offending source line. Lines the
        generator wrote for no node give ``node`` None.

    Examples
    --------
    A Mesa error on a line of function node ``shadow_fn``, line 3 of its code,
    reads ``node 'shadow_fn' line 3: error: fragment shader line 57, line 3 of
    its code: `lpositon' undeclared in `return lpositon.z;```.
    """
    return [_diagnostic(entry, source) for entry in parse_log_entries(log)]


_STAGE_HEADERS = {"vertex_shader": "vertex", "fragment_shader": "fragment", "program": None}
_QUOTED = re.compile(rf"[`'\"]({IDENTIFIER_PATTERN})['\"]")


def split_program_log(log: str) -> list[tuple[str | None, str]]:
    """Split a moderngl program error into ``(stage, log)`` parts.

    moderngl's message holds a header (``GLSL Compiler failed``), then per
    failing shader its name (``fragment_shader``), a rule of ``=`` and the
    driver's log; link errors come under ``Program`` (stage None). A log with
    no such headers is returned whole with stage None.
    """
    parts: list[tuple[str | None, list[str]]] = [(None, [])]
    lines = log.replace("\r\n", "\n").split("\n")
    i = 0
    while i < len(lines):
        key = lines[i].strip().lower()
        if key in _STAGE_HEADERS and i + 1 < len(lines) and re.fullmatch(r"=+", lines[i + 1].strip()):
            parts.append((_STAGE_HEADERS[key], []))
            i += 2
            continue
        parts[-1][1].append(lines[i])
        i += 1
    found = []
    for stage, body in parts:
        text = "\n".join(body)
        # the part before any header is moderngl's title; keep it only if it holds messages
        if text.strip() and (stage is not None or parse_log_entries(text)):
            found.append((stage, text))
    return found


def _declaring_origin(name: str, sources: tuple[ShaderSource, ...]) -> LineOrigin | None:
    """The origin of the global declaration of ``name`` in ``sources`` (for link errors without lines)."""
    decl = re.compile(rf"^\S.*\b{re.escape(name)}\s*(\[[^\]]*\])?\s*;")
    for source in sources:
        for number, text in enumerate(source.lines, start=1):
            if decl.match(text):
                origin = source.origin_of(number)
                if origin is not None:
                    return origin
    return None


def map_program_log(log: str, source: PassSource) -> list[Diagnostic]:
    """Map a whole program error (moderngl's exception text) of one pass to diagnostics.

    Compile errors are mapped through the failing stage's line map; link
    errors, which have no line, name the node that declared the first
    symbol quoted in the message when there is one (a mismatched varying
    names its varying node).
    """
    found: list[Diagnostic] = []
    for stage, part in split_program_log(log):
        if stage is not None:
            found.extend(map_log(part, source.stage(stage)))
            continue
        for entry in parse_log_entries(part):
            node = None
            for name in _QUOTED.findall(entry.message):
                origin = _declaring_origin(name, (source.vertex, source.fragment))
                if origin is not None:
                    node = origin.node
                    break
            found.append(Diagnostic(f"pass '{source.name}', linking: {entry.message}", node=node,
                                    severity=entry.severity))
    return found
