"""The merge conditions: whether two passes can become one, and if not, why (thesis 5.4).

:func:`can_merge` runs one small check per condition, in the order of
:data:`CONDITIONS`, and returns the first refusal as a :class:`MergeCheck`
whose reason names both passes, their effects and what differs. The wording
of those reasons is part of the command line's output, so it is kept here
beside the checks that give it.

Pure: no OpenGL, no GUI, no files. It only reads passes; merging them is
:mod:`codegen.combine.merging`'s job.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields, replace

from codegen.combine.pass_facts import clear_parts, declared_attributes, is_empty, samples, stages, symbols, written
from codegen.cube import is_cube_pass
from codegen.ir import ATTRIBUTES, FunctionSpec, Pass, Size, UniformSpec

#: The most colour targets one pass may write (GL_MAX_DRAW_BUFFERS is at least 8).
MAX_COLOR_TARGETS = 8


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
class _Pair:
    """The two passes under test, how reasons name them, and their effects' lights."""

    a: Pass
    b: Pass
    # how the reasons name the passes ("pass 'blur' of effect glow"), as in f"{A} and {B}"
    A: str
    B: str
    lights_a: Mapping | None
    lights_b: Mapping | None


# --------------------------------------------------------------------------
# describing things in reasons


def effect_label(effect: str) -> str:
    """An effect's name as reasons and diagnostics quote it: in quotes when it holds a space."""
    return f"'{effect}'" if any(c.isspace() for c in effect) else effect


_label = effect_label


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


def _both(who: str, one: str, several: str) -> str:
    """``who`` followed by the verb that agrees with it: one pass or ``X and Y``."""
    return f"{who} {one if ' and ' not in who else several}"


def _fmt_value(v) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) + ")"
    if isinstance(v, float):
        return f"{v:g}"
    return repr(v) if isinstance(v, str) else str(v)


def _first_difference(x, y, skip: tuple[str, ...] = ("id",)) -> str | None:
    """Name of the first dataclass field (other than ``skip``) in which x and y differ."""
    for f in fields(x):
        if f.name not in skip and getattr(x, f.name) != getattr(y, f.name):
            return f.name
    return None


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
    """Why two scenes are not the same scene, or None when they are (lights compared as for cameras)."""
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


# --------------------------------------------------------------------------
# the checks: each returns the reason its condition fails, or None


def _mergeable(pr: _Pair) -> str | None:
    if not pr.a.mergeable or not pr.b.mergeable:
        who = " and ".join(w for w, p in ((pr.A, pr.a), (pr.B, pr.b)) if not p.mergeable)
        return f"{_both(who, 'is', 'are')} marked not mergeable"
    return None


def _kind(pr: _Pair) -> str | None:
    if pr.a.kind != pr.b.kind:
        return f"{pr.A} is a {pr.a.kind.upper()} pass and {pr.B} a {pr.b.kind.upper()} pass"
    return None


def _semantics(pr: _Pair) -> str | None:
    if pr.a.semantics != pr.b.semantics:
        return f"{pr.A} is a {pr.a.semantics} pass and {pr.B} a {pr.b.semantics} pass"
    return None


def _viewport(pr: _Pair) -> str | None:  # 1
    if pr.a.viewport != pr.b.viewport:
        return f"{pr.A} renders at {_size_words(pr.a.viewport)} and {pr.B} at {_size_words(pr.b.viewport)}"
    return None


def _culling(pr: _Pair) -> str | None:  # 2: a pass that culls nothing merges with any culling
    ca, cb = pr.a.state.cull, pr.b.state.cull
    if ca != cb and "none" not in (ca, cb):
        return f"{pr.A} {_CULL_WORDS.get(ca, ca)} and {pr.B} {_CULL_WORDS.get(cb, cb)}"
    return None


def _depth(pr: _Pair) -> str | None:  # 3
    sa, sb, A, B = pr.a.state, pr.b.state, pr.A, pr.B
    if (sa.depth_test, sa.depth_write) != (sb.depth_test, sb.depth_write):
        return (f"{A} has depth test {_on(sa.depth_test)} and depth write {_on(sa.depth_write)}, "
                f"{B} depth test {_on(sb.depth_test)} and depth write {_on(sb.depth_write)}")
    if sa.depth_test and sa.depth_func != sb.depth_func:
        return f"{A} tests depth with '{sa.depth_func}' and {B} with '{sb.depth_func}'"
    return None


def _stencil(pr: _Pair) -> str | None:  # 4: passgraph merges no pass that uses the stencil test
    sa, sb = pr.a.state, pr.b.state
    if sa.stencil is not None or sb.stencil is not None:
        who = " and ".join(w for w, s in ((pr.A, sa), (pr.B, sb)) if s.stencil is not None)
        return f"{_both(who, 'uses', 'use')} the stencil test"
    return None


def _scissor(pr: _Pair) -> str | None:  # 5
    sa, sb = pr.a.state, pr.b.state
    if sa.scissor != sb.scissor:
        def sc(s):
            return f"scissor {s.scissor}" if s.scissor is not None else "no scissor"
        return f"{pr.A} uses {sc(sa)} and {pr.B} {sc(sb)}"
    return None


def _multisampling(pr: _Pair) -> str | None:  # 6
    ma, mb = samples(pr.a), samples(pr.b)
    if ma != mb:
        def ms(n):
            return f"with {n} samples" if n else "without multisampling"
        return f"{pr.A} renders {ms(ma)} and {pr.B} {ms(mb)}"
    return None


def _uniforms(pr: _Pair) -> str | None:  # 7
    ua = {u.name: u for u in pr.a.uniforms}
    for u in pr.b.uniforms:
        v = ua.get(u.name)
        if v is not None and (v.type, v.array) != (u.type, u.array):
            return f"uniform '{u.name}' is {_utype(v)} in {pr.A} and {_utype(u)} in {pr.B}"
    return None


def _varyings(pr: _Pair) -> str | None:  # 8
    va = {v.name: v for v in pr.a.varyings}
    for v in pr.b.varyings:
        w = va.get(v.name)
        if w is None:
            continue
        if w.type != v.type:
            return f"varying '{v.name}' is {w.type} in {pr.A} and {v.type} in {pr.B}"
        if w.flat != v.flat:
            return (f"varying '{v.name}' is {'flat' if w.flat else 'smooth'} in {pr.A} "
                    f"and {'flat' if v.flat else 'smooth'} in {pr.B}")
    return None


def _functions(pr: _Pair) -> str | None:  # 9: the priority rule needs two different priorities
    fa: dict[str, list[FunctionSpec]] = {}
    for f in pr.a.functions:
        fa.setdefault(f.name, []).append(f)
    for f in pr.b.functions:
        for g in fa.get(f.name, ()):
            shared = stages(f.stage) & stages(g.stage)
            if shared and f.priority == g.priority and not _same_function(f, g):
                stage = "vertex" if "vertex" in shared else "fragment"
                return (f"function '{f.name}' is in the {stage} shader of both {pr.A} and {pr.B} "
                        f"with the same priority {f.priority}")
    return None


def _inputs(pr: _Pair) -> str | None:  # 10
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    wa, wb = written(a), written(b)
    for i in b.inputs:
        if i.texture.name in wa:
            return f"{B} reads texture '{i.texture.name}' that {A} writes"
    for i in a.inputs:
        if i.texture.name in wb:
            return f"{A} reads texture '{i.texture.name}' that {B} writes"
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
                    return f"texture '{s.name}' is read as {x} in {A} and as {y} in {B}"
                return f"texture '{s.name}' is read with {what} {x} in {A} and {y} in {B}"
    return None


def _same_output(oa, ob) -> bool:
    """Whether two outputs are one: the same texture, code, mask and priority, and neither blends."""
    return (oa.blend is None and ob.blend is None and oa.code == ob.code and oa.color_mask == ob.color_mask
            and replace(oa.texture, origin="") == replace(ob.texture, origin=""))


def _outputs(pr: _Pair) -> str | None:  # 11
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    united = 0
    for ob in b.outputs:
        tb, sem = ob.texture, ob.texture.semantic
        for oa in a.outputs:
            ta = oa.texture
            if sem and ta.semantic == sem:
                united += 1
                pre = f"outputs '{ta.name}' of {A} and '{tb.name}' of {B} share semantic '{sem}' but"
                if ta.channels != tb.channels:
                    return f"{pre} have {ta.channels} and {tb.channels} channels"
                if oa.color_mask != ob.color_mask:
                    return f"{pre} have colour masks {_mask_words(oa.color_mask)} and {_mask_words(ob.color_mask)}"
                # the same output in both (one shared surface definition) is simply kept once
                if oa.priority == ob.priority and not _same_output(oa, ob):
                    return f"{pre} have the same priority {oa.priority}"
                if oa.blend is not None or ob.blend is not None:
                    return f"{pre} {'the first' if oa.blend is not None else 'the second'} blends"
                break
            if ta.name == tb.name:
                if ta.semantic != tb.semantic:
                    return (f"texture '{ta.name}' is written with semantic '{ta.semantic}' in {A} "
                            f"and '{tb.semantic}' in {B}")
                return f"{A} and {B} both write texture '{ta.name}'"
    n_targets = len(a.outputs) + len(b.outputs) - united
    if n_targets > MAX_COLOR_TARGETS:
        return (f"{A} and {B} together write {n_targets} colour targets, "
                f"more than the {MAX_COLOR_TARGETS} a pass may have")
    return None


def _camera(pr: _Pair) -> str | None:  # 12: a 3D pass always draws through its camera; 2D ones may
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    if a.kind == "3d" and (a.camera is None) != (b.camera is None):
        has, lacks = (A, B) if a.camera is not None else (B, A)
        return f"{has} draws through camera '{(a.camera or b.camera).id}' and {lacks} has no camera"
    if a.camera is not None and b.camera is not None:
        diff = _camera_difference(a.camera, b.camera, pr.lights_a, pr.lights_b)
        if diff is not None:
            return (f"{A} draws through camera '{a.camera.id}' and {B} through camera "
                    f"'{b.camera.id}', which differ in {diff}")
    return None


def _scene(pr: _Pair) -> str | None:  # 13: as for the camera
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    if a.kind == "3d" and (a.scene is None) != (b.scene is None):
        has, lacks = (A, B) if a.scene is not None else (B, A)
        return f"{has} draws scene '{(a.scene or b.scene).id}' and {lacks} has no scene"
    if a.scene is not None and b.scene is not None:
        diff = _scene_difference(a.scene, b.scene, pr.lights_a, pr.lights_b)
        if diff is not None:
            return f"{A} draws scene '{a.scene.id}' and {B} scene '{b.scene.id}', which differ in {diff}"
    if a.models != b.models:     # a pass drawing a subset of the scene's models draws other meshes
        def shown(p):
            return "all its models" if p.models is None else f"its models {list(p.models)}"
        return f"{A} draws {shown(a)} and {B} {shown(b)}"
    return None


def _light_space(pr: _Pair) -> str | None:  # 14: lights are given in the pass's space, in 2D passes too
    a, b = pr.a, pr.b
    if (a.lights or b.lights) and a.space != b.space:
        return f"{pr.A} gives lights in {a.space} space and {pr.B} in {b.space} space"
    return None


def _depth_buffer(pr: _Pair) -> str | None:  # 15
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    if a.kind == "3d" and a.depth is not None and b.depth is not None:
        da, db = a.depth, b.depth
        if da.semantic and db.semantic and da.semantic != db.semantic:
            return (f"depth buffers '{da.name}' of {A} and '{db.name}' of {B} have "
                    f"semantics '{da.semantic}' and '{db.semantic}'")
        if max(da.samples, 1) != max(db.samples, 1):
            return (f"depth buffers '{da.name}' of {A} and '{db.name}' of {B} have "
                    f"{da.samples} and {db.samples} samples")
    return None


def _geometry_varyings(pr: _Pair) -> str | None:  # 16
    # geometry varyings are transformed into the pass's space; user varyings
    # of one name must compute the same value
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    if a.kind == "3d" and (a.attributes or b.attributes) and a.space != b.space:
        attrs = ", ".join(x for x in ATTRIBUTES if x in a.attributes or x in b.attributes)
        return f"{A} interpolates {attrs} in {a.space} space and {B} in {b.space} space"
    va = {v.name: v for v in a.varyings}
    for v in b.varyings:
        w = va.get(v.name)
        if w is not None and (w.vertex_code != v.vertex_code or w.fragment_code != v.fragment_code):
            which = "vertex" if w.vertex_code != v.vertex_code else "fragment"
            return f"varying '{v.name}' has a different {which} transform in {A} and in {B}"
    return None


def _names(pr: _Pair) -> str | None:
    # one name, one thing; a standard attribute's name is taken only where
    # the pass declares it, which the merged pass does if either half does
    a, b, A, B = pr.a, pr.b, pr.A, pr.B
    syms_a, syms_b = symbols(a), symbols(b)
    for name, kind in syms_b.items():
        other = syms_a.get(name)
        if other is not None and other != kind:
            return f"'{name}' is a {other} in {A} and a {kind} in {B}"
    for syms, attrs, user, owner in ((syms_b, declared_attributes(a), B, A), (syms_a, declared_attributes(b), A, B)):
        for name in attrs:
            if name in syms:
                return f"'{name}' is a {syms[name]} in {user} and a standard attribute in {owner}"
    return None


def _clear(pr: _Pair) -> str | None:
    # only the clears that matter to both halves must agree
    sa, sb = pr.a.state, pr.b.state
    (ca_col, ca_dep), (cb_col, cb_dep) = clear_parts(pr.a), clear_parts(pr.b)
    if ca_col and cb_col and sa.clear.color != sb.clear.color:
        def cw(c):
            return f"clears colour to {_fmt_value(c)}" if c is not None else "keeps its colour targets"
        return f"{pr.A} {cw(sa.clear.color)} and {pr.B} {cw(sb.clear.color)}"
    if ca_dep and cb_dep and sa.clear.depth != sb.clear.depth:
        def dw(d):
            return f"clears depth to {d:g}" if d is not None else "keeps its depth"
        return f"{pr.A} {dw(sa.clear.depth)} and {pr.B} {dw(sb.clear.depth)}"
    return None


def _cube(pr: _Pair) -> str | None:
    # a cube pass draws six faces through face cameras: it merges only with another cube pass
    a_cube, b_cube = is_cube_pass(pr.a), is_cube_pass(pr.b)
    if a_cube != b_cube:
        drawn, flat = (pr.A, pr.B) if a_cube else (pr.B, pr.A)
        return f"{drawn} draws the six faces of a cube texture and {flat} draws 2D targets"
    return None


_Check = Callable[[_Pair], "str | None"]

# what must agree before the empty-pass rule applies
_PASS_CHECKS: tuple[tuple[str, _Check], ...] = (
    ("mergeable", _mergeable), ("kind", _kind), ("semantics", _semantics), ("cube", _cube),
)
# the thesis's conditions, then passgraph's two
_CONTENT_CHECKS: tuple[tuple[str, _Check], ...] = (
    ("1 viewport", _viewport), ("2 culling", _culling), ("3 depth", _depth), ("4 stencil", _stencil),
    ("5 scissor", _scissor), ("6 multisampling", _multisampling), ("7 uniforms", _uniforms),
    ("8 varyings", _varyings), ("9 functions", _functions), ("10 inputs", _inputs), ("11 outputs", _outputs),
    ("12 camera", _camera), ("13 scene", _scene), ("14 light space", _light_space),
    ("15 depth buffer", _depth_buffer), ("16 geometry varyings", _geometry_varyings),
    ("names", _names), ("clear", _clear),
)

#: The checks of :func:`can_merge`, in the order they are made. The numbered
#: ones are the thesis's conditions 1-16; ``names`` and ``clear`` are two
#: checks passgraph adds so that a merged pass still generates valid GLSL and
#: clears no target that one of its halves meant to keep.
CONDITIONS = tuple(name for name, _ in _PASS_CHECKS + _CONTENT_CHECKS)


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
    pair = _Pair(a, b, _where(a, effect_a), _where(b, effect_b), lights_a, lights_b)
    for condition, check in _PASS_CHECKS:
        reason = check(pair)
        if reason is not None:
            return MergeCheck(False, condition, reason)
    if is_empty(a) and is_empty(b):
        return MergeCheck(True, "empty", f"{pair.A} and {pair.B} are both empty")
    for condition, check in _CONTENT_CHECKS:
        reason = check(pair)
        if reason is not None:
            return MergeCheck(False, condition, reason)
    return MergeCheck(True, "", "all conditions hold")
