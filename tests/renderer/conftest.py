"""Renderer tests: make the hand-built IR of tests/codegen importable (``ir_samples``), and ``run``.

``run`` builds EffectRenderers for a test and releases them after it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

_CODEGEN_TESTS = str(Path(__file__).resolve().parents[1] / "codegen")
if _CODEGEN_TESTS not in sys.path:
    sys.path.append(_CODEGEN_TESTS)


@pytest.fixture()
def run(ctx):
    """``run(effect, **kw)``: a built EffectRenderer of ``effect`` (``kw`` as its constructor takes them).

    Every renderer made is released after the test.
    """
    from renderer.effect_renderer import EffectRenderer

    made = []

    def make(effect, **kw):
        r = EffectRenderer(ctx, effect, **kw)
        made.append(r)
        r.build()
        return r

    yield make
    for r in made:
        r.release()
