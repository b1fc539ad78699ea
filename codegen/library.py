"""The effect library: effects by id, switched on and off at run time (thesis 5.4).

:class:`EffectLibrary` holds effects by id and keeps ``current``, the
combination of the active ones. Combining is not reversible, so every
activation or deactivation makes the combination of the wanted set anew, by
the thesis's six steps: (1) nothing if the effect is missing or already in
that state; (2) a single active effect is used as it is; (3) list the wanted
effects; (4) find the best match in the cache, the largest cached subset of
the wanted set; (5) combine the rest into it; (6) store the result. The
cache is bounded (least recently used entries go first; size 0 turns it off).

Building is a hook: ``build`` is called with each new combination (and with
each single effect when it is added) and what it returns is cached beside
the effect, so a cache hit reuses it. The renderer layer passes a hook that
generates GLSL and builds GL programs; ``release`` is called when a built
object is dropped. A combination shares every pass it did not change with
the effects it came from (same object), so a hook can redo work only for the
new passes, as the thesis compiles only those: :class:`PassCache` keeps what
was made from each pass while the pass lives. This module itself never
imports OpenGL or a GUI.
"""

from __future__ import annotations

import time
import weakref
from collections import OrderedDict, deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from codegen.combine import MergeLogEntry, combine_into, finish
from codegen.ir import Effect, Pass

#: what ``Action.cache`` says about the cache for one action
HIT, PARTIAL, MISS, NONE = "hit", "partial", "miss", "n/a"


@dataclass
class LibraryStats:
    """Counts of cache lookups: full hits, partial hits (a cached subset was
    extended) and misses (combined from scratch)."""

    hits: int = 0
    partial_hits: int = 0
    misses: int = 0


@dataclass(frozen=True)
class Action:
    """One activation or deactivation, as in the thesis's Tables 6.3 and 6.4.

    ``cache`` is ``"hit"``, ``"partial"``, ``"miss"`` or ``"n/a"`` (no lookup:
    one or no effect active). ``merged_effects`` is how many effects were
    combined in, ``merged_passes`` how many pairs of passes merged doing it,
    ``active_effects`` and ``active_passes`` the state afterwards.
    ``combine_s`` and ``build_s`` are the seconds spent combining and in the
    build hook; ``total_s`` the whole call.
    """

    effect_id: str
    action: str
    cache: str
    merged_effects: int
    merged_passes: int
    active_effects: int
    active_passes: int
    combine_s: float
    build_s: float
    total_s: float


@dataclass
class _Entry:
    effect: Effect                      # as combined: later effects fold into this
    labels: dict[str, str]
    log: list[MergeLogEntry]
    built: Any = None
    order: tuple[str, ...] = ()
    members: dict[str, tuple[str, ...]] | None = None
    shown: Effect | None = None         # checked for lost effects and, with cull, without dead passes


class EffectLibrary:
    """Effects by id, a current combination of the active ones, and a cache of combinations.

    Parameters
    ----------
    cache_size : int
        How many combinations to keep (least recently used dropped first);
        0 turns the cache off. Single effects are not combinations and are
        always kept while they are in the library.
    build : callable, optional
        ``build(effect) -> object``, called for every new combination and for
        every effect added; the result is cached with it (``current_built``).
    release : callable, optional
        ``release(object)``, called with a built object when it is dropped.
    cull : bool
        Show combinations without the passes nothing on screen depends on
        (a post effect's own stand-in scene, say). ``build`` and
        :attr:`current` get the culled combination; later effects still fold
        into the whole one. Default False.

    The order of activation is the order of combining: post effects apply
    in that order (:meth:`move` changes it). A cached combination is
    reused only for the same effects in the same order.

    Example
    -------
    >>> from codegen.ir import Effect, Pass
    >>> lib = EffectLibrary(cache_size=5)
    >>> lib.add("shadow", Effect("shadow", (Pass("shadow_pass", semantics="pre"), Pass("surface"))))
    >>> lib.add("light", Effect("lighting", (Pass("lit"),)))
    >>> lib.activate("light"), lib.activate("shadow")
    (True, True)
    >>> lib.current.name, [p.name for p in lib.current.passes], lib.last_action.cache
    ('lighting+shadow', ['shadow_pass', 'lit+surface'], 'miss')
    """

    def __init__(self, cache_size: int = 5, build: Callable[[Effect], Any] | None = None,
                 release: Callable[[Any], None] | None = None, cull: bool = False):
        if cache_size < 0:
            raise ValueError(f"cache_size must be 0 or more, got {cache_size}")
        self.cache_size = cache_size
        self.build = build
        self.release = release
        self.cull = cull
        self._effects: dict[str, Effect] = {}
        self._singles: dict[str, _Entry] = {}
        self._active: list[str] = []
        self._cache: OrderedDict[frozenset[str], _Entry] = OrderedDict()
        self._current: _Entry | None = None
        self.stats = LibraryStats()
        # bounded: an application may toggle effects for hours
        self.history: deque[Action] = deque(maxlen=1000)

    # -- contents ------------------------------------------------------

    def __contains__(self, effect_id: str) -> bool:
        return effect_id in self._effects

    def __len__(self) -> int:
        return len(self._effects)

    @property
    def ids(self) -> tuple[str, ...]:
        """Ids of every effect in the library, in the order they were added."""
        return tuple(self._effects)

    def effect(self, effect_id: str) -> Effect:
        """The effect stored under ``effect_id`` (KeyError if there is none)."""
        return self._effects[effect_id]

    def add(self, effect_id: str, effect: Effect) -> None:
        """Add an effect, or replace the one stored under that id.

        Replacing drops every cached combination that contains the id and,
        when the effect is active, rebuilds the current combination.
        """
        # build first: an effect the hook refuses leaves the library as it was
        single = _Entry(effect, {p.name: effect.name for p in effect.passes}, [], self._build(effect), (effect_id,),
                        {p.name: (effect.name,) for p in effect.passes}, effect)
        replacing = effect_id in self._effects
        if replacing:
            self._forget(effect_id)
        self._effects[effect_id] = effect
        self._singles[effect_id] = single
        if replacing and effect_id in self._active:
            self._refresh(effect_id, "replace")

    def remove(self, effect_id: str) -> bool:
        """Remove an effect (deactivating it first). Returns False if there was none."""
        if effect_id not in self._effects:
            return False
        if effect_id in self._active:
            self.deactivate(effect_id)
        self._forget(effect_id)
        del self._effects[effect_id]
        return True

    def _forget(self, effect_id: str) -> None:
        for key in [k for k in self._cache if effect_id in k]:
            self._drop(self._cache.pop(key))
        single = self._singles.pop(effect_id, None)
        if single is not None:
            self._drop(single)

    def clear_cache(self) -> None:
        """Drop every cached combination (the current one stays in use)."""
        for entry in self._cache.values():
            self._drop(entry)
        self._cache.clear()

    @property
    def cached(self) -> tuple[frozenset[str], ...]:
        """The id sets of the cached combinations, least recently used first."""
        return tuple(self._cache)

    # -- state -----------------------------------------------------------

    @property
    def active_ids(self) -> tuple[str, ...]:
        """Ids of the active effects, in the order they were activated."""
        return tuple(self._active)

    @property
    def current(self) -> Effect | None:
        """The combination of the active effects as shown (None when none is active).

        Its ``lost`` lists the effects that no longer reach the screen
        (:func:`codegen.combine.finish`); with ``cull`` its dead passes are gone.
        """
        if self._current is None:
            return None
        return self._current.shown if self._current.shown is not None else self._current.effect

    @property
    def lost(self) -> tuple[str, ...]:
        """Diagnostics of the active effects that do not reach the screen (empty when all do)."""
        return self.current.lost if self._current is not None else ()

    def pass_counts(self) -> dict[str, tuple[int, int]]:
        """For each active effect: (its passes alone, the passes of the current combination it is in).

        A merged pass counts for every effect it came from, so the second
        figures may add up to more than the combination's passes.
        """
        cur = self.current
        if cur is None:
            return {}
        members = self._current.members or {}
        out = {}
        for eid in self._active:
            e = self._effects[eid]
            out[eid] = (len(e.passes), sum(1 for p in cur.passes if e.name in members.get(p.name, (cur.name,))))
        return out

    def move(self, effect_id: str, index: int) -> bool:
        """Move an active effect to position ``index`` of the active order and rebuild the combination.

        Returns False (and nothing happens) when the effect is not active or already there.
        """
        if effect_id not in self._active:
            return False
        old = self._active.index(effect_id)
        index = max(0, min(index, len(self._active) - 1))
        if old == index:
            return False
        self._active.insert(index, self._active.pop(old))
        try:
            self._refresh(effect_id, "move")
        except BaseException:
            self._active.insert(old, self._active.pop(index))
            raise
        return True

    @property
    def current_built(self) -> Any:
        """What ``build`` returned for :attr:`current` (None without a hook)."""
        return self._current.built if self._current is not None else None

    @property
    def last_log(self) -> list[MergeLogEntry]:
        """The merge log of the current combination, every step that made it."""
        return list(self._current.log) if self._current is not None else []

    @property
    def last_action(self) -> Action | None:
        """The record of the latest activation, deactivation or replacement (None before any)."""
        return self.history[-1] if self.history else None

    def is_active(self, effect_id: str) -> bool:
        """Whether the effect stored under ``effect_id`` is active."""
        return effect_id in self._active

    # -- switching -------------------------------------------------------

    def activate(self, effect_id: str) -> bool:
        """Activate an effect and rebuild the combination.

        Returns
        -------
        bool
            False (and nothing happens) when the effect is missing or already active.

        Raises
        ------
        PassgraphError
            Whatever the build hook raises for the new combination (a
            :class:`~codegen.diagnostics.CodegenError` from GLSL generation, say);
            the library then stays as it was.
        """
        if effect_id not in self._effects or effect_id in self._active:
            return False
        self._active.append(effect_id)
        try:
            self._refresh(effect_id, "activate")
        except BaseException:
            # combining or the build hook failed: stay as before
            self._active.remove(effect_id)
            raise
        return True

    def deactivate(self, effect_id: str) -> bool:
        """Deactivate an effect and rebuild the combination of the others.

        Returns
        -------
        bool
            False (and nothing happens) when the effect is missing or not active.
        """
        if effect_id not in self._effects or effect_id not in self._active:
            return False
        index = self._active.index(effect_id)
        del self._active[index]
        try:
            self._refresh(effect_id, "deactivate")
        except BaseException:
            self._active.insert(index, effect_id)
            raise
        return True

    def _refresh(self, effect_id: str, action: str) -> None:
        t0 = time.perf_counter()
        combine_s = build_s = 0.0
        merged_effects = merged_passes = 0
        cache = NONE
        wanted = self._active
        if not wanted:
            entry = None
        elif len(wanted) == 1:
            # step 2: one effect is used as it is
            entry = self._singles[wanted[0]]
        else:
            key = frozenset(wanted)
            entry = self._cache.get(key)
            if entry is not None and entry.order != tuple(wanted):
                entry = None  # the same effects in another order combine differently
            if entry is not None:
                cache = HIT
                self.stats.hits += 1
                self._cache.move_to_end(key)
            else:
                base = self._best_match(key)
                cache = MISS if base is None else PARTIAL
                if base is None:
                    base = self._singles[wanted[0]]
                rest = [i for i in wanted if i not in base.order]
                c0 = time.perf_counter()
                effect, labels, log, members = combine_into(base.effect, base.labels,
                                                            [self._effects[i] for i in rest], members=base.members)
                shown = finish(effect, members, [self._effects[i].name for i in wanted], cull=self.cull,
                               log=base.log + log)
                combine_s = time.perf_counter() - c0
                merged_effects = len(rest)
                merged_passes = sum(1 for e in log if e.merged)
                b0 = time.perf_counter()
                built = self._build(shown)
                build_s = time.perf_counter() - b0
                entry = _Entry(effect, labels, base.log + log, built, base.order + tuple(rest), members, shown)
                # counted once it worked: a failed build leaves the statistics alone
                if cache == MISS:
                    self.stats.misses += 1
                else:
                    self.stats.partial_hits += 1
                self._store(key, entry)
        previous = self._current
        self._current = entry
        if previous is not None and previous is not entry and not self._kept(previous):
            self._drop(previous)
        self.history.append(Action(
            effect_id, action, cache, merged_effects, merged_passes, len(wanted),
            len(self.current.passes) if entry is not None else 0,
            combine_s, build_s, time.perf_counter() - t0))

    def _best_match(self, wanted: frozenset[str]) -> _Entry | None:
        """Step 4: the cached combination of the most wanted effects and no others, in the wanted order."""
        best_key = None
        order = tuple(self._active)
        for key, e in self._cache.items():
            if key < wanted and e.order == order[:len(e.order)] and (best_key is None or len(key) > len(best_key)):
                best_key = key
        if best_key is None:
            return None
        self._cache.move_to_end(best_key)
        return self._cache[best_key]

    def _store(self, key: frozenset[str], entry: _Entry) -> None:
        """Step 6: keep the result, dropping the least recently used beyond cache_size."""
        if self.cache_size == 0:
            return
        self._cache[key] = entry
        self._cache.move_to_end(key)
        while len(self._cache) > self.cache_size:
            _, old = self._cache.popitem(last=False)
            self._drop(old)

    def _kept(self, entry: _Entry) -> bool:
        return any(entry is e for e in self._cache.values()) or any(entry is e for e in self._singles.values())

    def _build(self, effect: Effect) -> Any:
        return self.build(effect) if self.build is not None else None

    def _drop(self, entry: _Entry) -> None:
        """Release what was built for ``entry``, unless it is the combination in use."""
        if self.release is not None and entry.built is not None and entry is not self._current:
            self.release(entry.built)
            entry.built = None

    def combinations(self) -> Mapping[frozenset[str], Effect]:
        """The cached combinations by id set (a copy)."""
        return {k: e.effect for k, e in self._cache.items()}


class PassCache:
    """What a build hook made from each pass, kept while that pass object lives.

    Combining keeps the passes it does not change (the same objects), so a
    hook that asks this cache builds only the passes a combination created.
    Passes are told apart by identity, not by value: comparing two passes by
    value would cost more than it saves.

    Example
    -------
    >>> glsl = PassCache()                                          # doctest: +SKIP
    >>> def build(effect):
    ...     return [glsl.get(p, lambda p: generate_pass(p, "330")) for p in effect.passes]
    >>> lib = EffectLibrary(build=build)
    """

    def __init__(self):
        self._items: dict[int, tuple[weakref.ref, Any]] = {}
        self.made = 0
        self.reused = 0

    def get(self, p: Pass, make: Callable[[Pass], Any]) -> Any:
        """``make(p)``, or what it returned the last time for this same pass object."""
        key = id(p)
        item = self._items.get(key)
        if item is not None and item[0]() is p:
            self.reused += 1
            return item[1]
        value = make(p)
        self.made += 1

        def forget(ref, key=key, items=self._items):
            # only this entry: a newer pass may have been given the same id since
            if items.get(key, (None,))[0] is ref:
                del items[key]

        self._items[key] = (weakref.ref(p, forget), value)
        return value

    def __len__(self) -> int:
        return len(self._items)
