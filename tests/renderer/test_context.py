"""Contexts: headless EGL, attaching to the current context, clear errors, owner thread."""

from __future__ import annotations

import threading

import pytest

from renderer.context import INSTALL_HINT, check_thread, create_headless, owner_thread, release
from renderer.errors import RenderError

pytestmark = pytest.mark.gl


def test_headless_context_is_opengl_33_or_newer_and_owned_by_this_thread(ctx):
    assert ctx.version_code >= 330
    assert owner_thread(ctx) == threading.get_ident()
    check_thread(ctx)            # the owner may use it


def test_too_new_a_version_is_a_clear_error_saying_what_to_install():
    with pytest.raises(RenderError) as info:
        create_headless(require=990)
    message = str(info.value)
    assert "OpenGL 9.9" in message
    assert "libegl1 libegl-mesa0 libgl1-mesa-dri" in message
    assert "libegl-mesa0" in INSTALL_HINT


ATTACH_SCRIPT = """
import moderngl
from renderer.context import attach, owner_thread, release
from renderer.errors import RenderError
try:
    attach()
except RenderError as exc:
    print("no-context:", exc.message)
host = moderngl.create_context(standalone=True)   # GLX on X11: stands in for the editor window
wrapped = attach()
buf = wrapped.buffer(b"abcd")
print("read:", buf.read().decode(), wrapped.version_code >= 330, owner_thread(wrapped) is not None)
buf.release()
release(wrapped)
print("host alive:", host.buffer(b"wxyz").read().decode())
"""


def test_attach_wraps_the_current_context_and_release_leaves_it_alive(xvfb):
    # In a child process: making a GLX context current here would take the EGL one from the other tests.
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", ATTACH_SCRIPT], cwd=root, capture_output=True, text=True,
                         timeout=120, env={**os.environ, "DISPLAY": xvfb, "PYTHONPATH": str(root)})
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("no-context: no OpenGL 3.3 context is current on this thread")
    assert lines[1] == "read: abcd True True"
    assert lines[2] == "host alive: wxyz"


def test_use_from_another_thread_is_refused(ctx):
    caught = []

    def worker():
        try:
            check_thread(ctx)
        except RenderError as exc:
            caught.append(exc)

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert len(caught) == 1
    assert "call the renderer only from the thread that created it" in caught[0].message


def test_release_gives_the_thread_back_the_context_current_before(ctx):
    from renderer.context import _current_egl, make_current, release_current

    session = _current_egl()[3]
    assert session
    other = create_headless()
    assert _current_egl()[3] not in (0, None, session)        # the new context is current
    release(other)
    assert _current_egl()[3] == session                       # and the session's is back
    release_current(ctx)
    assert not _current_egl()[3]
    make_current(ctx)
    buf = ctx.buffer(b"back")
    assert buf.read() == b"back"
    buf.release()
