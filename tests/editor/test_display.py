"""``passgraph edit`` without a display: a clear message and exit status 1, not a crash in C."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from nodegraph.editor.display import display_problem

ROOT = Path(__file__).resolve().parents[2]
HINT = "the editor needs an X display (use `passgraph render` or `passgraph compile` without one)"
UNUSED_DISPLAY = ":7913"  # no X server is expected on this number


def _edit_without(env_changes: dict) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(env_changes)
    return subprocess.run([sys.executable, "-m", "nodegraph.cli", "edit", "examples/blur.json"],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)


def test_edit_with_no_display_set_says_so_and_exits_1():
    proc = _edit_without({})
    assert proc.returncode == 1
    assert proc.stderr == f"passgraph edit: error: no display (DISPLAY is not set); {HINT}\n"
    assert proc.stdout == "" and "Traceback" not in proc.stderr


def test_edit_on_a_display_no_server_answers_says_so_and_exits_1():
    if Path(f"/tmp/.X11-unix/X{UNUSED_DISPLAY[1:]}").exists():
        pytest.skip(f"an X server runs on {UNUSED_DISPLAY}")
    proc = _edit_without({"DISPLAY": UNUSED_DISPLAY})
    assert proc.returncode == 1
    assert proc.stderr == (f"passgraph edit: error: cannot open the display '{UNUSED_DISPLAY}' (DISPLAY is set, "
                           f"but no X server there accepts a connection); {HINT}\n")


def test_display_problem_reads_display_from_the_environment():
    assert display_problem({}) == "no display (DISPLAY is not set)"
    assert display_problem({"DISPLAY": "", "WAYLAND_DISPLAY": "wayland-0"}) == "no display (DISPLAY is not set)"


@pytest.mark.gui
def test_display_problem_finds_none_on_a_running_x_server(xvfb):
    assert display_problem() is None
