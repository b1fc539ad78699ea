"""Run the benchmarks: every ``benchmarks/*.py`` module's ``main()``, or the ones named.

Usage: ``python -m benchmarks [NAME ...]`` (``make bench`` runs them all).
"""

from __future__ import annotations

import importlib
import platform
import pkgutil
import sys
from pathlib import Path


def modules() -> list[str]:
    """Names of the benchmark modules, sorted."""
    here = Path(__file__).resolve().parent
    return sorted(m.name for m in pkgutil.iter_modules([str(here)]) if not m.name.startswith("_"))


def interpreter() -> str:
    """Which Python runs the benchmarks: its figures depend on how that interpreter was built."""
    return f"Python {platform.python_version()} ({sys._base_executable}), on {platform.machine()}"


def run(argv: list[str]) -> int:
    known = modules()
    wanted = argv or known
    unknown = [n for n in wanted if n not in known]
    if unknown:
        print(f"unknown benchmark {', '.join(unknown)}: expected one of {', '.join(known)}", file=sys.stderr)
        return 2
    print(interpreter())
    for name in wanted:
        module = importlib.import_module(f"benchmarks.{name}")
        main = getattr(module, "main", None)
        if main is None:
            continue
        print(f"==== benchmarks.{name} ====")
        main()
        print()
    return 0


if __name__ == "__main__":
    sys.exit(run(sys.argv[1:]))
