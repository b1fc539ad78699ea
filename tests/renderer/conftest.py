"""Renderer tests: make the hand-built IR of tests/codegen importable (``ir_samples``)."""

from __future__ import annotations

import sys
from pathlib import Path

_CODEGEN_TESTS = str(Path(__file__).resolve().parents[1] / "codegen")
if _CODEGEN_TESTS not in sys.path:
    sys.path.append(_CODEGEN_TESTS)
