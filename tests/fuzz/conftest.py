"""Hypothesis profiles of the fuzz tests, chosen by ``PASSGRAPH_FUZZ``.

* ``quick`` (the default, what ``make test`` runs): a few dozen cases per
  test, the same ones every run (derandomized, no example database), a few
  seconds in all;
* ``long`` (``make fuzz``): 100 000 cases for each file test, random, failures
  kept in ``.hypothesis/`` so that the next run tries them first. A case
  slower than the deadline is reported as a hang. ``PASSGRAPH_FUZZ_EXAMPLES``
  sets another number of cases (a shorter run of the long profile). The
  editing test's case is a run of up to 50 edits, each saved, reloaded and
  checked: it runs ``PASSGRAPH_FUZZ_EDIT_CASES`` cases (by default 3 000,
  some 100 000 steps), and the run's last line gives the count of steps.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis", reason="the fuzz tests need Hypothesis (the 'test' extra)")

from hypothesis import HealthCheck, settings  # noqa: E402
from hypothesis.database import DirectoryBasedExampleDatabase  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
_CHECKS_THAT_BIG_INPUTS_TRIP = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
                                HealthCheck.large_base_example]

settings.register_profile("quick", max_examples=25, deadline=5_000, derandomize=True, database=None,
                          suppress_health_check=_CHECKS_THAT_BIG_INPUTS_TRIP, stateful_step_count=10,
                          print_blob=True)
settings.register_profile("long", max_examples=int(os.environ.get("PASSGRAPH_FUZZ_EXAMPLES", "100000")),
                          deadline=10_000, database=DirectoryBasedExampleDatabase(str(ROOT / ".hypothesis")),
                          suppress_health_check=_CHECKS_THAT_BIG_INPUTS_TRIP, stateful_step_count=50,
                          print_blob=True)
settings.load_profile(os.environ.get("PASSGRAPH_FUZZ", "quick"))


def pytest_terminal_summary(terminalreporter):
    from tally import COUNTS

    for what in sorted(COUNTS):
        if what.startswith(("mutated examples", "schema files")):
            terminalreporter.write_line(f"fuzz: {COUNTS[what]} {what}")
    cases, states = COUNTS["editing cases"], COUNTS["editing states"]
    if cases:
        terminalreporter.write_line(f"fuzz: editing: {cases} cases, {states - cases} steps (edits, undos, redos, "
                                    f"pauses, seals), each state saved, reloaded and checked")
