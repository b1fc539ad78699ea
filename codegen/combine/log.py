"""The merge log: for every pair of passes combining tried, whether they merged or why not.

:class:`MergeLogEntry` is one pair, holding a :class:`PriorityDecision` for
each function or output that the priority rule replaced when they merged.
:func:`format_log` writes the pairs as ``passgraph combine`` prints them; the
command then prints each decision's :meth:`PriorityDecision.format` line.
The entries are plain frozen data (the command also writes their fields
into ``plan.json``); this module only describes what combining decided and
never decides anything itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class PriorityDecision:
    """A function, or an output of one semantic, that a higher priority replaced in a merge.

    ``kind`` is ``"function"`` or ``"output"``; ``key`` the function's name
    or the semantic the two outputs share; ``winner``/``loser`` the function
    name or the two outputs' texture names. ``winner_effect`` and
    ``loser_effect`` name the effects the two came from (a pass that is
    already a merge knows which of its effects gave each function and
    output). A function counts as replaced when it loses in at least one
    shader; two variants with the same code are not recorded, since nothing
    changed.
    """

    kind: str
    key: str
    winner: str
    winner_effect: str
    winner_priority: int
    loser: str
    loser_effect: str
    loser_priority: int

    def format(self) -> str:
        """One line: ``priority: function 'f' of 'W' (priority 5) replaces the one of 'L' (priority 0)``."""
        won = f"of '{self.winner_effect}' (priority {self.winner_priority}) replaces"
        lost = f"of '{self.loser_effect}' (priority {self.loser_priority})"
        if self.kind == "function":
            return f"priority: function '{self.key}' {won} the one {lost}"
        return f"priority: output '{self.winner}' {won} output '{self.loser}' {lost}, both of semantic '{self.key}'"


@dataclass(frozen=True)
class MergeLogEntry:
    """One pair of passes that combining tried to merge.

    ``first``/``second`` are pass names, ``first_effect``/``second_effect``
    the effects they came from (``"shadow+lighting"`` for a pass that is
    already a merge). ``result`` is the merged pass's name when they merged,
    and ``replaced`` what the priority rule decided in that merge.
    """

    first: str
    first_effect: str
    second: str
    second_effect: str
    merged: bool
    condition: str
    reason: str
    result: str | None = None
    replaced: tuple[PriorityDecision, ...] = ()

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
