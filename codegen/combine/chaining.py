"""Post effects applied in the order given: a later effect's post passes read what the earlier ones show.

Used by :mod:`codegen.combine.effects` before the passes are merged
(:func:`chain_post`) and after (:func:`rename_stand_in`). Pure: no OpenGL.
"""

from __future__ import annotations

from dataclasses import replace

from codegen.combine.merging import Placed
from codegen.combine.pass_facts import written
from codegen.combine.retexture import all_textures as _all_textures
from codegen.combine.retexture import retexture as _retexture
from codegen.combine.retexture import unique_name as _unique
from codegen.ir import Effect, Pass, TextureSpec


def chain_post(a: Effect, b_passes: list[Pass]) -> tuple[list[Pass], TextureSpec | None]:
    """Point B's post passes at what A shows, so post effects apply in the order given.

    A post pass reads the semantic ``surface`` image (and, like depth of
    field, the ``depth`` buffer). Alone, an effect's post passes read the
    ones its own surface stage draws (a stand-in scene for a pure post
    effect). Combined after A, what they process is A's result: every input
    of B's post passes with semantic ``surface`` that no earlier post pass
    of B writes reads A's screen texture instead, and every input with
    semantic ``depth`` reads the depth buffer A's passes publish under that
    semantic (the last one), if any. B's stand-in then has no reader and is
    culled (:func:`codegen.combine.reach.cull`).

    Returns B's passes and A's screen texture when some input now reads it (else None).
    """
    shown = _all_textures(a).get(a.screen) if a.screen is not None else None
    if shown is not None and shown.is_depth:
        shown = None
    depth = None
    for p in a.passes:
        for t in written(p).values():
            if t.semantic == "depth" and t.is_depth:
                depth = t
    if shown is None and depth is None:
        return b_passes, None
    own_post: set[str] = set()
    out = []
    hit = None
    for p in b_passes:
        if p.semantics == "post":
            swap = {}
            for i in p.inputs:
                t = i.texture
                if t.name in own_post:
                    continue
                new = shown if (t.semantic == "surface" and not t.is_depth) else (
                    depth if (t.semantic == "depth" and t.is_depth) else None)
                if new is depth and new is not None and new.samples != t.samples:
                    new = None  # a multisampled depth buffer needs another sampler: keep the stand-in's
                if new is not None and new.name != t.name:
                    swap[t.name] = new
                if new is shown and shown is not None:
                    hit = shown
            if swap:
                p = _retexture(p, swap)
            own_post |= set(written(p))
        out.append(p)
    return out, hit


def rename_stand_in(placed: list[Placed], shown: TextureSpec, taken: set[str]) -> list[Placed]:
    """Give B's own unmerged writes of the texture A shows a name of their own.

    A post effect's stand-in scene may write the very texture the effects
    before it show (the same name and definition is one texture). When the
    stand-in did not merge, it would draw over their image after them; its
    post passes now read that image, so the stand-in's copy is renamed and,
    read by nothing, culled.
    """
    if not any(pl.first is not None and shown.name in written(pl.pass_) for pl in placed):
        return placed
    new = replace(shown, name=_unique(f"{shown.name}_standin", taken))
    taken.add(new.name)
    out = []
    for pl in placed:
        if pl.first is None and pl.pass_.semantics != "post" and shown.name in written(pl.pass_):
            pl = pl._replace(pass_=_retexture(pl.pass_, {shown.name: new}))
        out.append(pl)
    return out
