"""Shared fixtures: the one place that creates OpenGL contexts and the X display.

* ``gl_ctx`` (session): a headless EGL moderngl context made by
  ``renderer.context.create_headless`` (Mesa llvmpipe is enough). Tests
  marked ``gl`` use ``ctx``, which checks that the GL error state is clean
  before and after each test and puts the GL state back to its defaults
  (render state, masks, bound framebuffer) so tests do not depend on order.
* ``xvfb`` (session): starts Xvfb on a free display for tests marked ``gui``
  and sets ``DISPLAY``.
* ``regen_golden`` (session): whether pytest runs with ``--regen-golden``,
  which makes the golden-image tests (``tests/golden_images.py``) rewrite
  their references.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest


def pytest_addoption(parser):
    parser.addoption("--regen-golden", action="store_true", help="rewrite golden reference images instead of comparing")


@pytest.fixture(scope="session")
def regen_golden(request) -> bool:
    return bool(request.config.getoption("--regen-golden"))


# The session's EGL context and a GLX context (Dear PyGui's window) set aside while GL tests run.
_GL: dict = {"ctx": None, "glx": None}


def _glx():
    import ctypes

    try:
        lib = ctypes.CDLL("libGLX.so.0")
    except OSError:
        return None
    for name in ("glXGetCurrentContext", "glXGetCurrentDisplay", "glXGetCurrentDrawable",
                 "glXGetCurrentReadDrawable"):
        getattr(lib, name).restype = ctypes.c_void_p
    lib.glXMakeContextCurrent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_void_p]
    return lib


def _switch_to_egl() -> None:
    """Set a current GLX context aside and make the session's EGL context current.

    A thread has one current context: while Dear PyGui's GLX context is
    current, EGL cannot be made current (EGL_BAD_ACCESS), and the reverse
    ends the process with an X error (BadAccess in X_GLXMakeCurrent). GUI
    and GL tests share this process and thread, so the fixtures switch.
    """
    glx = _glx()
    if glx is not None and glx.glXGetCurrentContext():
        _GL["glx"] = (glx.glXGetCurrentDisplay(), glx.glXGetCurrentDrawable(), glx.glXGetCurrentReadDrawable(),
                      glx.glXGetCurrentContext())
        glx.glXMakeContextCurrent(_GL["glx"][0], 0, 0, None)
    if _GL["ctx"] is not None:
        from renderer.context import make_current

        make_current(_GL["ctx"])


def _switch_to_glx() -> None:
    """Release the EGL context and give back the GLX context set aside, if any (before a GUI test)."""
    from renderer.context import release_current

    release_current()
    saved, _GL["glx"] = _GL["glx"], None
    glx = _glx()
    if saved is not None and glx is not None:
        glx.glXMakeContextCurrent(*saved)


def _is_gui(item) -> bool:
    return item.get_closest_marker("gui") is not None or "xvfb" in getattr(item, "fixturenames", ())


@pytest.fixture(autouse=True, scope="module")
def _gl_api_for_module(request):
    """Before a module without GUI tests: EGL current, so module fixtures using ``gl_ctx`` work."""
    items = [i for i in request.session.items if getattr(i, "module", None) is request.module]
    if not any(_is_gui(i) for i in items):
        _switch_to_egl()
    yield


@pytest.fixture(autouse=True)
def _gl_api_for_test(request):
    """Before each test: GLX for GUI tests, the session's EGL context for the others."""
    if _is_gui(request.node):
        _switch_to_glx()
    else:
        _switch_to_egl()
    yield


@pytest.fixture(scope="session")
def gl_ctx():
    """One headless EGL context for the session, made the way the renderer makes them; current for
    every test that is not a GUI test (see ``_switch_to_egl``)."""
    pytest.importorskip("moderngl")
    from renderer.errors import RenderError
    from renderer.context import create_headless, release

    _switch_to_egl()
    try:
        ctx = create_headless(require=330)
    except RenderError as exc:  # no EGL on this machine: the gl tests cannot run
        pytest.fail(f"cannot create a headless EGL OpenGL 3.3 context: {exc}")
    _GL["ctx"] = ctx
    yield ctx
    _GL["ctx"] = None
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
    """The session context, current for the test, asserted free of GL errors before and after, state reset after."""
    from renderer.context import make_current

    make_current(gl_ctx)
    before = gl_ctx.error
    assert before == "GL_NO_ERROR", f"GL error {before} before the test"
    _reset_gl_state(gl_ctx)
    yield gl_ctx
    make_current(gl_ctx)          # the test may have made and released contexts of its own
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
    # Dear PyGui cannot make its GLX context current while EGL holds this thread.
    _switch_to_glx()
    yield display
    proc.terminate()
    proc.wait(timeout=10)
    if old is None:
        os.environ.pop("DISPLAY", None)
    else:
        os.environ["DISPLAY"] = old
