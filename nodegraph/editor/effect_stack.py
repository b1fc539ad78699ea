"""The effect stack behind the Effects panel: effect files switched on and off through the effect library.

:class:`EffectStack` is a list of effect files, each compiled from its file
(``nodegraph.compiler``) and added to a :class:`codegen.library.EffectLibrary`
under its own id. Each entry has an on/off state and a place in the stack;
switching one goes through the library's ``activate`` / ``deactivate``, so
the library's cache decides whether the combination is reused (a hit),
extended (partial) or combined anew (a miss), and the library's
``current`` is what the preview shows.

The library keeps its active effects in the order they were activated and
combines in that order; the stack keeps the library's order equal to its
own, from the top down: switching on an effect above others that are on
first switches those off and then on again after it (each a library action,
all reported). Moving an effect that is on is one library ``move``: the
library's cache is keyed by the effects and their order, so the same
effects in another order combine anew, and the combinations cached in the
old order stay for when they are wanted again.

After each change the stack reports what the library says about the
combination shown: each effect's passes alone and in the combination
(``pass_counts``), the passes culled because nothing on screen depends on
them, and the ``lost`` diagnostics, one line per effect that no longer
reaches the screen (naming the effect, its pass and the pass that
overwrote it). The library culls by default here, as ``passgraph combine``
does.

This module is plain Python (no Dear PyGui, no OpenGL): the panel
(``effects_panel``) only shows what it says, and the tests drive it without
a window. The document being edited is never touched: the stack is a view
for trying combinations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from codegen.diagnostics import PassgraphError
from codegen.library import EffectLibrary
from nodegraph.compiler import compile_file


@dataclass
class StackEntry:
    """One effect file in the stack.

    ``effect`` is the compiled effect (None when the file failed to
    compile, and then ``error`` says why); ``enabled`` whether the user
    switched it on.
    """

    effect_id: str
    path: Path
    effect: object = None
    error: str = ""
    enabled: bool = False

    @property
    def passes(self) -> int:
        """How many passes the effect has alone (0 when it did not compile)."""
        return len(getattr(self.effect, "passes", ()) or ())

    @property
    def label(self) -> str:
        """The entry as the panel names it: the file name and the effect's own name."""
        name = getattr(self.effect, "name", None)
        return f"{self.path.name} ({name})" if name else self.path.name


@dataclass
class StackChange:
    """What one change of the stack did: the library actions in order, and a refusal if there was one."""

    actions: list = field(default_factory=list)
    error: str = ""

    @property
    def cache(self) -> str:
        """The cache result of the action that made the combination now shown ("hit", "miss", ...)."""
        return self.actions[-1].cache if self.actions else ""


@dataclass(frozen=True)
class EntryView:
    """One entry of a :class:`StackView`: what the panel shows for an effect file."""

    effect_id: str
    label: str
    enabled: bool
    passes: int
    error: str
    #: how many passes of the combination shown come from this effect (0 when it is off)
    in_combination: int = 0


@dataclass(frozen=True)
class StackView:
    """A copy of the stack's state as plain values, safe to hand from the preview thread to the UI.

    ``serial`` is the last command it includes (``PreviewWorker.stack_command``);
    ``change`` the lines of :meth:`EffectStack.describe_change`; ``compiled``
    the passes whose GL programs the last change compiled (None when the
    library builds no programs, without OpenGL); ``render_error`` why the
    combination could not be shown, if it could not; ``lost`` the library's
    diagnostics of effects that do not reach the screen; ``culled`` the
    passes dropped from the combination because nothing shown depends on them.
    """

    serial: int = 0
    entries: tuple[EntryView, ...] = ()
    on: bool = False
    current_name: str = ""
    combined_passes: int = 0
    summed_passes: int = 0
    active_ids: tuple[str, ...] = ()
    cache: str = ""
    change: tuple[str, ...] = ()
    merge_log: tuple[str, ...] = ()
    compiled: tuple[str, ...] | None = None
    render_error: str = ""
    lost: tuple[str, ...] = ()
    culled: tuple[str, ...] = ()


def _messages(exc: PassgraphError) -> str:
    diags = getattr(exc, "diagnostics", None) or []
    return "\n".join(d.format() for d in diags) or str(exc)


class EffectStack:
    """Effect files in an order, each on or off, combined through an :class:`EffectLibrary`.

    Parameters
    ----------
    library : EffectLibrary, optional
        The library the effects go into (a new one with ``cache_size`` by default).
    compile_fn : callable, optional
        ``compile_fn(path) -> result with .effect``; ``nodegraph.compiler.compile_file`` by default.
    cache_size : int
        The new library's cache size, when ``library`` is not given.
    cull : bool
        Whether the new library culls dead passes, when ``library`` is not given.
    """

    def __init__(self, library: EffectLibrary | None = None,
                 compile_fn: Callable = compile_file, cache_size: int = 8, cull: bool = True):
        self.library = library if library is not None else EffectLibrary(cache_size=cache_size, cull=cull)
        self.compile_fn = compile_fn
        self.entries: list[StackEntry] = []
        self.last_change = StackChange()
        #: bumped on every change of the combination: the preview resubmits when it moves
        self.serial = 0

    # ---- contents ---------------------------------------------------------------
    def _new_id(self, path: Path) -> str:
        taken = {e.effect_id for e in self.entries}
        base, n = path.stem, 2
        effect_id = base
        while effect_id in taken:
            effect_id, n = f"{base}_{n}", n + 1
        return effect_id

    def add_file(self, path, enable: bool = True) -> StackEntry:
        """Compile the effect file ``path`` and put it at the bottom of the stack (switched on if it compiled).

        A file that fails to compile is listed with its diagnostics and stays
        off; nothing is raised.
        """
        path = Path(path)
        entry = StackEntry(self._new_id(path), path)
        try:
            entry.effect = self.compile_fn(path).effect
            self.library.add(entry.effect_id, entry.effect)
        except PassgraphError as exc:
            entry.effect, entry.error = None, _messages(exc)
        except OSError as exc:
            entry.effect, entry.error = None, f"{path}: {exc.strerror or exc}"
        self.entries.append(entry)
        if entry.effect is not None and enable:
            self.set_enabled(entry.effect_id, True)
        return entry

    def entry(self, effect_id: str) -> StackEntry:
        """The entry stored under ``effect_id`` (KeyError if there is none)."""
        for e in self.entries:
            if e.effect_id == effect_id:
                return e
        raise KeyError(effect_id)

    def remove(self, effect_id: str) -> None:
        """Take an entry out of the stack (and its effect out of the library)."""
        entry = self.entry(effect_id)
        was_on = self.library.is_active(effect_id)
        self.entries.remove(entry)
        self.last_change = StackChange()
        if effect_id in self.library:
            self.library.remove(effect_id)
            if was_on:
                self.last_change.actions.append(self.library.last_action)
        self.serial += 1

    # ---- switching and order -----------------------------------------------------
    def set_enabled(self, effect_id: str, on: bool) -> StackChange:
        """Switch an entry on or off through the library; returns what the library did.

        A combination the library refuses (combining or the build hook raised
        a :class:`PassgraphError`) leaves the entry off and the message in
        ``StackChange.error``.
        """
        entry = self.entry(effect_id)
        change = StackChange()
        if entry.effect is None or entry.enabled == on:
            self.last_change = change
            return change
        entry.enabled = on
        try:
            self._sync(change)
        except PassgraphError as exc:
            entry.enabled = False
            change.error = _messages(exc)
            self._sync(change)   # back to the stack without it
        self.last_change = change
        self.serial += 1
        return change

    def move(self, effect_id: str, step: int) -> StackChange:
        """Move an entry ``step`` places (-1: up, +1: down); an effect that is on moves in the library too.

        The library combines the effects in their new order (its cache
        knows combinations by their order); one it refuses leaves the stack
        as it was, with the message in ``StackChange.error``.
        """
        entry = self.entry(effect_id)
        i = self.entries.index(entry)
        j = max(0, min(len(self.entries) - 1, i + step))
        change = StackChange()
        if i != j:
            self.entries.insert(j, self.entries.pop(i))
            want = self.wanted()
            if effect_id in want and want != list(self.library.active_ids):
                # only this entry moved: the others keep their order, so one library move suffices
                try:
                    if self.library.move(effect_id, want.index(effect_id)):
                        change.actions.append(self.library.last_action)
                except PassgraphError as exc:
                    self.entries.insert(i, self.entries.pop(j))   # the library stayed as it was
                    change.error = _messages(exc)
            self.serial += 1
        self.last_change = change
        return change

    def wanted(self) -> list[str]:
        """The ids that should be active, top of the stack first."""
        return [e.effect_id for e in self.entries if e.enabled and e.effect is not None]

    def _sync(self, change: StackChange) -> None:
        """Bring the library's active effects to :meth:`wanted`, keeping the longest common prefix."""
        lib, want = self.library, self.wanted()
        have = list(lib.active_ids)
        if [i for i in have if i in want] == want:
            # only switching off: the others keep their order
            for effect_id in [i for i in have if i not in want]:
                if lib.deactivate(effect_id):
                    change.actions.append(lib.last_action)
            return
        keep = 0
        while keep < min(len(have), len(want)) and have[keep] == want[keep]:
            keep += 1
        for effect_id in reversed(have[keep:]):
            if lib.deactivate(effect_id):
                change.actions.append(lib.last_action)
        for effect_id in want[keep:]:
            if lib.activate(effect_id):
                change.actions.append(lib.last_action)

    # ---- what the panel shows ------------------------------------------------------
    @property
    def on(self) -> bool:
        """Whether at least one effect of the stack is on (then the preview shows the combination)."""
        return self.library.current is not None

    @property
    def current(self):
        """The combination of the effects that are on (None when none is)."""
        return self.library.current

    @property
    def base_dir(self) -> Path | None:
        """The folder relative paths in the combination are read from: the top active file's."""
        want = self.wanted()
        return self.entry(want[0]).path.parent if want else None

    @property
    def combined_passes(self) -> int:
        """How many passes the combination has (0 when nothing is on)."""
        cur = self.library.current
        return len(cur.passes) if cur is not None else 0

    @property
    def summed_passes(self) -> int:
        """How many passes the effects that are on have together, run one after another."""
        return sum(self.entry(i).passes for i in self.wanted())

    def merge_log(self) -> list[str]:
        """The library's merge log of the current combination, one readable line per entry."""
        return [e.format() if hasattr(e, "format") else str(e) for e in self.library.last_log]

    @property
    def lost(self) -> tuple[str, ...]:
        """The library's diagnostics of effects that are on but do not reach the screen (empty when all do)."""
        return tuple(self.library.lost)

    @property
    def culled(self) -> tuple[str, ...]:
        """The passes the combination shown dropped because nothing on screen depends on them."""
        return tuple(getattr(self.current, "culled", ()) or ())

    def view(self, serial: int = 0, compiled=None, render_error: str = "") -> StackView:
        """The stack's state as a :class:`StackView` (plain values, for another thread)."""
        cur = self.current
        counts = self.library.pass_counts()
        entries = tuple(EntryView(e.effect_id, e.label, e.enabled, e.passes, e.error,
                                  counts.get(e.effect_id, (0, 0))[1]) for e in self.entries)
        return StackView(serial, entries, cur is not None, getattr(cur, "name", ""), self.combined_passes,
                         self.summed_passes, tuple(self.library.active_ids), self.last_change.cache,
                         tuple(self.describe_change()), tuple(self.merge_log()),
                         None if compiled is None else tuple(compiled), render_error, self.lost, self.culled)

    def describe_change(self, change: StackChange | None = None) -> list[str]:
        """One line per library action of ``change`` (the last one by default)."""
        change = change or self.last_change
        lines = []
        for a in change.actions:
            lines.append(f"{a.action} {a.effect_id}: cache {a.cache}, {a.active_effects} on, "
                         f"{a.active_passes} pass{'es' * (a.active_passes != 1)}, {a.merged_passes} merged, {a.total_s * 1000:.1f} ms")
        if change.error:
            lines.append(f"refused: {change.error}")
        return lines
