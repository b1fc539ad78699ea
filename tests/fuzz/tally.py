"""How long the editing fuzz test runs, and how much a fuzz run did (printed at its end).

Hypothesis counts its cases per test; a state machine's case is a run of
edits, so the editing test counts the states it checked here too
(``conftest.pytest_terminal_summary`` prints them).
"""

from __future__ import annotations

import os
from collections import Counter

#: True under the long profile (``make fuzz``).
LONG = os.environ.get("PASSGRAPH_FUZZ") == "long"
#: Cases of the editing test under the long profile: each a run of up to 50 steps.
EDIT_CASES = int(os.environ.get("PASSGRAPH_FUZZ_EDIT_CASES", "2500"))

COUNTS: Counter = Counter()
