"""render_png (renderer.headless): the PNG it writes and the timings it returns."""

from __future__ import annotations

import pytest
from effect_builders import chain
from PIL import Image

from renderer.headless import render_png

pytestmark = pytest.mark.gl


def test_render_png_writes_the_screen_and_returns_timings(tmp_path):
    path = tmp_path / "chain.png"
    table = render_png(chain(), path, size=(8, 8), frames=2, profile=True)
    assert path.is_file()
    with Image.open(path) as img:
        assert img.size == (8, 8)
    assert [row["pass"] for row in table["passes"]] == ["pa", "pb", "pc", "pd"]
    assert table["total_cpu_us"] > 0 and table["frames"] == 2
    assert table["memory"]["bytes_aliased"] < table["memory"]["bytes_unaliased"]


def test_render_png_profile_rows_are_believable_after_the_warm_up(tmp_path):
    table = render_png(chain(), tmp_path / "p.png", size=(8, 8), frames=1, profile=True)
    rows = table["passes"]
    assert [row["pass"] for row in rows] == ["pa", "pb", "pc", "pd"]
    for row in rows:
        assert row["gpu_ms"] is not None and 0.0 <= row["gpu_ms"] < 1000.0, row
        assert row["finished_ms"] >= row["cpu_us"] / 1e3
        assert row["query_ms"] is None or row["query_ms"] < 1000.0
    assert table["gpu_source"] in ("query", "finished")
