"""What reaches the screen in a combination: dead passes culled, lost effects reported.

After the passes of several effects are merged, two things can go wrong
that no merge condition sees. A pass may be left that nothing shown
depends on (a post effect's own stand-in scene, once the post effect
reads the image of the effects before it): it is culled, as a render
graph culls passes nobody reads. And an effect may no longer reach the
screen at all (two complete surface passes that did not merge: the later
one overwrites the semantic ``surface`` image before anything reads the
earlier one). :func:`losses` finds every such effect and says which pass
wrote what was lost and which pass overwrote it; the caller decides
whether that is an error (``passgraph combine`` exits 1 unless
``--allow-partial``).

Pure: no OpenGL, no files; nothing here changes its arguments.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from codegen.combine.conditions import effect_label
from codegen.combine.pass_facts import pass_textures, written
from codegen.ir import Effect, Pass
from codegen.lifetimes import pass_lifetimes


def _keeps_color(p: Pass) -> bool:
    """Whether what the pass's colour targets held before it still matters after it (no clear, or blending)."""
    return bool(p.outputs) and (p.state.clear.color is None or any(o.blend is not None for o in p.outputs))


def _keeps_depth(p: Pass) -> bool:
    """Whether the pass tests against a depth buffer it does not clear (a z-prepass's reader)."""
    return p.depth is not None and p.kind == "3d" and p.state.depth_test and p.state.clear.depth is None


def _reads(p: Pass) -> set[str]:
    """The textures whose earlier contents the pass depends on."""
    out = {i.texture.name for i in p.inputs}
    if _keeps_color(p):
        out |= {o.texture.name for o in p.outputs}
    if _keeps_depth(p):
        out.add(p.depth.name)
    return out


def reaching(passes: Sequence[Pass], screen: str | None, keep: frozenset[str] = frozenset()) -> list[bool]:
    """For each pass, whether the image on screen (or a kept texture) depends on it.

    Walks the passes backwards from the screen: a pass is needed when it
    writes a texture that a later needed pass (or the screen) reads; its
    inputs then become needed in turn. A write that clears replaces what
    was there, so the writer before it is needed only when this pass keeps
    the old contents (no clear, blending, a depth test on an uncleared
    depth buffer).

    Parameters
    ----------
    passes : sequence of Pass
        In running order.
    screen : str or None
        The texture shown.
    keep : frozenset of str
        Textures kept after the frame (``TextureSpec.keep``): their writers are needed too.

    Returns
    -------
    list of bool
    """
    need = set(keep) | ({screen} if screen else set())
    out = [False] * len(passes)
    for k in range(len(passes) - 1, -1, -1):
        p = passes[k]
        hit = need & set(written(p))
        if not hit:
            continue
        out[k] = True
        reads = _reads(p)
        need -= hit - reads
        need |= reads
    return out


def cull(effect: Effect) -> tuple[Effect, tuple[str, ...]]:
    """The effect without the passes nothing shown depends on, and their names.

    Only whole passes go; lifetimes and the texture table follow. An effect
    whose passes all count comes back as it is.
    """
    if effect.screen is None:
        return effect, ()
    keep = frozenset(n for n, t in effect.textures.items() if t.keep)
    # a pass that writes nothing is a placeholder, not a dead pass
    flags = [f or not written(p) for p, f in zip(effect.passes, reaching(effect.passes, effect.screen, keep),
                                                 strict=True)]
    if all(flags):
        return effect, ()
    gone = tuple(p.name for p, f in zip(effect.passes, flags, strict=True) if not f)
    passes = tuple(p for p, f in zip(effect.passes, flags, strict=True) if f)
    used = {t.name for p in passes for t in pass_textures(p)}
    textures = {n: t for n, t in effect.textures.items() if n in used or t.keep or n == effect.screen}
    exclude = {n for n, t in textures.items() if t.keep or t.image is not None} | {effect.screen}
    lifetimes = {n: s for n, s in pass_lifetimes(passes).items() if n not in exclude}
    return replace(effect, passes=passes, textures=textures, lifetimes=lifetimes,
                   culled=tuple(dict.fromkeys(effect.culled + gone))), gone


@dataclass(frozen=True)
class Loss:
    """An effect that no longer reaches the screen of a combination.

    ``effect`` is its name, ``pass_`` the pass whose output was lost (the
    effect's last pass that wrote something), ``texture`` that output, and
    ``overwritten_by`` the pass that wrote the texture (or the same
    semantic's image read in its place) before anything read it, or None
    when nothing reads it at all.
    """

    effect: str
    pass_: str
    texture: str
    overwritten_by: str | None
    overwriter_effect: str | None = None
    why_apart: str = ""   # the merge log's reason the two passes were kept apart, when it has one

    def format(self) -> str:
        """One line: which effect is lost, where, and by what."""
        head = f"effect {effect_label(self.effect)} does not reach the screen: "
        if self.overwritten_by is None:
            return head + f"nothing shown reads texture '{self.texture}' that its pass '{self.pass_}' writes"
        by = f"pass '{self.overwritten_by}'"
        if self.overwriter_effect:
            by += f" of effect {effect_label(self.overwriter_effect)}"
        text = head + f"texture '{self.texture}' of its pass '{self.pass_}' is replaced by {by} before anything reads it"
        if self.why_apart:
            return text + f"; the two passes could not merge: {self.why_apart}"
        return text + (" (combine surface effects first, then post effects in the order they apply; "
                       "two complete surface passes only combine when they merge)")


def losses(effect: Effect, members: Mapping[str, tuple[str, ...]], order: Sequence[str],
           log: Sequence = ()) -> list[Loss]:
    """Every effect of a combination that no longer reaches its screen.

    Parameters
    ----------
    effect : Effect
        The combination, before culling.
    members : mapping of pass name to tuple of effect names
        Which effects each pass came from (a merged pass, all of them).
    order : sequence of str
        The effects' names in the order they were combined.
    log : sequence of MergeLogEntry
        The merge log: the reason a lost pass and the pass that replaced it
        were kept apart is quoted from it.

    Returns
    -------
    list of Loss
        In ``order``; empty when every effect is seen.
    """
    passes = effect.passes
    if effect.screen is None:
        return []
    keep = frozenset(n for n, t in effect.textures.items() if t.keep)
    flags = reaching(passes, effect.screen, keep)
    alive = {e for p, f in zip(passes, flags, strict=True) if f for e in members.get(p.name, ())}
    out = []
    for name in order:
        if name in alive:
            continue
        own = [k for k, p in enumerate(passes) if name in members.get(p.name, ()) and written(p)]
        if not own:
            continue
        k = own[-1]
        p = passes[k]
        # the output that mattered most: one with a semantic, else the first
        outs = [o.texture for o in p.outputs] or ([p.depth] if p.depth is not None else [])
        tex = next((t for t in outs if t.semantic), outs[0])
        by = _overwriter(passes, k, tex, flags)
        why = _why_apart(log, p.name, by.name, name, members.get(by.name, ())) if by is not None else ""
        out.append(Loss(name, p.name, tex.name, by.name if by is not None else None,
                        "+".join(members.get(by.name, ())) if by is not None else None, why))
    return out


def _overwriter(passes: Sequence[Pass], k: int, tex, flags: Sequence[bool]) -> Pass | None:
    """The pass that took the place of ``tex``, written by pass ``k``.

    The first later pass that writes ``tex`` itself; else the first later
    pass the screen depends on that writes an image of the same semantic,
    or else one of the same semantics group (what is shown instead).
    """
    for q in passes[k + 1:]:
        if tex.name in written(q):
            return q
    later = [q for q, f in zip(passes[k + 1:], flags[k + 1:], strict=True) if f]
    if tex.semantic:
        for q in later:
            if any(t.semantic == tex.semantic for t in written(q).values()):
                return q
    for q in later:
        if q.semantics == passes[k].semantics:
            return q
    return None


def _base(name: str) -> set[str]:
    """The names a pass had before combining made it unique or merged it (``a_2`` -> a; ``a+b`` -> a, b)."""
    out = set()
    for part in name.split("+"):
        head, _, tail = part.rpartition("_")
        out.add(head if head and tail.isdigit() else part)
    return out


def _why_apart(log: Sequence, lost: str, by: str, lost_effect: str, by_effects: Sequence[str]) -> str:
    """The log's reason that the lost pass and the pass that replaced it did not merge ('' if none)."""
    a, b = _base(lost), _base(by)
    for entry in reversed(log):
        if entry.merged:
            continue
        effects = {entry.first_effect, entry.second_effect}
        names = _base(entry.first) | _base(entry.second)
        if (any(lost_effect in e.split("+") for e in effects) and any(x in e.split("+") for e in effects for x in by_effects)
                and names & a and names & b):
            return f"{entry.condition}: {entry.reason}"
    return ""


def mixed_views(effect: Effect, members: Mapping[str, tuple[str, ...]]) -> list[str]:
    """Diagnostics of passes that read images drawn through two different viewer cameras.

    A post effect given after an effect with its own camera processes that
    effect's image, but an input only its own stand-in scene publishes (the
    depth buffer depth of field reads, say) is still drawn through the
    stand-in's camera: the frame then mixes two views and no merge condition
    sees it. Light cameras (shadow maps) are left out: they are meant to
    differ.

    Returns
    -------
    list of str
        One line per effect whose pass mixes views, in pass order.
    """
    flags = reaching(effect.passes, effect.screen, frozenset(n for n, t in effect.textures.items() if t.keep))
    writer: dict[str, int] = {}
    views: list[dict[str, str]] = []   # per pass: camera id -> a pass drawn through it that this one depends on
    out, told = [], set()
    for k, p in enumerate(effect.passes):
        v: dict[str, str] = {}
        if p.camera is not None and p.camera.mode != "light":
            v[p.camera.id] = p.name
        for i in p.inputs:
            w = writer.get(i.texture.name)
            if w is not None:
                for cam, by in views[w].items():
                    v.setdefault(cam, by)
        views.append(v)
        for n in written(p):
            writer[n] = k
        owners = members.get(p.name, ())
        if len(v) > 1 and flags[k] and owners and owners[-1] not in told:
            told.add(owners[-1])
            seen = ", ".join(f"camera '{cam}' (pass '{by}' of effect "
                             f"{effect_label('+'.join(members.get(by, ())))})" for cam, by in v.items())
            out.append(f"effect {effect_label(owners[-1])} mixes two views: its pass '{p.name}' reads images "
                       f"drawn through {seen}; effects that combine must draw through one camera")
    return out
