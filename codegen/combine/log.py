"""The merge log: for every pair of passes combining tried, whether they merged or why not.

:class:`MergeLogEntry` is one pair; :func:`format_log` writes the log as the
``passgraph combine`` command prints it. The entries are plain frozen data
(the command also writes their fields into ``plan.json``); this module only
describes what combining decided and never decides anything itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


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
