"""Merging passes: two passes into one (:func:`merge`), and two pass sequences (:func:`merge_ranges`).

:func:`merge` applies the thesis's rules to two passes that
:func:`~codegen.combine.conditions.can_merge` accepted: culling off if either
has it off, lights the maximum, uniforms and varyings united, the higher
priority winning among same-name functions and same-semantic outputs, the
depth buffer chosen by semantic, stencil and bits. :func:`merge_ranges` is the
thesis's MergeRanges: it pairs the passes of two sequences, keeping the order
of each, and logs every pair it tried with what the priority rule replaced in
each merge, naming the effect every winner and loser came from (inside a pass
that is already a merge too, which is what the per-pass ``owners`` tables
carry from one combining step to the next).

Pure: no OpenGL, no GUI, no files. It never changes its arguments (the IR is
frozen); it returns new passes that share the unchanged parts.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple

from codegen.combine.conditions import can_merge, effect_label
from codegen.combine.log import MergeLogEntry, PriorityDecision
from codegen.combine.pass_facts import SHADER_STAGES, clear_parts, stages, unite_stage, written
from codegen.ir import (
    ATTRIBUTES,
    Clear,
    FunctionSpec,
    InputSpec,
    OutputSpec,
    Pass,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)

# bits of depth each depth format stores, for the depth-buffer choice
_DEPTH_BITS = {"depth16": 16, "depth24": 24, "depth32f": 32, "depth24_stencil8": 24}

#: Where in a pass the priority rule can decide: ``(stage, function name)``
#: for a function in one shader, ``("output", semantic)`` for an output.
Slot = tuple[str, str]


@dataclass(frozen=True)
class _Contest:
    """One element that a higher priority beat when two passes merged.

    ``winner_first``/``loser_first`` tell which pass each came from (True:
    the first), so that the log can name their effects.
    """

    slot: Slot
    winner: FunctionSpec | OutputSpec
    winner_first: bool
    loser: FunctionSpec | OutputSpec
    loser_first: bool


def _pick_depth(da: TextureSpec, db: TextureSpec) -> TextureSpec:
    """The thesis's depth-buffer choice: a semantic wins, then stencil, then more bits."""
    if bool(da.semantic) != bool(db.semantic):
        return da if da.semantic else db
    if da.has_stencil != db.has_stencil:
        return da if da.has_stencil else db
    return db if _DEPTH_BITS.get(db.format, 0) > _DEPTH_BITS.get(da.format, 0) else da


def _merge_functions(fa: tuple[FunctionSpec, ...], fb: tuple[FunctionSpec, ...],
                     contests: list[_Contest]) -> tuple[FunctionSpec, ...]:
    """Unite two passes' functions; of same-name functions in one shader the higher priority wins.

    A ``both`` function beaten in one stage only stays in the other stage.
    Every function beaten by a higher priority is added to ``contests``.
    """
    by_name: dict[str, list[tuple[FunctionSpec, bool]]] = {}
    for f, first in [(f, True) for f in fa] + [(f, False) for f in fb]:
        by_name.setdefault(f.name, []).append((f, first))
    out: list[FunctionSpec] = []
    for name, funcs in by_name.items():
        if len(funcs) == 1:
            out.append(funcs[0][0])
            continue
        # the winner of each stage (the first of equal priorities), then the stages each winner keeps
        kept: dict[int, tuple[FunctionSpec, list[str]]] = {}
        for stage in SHADER_STAGES:
            entrants = [(f, first) for f, first in funcs if stage in stages(f.stage)]
            if entrants:
                best, best_first = max(entrants, key=lambda entrant: entrant[0].priority)
                kept.setdefault(id(best), (best, []))[1].append(stage)
                contests.extend(_Contest((stage, name), best, best_first, f, first)
                                for f, first in entrants if f.priority < best.priority)
        for f, won in kept.values():
            new_stage = "both" if len(won) == 2 else won[0]
            out.append(f if f.stage == new_stage else replace(f, stage=new_stage))
    return tuple(out)


def _merge(a: Pass, b: Pass) -> tuple[Pass, dict[str, TextureSpec], list[_Contest]]:
    """Merge two passes that :func:`can_merge` accepted.

    Returns the merged pass, the textures it dropped (name of a dropped
    output or depth buffer -> the texture that now holds its content, so that
    the passes reading the dropped one can be pointed at the kept one), and
    the functions and outputs that a higher priority beat.
    """
    drop: dict[str, TextureSpec] = {}
    contests: list[_Contest] = []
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

    # functions first, so that the log lists a merge's functions before its outputs
    functions = _merge_functions(a.functions, b.functions, contests)

    # outputs: same semantic unite, the higher priority keeps its texture and code
    outputs = list(a.outputs)
    from_a = [True] * len(outputs)  # which pass each kept output came from
    for ob in b.outputs:
        sem = ob.texture.semantic
        idx = next((k for k, oa in enumerate(outputs) if sem and oa.texture.semantic == sem), None)
        if idx is None:
            outputs.append(ob)
            from_a.append(False)
            continue
        oa, oa_first = outputs[idx], from_a[idx]
        if ob.priority > oa.priority:
            win, win_first, lose, lose_first = ob, False, oa, oa_first
        else:
            win, win_first, lose, lose_first = oa, oa_first, ob, False
        outputs[idx], from_a[idx] = win, win_first
        if win.priority > lose.priority:
            contests.append(_Contest(("output", sem), win, win_first, lose, lose_first))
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
        functions=functions,
        mergeable=True,
        after=after,
        origin=origin,
        models=a.models,          # equal in both: condition 13
    )
    return merged, drop, contests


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
    merged, _, _ = _merge(a, b)
    return merged


# --------------------------------------------------------------------------
# merge_ranges


def label_of(labels: str | Mapping[str, str], p: Pass) -> str:
    """The effect label of pass ``p``: ``labels`` itself, or its entry for the pass."""
    return labels if isinstance(labels, str) else labels.get(p.name, "?")


#: Pass name -> the effect each function and semantic output of that pass
#: came from, by :data:`Slot`. Only merged passes need one: elsewhere the
#: pass's own label says it.
Owners = Mapping[str, Mapping[Slot, str]]


class Placed(NamedTuple):
    """A pass of the merged sequence, where it came from, and which effect gave each of its slots."""

    pass_: Pass
    first: Pass | None       # its source in the first sequence, if any
    second: Pass | None      # its source in the second sequence, if any
    owners: Mapping[Slot, str]


def _slots(p: Pass) -> Iterator[Slot]:
    """Every slot of a pass: each function once per shader it is in, each semantic output."""
    for f in p.functions:
        for stage in SHADER_STAGES:
            if stage in stages(f.stage):
                yield (stage, f.name)
    for o in p.outputs:
        if o.texture.semantic:
            yield ("output", o.texture.semantic)


class _Side(NamedTuple):
    """One of two merging passes, as the log names the effects of its elements."""

    owners: Mapping[Slot, str]
    label: str

    def owner(self, slot: Slot) -> str:
        return self.owners.get(slot, self.label)


def _merged_owners(p1: Pass, p2: Pass, contests: Sequence[_Contest], first: _Side, second: _Side) -> dict[Slot, str]:
    """Which effect gave each slot of the merge of ``p1`` and ``p2``: its own, or the winner's."""
    owners = {slot: first.owner(slot) for slot in _slots(p1)}
    for slot in _slots(p2):
        owners.setdefault(slot, second.owner(slot))
    for c in contests:
        owners[c.slot] = (first if c.winner_first else second).owner(c.slot)
    return owners


def _decisions(contests: Sequence[_Contest], first: _Side, second: _Side) -> tuple[PriorityDecision, ...]:
    """The log's record of the contests; a loser with the winner's code replaced nothing."""
    out: dict[PriorityDecision, None] = {}  # a function beaten in both shaders is one decision
    for c in contests:
        if c.loser.code == c.winner.code:
            continue
        w, lo = c.winner, c.loser
        if c.slot[0] == "output":
            kind, w_name, lo_name = "output", w.texture.name, lo.texture.name
        else:
            kind, w_name, lo_name = "function", w.name, lo.name
        out.setdefault(PriorityDecision(
            kind, c.slot[1],
            w_name, (first if c.winner_first else second).owner(c.slot), w.priority,
            lo_name, (first if c.loser_first else second).owner(c.slot), lo.priority,
        ))
    return tuple(out)


def _reads_later(moved: Sequence[Pass], later: Mapping[str, str], p1: Pass, labels_b, la: str) -> str | None:
    """Why placing ``moved`` at ``p1``'s place would break an order, or None.

    A merge puts the second sequence's passes up to the partner before or at
    the first sequence's pass ``p1``; one that reads a texture ``p1`` or a
    later pass of the first sequence writes would then run before its writer.
    (The partner reading ``p1``'s own outputs is condition 10's to report.)
    """
    for k, q in enumerate(moved):
        for i in q.inputs:
            writer = later.get(i.texture.name)
            # the partner itself reading p1's outputs is condition 10's to report; a pass
            # skipped over would run before p1 and so before what it reads
            if writer is not None and (writer != p1.name or k < len(moved) - 1):
                return (f"pass '{q.name}' of effect {effect_label(label_of(labels_b, q))} reads texture "
                        f"'{i.texture.name}', which pass '{writer}' of effect {effect_label(la)} writes after "
                        f"pass '{p1.name}'")
    return None


def pair_ranges(seq_a: Sequence[Pass], seq_b: Sequence[Pass], log: list | None,
                labels_a, labels_b, drop: dict[str, TextureSpec],
                owners_a: Owners | None = None, owners_b: Owners | None = None) -> list[Placed]:
    """The thesis's MergeRanges, keeping track of where each pass and its elements came from.

    ``owners_a``/``owners_b`` say which effect gave the elements of already
    merged passes (an element they do not list belongs to its pass's label).
    The textures the merges drop are added to ``drop`` (see :func:`_merge`).
    """
    owners_a, owners_b = owners_a or {}, owners_b or {}
    result: list[Placed] = []

    def alone_a(p: Pass) -> Placed:
        return Placed(p, p, None, owners_a.get(p.name, {}))

    def alone_b(p: Pass) -> Placed:
        return Placed(p, None, p, owners_b.get(p.name, {}))

    begin2, end2 = 0, len(seq_b)
    # what seq_a[i:] writes: a pass of seq_b placed at or before seq_a[i] must not read it
    writes_from: list[dict[str, str]] = [{} for _ in range(len(seq_a) + 1)]
    for i in range(len(seq_a) - 1, -1, -1):
        writes_from[i] = {**writes_from[i + 1], **{n: seq_a[i].name for n in written(seq_a[i])}}
    for i, p1 in enumerate(seq_a):
        la = label_of(labels_a, p1)
        partner = None
        for k in range(begin2, end2):
            p2 = seq_b[k]
            lb = label_of(labels_b, p2)
            late = _reads_later(seq_b[begin2:k + 1], writes_from[i], p1, labels_b, la)
            if late is not None:
                if log is not None:
                    log.append(MergeLogEntry(p1.name, la, p2.name, lb, False, "order", late))
                continue
            # no light tables: combining has already given lights of equal definition one id
            check = can_merge(p1, p2, la, lb)
            if not check.ok:
                if log is not None:
                    log.append(MergeLogEntry(p1.name, la, p2.name, lb, False, check.condition, check.reason))
                continue
            # the second sequence's passes skipped over come first, to keep its order
            result.extend(alone_b(seq_b[j]) for j in range(begin2, k))
            merged, dropped, contests = _merge(p1, p2)
            drop.update(dropped)
            first, second = _Side(owners_a.get(p1.name, {}), la), _Side(owners_b.get(p2.name, {}), lb)
            if log is not None:
                log.append(MergeLogEntry(p1.name, la, p2.name, lb, True, check.condition, check.reason, merged.name,
                                         _decisions(contests, first, second)))
            result.append(Placed(merged, p1, p2, _merged_owners(p1, p2, contests, first, second)))
            begin2 = k + 1
            partner = p2
            break
        if partner is None:
            result.append(alone_a(p1))
    result.extend(alone_b(seq_b[j]) for j in range(begin2, end2))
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
    return [placed.pass_ for placed in pair_ranges(seq_a, seq_b, log, effect_a, effect_b, {})]
