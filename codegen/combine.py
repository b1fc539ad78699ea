"""Combining effects: merge the passes of several effects into one (thesis 5.4).

Independently written effects combine into one :class:`~codegen.ir.Effect`.
Their pass sequences are split into the three semantics groups (pre, surface,
post) and merged group by group with :func:`merge_ranges`, which keeps each
effect's own order. Two passes merge only when :func:`can_merge` finds every
condition of the thesis satisfied; :func:`merge` then unites them (culling
off if either has it off, lights the maximum, uniforms and varyings united,
the higher priority wins among same-name functions and same-semantic
outputs, the depth buffer chosen by semantic, stencil and bits).

:func:`combine_effects` does the bookkeeping around that: cameras, lights and
scenes of different effects with equal definitions become one; textures of
the same name that are not the same texture are renamed (and the GLSL that
names them rewritten); inputs whose semantic an earlier pass already produces
read that texture (the thesis's table of outputs by semantic); lifetimes and
the screen texture are recomputed. It records, for every pair of passes it
tried, whether they merged or which condition failed (:class:`MergeLogEntry`,
:func:`format_log`).

This module is pure: no OpenGL, no GUI, no files. It never changes its
arguments (the IR is frozen); it returns new objects that share the
unchanged parts with the old ones.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace

from codegen.ir import (
    ATTRIBUTES,
    SEMANTICS,
    Clear,
    Effect,
    FunctionSpec,
    InputSpec,
    Pass,
    Size,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)

#: The checks of :func:`can_merge`, in the order they are made. The numbered
#: ones are the thesis's conditions 1-16; ``names`` and ``clear`` are two
#: checks passgraph adds so that a merged pass still generates valid GLSL and
#: clears no target that one of its halves meant to keep.
CONDITIONS = (
    "mergeable", "kind", "semantics",
    "1 viewport", "2 culling", "3 depth", "4 stencil", "5 scissor", "6 multisampling",
    "7 uniforms", "8 varyings", "9 functions", "10 inputs", "11 outputs",
    "12 camera", "13 scene", "14 light space", "15 depth buffer", "16 geometry varyings",
    "names", "clear",
)

#: The most colour targets one pass may write (GL_MAX_DRAW_BUFFERS is at least 8).
MAX_COLOR_TARGETS = 8

# bits of depth each depth format stores, for the depth-buffer choice
_DEPTH_BITS = {"depth16": 16, "depth24": 24, "depth32f": 32, "depth24_stencil8": 24}


@dataclass(frozen=True)
class MergeCheck:
    """The verdict of :func:`can_merge`.

    Parameters
    ----------
    ok : bool
        True when the passes can merge.
    condition : str
        The first condition that failed (one of :data:`CONDITIONS`), or
        ``"empty"`` when two empty passes merge, or ``""`` when all hold.
    reason : str
        A sentence naming the passes, their effects and what differs.
    """

    ok: bool
    condition: str
    reason: str

    def __bool__(self) -> bool:
        return self.ok


@dataclass(frozen=True)
class MergeLogEntry:
    """One pair of passes that combining tried to merge.

    ``first``/``second`` are pass names, ``first_effect``/``second_effect``
    the effects they came from (``"shadow+lighting"`` for a pass that is
    already a merge). ``result`` is the merged pass's name when they merged.
    """

    first: str
    first_effect: str
    second: str
    second_effect: str
    merged: bool
    condition: str
    reason: str
    result: str | None = None

    def format(self) -> str:
        """One line: ``merged 'a' (A) + 'b' (B)`` or ``kept apart ...: CONDITION: REASON``."""
        if self.merged:
            return f"merged '{self.first}' ({self.first_effect}) + '{self.second}' ({self.second_effect})"
        return (f"kept apart '{self.first}' ({self.first_effect}) and '{self.second}' "
                f"({self.second_effect}): {self.condition}: {self.reason}")


def format_log(entries: Sequence[MergeLogEntry]) -> str:
    """Return the merge log as text, one line per pair of passes tried.

    Parameters
    ----------
    entries : sequence of MergeLogEntry

    Returns
    -------
    str
        The lines, joined with newlines; ``"no passes were compared"`` when
        there are none.

    Example
    -------
    >>> print(format_log(log))                                   # doctest: +SKIP
    merged 'shadow' (shadow) + 'surface' (lighting)
    kept apart 'blur_h' (glow) and 'tone' (bloom): 7 uniforms: uniform 'k' is ...
    """
    if not entries:
        return "no passes were compared"
    return "\n".join(e.format() for e in entries)


# --------------------------------------------------------------------------
# describing things in reasons


def _label(effect: str) -> str:
    return f"'{effect}'" if any(c.isspace() for c in effect) else effect


def _where(p: Pass, effect: str) -> str:
    return f"pass '{p.name}' of effect {_label(effect)}"


def _size_words(s: Size) -> str:
    if not s.relative:
        return f"{s.width}x{s.height}"
    if s.scale == 1.0:
        return "the viewport size"
    return f"{s.scale:g} of the viewport size"


_CULL_WORDS = {"back": "culls back faces", "front": "culls front faces", "both": "culls all faces",
               "none": "culls nothing"}


def _on(flag: bool) -> str:
    return "on" if flag else "off"


def _utype(u: UniformSpec) -> str:
    return f"{u.type}[{u.array}]" if u.array else u.type


def _mask_words(mask: tuple[bool, bool, bool, bool]) -> str:
    return "".join(c if m else "-" for c, m in zip("RGBA", mask))


def _stages(stage: str) -> frozenset[str]:
    return frozenset(("vertex", "fragment")) if stage == "both" else frozenset((stage,))


def _samples(p: Pass) -> int:
    """The pass's multisampling: 0 when not multisampled (1 sample counts as none)."""
    n = max([p.state.samples] + [o.texture.samples for o in p.outputs])
    return n if n > 1 else 0


def _is_empty(p: Pass) -> bool:
    return not (p.inputs or p.outputs or p.depth is not None or p.uniforms or p.varyings
                or p.functions or p.lights or p.materials or p.attributes)


def _first_difference(x, y, skip: tuple[str, ...] = ("id",)) -> str | None:
    """Name of the first dataclass field (other than ``skip``) in which x and y differ."""
    for f in fields(x):
        if f.name not in skip and getattr(x, f.name) != getattr(y, f.name):
            return f.name
    return None


def _fmt_value(v) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) + ")"
    if isinstance(v, float):
        return f"{v:g}"
    return repr(v) if isinstance(v, str) else str(v)


def _camera_difference(ca, cb, lights_a, lights_b) -> str | None:
    """Why two cameras are not the same camera, or None when they are.

    Cameras are compared by definition, not id. A light camera also compares
    the definitions of its lights when both effects' lights are given;
    otherwise the light ids must agree (after combining has given equal lights
    one id).
    """
    if ca == cb:
        return None
    diff = _first_difference(ca, cb, skip=("id", "light"))
    if diff is not None:
        return f"{diff} {_fmt_value(getattr(ca, diff))} and {_fmt_value(getattr(cb, diff))}"
    if ca.light != cb.light:
        if lights_a is not None and lights_b is not None and ca.light in lights_a and cb.light in lights_b:
            la, lb = lights_a[ca.light], lights_b[cb.light]
            ldiff = _first_difference(la, lb)
            if ldiff is not None:
                return (f"their lights '{ca.light}' and '{cb.light}' ({ldiff} "
                        f"{_fmt_value(getattr(la, ldiff))} and {_fmt_value(getattr(lb, ldiff))})")
            return None
        return f"light '{ca.light}' and light '{cb.light}'"
    return None


def _scene_difference(sa, sb, lights_a, lights_b) -> str | None:
    if sa == sb:
        return None
    if sa.models != sb.models:
        return "their models"
    if len(sa.lights) != len(sb.lights):
        return f"{len(sa.lights)} and {len(sb.lights)} lights"
    for ia, ib in zip(sa.lights, sb.lights, strict=True):
        same_definition = (lights_a is not None and lights_b is not None and ia in lights_a and ib in lights_b
                           and _first_difference(lights_a[ia], lights_b[ib]) is None)
        if ia != ib and not same_definition:
            return f"their lights '{ia}' and '{ib}'"
    return None


def _same_function(f: FunctionSpec, g: FunctionSpec) -> bool:
    """Identical source and signature: the same library function included twice."""
    return f.code == g.code and f.return_type == g.return_type and f.params == g.params


def _written(p: Pass) -> dict[str, TextureSpec]:
    out = {o.texture.name: o.texture for o in p.outputs}
    if p.depth is not None:
        out[p.depth.name] = p.depth
    return out


def _symbols(p: Pass) -> dict[str, str]:
    """Every user name of a pass and what it names (for the ``names`` check)."""
    sym: dict[str, str] = {}
    for u in p.uniforms:
        sym[u.name] = "uniform"
    for v in p.varyings:
        sym.setdefault(v.name, "varying")
    for f in p.functions:
        sym.setdefault(f.name, "function")
    for i in p.inputs:
        sym.setdefault(i.texture.name, "texture")
    for name in _written(p):
        sym.setdefault(name, "texture")
    return sym


def _declared_attributes(p: Pass) -> tuple[str, ...]:
    """The standard attributes whose names the generated shaders of a pass declare."""
    if p.kind != "3d":
        return ()
    return tuple(x for x in ATTRIBUTES if x == "position" or x in p.attributes)


def _clear_parts(p: Pass) -> tuple[bool, bool]:
    """Whether the pass's colour clear and its depth clear matter at all."""
    uses_depth = p.kind == "3d" and (p.depth is not None or p.state.depth_test or p.state.depth_write)
    return bool(p.outputs), uses_depth


# --------------------------------------------------------------------------
# can_merge


def can_merge(a: Pass, b: Pass, effect_a: str = "A", effect_b: str = "B", *,
              lights_a: Mapping | None = None, lights_b: Mapping | None = None) -> MergeCheck:
    """Tell whether passes ``a`` and ``b`` can merge into one pass, and if not, why.

    The checks run in the order of :data:`CONDITIONS` and the first one that
    fails is returned: both mergeable, same kind and semantics, then the
    thesis's conditions 1-16 (1-11 for every pass, 12-16 for 3D passes; 12,
    13 and 14 also for 2D passes that have a camera, a scene or lights), then
    ``names`` (a name may not be a uniform in one pass and a texture or
    function in the other) and ``clear`` (both passes clear their targets to
    the same values). Two empty passes of one kind and semantics always merge.

    Parameters
    ----------
    a, b : Pass
        The passes; ``a`` comes first in the combined order.
    effect_a, effect_b : str
        Names of the effects they belong to, used in the reason.
    lights_a, lights_b : mapping of str to LightSpec, optional
        The effects' lights (``Effect.lights``): light cameras and scenes are
        then compared by the definitions of their lights rather than by id.

    Returns
    -------
    MergeCheck
        ``ok``, the failed ``condition`` and a ``reason`` naming both passes.

    Example
    -------
    >>> can_merge(blur, tone, "glow", "bloom").reason              # doctest: +SKIP
    "uniform 'k' is float in pass 'blur' of effect glow and vec2 in pass 'tone' of effect bloom"
    """
    A, B = _where(a, effect_a), _where(b, effect_b)

    def no(condition: str, reason: str) -> MergeCheck:
        return MergeCheck(False, condition, reason)

    if not a.mergeable or not b.mergeable:
        who = " and ".join(w for w, p in ((A, a), (B, b)) if not p.mergeable)
        return no("mergeable", f"{who} {'is' if ' and ' not in who else 'are'} marked not mergeable")
    if a.kind != b.kind:
        return no("kind", f"{A} is a {a.kind.upper()} pass and {B} a {b.kind.upper()} pass")
    if a.semantics != b.semantics:
        return no("semantics", f"{A} is a {a.semantics} pass and {B} a {b.semantics} pass")
    if _is_empty(a) and _is_empty(b):
        return MergeCheck(True, "empty", f"{A} and {B} are both empty")

    sa, sb = a.state, b.state
    # 1
    if a.viewport != b.viewport:
        return no("1 viewport", f"{A} renders at {_size_words(a.viewport)} and {B} at {_size_words(b.viewport)}")
    # 2
    if sa.cull != sb.cull and "none" not in (sa.cull, sb.cull):
        return no("2 culling", f"{A} {_CULL_WORDS.get(sa.cull, sa.cull)} and {B} {_CULL_WORDS.get(sb.cull, sb.cull)}")
    # 3
    if (sa.depth_test, sa.depth_write) != (sb.depth_test, sb.depth_write):
        return no("3 depth", f"{A} has depth test {_on(sa.depth_test)} and depth write {_on(sa.depth_write)}, "
                             f"{B} depth test {_on(sb.depth_test)} and depth write {_on(sb.depth_write)}")
    if sa.depth_test and sa.depth_func != sb.depth_func:
        return no("3 depth", f"{A} tests depth with '{sa.depth_func}' and {B} with '{sb.depth_func}'")
    # 4
    if sa.stencil is not None or sb.stencil is not None:
        who = " and ".join(w for w, s in ((A, sa), (B, sb)) if s.stencil is not None)
        return no("4 stencil", f"{who} {'uses' if ' and ' not in who else 'use'} the stencil test")
    # 5
    if sa.scissor != sb.scissor:
        def sc(s):
            return f"scissor {s.scissor}" if s.scissor is not None else "no scissor"
        return no("5 scissor", f"{A} uses {sc(sa)} and {B} {sc(sb)}")
    # 6
    ma, mb = _samples(a), _samples(b)
    if ma != mb:
        def ms(n):
            return f"with {n} samples" if n else "without multisampling"
        return no("6 multisampling", f"{A} renders {ms(ma)} and {B} {ms(mb)}")
    # 7
    ua = {u.name: u for u in a.uniforms}
    for u in b.uniforms:
        v = ua.get(u.name)
        if v is not None and (v.type, v.array) != (u.type, u.array):
            return no("7 uniforms", f"uniform '{u.name}' is {_utype(v)} in {A} and {_utype(u)} in {B}")
    # 8
    va = {v.name: v for v in a.varyings}
    for v in b.varyings:
        w = va.get(v.name)
        if w is None:
            continue
        if w.type != v.type:
            return no("8 varyings", f"varying '{v.name}' is {w.type} in {A} and {v.type} in {B}")
        if w.flat != v.flat:
            return no("8 varyings", f"varying '{v.name}' is {'flat' if w.flat else 'smooth'} in {A} "
                                    f"and {'flat' if v.flat else 'smooth'} in {B}")
    # 9
    fa: dict[str, list[FunctionSpec]] = {}
    for f in a.functions:
        fa.setdefault(f.name, []).append(f)
    for f in b.functions:
        for g in fa.get(f.name, ()):
            shared = _stages(f.stage) & _stages(g.stage)
            if shared and f.priority == g.priority and not _same_function(f, g):
                stage = "vertex" if "vertex" in shared else "fragment"
                return no("9 functions", f"function '{f.name}' is in the {stage} shader of both {A} and {B} "
                                         f"with the same priority {f.priority}")
    # 10
    wa, wb = _written(a), _written(b)
    for i in b.inputs:
        if i.texture.name in wa:
            return no("10 inputs", f"{B} reads texture '{i.texture.name}' that {A} writes")
    for i in a.inputs:
        if i.texture.name in wb:
            return no("10 inputs", f"{A} reads texture '{i.texture.name}' that {B} writes")
    ia = {i.texture.name: i.texture for i in a.inputs}
    for i in b.inputs:
        t, s = ia.get(i.texture.name), i.texture
        if t is None or t == s:
            continue
        # One sampler name is one texture unit in a program, so a name read
        # in both passes must be the same texture whatever stage reads it.
        for what, x, y in (("semantic", repr(t.semantic), repr(s.semantic)),
                           ("samples", t.samples, s.samples),
                           ("channels", t.channels, s.channels),
                           ("depth", "a depth texture" if t.is_depth else "a colour texture",
                            "a depth texture" if s.is_depth else "a colour texture")):
            if x != y:
                if what == "depth":
                    return no("10 inputs", f"texture '{s.name}' is read as {x} in {A} and as {y} in {B}")
                return no("10 inputs", f"texture '{s.name}' is read with {what} {x} in {A} and {y} in {B}")
    # 11
    united = 0
    for ob in b.outputs:
        tb, sem = ob.texture, ob.texture.semantic
        for oa in a.outputs:
            ta = oa.texture
            if sem and ta.semantic == sem:
                united += 1
                pre = f"outputs '{ta.name}' of {A} and '{tb.name}' of {B} share semantic '{sem}' but"
                if ta.channels != tb.channels:
                    return no("11 outputs", f"{pre} have {ta.channels} and {tb.channels} channels")
                if oa.color_mask != ob.color_mask:
                    return no("11 outputs", f"{pre} have colour masks {_mask_words(oa.color_mask)} "
                                            f"and {_mask_words(ob.color_mask)}")
                if oa.priority == ob.priority:
                    return no("11 outputs", f"{pre} have the same priority {oa.priority}")
                if oa.blend is not None or ob.blend is not None:
                    return no("11 outputs", f"{pre} {'the first' if oa.blend is not None else 'the second'} blends")
                break
            if ta.name == tb.name:
                if ta.semantic != tb.semantic:
                    return no("11 outputs", f"texture '{ta.name}' is written with semantic '{ta.semantic}' in {A} "
                                            f"and '{tb.semantic}' in {B}")
                return no("11 outputs", f"{A} and {B} both write texture '{ta.name}'")
    n_targets = len(a.outputs) + len(b.outputs) - united
    if n_targets > MAX_COLOR_TARGETS:
        return no("11 outputs", f"{A} and {B} together write {n_targets} colour targets, "
                                f"more than the {MAX_COLOR_TARGETS} a pass may have")
    # 12, 13: a 3D pass always draws through its camera; a 2D pass only
    # conflicts when both have one.
    three_d = a.kind == "3d"
    if three_d and (a.camera is None) != (b.camera is None):
        has, lacks = (A, B) if a.camera is not None else (B, A)
        return no("12 camera", f"{has} draws through camera '{(a.camera or b.camera).id}' and {lacks} has no camera")
    if a.camera is not None and b.camera is not None:
        diff = _camera_difference(a.camera, b.camera, lights_a, lights_b)
        if diff is not None:
            return no("12 camera", f"{A} draws through camera '{a.camera.id}' and {B} through camera "
                                   f"'{b.camera.id}', which differ in {diff}")
    if three_d and (a.scene is None) != (b.scene is None):
        has, lacks = (A, B) if a.scene is not None else (B, A)
        return no("13 scene", f"{has} draws scene '{(a.scene or b.scene).id}' and {lacks} has no scene")
    if a.scene is not None and b.scene is not None:
        diff = _scene_difference(a.scene, b.scene, lights_a, lights_b)
        if diff is not None:
            return no("13 scene", f"{A} draws scene '{a.scene.id}' and {B} scene '{b.scene.id}', "
                                  f"which differ in {diff}")
    # 14: lights are given in the pass's space, in 2D passes too (deferred shading)
    if (a.lights or b.lights) and a.space != b.space:
        return no("14 light space", f"{A} gives lights in {a.space} space and {B} in {b.space} space")
    # 15
    if three_d and a.depth is not None and b.depth is not None:
        da, db = a.depth, b.depth
        if da.semantic and db.semantic and da.semantic != db.semantic:
            return no("15 depth buffer", f"depth buffers '{da.name}' of {A} and '{db.name}' of {B} have "
                                         f"semantics '{da.semantic}' and '{db.semantic}'")
        if max(da.samples, 1) != max(db.samples, 1):
            return no("15 depth buffer", f"depth buffers '{da.name}' of {A} and '{db.name}' of {B} have "
                                         f"{da.samples} and {db.samples} samples")
    # 16: geometry varyings are transformed into the pass's space; user
    # varyings of one name must compute the same value.
    if three_d and (a.attributes or b.attributes) and a.space != b.space:
        attrs = ", ".join(x for x in ATTRIBUTES if x in a.attributes or x in b.attributes)
        return no("16 geometry varyings", f"{A} interpolates {attrs} in {a.space} space and {B} in {b.space} space")
    for v in b.varyings:
        w = va.get(v.name)
        if w is not None and (w.vertex_code != v.vertex_code or w.fragment_code != v.fragment_code):
            which = "vertex" if w.vertex_code != v.vertex_code else "fragment"
            return no("16 geometry varyings", f"varying '{v.name}' has a different {which} transform in {A} and in {B}")
    # names: one name, one thing; a standard attribute's name is taken only
    # where the pass declares it, which the merged pass does if either half does
    syms_a, syms_b = _symbols(a), _symbols(b)
    for name, kind in syms_b.items():
        other = syms_a.get(name)
        if other is not None and other != kind:
            return no("names", f"'{name}' is a {other} in {A} and a {kind} in {B}")
    for syms, attrs, user, owner in ((syms_b, _declared_attributes(a), B, A), (syms_a, _declared_attributes(b), A, B)):
        for name in attrs:
            if name in syms:
                return no("names", f"'{name}' is a {syms[name]} in {user} and a standard attribute in {owner}")
    # clear
    (ca_col, ca_dep), (cb_col, cb_dep) = _clear_parts(a), _clear_parts(b)
    if ca_col and cb_col and sa.clear.color != sb.clear.color:
        def cw(c):
            return f"clears colour to {_fmt_value(c)}" if c is not None else "keeps its colour targets"
        return no("clear", f"{A} {cw(sa.clear.color)} and {B} {cw(sb.clear.color)}")
    if ca_dep and cb_dep and sa.clear.depth != sb.clear.depth:
        def dw(d):
            return f"clears depth to {d:g}" if d is not None else "keeps its depth"
        return no("clear", f"{A} {dw(sa.clear.depth)} and {B} {dw(sb.clear.depth)}")
    return MergeCheck(True, "", "all conditions hold")


# --------------------------------------------------------------------------
# merge


def _unite_stage(s: str, t: str) -> str:
    return s if s == t else "both"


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
        for stage in ("vertex", "fragment"):
            entrants = [f for f in funcs if stage in _stages(f.stage)]
            if entrants:
                best = max(entrants, key=lambda f: f.priority)
                kept.setdefault(id(best), (best, []))[1].append(stage)
        for f, stages in kept.values():
            new_stage = "both" if len(stages) == 2 else stages[0]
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
    (ca_col, ca_dep), (cb_col, _) = _clear_parts(a), _clear_parts(b)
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
            inputs[i.texture.name] = replace(old, stage=_unite_stage(old.stage, i.stage))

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
            new = replace(new, stage=_unite_stage(old.stage, u.stage))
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
    reported here; :func:`combine_effects` points their readers at the kept
    ones.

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


def _label_of(labels: str | Mapping[str, str], p: Pass) -> str:
    return labels if isinstance(labels, str) else labels.get(p.name, "?")


def _merge_ranges(seq_a: Sequence[Pass], seq_b: Sequence[Pass], log: list | None,
                  labels_a, labels_b, drop: dict[str, TextureSpec]):
    """The thesis's MergeRanges; returns (pass, source in a or None, source in b or None) triples."""
    result: list[tuple[Pass, Pass | None, Pass | None]] = []
    begin2, end2 = 0, len(seq_b)
    for p1 in seq_a:
        la = _label_of(labels_a, p1)
        partner = None
        for k in range(begin2, end2):
            p2 = seq_b[k]
            lb = _label_of(labels_b, p2)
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
    is appended. :func:`combine_effects` calls this once per semantics group.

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
    return [p for p, _, _ in _merge_ranges(seq_a, seq_b, log, effect_a, effect_b, {})]


# --------------------------------------------------------------------------
# renaming textures inside a pass


def _rename_code(code: str, pattern: re.Pattern, names: Mapping[str, str]) -> str:
    return pattern.sub(lambda m: names[m.group(0)], code) if code else code


def _name_pattern(names) -> re.Pattern:
    # whole identifiers only, and not after a '.', so 'light.color' keeps its member
    alt = "|".join(re.escape(n) for n in sorted(names, key=len, reverse=True))
    return re.compile(rf"(?<![\w.])(?:{alt})(?!\w)")


def _retexture(p: Pass, specs: Mapping[str, TextureSpec]) -> Pass:
    """Point every use of the textures named in ``specs`` at the given texture.

    Inputs, outputs and the depth buffer take the new spec, and the GLSL of
    the pass (output code, functions, varying transforms) that names a
    renamed sampler or output is rewritten.
    """
    hits = {}
    for t in _pass_textures(p):
        new = specs.get(t.name)
        if new is not None and new != t:
            hits[t.name] = new
    if not hits:
        return p
    renames = {old: t.name for old, t in hits.items() if t.name != old}
    pat = _name_pattern(renames) if renames else None

    def code(c: str) -> str:
        return _rename_code(c, pat, renames) if pat is not None and pat.search(c) else c

    inputs: dict[str, InputSpec] = {}
    for i in p.inputs:
        t = hits.get(i.texture.name, i.texture)
        j = i if t is i.texture else replace(i, texture=t)
        old = inputs.get(t.name)
        inputs[t.name] = j if old is None else replace(old, stage=_unite_stage(old.stage, j.stage))
    outputs = []
    for o in p.outputs:
        t, c = hits.get(o.texture.name, o.texture), code(o.code)
        outputs.append(o if t is o.texture and c is o.code else replace(o, texture=t, code=c))
    depth = hits.get(p.depth.name, p.depth) if p.depth is not None else None
    functions, varyings = p.functions, p.varyings
    if pat is not None:
        functions = tuple(f if not pat.search(f.code) else replace(f, code=code(f.code)) for f in p.functions)
        varyings = tuple(v if not (pat.search(v.vertex_code) or pat.search(v.fragment_code)) else
                         replace(v, vertex_code=code(v.vertex_code), fragment_code=code(v.fragment_code))
                         for v in p.varyings)
    return replace(p, inputs=tuple(inputs.values()), outputs=tuple(outputs), depth=depth,
                   functions=functions, varyings=varyings)


def _pass_textures(p: Pass):
    for i in p.inputs:
        yield i.texture
    for o in p.outputs:
        yield o.texture
    if p.depth is not None:
        yield p.depth


def _all_textures(e: Effect) -> dict[str, TextureSpec]:
    out = dict(e.textures)
    for p in e.passes:
        for t in _pass_textures(p):
            out.setdefault(t.name, t)
    return out


def _unique(name: str, taken) -> str:
    if name not in taken:
        return name
    k = 2
    while f"{name}_{k}" in taken:
        k += 1
    return f"{name}_{k}"


def _same_texture(t: TextureSpec, u: TextureSpec) -> bool:
    """Whether two effects' textures of one name are one texture: same semantic or image, same definition."""
    if not (t.semantic or t.image):
        return False
    return t == u or replace(t, origin="") == replace(u, origin="")


# --------------------------------------------------------------------------
# combine_effects


def _canon(value, candidates: Mapping, taken_ids) -> str:
    """The id of an equal definition among ``candidates`` (the earlier effects'),
    else ``value.id`` made unique among ``taken_ids``.

    Only the earlier effects' definitions are candidates: two equal lights of
    one effect are two lights.
    """
    bare = replace(value, id="")
    for key, other in candidates.items():
        if replace(other, id="") == bare:
            return key
    return _unique(value.id, taken_ids)


def _unify_ids(a: Effect, b: Effect):
    """United lights, cameras and scenes, and B's id -> united id for each."""
    lights, cameras, scenes = dict(a.lights), dict(a.cameras), dict(a.scenes)
    # an effect built by hand may name a camera or scene only in its passes
    for p in a.passes:
        if p.camera is not None:
            cameras.setdefault(p.camera.id, p.camera)
        if p.scene is not None:
            scenes.setdefault(p.scene.id, p.scene)
    old_lights, old_cameras, old_scenes = dict(lights), dict(cameras), dict(scenes)
    light_map: dict[str, str] = {}
    for lid, light in b.lights.items():
        new = _canon(light, old_lights, lights)
        light_map[lid] = new
        lights.setdefault(new, replace(light, id=new))

    cam_map: dict[str, str] = {}
    cam_spec: dict[str, object] = {}

    def canon_camera(cam):
        if cam is None:
            return None
        got = cam_spec.get(cam.id)
        if got is not None:
            return got
        c = replace(cam, light=light_map.get(cam.light, cam.light)) if cam.light else cam
        new = _canon(c, old_cameras, cameras)
        cameras.setdefault(new, replace(c, id=new))
        cam_map[cam.id] = new
        cam_spec[cam.id] = cameras[new]
        return cameras[new]

    scene_spec: dict[str, object] = {}

    def canon_scene(sc):
        if sc is None:
            return None
        got = scene_spec.get(sc.id)
        if got is not None:
            return got
        s = replace(sc, lights=tuple(light_map.get(x, x) for x in sc.lights))
        new = _canon(s, old_scenes, scenes)
        scenes.setdefault(new, replace(s, id=new))
        scene_spec[sc.id] = scenes[new]
        return scenes[new]

    for cam in b.cameras.values():
        canon_camera(cam)
    for sc in b.scenes.values():
        canon_scene(sc)
    return lights, cameras, scenes, light_map, cam_map, canon_camera, canon_scene


def _reid_pass(p: Pass, canon_camera, canon_scene, node_map: Mapping[str, str]) -> Pass:
    camera, scene = canon_camera(p.camera), canon_scene(p.scene)
    uniforms = p.uniforms
    # node_map holds only ids that change
    if any(u.source is not None and u.source.node in node_map for u in uniforms):
        uniforms = tuple(u if u.source is None or u.source.node not in node_map else
                         replace(u, source=replace(u.source, node=node_map[u.source.node])) for u in uniforms)
    if camera is p.camera and scene is p.scene and uniforms is p.uniforms:
        return p
    return replace(p, camera=camera, scene=scene, uniforms=uniforms)


def _group(passes: Sequence[Pass], semantics: str) -> list[Pass]:
    return [p for p in passes if p.semantics == semantics]


def _resolve_semantics(passes: list[Pass]) -> list[Pass]:
    """The thesis's table of outputs by semantic.

    An input with a semantic that no earlier pass writes under its own name
    reads the texture of that semantic written last before it (so a lighting
    effect's ``shadow`` input reads the shadow map another effect renders).
    A pass never gets an input it writes itself.
    """
    table: dict[str, TextureSpec] = {}
    written: set[str] = set()
    out = []
    for p in passes:
        swap = {}
        own = _written(p)
        for i in p.inputs:
            t = i.texture
            sub = table.get(t.semantic) if t.semantic else None
            if sub is not None and t.name not in written and sub.name != t.name and sub.name not in own:
                swap[t.name] = sub
        if swap:
            p = _retexture(p, swap)
        out.append(p)
        for t in _written(p).values():
            written.add(t.name)
            if t.semantic:
                table[t.semantic] = t
    return out


def _lifetimes(passes: Sequence[Pass], exclude) -> dict[str, tuple[int, int]]:
    """(first writer, last reader) per rendered texture; a texture never read ends at its last writer."""
    first_write: dict[str, int] = {}
    last_use: dict[str, int] = {}
    for k, p in enumerate(passes):
        for name in _written(p):
            first_write.setdefault(name, k)
            last_use[name] = k
        for i in p.inputs:
            last_use[i.texture.name] = k
    return {n: (first_write[n], max(last_use[n], first_write[n])) for n in first_write if n not in exclude}


def _combine_two(a: Effect, labels_a: Mapping[str, str], b: Effect, log: list,
                 name: str | None) -> tuple[Effect, dict[str, str]]:
    """Combine effect ``b`` into ``a`` (which may already be a combination)."""
    label_b = b.name
    # 1. one id for each camera, light and scene definition
    lights, cameras, scenes, light_map, cam_map, canon_camera, canon_scene = _unify_ids(a, b)
    node_map = {k: v for k, v in {**light_map, **cam_map}.items() if k != v}
    b_passes = [_reid_pass(p, canon_camera, canon_scene, node_map) for p in b.passes]

    # 2. B's textures whose names A already uses for another texture get new names
    tex_a, tex_b = _all_textures(a), _all_textures(b)
    taken = set(tex_a) | set(tex_b)
    tex_renames: dict[str, TextureSpec] = {}
    for n, t in tex_b.items():
        if n in tex_a and not _same_texture(tex_a[n], t):
            new = _unique(n, taken)
            taken.add(new)
            tex_renames[n] = replace(t, name=new)
    if tex_renames:
        b_passes = [_retexture(p, tex_renames) for p in b_passes]

    # 3. merge group by group
    drop: dict[str, TextureSpec] = {}
    triples = []
    for sem in SEMANTICS:
        triples += _merge_ranges(_group(a.passes, sem), _group(b_passes, sem), log, labels_a, label_b, drop)
    # passes of a semantics outside the three groups stay, in order, after them
    triples += [(p, p, None) for p in a.passes if p.semantics not in SEMANTICS]
    triples += [(p, None, p) for p in b_passes if p.semantics not in SEMANTICS]

    # 4. unique pass names; 'after' follows the new names
    used: set[str] = set()
    names_a: dict[str, str] = {}
    names_b: dict[str, str] = {}
    named = []
    for p, src_a, src_b in triples:
        final = _unique(p.name, used)
        used.add(final)
        if src_a is not None:
            names_a[src_a.name] = final
        if src_b is not None:
            names_b[src_b.name] = final
        named.append((final, p, src_a, src_b))
    passes: list[Pass] = []
    labels: dict[str, str] = {}
    for final, p, src_a, src_b in named:
        after = []
        for src, table in ((src_a, names_a), (src_b, names_b)):
            if src is not None:
                after += [table.get(x, x) for x in src.after]
        after = tuple(dict.fromkeys(x for x in after if x != final))
        if final != p.name or after != p.after:
            p = replace(p, name=final, after=after)
        passes.append(p)
        la = _label_of(labels_a, src_a) if src_a is not None else None
        labels[final] = la if src_b is None else (label_b if la is None or la == label_b else f"{la}+{label_b}")

    # 5. readers of dropped outputs and depth buffers read the kept ones
    if drop:
        for k in list(drop):  # follow chains: x dropped for y, y dropped for z
            t, seen = drop[k], {k}
            while t.name in drop and t.name not in seen:
                seen.add(t.name)
                t = drop[t.name]
            drop[k] = t
        passes = [_retexture(p, drop) for p in passes]

    # 6. inputs read what an earlier pass produced under the same semantic
    passes = _resolve_semantics(passes)

    # 7. the combined effect's tables
    def kept(n: str | None) -> str | None:
        return drop[n].name if n is not None and n in drop else n

    # the screen: of the two effects' screens, the one written last (the later
    # effect's on a tie). A 'surface' semantic alone does not decide: an effect
    # may give it to an intermediate image (FXAA's scene before antialiasing).
    b_screen = tex_renames[b.screen].name if b.screen in tex_renames else b.screen
    last_write: dict[str, int] = {}
    for k, p in enumerate(passes):
        for n in _written(p):
            last_write[n] = k
    candidates = [n for n in (kept(a.screen), kept(b_screen)) if n is not None]
    screen = max(reversed(candidates), key=lambda n: last_write.get(n, -1)) if candidates else None
    textures: dict[str, TextureSpec] = {}
    for p in passes:
        for t in _pass_textures(p):
            textures.setdefault(t.name, t)
    for t in list(a.textures.values()) + [tex_renames.get(n, t) for n, t in b.textures.items()]:
        if t.name not in textures and t.name not in drop and (t.keep or t.name == screen):
            textures[t.name] = t
    exclude = {n for n, t in textures.items() if t.keep or t.image is not None} | {screen}

    effect = Effect(
        name=name if name is not None else f"{a.name}+{b.name}",
        passes=tuple(passes),
        textures=textures,
        screen=screen,
        cameras=cameras,
        lights=lights,
        scenes=scenes,
        lifetimes=_lifetimes(passes, exclude),
        culled=tuple(dict.fromkeys(a.culled + b.culled)),
        size=a.size,
        glsl=a.glsl,
        description="; ".join(d for d in (a.description, b.description) if d),
    )
    return effect, labels


def combine_effects(effects: Sequence[Effect], name: str | None = None) -> tuple[Effect, list[MergeLogEntry]]:
    """Combine several effects into one, merging their passes where the thesis allows.

    The effects are folded in order: the second is combined into the first,
    the third into that result, and so on. Each step unites cameras, lights
    and scenes with equal definitions (ids made unique where two different
    ones share an id), renames the later effect's textures whose names the
    earlier ones use for other textures (textures with the same semantic and
    definition are shared), merges the passes group by group with
    :func:`merge_ranges`, points readers of dropped textures at the kept
    ones, resolves inputs by semantic against what earlier passes produced,
    and recomputes lifetimes. The screen is whichever of the effects' screens
    is written last (the later effect's when they tie).

    Parameters
    ----------
    effects : sequence of Effect
        At least one. A single effect is returned as it is.
    name : str, optional
        Name of the result; by default the names joined with ``+``.

    Returns
    -------
    (Effect, list of MergeLogEntry)
        The combined effect, and one log entry for every pair of passes tried.

    Raises
    ------
    ValueError
        When ``effects`` is empty.

    Example
    -------
    >>> from codegen.ir import Effect, Pass
    >>> shadow = Effect("shadow", (Pass("shadow_pass", semantics="pre"), Pass("surface")))
    >>> lighting = Effect("lighting", (Pass("lit"),))
    >>> combined, log = combine_effects([shadow, lighting])
    >>> print(format_log(log))
    merged 'surface' (shadow) + 'lit' (lighting)
    >>> [p.name for p in combined.passes]
    ['shadow_pass', 'surface+lit']
    """
    if not effects:
        raise ValueError("combine_effects needs at least one effect")
    first = effects[0]
    if len(effects) == 1:
        return (first if name is None else replace(first, name=name)), []
    combined, _, log = combine_into(first, None, effects[1:], name)
    return combined, log


def combine_into(base: Effect, labels: Mapping[str, str] | None, more: Sequence[Effect],
                 name: str | None = None) -> tuple[Effect, dict[str, str], list[MergeLogEntry]]:
    """Combine ``more`` into an existing combination ``base`` (the effect library's step 5).

    Parameters
    ----------
    base : Effect
        An effect or an earlier combination.
    labels : mapping of pass name to effect label, or None
        Which effects each pass of ``base`` came from (None: all from ``base.name``).
    more : sequence of Effect
        The effects to add, in order.
    name : str, optional
        Name of the result.

    Returns
    -------
    (Effect, dict, list of MergeLogEntry)
        The combination, its pass labels, and the log of this step only.
    """
    log: list[MergeLogEntry] = []
    labels = dict(labels) if labels is not None else {p.name: base.name for p in base.passes}
    acc = base
    for k, e in enumerate(more):
        acc, labels = _combine_two(acc, labels, e, log, name if k == len(more) - 1 else None)
    return acc, labels, log
