"""How long the editing fuzz test runs, and how much a fuzz run did (printed at its end).

Hypothesis counts its cases per test only when a test ends; a state
machine's case is a run of edits. So the tests count what they did here
(``conftest.pytest_terminal_summary`` prints it), and with
``PASSGRAPH_FUZZ_PROGRESS=FILE`` a long run appends its counts to ``FILE``
every 1 000 cases, to follow a run of hours.
"""

from __future__ import annotations

import os
import time
from collections import Counter

#: True under the long profile (``make fuzz``).
LONG = os.environ.get("PASSGRAPH_FUZZ") == "long"
#: Cases of the editing test under the long profile: each a run of up to 50 steps.
EDIT_CASES = int(os.environ.get("PASSGRAPH_FUZZ_EDIT_CASES", "3000"))

COUNTS: Counter = Counter()
_PROGRESS = os.environ.get("PASSGRAPH_FUZZ_PROGRESS")


def count(what: str) -> None:
    """Count one ``what``; every 1 000th appends the counts to the progress file, when there is one."""
    COUNTS[what] += 1
    if _PROGRESS and COUNTS[what] % 1000 == 0:
        with open(_PROGRESS, "a", encoding="utf-8") as out:
            out.write(f"{time.strftime('%H:%M:%S')} {dict(COUNTS)}\n")
