"""Merging passes: two passes into one (:func:`merge`), and two pass sequences (:func:`merge_ranges`).

:func:`merge` applies the thesis's rules to two passes that
:func:`~codegen.combine.conditions.can_merge` accepted: culling off if either
has it off, lights the maximum, uniforms and varyings united, the higher
priority winning among same-name functions and same-semantic outputs, the
depth buffer chosen by semantic, stencil and bits. :func:`merge_ranges` is the
thesis's MergeRanges: it pairs the passes of two sequences, keeping the order
of each, and logs every pair it tried.

Pure: no OpenGL, no GUI, no files. It never changes its arguments (the IR is
frozen); it returns new passes that share the unchanged parts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

from codegen.combine.conditions import can_merge
from codegen.combine.log import MergeLogEntry
from codegen.combine.pass_facts import SHADER_STAGES, clear_parts, stages, unite_stage
from codegen.ir import ATTRIBUTES, Clear, FunctionSpec, InputSpec, Pass, TextureSpec, UniformSpec, VaryingSpec

# bits of depth each depth format stores, for the depth-buffer choice
_DEPTH_BITS = {"depth16": 16, "depth24": 24, "depth32f": 32, "depth24_stencil8": 24}


def _pick_depth(da: TextureSpec, db: TextureSpec) -> TextureSpec:
    """The thesis's depth-buffer choice: a semantic wins, then stencil, then more bits."""
    if bool(da.semantic) != bool(db.semantic):
        return da if da.semantic else db
    if da.has_stencil != db.has_stencil:
        return da if da.has_stencil else db
    return db if _DEPTH_BITS.get(db.format, 0) > _DEPTH_BITS.get(da.format, 0) else da


def _merge_functions(fa: tuple[FunctionSpec, ...], fb: tuple[FunctionSpec, ...]) -> tuple[FunctionSpec, ...]:
    """Unite two passes' functions; of same-name functions in one shader the higher priority wins.

    A ``both`` function beaten in one stage only stays in the other stage.
    """
    by_name: dict[str, list[FunctionSpec]] = {}
    for f in fa + fb:
        by_name.setdefault(f.name, []).append(f)
    out: list[FunctionSpec] = []
    for funcs in by_name.values():
        if len(funcs) == 1:
            out.append(funcs[0])
            continue
        # the winner of each stage (the first of equal priorities), then the stages each winner keeps
        kept: dict[int, tuple[FunctionSpec, list[str]]] = {}
        for stage in SHADER_STAGES:
            entrants = [f for f in funcs if stage in stages(f.stage)]
            if entrants:
                best = max(entrants, key=lambda f: f.priority)
                kept.setdefault(id(best), (best, []))[1].append(stage)
        for f, won in kept.values():
            new_stage = "both" if len(won) == 2 else won[0]
            out.append(f if f.stage == new_stage else replace(f, stage=new_stage))
    return tuple(out)


def _merge(a: Pass, b: Pass) -> tuple[Pass, dict[str, TextureSpec]]:
    """Merge two passes that :func:`can_merge` accepted.

    Returns the merged pass and the textures it dropped: name of a dropped
    output or depth buffer -> the texture that now holds its content, so that
    the passes reading the dropped one can be pointed at the kept one.
    """
    drop: dict[str, TextureSpec] = {}
    sa, sb = a.state, b.state

    # state
    cull = "none" if "none" in (sa.cull, sb.cull) else sa.cull
    (ca_col, ca_dep), (cb_col, _) = clear_parts(a), clear_parts(b)
    clear = Clear(color=sa.clear.color if ca_col or not cb_col else sb.clear.color,
                  depth=sa.clear.depth if ca_dep else sb.clear.depth,
                  stencil=sa.clear.stencil)
    state = replace(sa, cull=cull, early_depth=sa.early_depth and sb.early_depth,
                    clear=clear if clear != sa.clear else sa.clear)

    # inputs: same-name inputs unite (their stages too)
    inputs: dict[str, InputSpec] = {}
    for i in a.inputs + b.inputs:
        old = inputs.get(i.texture.name)
        if old is None:
            inputs[i.texture.name] = i
        elif old.stage != i.stage:
            inputs[i.texture.name] = replace(old, stage=unite_stage(old.stage, i.stage))

    # outputs: same semantic unite, the higher priority keeps its texture and code
    outputs = list(a.outputs)
    for ob in b.outputs:
        sem = ob.texture.semantic
        idx = next((k for k, oa in enumerate(outputs) if sem and oa.texture.semantic == sem), None)
        if idx is None:
            outputs.append(ob)
            continue
        oa = outputs[idx]
        win, lose = (ob, oa) if ob.priority > oa.priority else (oa, ob)
        outputs[idx] = win
        if lose.texture.name != win.texture.name:
            drop[lose.texture.name] = win.texture

    # depth buffer
    depth = a.depth if a.depth is not None else b.depth
    if a.depth is not None and b.depth is not None:
        depth = _pick_depth(a.depth, b.depth)
        lose = b.depth if depth is a.depth else a.depth
        if lose.name != depth.name:
            drop[lose.name] = depth

    # uniforms: one per name, stages united, a value or source kept where one half has it
    uniforms: dict[str, UniformSpec] = {}
    for u in a.uniforms + b.uniforms:
        old = uniforms.get(u.name)
        if old is None:
            uniforms[u.name] = u
            continue
        new = old
        if old.stage != u.stage:
            new = replace(new, stage=unite_stage(old.stage, u.stage))
        if old.value is None and u.value is not None:
            new = replace(new, value=u.value)
        if old.source is None and u.source is not None:
            new = replace(new, source=u.source)
        if old.ui_range is None and u.ui_range is not None:
            new = replace(new, ui_range=u.ui_range)
        uniforms[u.name] = new

    varyings: dict[str, VaryingSpec] = {}
    for v in a.varyings + b.varyings:
        varyings.setdefault(v.name, v)

    attributes = tuple(x for x in ATTRIBUTES if x in a.attributes or x in b.attributes)
    # the space only matters to a pass with lights or geometry varyings
    space = a.space if (a.lights or a.attributes or not (b.lights or b.attributes)) else b.space
    names = {a.name, b.name}
    after = tuple(dict.fromkeys(x for x in a.after + b.after if x not in names))
    origin = "+".join(dict.fromkeys(o for o in (a.origin, b.origin) if o))

    merged = Pass(
        name=f"{a.name}+{b.name}",
        kind=a.kind,
        semantics=a.semantics,
        state=state,
        camera=a.camera if a.camera is not None else b.camera,
        scene=a.scene if a.scene is not None else b.scene,
        lights=max(a.lights, b.lights),
        materials=a.materials or b.materials,
        attributes=attributes,
        space=space,
        inputs=tuple(inputs.values()),
        outputs=tuple(outputs),
        depth=depth,
        uniforms=tuple(uniforms.values()),
        varyings=tuple(varyings.values()),
        functions=_merge_functions(a.functions, b.functions),
        mergeable=True,
        after=after,
        origin=origin,
    )
    return merged, drop


def merge(a: Pass, b: Pass) -> Pass:
    """Merge two passes into one, by the thesis's rules.

    Culling is off if either pass has it off; lights are the maximum;
    same-name uniforms (stages united), varyings and inputs unite; of
    same-name functions in one shader the higher priority wins; outputs with
    the same semantic unite, the higher priority keeping its texture and
    code; early depth test is off if either has it off; materials are on if
    either uses them; the depth buffer is the one with a semantic, else the
    one with stencil, else the one with more bits.

    Call it only on passes that :func:`can_merge` accepted. The dropped
    textures (a lower-priority output, the other depth buffer) are not
    reported here; :func:`~codegen.combine.effects.combine_effects` points
    their readers at the kept ones.

    Parameters
    ----------
    a, b : Pass
        The passes, ``a`` first.

    Returns
    -------
    Pass
        Named ``"A+B"`` from the two names; ``origin`` keeps both origins,
        joined with ``+``.
    """
    return _merge(a, b)[0]


# --------------------------------------------------------------------------
# merge_ranges


def label_of(labels: str | Mapping[str, str], p: Pass) -> str:
    """The effect label of pass ``p``: ``labels`` itself, or its entry for the pass."""
    return labels if isinstance(labels, str) else labels.get(p.name, "?")


def pair_ranges(seq_a: Sequence[Pass], seq_b: Sequence[Pass], log: list | None,
                labels_a, labels_b, drop: dict[str, TextureSpec]):
    """The thesis's MergeRanges; returns (pass, source in a or None, source in b or None) triples.

    The textures the merges drop are added to ``drop`` (see :func:`_merge`).
    """
    result: list[tuple[Pass, Pass | None, Pass | None]] = []
    begin2, end2 = 0, len(seq_b)
    for p1 in seq_a:
        la = label_of(labels_a, p1)
        partner = None
        for k in range(begin2, end2):
            p2 = seq_b[k]
            lb = label_of(labels_b, p2)
            # no light tables: combining has already given lights of equal definition one id
            check = can_merge(p1, p2, la, lb)
            if not check.ok:
                if log is not None:
                    log.append(MergeLogEntry(p1.name, la, p2.name, lb, False, check.condition, check.reason))
                continue
            # the second sequence's passes skipped over come first, to keep its order
            result.extend((seq_b[j], None, seq_b[j]) for j in range(begin2, k))
            merged, dropped = _merge(p1, p2)
            drop.update(dropped)
            if log is not None:
                log.append(MergeLogEntry(p1.name, la, p2.name, lb, True, check.condition, check.reason, merged.name))
            result.append((merged, p1, p2))
            begin2 = k + 1
            partner = p2
            break
        if partner is None:
            result.append((p1, p1, None))
    result.extend((seq_b[j], None, seq_b[j]) for j in range(begin2, end2))
    return result


def merge_ranges(seq_a: Sequence[Pass], seq_b: Sequence[Pass], log: list | None = None,
                 effect_a: str | Mapping[str, str] = "A", effect_b: str | Mapping[str, str] = "B") -> list[Pass]:
    """Merge two pass sequences, keeping the order of each (the thesis's MergeRanges).

    For each pass of ``seq_a``, the first pass of ``seq_b`` (after the last
    one used) that :func:`can_merge` accepts is merged with it; the passes of
    ``seq_b`` skipped over are emitted before the merged pass. A pass of
    ``seq_a`` with no partner is kept as it is, and what is left of ``seq_b``
    is appended. :func:`~codegen.combine.effects.combine_effects` calls this
    once per semantics group.

    Parameters
    ----------
    seq_a, seq_b : sequence of Pass
        The two sequences, ``seq_a`` first.
    log : list, optional
        A :class:`MergeLogEntry` is appended for every pair tried.
    effect_a, effect_b : str or mapping of pass name to str
        The effect each pass came from, for the log and the reasons.

    Returns
    -------
    list of Pass
    """
    return [p for p, _, _ in pair_ranges(seq_a, seq_b, log, effect_a, effect_b, {})]
