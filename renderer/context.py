"""OpenGL contexts for the renderer: a headless EGL one, or the caller's own.

A moderngl context belongs to the thread that made it current; every GL call
must come from that thread. The context made or attached here records its
owner thread, and :func:`check_thread` turns a call from another thread into
a :class:`~renderer.errors.RenderError` instead of a driver crash.

A thread has one current context at a time, and moderngl never switches:
:func:`make_current` and :func:`release_current` do, for headless contexts,
and :func:`release` gives the thread back the context that was current
before :func:`create_headless` (a thread that still holds an EGL context
cannot make a GLX window context current, and the reverse).

No GUI code here: the editor creates its window and then calls
:func:`attach` on its own thread.
"""

from __future__ import annotations

import ctypes
import threading

import moderngl

from renderer.errors import RenderError

INSTALL_HINT = ("install Mesa's EGL and software OpenGL (Debian/Ubuntu: "
                "apt install libegl1 libegl-mesa0 libgl1-mesa-dri)")

# moderngl contexts take no new attributes and have no weak references, so
# the owner of each context is recorded by its id while it is alive.
_OWNERS: dict[int, int] = {}
# id(ctx) -> ((display, draw, read, context) of the context, the same of the one current before)
_EGL_HANDLES: dict[int, tuple] = {}
_EGL_DRAW, _EGL_READ = 0x3059, 0x305A
_EGL_LIB = None


def _egl():
    global _EGL_LIB
    if _EGL_LIB is None:
        lib = ctypes.CDLL("libEGL.so.1")
        for name in ("eglGetCurrentDisplay", "eglGetCurrentContext"):
            getattr(lib, name).restype = ctypes.c_void_p
        lib.eglGetCurrentSurface.restype = ctypes.c_void_p
        lib.eglGetCurrentSurface.argtypes = [ctypes.c_int]
        lib.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
        lib.eglMakeCurrent.restype = ctypes.c_uint
        lib.eglGetError.restype = ctypes.c_int
        _EGL_LIB = lib
    return _EGL_LIB


def _current_egl() -> tuple:
    lib = _egl()
    return (lib.eglGetCurrentDisplay(), lib.eglGetCurrentSurface(_EGL_DRAW), lib.eglGetCurrentSurface(_EGL_READ),
            lib.eglGetCurrentContext())


def _version_text(code: int) -> str:
    return f"{code // 100}.{code % 100 // 10}"


def _check_version(ctx: moderngl.Context, require: int, how: str) -> None:
    if ctx.version_code < require:
        got = ctx.version_code
        renderer = ctx.info.get("GL_RENDERER", "unknown")
        ctx.release()
        raise RenderError(f"the {how} OpenGL context is version {_version_text(got)} ({renderer}); "
                          f"passgraph needs OpenGL {_version_text(require)} or newer: {INSTALL_HINT}")


def create_headless(require: int = 330) -> moderngl.Context:
    """Create a standalone OpenGL context on EGL, with no window.

    Mesa's llvmpipe is enough; a GPU is used when the driver offers one.
    The calling thread becomes the context's owner.

    Parameters
    ----------
    require : int
        Minimum OpenGL version as ``major*100 + minor*10`` (330 is 3.3).

    Returns
    -------
    moderngl.Context

    Raises
    ------
    RenderError
        When no EGL context of that version can be made; the message says
        which packages to install.
    """
    try:
        before = _current_egl()
        ctx = moderngl.create_context(standalone=True, backend="egl", require=require)
    except Exception as exc:  # moderngl/glcontext raise several unrelated types here
        raise RenderError(f"cannot create a headless OpenGL {_version_text(require)} context "
                          f"through EGL ({exc}); {INSTALL_HINT}") from None
    _check_version(ctx, require, "headless")
    _OWNERS[id(ctx)] = threading.get_ident()
    _EGL_HANDLES[id(ctx)] = (_current_egl(), before)
    return ctx


def attach(require: int = 330) -> moderngl.Context:
    """Wrap the OpenGL context that is current on this thread (an editor's window).

    Parameters
    ----------
    require : int
        Minimum OpenGL version, as for :func:`create_headless`.

    Returns
    -------
    moderngl.Context
        A context object sharing the caller's GL context; releasing it does
        not destroy the caller's context.

    Raises
    ------
    RenderError
        When no context is current on this thread or it is too old.
    """
    try:
        ctx = moderngl.create_context(require=require)
    except Exception as exc:  # no current context: glcontext raises different types per platform
        raise RenderError(f"no OpenGL {_version_text(require)} context is current on this thread "
                          f"to attach to ({exc})") from None
    _check_version(ctx, require, "current")
    _OWNERS[id(ctx)] = threading.get_ident()
    return ctx


def owner_thread(ctx: moderngl.Context) -> int | None:
    """Ident of the thread that created or attached ``ctx`` here (None if made elsewhere)."""
    return _OWNERS.get(id(ctx))


def check_thread(ctx: moderngl.Context) -> None:
    """Raise RenderError when called from a thread other than the context's owner.

    Contexts not made through this module are not checked.
    """
    owner = _OWNERS.get(id(ctx))
    here = threading.get_ident()
    if owner is not None and owner != here:
        raise RenderError(f"the OpenGL context belongs to thread {owner} but was used from thread {here}; "
                          f"call the renderer only from the thread that created it")


def make_current(ctx: moderngl.Context) -> None:
    """Make a headless context current on the calling thread (contexts from :func:`attach` are left alone).

    Raises
    ------
    RenderError
        When EGL refuses, e.g. because the thread holds a GLX context.
    """
    handles = _EGL_HANDLES.get(id(ctx))
    if handles is None:
        return
    own = handles[0]
    if _current_egl()[3] == own[3]:
        return
    lib = _egl()
    if not lib.eglMakeCurrent(*own):
        raise RenderError(f"cannot make the headless OpenGL context current on this thread (EGL error "
                          f"0x{lib.eglGetError():04X}); release the thread's other context (a window's GLX "
                          f"context) first")


def release_current(ctx: moderngl.Context | None = None) -> None:
    """Leave the calling thread with no EGL context current (only if it is ``ctx``'s, when given)."""
    display, _, _, current = _current_egl()
    if not current:
        return
    handles = _EGL_HANDLES.get(id(ctx)) if ctx is not None else None
    if ctx is not None and (handles is None or handles[0][3] != current):
        return
    _egl().eglMakeCurrent(display, None, None, None)


def forget(ctx: moderngl.Context) -> None:
    """Drop the owner record of a context that is being released."""
    _OWNERS.pop(id(ctx), None)
    _EGL_HANDLES.pop(id(ctx), None)


def release(ctx: moderngl.Context) -> None:
    """Release a context made here, giving the thread back the EGL context current before it was made."""
    handles = _EGL_HANDLES.get(id(ctx))
    forget(ctx)
    if handles is not None:
        own, before = handles
        display, _, _, current = _current_egl()
        if current and current == own[3]:
            lib = _egl()
            if not (before[3] and lib.eglMakeCurrent(*before)):
                lib.eglMakeCurrent(display, None, None, None)
    ctx.release()
