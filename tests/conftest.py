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
    """One headless EGL context for the session, made the way the renderer makes them."""
    pytest.importorskip("moderngl")
    from codegen.errors import RenderError
    from renderer.context import create_headless, release

    try:
        ctx = create_headless(require=330)
    except RenderError as exc:  # no EGL on this machine: the gl tests cannot run
        pytest.fail(f"cannot create a headless EGL OpenGL 3.3 context: {exc}")
    yield ctx
    release(ctx)


def _reset_gl_state(ctx) -> None:
    """Put back the GL state a test may have changed, so tests do not depend on their order."""
    from renderer import gl as G
    from renderer.state import StateCache

    StateCache().reset_defaults()
    gl = G.GL.get()
    gl.glDisable(G.SCISSOR_TEST)
    gl.glDepthMask(1)
    for i in range(8):
        gl.glColorMaski(i, 1, 1, 1, 1)
    ctx.blend_func = ctx.DEFAULT_BLENDING
    # A test may have released the framebuffer moderngl bound last.
    from renderer.targets import park_framebuffer

    park_framebuffer(ctx)


@pytest.fixture()
def ctx(gl_ctx):
    """The session context, asserted free of GL errors before and after the test, state reset after."""
    before = gl_ctx.error
    assert before == "GL_NO_ERROR", f"GL error {before} before the test"
    _reset_gl_state(gl_ctx)
    yield gl_ctx
    err = gl_ctx.error
    _reset_gl_state(gl_ctx)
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
