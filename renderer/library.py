"""The effect library on screen: EffectLibrary's build and release hooks on an EffectRenderer.

:class:`LibraryRenderer` owns an :class:`~codegen.library.EffectLibrary`
and one :class:`~renderer.effect_renderer.EffectRenderer`. The library's ``build``
hook generates the GLSL of every pass of a new combination (or of an effect
being added) and compiles and links its programs; ``release`` lets a
dropped combination's programs go. Activating or deactivating an effect then
rebuilds the renderer for the library's current combination
(:meth:`EffectRenderer.update`, given the sources the build hook generated),
which finds every program already compiled: only textures, framebuffers and
uniform bindings are redone.

Programs are shared by source: :class:`SharedPrograms` is the renderer's
program cache (keyed by a hash of the source text) plus a count of the
built combinations that hold each program, so a program lives while the
renderer draws it or a cached combination holds it. Every effect is shown
under one name (``LibraryRenderer.name``) because the generated shaders name
their effect in a comment; a pass that combining left unchanged therefore
generates the same text in every combination and is compiled once.

The viewer camera is made from the first effect shown and then follows the
user's input (its controllers), whatever is activated later.

This module drives OpenGL through the renderer; it never imports GUI code
and never imports ``nodegraph``.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from codegen.glsl import generate_pass
from codegen.ir import Effect
from codegen.library import EffectLibrary, PassCache
from codegen.linemap import PassSource
from renderer.errors import RenderError
from renderer.programs import ProgramCache
from renderer.effect_renderer import EffectRenderer

Log = Callable[[str], None] | None


class SharedPrograms(ProgramCache):
    """A program cache that also keeps the programs that built combinations hold.

    :meth:`retain` (which the renderer calls with the keys its passes use
    after every rebuild) releases only programs that are neither in use nor
    pinned; :meth:`pin` and :meth:`unpin` count holders per key.

    Parameters
    ----------
    ctx : moderngl.Context
    """

    def __init__(self, ctx):
        super().__init__(ctx)
        self._pins: Counter[str] = Counter()
        self._in_use: set[str] = set()

    def pin(self, keys: Iterable[str]) -> None:
        """Keep the programs of ``keys`` (one count per key) until :meth:`unpin`."""
        self._pins.update(keys)

    def unpin(self, keys: Iterable[str]) -> None:
        """Drop one count per key; programs no longer held or drawn are released."""
        self._pins.subtract(keys)
        for key in [k for k, n in self._pins.items() if n <= 0]:
            del self._pins[key]
        self.sweep()

    def retain(self, keys) -> None:
        """The renderer's passes use ``keys``: release what is neither drawn nor pinned."""
        self._in_use = set(keys)
        self.sweep()

    def sweep(self) -> None:
        """Release every program that is neither in use nor pinned."""
        super().retain(self._in_use | set(self._pins))

    @property
    def pinned(self) -> frozenset[str]:
        """Keys held by at least one built combination."""
        return frozenset(self._pins)


@dataclass(frozen=True)
class BuiltEffect:
    """What the build hook made for one effect or combination (``EffectLibrary.current_built``).

    ``effect`` is the effect as the renderer is given it (renamed to the
    library renderer's name), ``sources`` the generated GLSL per pass,
    ``keys`` the program cache keys, ``compiled`` the passes whose programs
    were compiled anew for it, and ``glsl_s``/``gl_s`` the seconds spent
    generating and compiling.
    """

    effect: Effect
    sources: tuple[PassSource, ...]
    keys: tuple[str, ...]
    compiled: tuple[str, ...]
    glsl_s: float
    gl_s: float


class LibraryRenderer:
    """Effects switched on and off at run time, drawn by one EffectRenderer.

    Parameters
    ----------
    ctx : moderngl.Context
        From :func:`renderer.context.create_headless` or :func:`renderer.context.attach`.
    size : (int, int)
        The viewport in pixels.
    cache_size : int
        The library's cache of combinations (0: none).
    base_dir : path, optional
        Folder for relative model and image paths.
    aliasing, profile : bool
        Passed to the renderer.
    name : str
        The name every effect is shown under (see the module's notes).
    target : str, optional
        GLSL target; by default each effect's own ``glsl``.
    log : callable, optional
        Receives the renderer's phase log.
    cull : bool
        Show combinations without the passes nothing on screen depends on
        (:class:`~codegen.library.EffectLibrary`'s ``cull``).

    Examples
    --------
    >>> lr = LibraryRenderer(create_headless(), size=(640, 480))   # doctest: +SKIP
    >>> lr.add("light", lighting); lr.add("shadow", shadow)
    >>> lr.activate("light"); lr.frame(); lr.activate("shadow"); lr.frame()
    >>> lr.last_compiled         # passes compiled for the last switch: only the merged one
    ['lit+surface']
    >>> lr.read()                # the combination's screen, uint8 RGBA
    """

    def __init__(self, ctx, size: tuple[int, int] = (800, 600), cache_size: int = 5, base_dir=None,
                 aliasing: bool = True, profile: bool = False, name: str = "effect library",
                 target: str | None = None, log: Log = None, cull: bool = False):
        self.ctx = ctx
        self.size = tuple(int(x) for x in size)
        self.base_dir = base_dir
        self.aliasing = aliasing
        self.profile = profile
        self.name = name
        self.target = target
        self.log = log
        self.programs = SharedPrograms(ctx)
        self.renderer: EffectRenderer | None = None
        self.library = EffectLibrary(cache_size=cache_size, build=self.build, release=self.release_built, cull=cull)
        #: passes whose programs the last add, activation or deactivation compiled
        self.last_compiled: list[str] = []
        #: seconds the last switch spent rebuilding the renderer (textures, framebuffers, bindings)
        self.last_switch_s = 0.0
        self._glsl: dict[str, PassCache] = {}
        self._followed: Effect | None = None          # the library's combination shown last
        self._shown_built: BuiltEffect | None = None

    # ------------------------------------------------------------------ hooks
    def build(self, effect: Effect, sources: list[PassSource] | None = None) -> BuiltEffect:
        """The library's build hook: GLSL for every pass, then its program, compiled where it is new.

        Parameters
        ----------
        effect : Effect
        sources : list of PassSource, optional
            Already generated GLSL (one per pass, generated under :attr:`name`).

        Returns
        -------
        BuiltEffect

        Raises
        ------
        CodegenError, ShaderCompileError
            The library then stays as it was.
        """
        shown = replace(effect, name=self.name)
        target = self.target or shown.glsl
        t0 = time.perf_counter()
        if sources is None:
            # the same pass object generates the same text: PassCache keeps it while the pass lives
            cache = self._glsl.setdefault(target, PassCache())
            sources = [cache.get(p, lambda p: generate_pass(p, target, self.name)) for p in shown.passes]
        t1 = time.perf_counter()
        keys, compiled = [], []
        try:
            for p, source in zip(shown.passes, sources):
                misses = self.programs.misses
                _, key = self.programs.get(source, self.log, node=p.origin or p.name)
                keys.append(key)
                if self.programs.misses != misses:
                    compiled.append(p.name)
        except BaseException:
            self.programs.sweep()   # what this build compiled is held by nothing
            raise
        self.programs.pin(keys)
        self.last_compiled += compiled
        t2 = time.perf_counter()
        if target != shown.glsl:
            shown = replace(shown, glsl=target)
        return BuiltEffect(shown, tuple(sources), tuple(keys), tuple(compiled), t1 - t0, t2 - t1)

    def release_built(self, built: BuiltEffect) -> None:
        """The library's release hook: the combination's programs may go once nothing draws them."""
        self.programs.unpin(built.keys)

    # ------------------------------------------------------------------ the library
    def add(self, effect_id: str, effect: Effect) -> None:
        """Add (or replace) an effect; its programs are compiled now. See :meth:`EffectLibrary.add`."""
        self.last_compiled = []
        self.library.add(effect_id, effect)
        self._follow()

    def remove(self, effect_id: str) -> bool:
        """Remove an effect, deactivating it first. Returns False if there was none."""
        self.last_compiled = []
        changed = self.library.remove(effect_id)
        self._follow()
        return changed

    def activate(self, effect_id: str) -> bool:
        """Activate an effect and show the new combination.

        Returns
        -------
        bool
            False (nothing happens) when the effect is missing or already active.

        Raises
        ------
        PassgraphError
            From GLSL generation, compiling, or the renderer's rebuild; the
            library and the screen stay as they were.
        """
        return self._switch(effect_id, self.library.activate, self.library.deactivate)

    def deactivate(self, effect_id: str) -> bool:
        """Deactivate an effect and show the combination of the others (False: it was not active)."""
        active = self.library.active_ids
        old = active.index(effect_id) if effect_id in active else None

        def undo(i):
            # back where it was: the order of the active effects is the order of combining
            self.library.activate(i)
            if old is not None:
                self.library.move(i, old)

        return self._switch(effect_id, self.library.deactivate, undo)

    def move(self, effect_id: str, index: int) -> bool:
        """Move an active effect to ``index`` of the active order and show the result (False: nothing moved)."""
        old = self.library.active_ids.index(effect_id) if effect_id in self.library.active_ids else None
        return self._switch(effect_id, lambda i: self.library.move(i, index),
                            lambda i: self.library.move(i, old))

    @property
    def lost(self) -> tuple[str, ...]:
        """Diagnostics of the active effects that do not reach the screen (see :attr:`EffectLibrary.lost`)."""
        return self.library.lost

    def pass_counts(self) -> dict[str, tuple[int, int]]:
        """Each active effect's passes alone and in the combination (:meth:`EffectLibrary.pass_counts`)."""
        return self.library.pass_counts()

    @property
    def last_log(self):
        """The merge log of the combination on screen (:attr:`EffectLibrary.last_log`)."""
        return self.library.last_log

    def _switch(self, effect_id: str, switch, undo) -> bool:
        """Switch the library and show the result; on a failure to show it, switch back."""
        self.last_compiled = []
        if not switch(effect_id):
            return False
        try:
            self._follow()
        except BaseException:
            undo(effect_id)
            self._follow()
            raise
        return True

    @property
    def active_ids(self) -> tuple[str, ...]:
        """Ids of the active effects, in activation order."""
        return self.library.active_ids

    @property
    def current(self) -> Effect | None:
        """The combination on screen, as the renderer draws it (None when nothing is active)."""
        return self._shown_built.effect if self._shown_built is not None else None

    def _follow(self) -> None:
        """Show the library's current combination when it is not the one it showed last."""
        current = self.library.current
        if current is self._followed:
            return
        self.show(self.library.current_built)
        self._followed = current

    def show(self, built: BuiltEffect | None) -> None:
        """Rebuild the renderer for ``built`` (what :meth:`build` returned), or show nothing (None).

        The library's switches call this; a caller that keeps its own
        :class:`~codegen.library.EffectLibrary` with :meth:`build` and
        :meth:`release_built` as hooks calls it with that library's
        ``current_built``. Programs the build hook compiled are found in the
        cache and the GLSL comes from ``built.sources``; textures,
        framebuffers and bindings are made anew where they changed
        (:meth:`EffectRenderer.update`). :attr:`last_switch_s` is the time
        it took.

        Raises
        ------
        PassgraphError
            From the renderer; what was shown before stays.
        """
        t0 = time.perf_counter()
        if built is not None:
            if self.renderer is None:
                r = EffectRenderer(self.ctx, built.effect, size=self.size, base_dir=self.base_dir,
                                   aliasing=self.aliasing, profile=self.profile)
                r.programs = self.programs     # the renderer's own cache is still empty: nothing to release
                r.build(self.log, sources=list(built.sources))
                self.renderer = r
            else:
                # the build hook generated every pass already: the renderer need not generate it again
                self.renderer.update(built.effect, self.log, sources=list(built.sources))
        # with nothing to show the renderer keeps its objects for the next activation
        self._shown_built = built
        self.last_switch_s = time.perf_counter() - t0

    # ------------------------------------------------------------------ drawing
    def frame(self, time: float | None = None) -> bool:
        """Draw one frame of the current combination; False (nothing drawn) when no effect is active.

        A switch made on :attr:`library` directly is picked up here.
        """
        self._follow()
        if self._shown_built is None:
            return False
        self.renderer.frame(time)
        return True

    def read(self, texture_name: str | None = None) -> np.ndarray:
        """A texture of the combination on screen (its screen by default) as uint8 RGBA, top row first.

        Raises
        ------
        RenderError
            No effect is active.
        """
        self._require_shown()
        return self.renderer.read(texture_name)

    def save_png(self, path, texture_name: str | None = None):
        """Write the screen (or a texture) of the combination on screen as a PNG."""
        self._require_shown()
        return self.renderer.save_png(path, texture_name)

    def _require_shown(self) -> None:
        if self._shown_built is None:
            raise RenderError("no effect of the library is active: activate one first")

    def release(self) -> None:
        """Release the renderer and every program."""
        if self.renderer is not None:
            self.renderer.release()      # releases self.programs with it
            self.renderer = None
        self.programs.release()
        self._followed = self._shown_built = None
