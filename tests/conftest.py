"""Shared fixtures: the one place that creates OpenGL contexts and the X display.

* ``gl_ctx`` (session): a headless EGL moderngl context (Mesa llvmpipe is
  enough). Tests marked ``gl`` use ``ctx``, which checks that the GL error
  state is clean before and after each test.
* ``xvfb`` (session): starts Xvfb on a free display for tests marked ``gui``
  and sets ``DISPLAY``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def pytest_addoption(parser):
    parser.addoption("--regen-golden", action="store_true", help="rewrite golden reference images instead of comparing")


@pytest.fixture(scope="session")
def regen_golden(request) -> bool:
    return bool(request.config.getoption("--regen-golden"))


@pytest.fixture(scope="session")
def gl_ctx():
    moderngl = pytest.importorskip("moderngl")
    try:
        ctx = moderngl.create_context(standalone=True, backend="egl", require=330)
    except Exception as exc:  # no EGL on this machine: the gl tests cannot run
        pytest.fail(f"cannot create a headless EGL OpenGL 3.3 context: {exc}")
    yield ctx
    ctx.release()


@pytest.fixture()
def ctx(gl_ctx):
    """The session context, asserted free of GL errors around the test."""
    assert gl_ctx.error == "GL_NO_ERROR"
    gl_ctx.screen.use() if gl_ctx.screen is not None else None
    yield gl_ctx
    err = gl_ctx.error
    gl_ctx.disable_direct(0x0BE2)  # GL_BLEND
    gl_ctx.blend_func = gl_ctx.DEFAULT_BLENDING
    assert err == "GL_NO_ERROR", f"test left GL error {err}"


@pytest.fixture(scope="session")
def glslang() -> str:
    path = shutil.which("glslangValidator")
    if path is None:
        pytest.fail("glslangValidator not found: install Debian's glslang-tools (make test does this)")
    return path


@pytest.fixture(scope="session")
def xvfb():
    """An Xvfb display for the whole session; DISPLAY is set while it runs."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.fail("Xvfb not found: install Debian's xvfb (make test does this)")
    for num in range(91, 120):
        if not Path(f"/tmp/.X11-unix/X{num}").exists() and not Path(f"/tmp/.X{num}-lock").exists():
            break
    display = f":{num}"
    proc = subprocess.Popen([exe, display, "-screen", "0", "1600x1000x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        if Path(f"/tmp/.X11-unix/X{num}").exists():
            break
        time.sleep(0.05)
    old = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = display
    yield display
    proc.terminate()
    proc.wait(timeout=10)
    if old is None:
        os.environ.pop("DISPLAY", None)
    else:
        os.environ["DISPLAY"] = old
