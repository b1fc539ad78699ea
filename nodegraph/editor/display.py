"""Whether an X display is there for the editor's window.

Dear PyGui draws through GLFW on X11 and, with no display to open, ends the
process in a C assertion when its viewport is made. :func:`display_problem`
asks first, so that ``passgraph edit`` can say so and exit. No Dear PyGui
here: the answer must come before it is asked to open anything.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
from functools import cache


@cache
def _xlib():
    """The system's Xlib with the prototypes of the calls made here, or None when it cannot be loaded."""
    name = ctypes.util.find_library("X11")
    if name is None:
        return None
    try:
        xlib = ctypes.CDLL(name)
    except OSError:
        return None
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    xlib.XDefaultScreen.argtypes = [ctypes.c_void_p]
    xlib.XDisplayWidth.argtypes = xlib.XDisplayHeight.argtypes = [ctypes.c_void_p, ctypes.c_int]
    return xlib


def display_problem(environ=None) -> str | None:
    """Why no window can open here, or None when an X display is there.

    Parameters
    ----------
    environ : mapping, optional
        The environment to read ``DISPLAY`` from (default ``os.environ``).

    Returns
    -------
    str or None
        For example ``"no display (DISPLAY is not set)"``.

    Notes
    -----
    With ``DISPLAY`` set, Xlib is asked to open it (and closes it at
    once); without Xlib on the system the display is assumed to work.
    """
    environ = os.environ if environ is None else environ
    display = environ.get("DISPLAY")
    if not display:
        return "no display (DISPLAY is not set)"
    xlib = _xlib()
    if xlib is None:
        return None  # cannot ask the X server: let Dear PyGui try
    handle = xlib.XOpenDisplay(display.encode())
    if not handle:
        return f"cannot open the display {display!r} (DISPLAY is set, but no X server there accepts a connection)"
    xlib.XCloseDisplay(handle)
    return None


def screen_size(environ=None) -> tuple[int, int] | None:
    """(width, height) in pixels of the X display's default screen, or None when it cannot be asked.

    The editor's window is made to fit it: a fixed size larger than the
    screen put the status bar and the bottom panels out of reach.
    """
    environ = os.environ if environ is None else environ
    display = environ.get("DISPLAY")
    xlib = _xlib() if display else None
    if xlib is None:
        return None
    handle = xlib.XOpenDisplay(display.encode())
    if not handle:
        return None
    try:
        screen = xlib.XDefaultScreen(handle)
        return (int(xlib.XDisplayWidth(handle, screen)), int(xlib.XDisplayHeight(handle, screen)))
    finally:
        xlib.XCloseDisplay(handle)


def window_geometry(screen: tuple[int, int] | None, wanted=(1560, 940), margin: int = 0) -> tuple[int, int, int, int]:
    """(x, y, width, height) of the editor's window: ``wanted`` shrunk to fit ``screen``, centred on it.

    Without a known screen size the window gets ``wanted`` at (0, 0).
    """
    if screen is None:
        return (0, 0, wanted[0], wanted[1])
    w = max(640, min(wanted[0], screen[0] - 2 * margin))
    h = max(480, min(wanted[1], screen[1] - 2 * margin))
    return (max(0, (screen[0] - w) // 2), max(0, (screen[1] - h) // 2), w, h)
