"""Pointing a pass at other textures, for combining: the textures swapped and the GLSL that names them rewritten.

Pure: no OpenGL; the IR is frozen, so a changed pass is a new object.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from codegen.combine.pass_facts import pass_textures, unite_stage
from codegen.ir import Effect, InputSpec, Pass, TextureSpec
from codegen.rename import Renaming


def retexture(p: Pass, specs: Mapping[str, TextureSpec]) -> Pass:
    """Point every use of the textures named in ``specs`` at the given texture.

    Inputs, outputs and the depth buffer take the new spec, and the GLSL of
    the pass (output code, functions, varying transforms) that names a
    renamed sampler or output is rewritten.
    """
    hits = {}
    for t in pass_textures(p):
        new = specs.get(t.name)
        if new is not None and new != t:
            hits[t.name] = new
    if not hits:
        return p
    renames = {old: t.name for old, t in hits.items() if t.name != old}
    renaming = Renaming(renames) if renames else None

    def code(c: str) -> str:
        return renaming.apply(c) if renaming is not None else c

    inputs: dict[str, InputSpec] = {}
    for i in p.inputs:
        t = hits.get(i.texture.name, i.texture)
        j = i if t is i.texture else replace(i, texture=t)
        old = inputs.get(t.name)
        inputs[t.name] = j if old is None else replace(old, stage=unite_stage(old.stage, j.stage))
    outputs = []
    for o in p.outputs:
        t, c = hits.get(o.texture.name, o.texture), code(o.code)
        outputs.append(o if t is o.texture and c is o.code else replace(o, texture=t, code=c))
    depth = hits.get(p.depth.name, p.depth) if p.depth is not None else None
    functions, varyings = p.functions, p.varyings
    if renaming is not None:
        functions = tuple(f if not renaming.finds(f.code) else replace(f, code=renaming.apply(f.code))
                          for f in p.functions)
        varyings = tuple(v if not (renaming.finds(v.vertex_code) or renaming.finds(v.fragment_code)) else
                         replace(v, vertex_code=renaming.apply(v.vertex_code),
                                 fragment_code=renaming.apply(v.fragment_code))
                         for v in p.varyings)
    return replace(p, inputs=tuple(inputs.values()), outputs=tuple(outputs), depth=depth,
                   functions=functions, varyings=varyings)


def all_textures(e: Effect) -> dict[str, TextureSpec]:
    out = dict(e.textures)
    for p in e.passes:
        for t in pass_textures(p):
            out.setdefault(t.name, t)
    return out


def unique_name(name: str, taken) -> str:
    if name not in taken:
        return name
    k = 2
    while f"{name}_{k}" in taken:
        k += 1
    return f"{name}_{k}"
