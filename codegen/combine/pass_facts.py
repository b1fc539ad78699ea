"""What combining reads off a pass: its textures, stages, names, sampling, which clears matter.

The merge conditions, the merge itself and the effect-combining driver ask
these questions of a :class:`~codegen.ir.Pass`; they are answered here once
so that the three agree. Pure functions of the frozen IR: nothing here
builds or changes a pass.
"""

from __future__ import annotations

from collections.abc import Iterator

from codegen.ir import ATTRIBUTES, Pass, TextureSpec

#: The two shader stages a function, input or uniform can be in.
SHADER_STAGES = ("vertex", "fragment")


def stages(stage: str) -> frozenset[str]:
    """The shader stages a ``stage`` value stands for (``"both"`` is vertex and fragment)."""
    return frozenset(SHADER_STAGES) if stage == "both" else frozenset((stage,))


def unite_stage(s: str, t: str) -> str:
    """The stage of one element that two passes had in stages ``s`` and ``t``."""
    return s if s == t else "both"


def written(p: Pass) -> dict[str, TextureSpec]:
    """The textures the pass renders into by name: its colour outputs and its depth buffer."""
    out = {o.texture.name: o.texture for o in p.outputs}
    if p.depth is not None:
        out[p.depth.name] = p.depth
    return out


def pass_textures(p: Pass) -> Iterator[TextureSpec]:
    """Every texture the pass names, read or written, in the order inputs, outputs, depth buffer."""
    for i in p.inputs:
        yield i.texture
    for o in p.outputs:
        yield o.texture
    if p.depth is not None:
        yield p.depth


def clear_parts(p: Pass) -> tuple[bool, bool]:
    """Whether the pass's colour clear and its depth clear matter at all."""
    uses_depth = p.kind == "3d" and (p.depth is not None or p.state.depth_test or p.state.depth_write)
    return bool(p.outputs), uses_depth


def samples(p: Pass) -> int:
    """The pass's multisampling: 0 when not multisampled (1 sample counts as none)."""
    n = max([p.state.samples] + [o.texture.samples for o in p.outputs])
    return n if n > 1 else 0


def is_empty(p: Pass) -> bool:
    """Whether the pass reads, writes, declares and draws nothing."""
    return not (p.inputs or p.outputs or p.depth is not None or p.uniforms or p.varyings
                or p.functions or p.lights or p.materials or p.attributes)


def symbols(p: Pass) -> dict[str, str]:
    """Every user name of a pass and what it names: uniform, varying, function or texture."""
    sym: dict[str, str] = {}
    for u in p.uniforms:
        sym[u.name] = "uniform"
    for v in p.varyings:
        sym.setdefault(v.name, "varying")
    for f in p.functions:
        sym.setdefault(f.name, "function")
    for i in p.inputs:
        sym.setdefault(i.texture.name, "texture")
    for name in written(p):
        sym.setdefault(name, "texture")
    return sym


def declared_attributes(p: Pass) -> tuple[str, ...]:
    """The standard attributes whose names the generated shaders of a pass declare."""
    if p.kind != "3d":
        return ()
    return tuple(x for x in ATTRIBUTES if x == "position" or x in p.attributes)
