"""Combining effects: the passes of several effects merged into one effect (thesis 5.4).

Independently written effects combine into one :class:`~codegen.ir.Effect`.
:func:`combine_effects` folds them in order; each step (:func:`combine_into`)
does the bookkeeping around merging: cameras, lights and scenes of different
effects with equal definitions become one; textures of the same name that
are not the same texture are renamed (and the GLSL that names them
rewritten, :mod:`codegen.rename`); the pass sequences are split into the
three semantics groups (pre, surface, post) and merged group by group with
:mod:`codegen.combine.merging`, which keeps each effect's own order and logs
every pair tried; inputs whose semantic an earlier pass already produces
read that texture (the thesis's table of outputs by semantic); lifetimes and
the screen texture are recomputed.

Pure: no OpenGL, no GUI, no files. It never changes its arguments (the IR
is frozen); it returns new objects that share the unchanged parts with the
old ones.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import NamedTuple

from codegen.combine.chaining import chain_post, rename_stand_in
from codegen.combine.log import MergeLogEntry
from codegen.combine.merging import Owners, Placed, Slot, label_of, pair_ranges
from codegen.combine.pass_facts import pass_textures, written
from codegen.combine.reach import cull as cull_dead
from codegen.combine.reach import losses, mixed_views
from codegen.combine.retexture import all_textures, retexture, unique_name
from codegen.ir import SEMANTICS, Effect, Pass, TextureSpec
from codegen.lifetimes import pass_lifetimes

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
    return unique_name(value.id, taken_ids)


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
    written_before: set[str] = set()
    out = []
    for p in passes:
        swap = {}
        own = written(p)
        for i in p.inputs:
            t = i.texture
            sub = table.get(t.semantic) if t.semantic else None
            if sub is not None and t.name not in written_before and sub.name != t.name and sub.name not in own:
                swap[t.name] = sub
        if swap:
            p = retexture(p, swap)
        out.append(p)
        for t in written(p).values():
            written_before.add(t.name)
            if t.semantic:
                table[t.semantic] = t
    return out


def _lifetimes(passes: Sequence[Pass], exclude) -> dict[str, tuple[int, int]]:
    """The lifetimes (:func:`codegen.lifetimes.pass_lifetimes`) of the combination's transient textures:
    ``exclude`` (images, kept textures, the screen) is left out."""
    return {n: span for n, span in pass_lifetimes(passes).items() if n not in exclude}


def _combine_two(a: Effect, labels_a: Mapping[str, str], owners_a: Owners, members_a: Mapping[str, tuple[str, ...]],
                 b: Effect, log: list, name: str | None):
    """Combine effect ``b`` into ``a`` (which may already be a combination).

    Returns the combination, its pass labels, for its merged passes which
    effect gave each function and semantic output (for the log), and the
    effects each pass came from.
    """
    label_b = b.name
    # 1. one id for each camera, light and scene definition
    lights, cameras, scenes, light_map, cam_map, canon_camera, canon_scene = _unify_ids(a, b)
    node_map = {k: v for k, v in {**light_map, **cam_map}.items() if k != v}
    b_passes = [_reid_pass(p, canon_camera, canon_scene, node_map) for p in b.passes]

    # 2. B's textures whose names A already uses for another texture get new names
    tex_a, tex_b = all_textures(a), all_textures(b)
    taken = set(tex_a) | set(tex_b)
    tex_renames: dict[str, TextureSpec] = {}
    for n, t in tex_b.items():
        if n in tex_a and not _same_texture(tex_a[n], t):
            new = unique_name(n, taken)
            taken.add(new)
            tex_renames[n] = replace(t, name=new)
    if tex_renames:
        b_passes = [retexture(p, tex_renames) for p in b_passes]

    # 3. post effects chain: B's post passes read the image A shows where they
    # read the 'surface' image of their own surface stage
    b_passes, chained = chain_post(a, b_passes)

    # 4. merge group by group
    drop: dict[str, TextureSpec] = {}
    placed: list[Placed] = []
    for sem in SEMANTICS:
        placed += pair_ranges(_group(a.passes, sem), _group(b_passes, sem), log, labels_a, label_b, drop, owners_a)
    if chained:
        placed = rename_stand_in(placed, chained, taken)
    # passes of a semantics outside the three groups stay, in order, after them
    placed += [Placed(p, p, None, owners_a.get(p.name, {})) for p in a.passes if p.semantics not in SEMANTICS]
    placed += [Placed(p, None, p, {}) for p in b_passes if p.semantics not in SEMANTICS]

    # 5. unique pass names; 'after' follows the new names
    used: set[str] = set()
    names_a: dict[str, str] = {}
    names_b: dict[str, str] = {}
    named = []
    for p, src_a, src_b, owners in placed:
        final = unique_name(p.name, used)
        used.add(final)
        if src_a is not None:
            names_a[src_a.name] = final
        if src_b is not None:
            names_b[src_b.name] = final
        named.append((final, p, src_a, src_b, owners))
    passes: list[Pass] = []
    labels: dict[str, str] = {}
    members: dict[str, tuple[str, ...]] = {}
    owners_out: dict[str, Mapping[Slot, str]] = {}
    for final, p, src_a, src_b, owners in named:
        after = []
        for src, table in ((src_a, names_a), (src_b, names_b)):
            if src is not None:
                after += [table.get(x, x) for x in src.after]
        after = tuple(dict.fromkeys(x for x in after if x != final))
        if final != p.name or after != p.after:
            p = replace(p, name=final, after=after)
        passes.append(p)
        la = label_of(labels_a, src_a) if src_a is not None else None
        labels[final] = la if src_b is None else (label_b if la is None or la == label_b else f"{la}+{label_b}")
        mem = members_a.get(src_a.name, (la,)) if src_a is not None else ()
        members[final] = tuple(dict.fromkeys(mem + ((b.name,) if src_b is not None else ())))
        if owners:
            owners_out[final] = owners

    # 6. readers of dropped outputs and depth buffers read the kept ones
    if drop:
        for k in list(drop):  # follow chains: x dropped for y, y dropped for z
            t, seen = drop[k], {k}
            while t.name in drop and t.name not in seen:
                seen.add(t.name)
                t = drop[t.name]
            drop[k] = t
        passes = [retexture(p, drop) for p in passes]

    # 7. inputs read what an earlier pass produced under the same semantic
    passes = _resolve_semantics(passes)

    # 8. the combined effect's tables
    def kept(n: str | None) -> str | None:
        return drop[n].name if n is not None and n in drop else n

    # the screen: of the two effects' screens, the one written last (the later
    # effect's on a tie). A 'surface' semantic alone does not decide: an effect
    # may give it to an intermediate image (FXAA's scene before antialiasing).
    b_screen = tex_renames[b.screen].name if b.screen in tex_renames else b.screen
    last_write: dict[str, int] = {}
    for k, p in enumerate(passes):
        for n in written(p):
            last_write[n] = k
    candidates = [n for n in (kept(a.screen), kept(b_screen)) if n is not None]
    screen = max(reversed(candidates), key=lambda n: last_write.get(n, -1)) if candidates else None
    textures: dict[str, TextureSpec] = {}
    for p in passes:
        for t in pass_textures(p):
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
    return effect, labels, owners_out, members


class Combination(NamedTuple):
    """What :func:`combine_into` returns: the combination and what it knows of its passes."""

    effect: Effect
    labels: dict[str, str]             # pass name -> the effects it came from, joined with '+'
    log: list[MergeLogEntry]           # this step's merge log
    members: dict[str, tuple[str, ...]]  # pass name -> the names of the effects it came from


def combine_effects(effects: Sequence[Effect], name: str | None = None,
                    cull: bool = True) -> tuple[Effect, list[MergeLogEntry]]:
    """Combine several effects into one, merging their passes where the thesis allows.

    The effects are folded in order: the second is combined into the first,
    the third into that result, and so on. Each step unites cameras, lights
    and scenes with equal definitions (ids made unique where two different
    ones share an id), renames the later effect's textures whose names the
    earlier ones use for other textures (textures with the same semantic and
    definition are shared), points the later effect's post passes at the
    image the earlier ones show (post effects chain in the order given),
    merges the passes group by group with
    :func:`~codegen.combine.merging.merge_ranges`, points readers of
    dropped textures at the kept ones, resolves inputs by semantic against
    what earlier passes produced, and recomputes lifetimes. The screen is
    whichever of the effects' screens is written last (the later effect's
    when they tie).

    Then it checks that every effect still reaches the screen
    (:func:`codegen.combine.reach.losses`) and that no pass mixes images of
    two viewer cameras (:func:`codegen.combine.reach.mixed_views`): the
    diagnostics are in the result's ``lost``, and the caller decides what to do
    (``passgraph combine`` exits 1). Last, passes nothing shown depends on
    are culled (their names added to ``culled``).

    Parameters
    ----------
    effects : sequence of Effect
        At least one. A single effect is returned as it is.
    name : str, optional
        Name of the result; by default the names joined with ``+``.
    cull : bool
        Drop the passes nothing shown depends on (default True).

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
    >>> from codegen.combine import format_log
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
    combined, _, log, members = combine_into(first, None, effects[1:], name)
    return finish(combined, members, [e.name for e in effects], cull=cull, log=log), log


def finish(effect: Effect, members: Mapping[str, tuple[str, ...]], order: Sequence[str],
           cull: bool = True, log: Sequence[MergeLogEntry] = ()) -> Effect:
    """A combination checked for lost effects (``lost``) and, with ``cull``, without its dead passes.

    Parameters
    ----------
    effect : Effect
        What :func:`combine_into` made.
    members : mapping of pass name to tuple of str
        :attr:`Combination.members`.
    order : sequence of str
        The combined effects' names, in order.
    cull : bool
        Drop the passes nothing shown depends on.
    log : sequence of MergeLogEntry
        The merge log, to say why a lost pass did not merge.
    """
    lost = tuple(loss.format() for loss in losses(effect, members, order, log))
    lost += tuple(mixed_views(effect, members))
    if lost:
        effect = replace(effect, lost=lost)
    if cull:
        effect = cull_dead(effect)[0]
    return effect


def combine_into(base: Effect, labels: Mapping[str, str] | None, more: Sequence[Effect],
                 name: str | None = None, members: Mapping[str, tuple[str, ...]] | None = None) -> Combination:
    """Combine ``more`` into an existing combination ``base`` (the effect library's step 5).

    Parameters
    ----------
    base : Effect
        An effect or an earlier combination (not culled: a later effect may
        still read what an earlier one's culled pass would have drawn).
    labels : mapping of pass name to effect label, or None
        Which effects each pass of ``base`` came from (None: all from ``base.name``).
    more : sequence of Effect
        The effects to add, in order.
    name : str, optional
        Name of the result.
    members : mapping of pass name to tuple of effect names, or None
        :attr:`Combination.members` of ``base`` (None: all from ``base.name``).

    Returns
    -------
    Combination
        The combination, its pass labels, the log of this step only, and
        which effects each pass came from.
    """
    log: list[MergeLogEntry] = []
    labels = dict(labels) if labels is not None else {p.name: base.name for p in base.passes}
    members = dict(members) if members is not None else {p.name: (labels[p.name],) for p in base.passes}
    # which effect gave each function and output of a pass merged in this call;
    # a pass of ``base`` speaks for all its elements through its label
    owners: dict[str, Mapping[Slot, str]] = {}
    acc = base
    for k, e in enumerate(more):
        acc, labels, owners, members = _combine_two(acc, labels, owners, members, e, log,
                                                    name if k == len(more) - 1 else None)
    return Combination(acc, labels, log, members)
