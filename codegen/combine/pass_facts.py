"""What combining reads off a pass: the textures it touches, its shader stages, which clears matter.

The merge conditions, the merge itself and the effect-combining driver all
ask these questions of a :class:`~codegen.ir.Pass`; they are answered here
once so that the three agree. Pure functions of the frozen IR: nothing here
builds or changes a pass.
"""

from __future__ import annotations

from collections.abc import Iterator

from codegen.ir import Pass, TextureSpec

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
