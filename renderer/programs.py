"""Shader programs: compiled once per distinct source, with a compile log per phase.

:class:`ProgramCache` keys programs by a SHA-256 of their vertex and
fragment text (and the attribute locations of their binding table, which
every program is linked with: :func:`apply_attribute_locations`), so rebuilding an effect after an edit compiles only the
passes whose generated source changed. Every build reports the thesis's
phases, one line each, through a ``log`` callable::

    pass 'surface': processing definitions ... OK
    pass 'surface': compiling vertex shader ... OK
    pass 'surface': compiling fragment shader ... FAILED
        0:57(12): error: `lpositon' undeclared
    pass 'surface': linking program ... skipped

A driver error becomes a :class:`~codegen.diagnostics.ShaderCompileError` whose
diagnostics name the node and the line inside that node's own code
(through the generator's line map, :func:`codegen.linemap.map_program_log`).

No GUI here.
"""

from __future__ import annotations

import hashlib
from typing import Callable

import moderngl

from codegen.diagnostics import Diagnostic, ShaderCompileError
from codegen.linemap import PassSource, map_log, map_program_log, split_program_log
from renderer import gl as G
from renderer.errors import RenderError

Log = Callable[[str], None] | None


def source_key(vertex: str, fragment: str, attributes: dict[str, int] | None = None) -> str:
    """The cache key of a program: SHA-256 over both stages' text and the attribute locations it is linked with."""
    h = hashlib.sha256()
    h.update(vertex.encode())
    h.update(b"\0--fragment--\0")
    h.update(fragment.encode())
    if attributes:
        h.update(b"\0--attributes--\0")
        h.update(repr(sorted(attributes.items())).encode())
    return h.hexdigest()


def apply_attribute_locations(program, locations: dict[str, int], name: str, node: str | None = None) -> bool:
    """Give ``program``'s vertex inputs the locations of the binding table ``locations``.

    A target with explicit locations wrote them into the GLSL, so the linked
    program has them already. For the others (330, 410, 300es) the driver
    chose its own at the link; the program is then linked again with the
    table's locations bound by name (``glBindAttribLocation``), which every
    uniform and block keeps its place through (checked). moderngl's record of
    the program's inputs follows, so vertex arrays made for it bind the
    buffers at the table's locations.

    Parameters
    ----------
    program : moderngl.Program
        Just linked: no uniform value set yet (linking again resets them).
    locations : dict of str to int
        ``PassSource.bindings.attributes``.
    name : str
        The pass, for messages.
    node : str, optional
        The pass's node, for diagnostics.

    Returns
    -------
    bool
        True when the program was linked again, False when its inputs
        already stood at the table's locations.

    Raises
    ------
    RenderError
        The program reads a vertex input the table gives no location, or
        linking again fails or moves a uniform.
    """
    # gl_VertexID and its kin are listed as inputs too, but no buffer feeds them
    inputs = {n: m for n, m in program._members.items()
              if isinstance(m, moderngl.Attribute) and not n.startswith("gl_")}
    for input_name in inputs:
        if input_name not in locations:
            raise RenderError(f"pass '{name}': its source gives no location to vertex input '{input_name}'; "
                              f"render the sources the generator made for it", node=node)
    if all(m.location == locations[n] for n, m in inputs.items()):
        return False
    gl = G.GL.get()
    glo = program.glo
    ok, info = gl.relink_with_attribute_locations(glo, dict(locations))
    if not ok:
        raise RenderError(f"pass '{name}': the program does not link with the table's attribute locations "
                          f"{dict(locations)}: {info.strip()}", node=node)
    for member_name, member in program._members.items():
        if isinstance(member, moderngl.Uniform):
            moved = gl.uniform_location(glo, member_name) != member.location
        elif isinstance(member, moderngl.UniformBlock):
            moved = gl.uniform_block_index(glo, member_name) != member.index
        else:
            continue
        if moved:
            raise RenderError(f"pass '{name}': linking again with the table's attribute locations moved "
                              f"'{member_name}'; this driver cannot take the table's locations after the "
                              f"first link", node=node)
    for input_name, member in inputs.items():
        member.location = locations[input_name]
    program._attribute_locations = {n: locations[n] for n in inputs}
    program._attribute_types = {locations[n]: m for n, m in inputs.items()}
    return True


def phase(log: Log, name: str, what: str, status: str, detail: str = "") -> None:
    """Write one phase line (and an indented detail block) to ``log``."""
    if log is None:
        return
    log(f"pass '{name}': {what} ... {status}")
    for line in detail.strip("\n").split("\n") if detail.strip() else []:
        log(f"    {line}")


class ProgramCache:
    """Linked programs by source hash, shared by every pass with the same source.

    Parameters
    ----------
    ctx : moderngl.Context
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self.programs: dict[str, moderngl.Program] = {}
        self.hits = 0
        self.misses = 0

    def get(self, source: PassSource, log: Log = None, node: str | None = None) -> tuple[moderngl.Program, str]:
        """The program for a pass's generated shaders, compiling and linking it on a miss.

        Parameters
        ----------
        source : PassSource
            The generator's output for the pass (text and line maps).
        log : callable, optional
            Receives one line per phase.
        node : str, optional
            The pass's node id, for diagnostics the line map cannot place.

        Returns
        -------
        (moderngl.Program, str)
            The program and its cache key.

        Raises
        ------
        ShaderCompileError
            A stage does not compile or the program does not link; the
            diagnostics name the node and the line in its code.
        """
        # moderngl strips the sources; strip here too so log line numbers match the text mapped.
        vertex, fragment = source.vertex.text.strip(), source.fragment.text.strip()
        key = source_key(vertex, fragment, source.bindings.attributes)
        program = self.programs.get(key)
        name = source.name
        if program is not None:
            self.hits += 1
            phase(log, name, "compiling vertex shader", "cached")
            phase(log, name, "compiling fragment shader", "cached")
            phase(log, name, "linking program", "cached")
            return program, key
        self.misses += 1
        try:
            program = self.ctx.program(vertex_shader=vertex, fragment_shader=fragment)
        except moderngl.Error as exc:
            raise self._failure(source, str(exc), log, node) from None
        phase(log, name, "compiling vertex shader", "OK")
        phase(log, name, "compiling fragment shader", "OK")
        try:
            relinked = apply_attribute_locations(program, source.bindings.attributes, name, node)
        except RenderError:
            phase(log, name, "linking program", "FAILED")
            program.release()
            raise
        phase(log, name, "linking program", "OK (relinked with the table's attribute locations)" if relinked
              else "OK")
        self.programs[key] = program
        return program, key

    def _failure(self, source: PassSource, message: str, log: Log, node: str | None) -> ShaderCompileError:
        name = source.name
        parts = dict(split_program_log(message))
        diagnostics: list[Diagnostic] = []
        if message.startswith("GLSL Compiler failed"):
            failed = [s for s in ("vertex", "fragment") if s in parts]
            stages = {}
            for stage in ("vertex", "fragment"):
                if stage in parts:
                    stages[stage] = (False, parts[stage])
                else:
                    # moderngl stops at the first stage that fails: compile the
                    # other one alone so the log reports every stage.
                    text = source.stage(stage).text.strip()
                    stages[stage] = G.GL.get().compile_status(
                        G.VERTEX_SHADER if stage == "vertex" else G.FRAGMENT_SHADER, text)
            for stage in ("vertex", "fragment"):
                ok, stage_log = stages[stage]
                phase(log, name, f"compiling {stage} shader", "OK" if ok else "FAILED", "" if ok else stage_log)
                if not ok:
                    diagnostics.extend(map_log(stage_log, source.stage(stage)))
            phase(log, name, "linking program", "skipped")
            what = " and ".join(failed or [s for s, (ok, _) in stages.items() if not ok])
            summary = f"pass '{name}': the {what} shader does not compile"
        else:
            phase(log, name, "compiling vertex shader", "OK")
            phase(log, name, "compiling fragment shader", "OK")
            phase(log, name, "linking program", "FAILED", parts.get(None, message))
            diagnostics.extend(map_program_log(message, source))
            summary = f"pass '{name}': the program does not link"
        diagnostics = [d if d.node is not None else Diagnostic(d.message, node=node, severity=d.severity)
                       for d in diagnostics] or [Diagnostic(f"{summary}: {message.strip()}", node=node)]
        first = diagnostics[0]
        where = f" (node '{first.node}'" + (f", line {first.line}" if first.line else "") + ")" if first.node else ""
        return ShaderCompileError(f"{summary}{where}: {first.message}", diagnostics)

    def retain(self, keys) -> None:
        """Release every cached program whose key is not in ``keys``."""
        keys = set(keys)
        for key in [k for k in self.programs if k not in keys]:
            self.programs.pop(key).release()

    def release(self) -> None:
        for program in self.programs.values():
            program.release()
        self.programs.clear()
