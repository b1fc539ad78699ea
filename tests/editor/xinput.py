"""Real input for the editor tests: xdotool moves, clicks, drags and keys, and a window-close request.

A helper module, not a test file: the tests import it. Frames are rendered
while input happens, since Dear PyGui sees input only when it renders.
"""

from __future__ import annotations

import subprocess

import dearpygui.dearpygui as dpg


class Driver:
    """Real input into the editor's window, with frames rendered while it happens."""

    def __init__(self, ed):
        self.ed = ed
        out = subprocess.run(["xdotool", "search", "--name", "passgraph$"], capture_output=True, text=True)
        ids = out.stdout.split()
        assert ids, f"editor window not found: {out.stderr}"
        self.wid = ids[0]

    def xd(self, *args):
        subprocess.run(["xdotool", *map(str, args)], check=True)

    def move(self, x, y, frames=2):
        self.xd("mousemove", "--window", self.wid, int(round(x)), int(round(y)))
        self.ed.step(frames)

    def drag(self, a, b, button=1, steps=6, keys=()):
        self.move(*a, frames=3)
        for k in keys:
            self.xd("keydown", k)
        self.xd("mousedown", button)
        self.ed.step(3)
        for i in range(1, steps + 1):
            self.move(a[0] + (b[0] - a[0]) * i / steps, a[1] + (b[1] - a[1]) * i / steps)
        self.ed.step(2)
        self.xd("mouseup", button)
        for k in keys:
            self.xd("keyup", k)
        self.ed.step(4)

    def click(self, x, y):
        self.move(x, y, frames=3)
        self.xd("click", 1)
        self.ed.step(4)

    def key(self, combo):
        self.xd("key", "--window", self.wid, combo)
        self.ed.step(4)

    def type(self, text):
        self.xd("type", "--window", self.wid, "--delay", 60, text)
        self.ed.step(len(text) * 2 + 4)


def centre(item):
    x, y = dpg.get_item_rect_min(item)
    w, h = dpg.get_item_rect_size(item)
    return (x + w / 2, y + h / 2)


def pin_point(ed, node_id, side, name):
    """Where a pin is drawn: the node's left or right edge, level with the pin's label."""
    from nodegraph.editor.canvas import PinRef

    attr = ed.canvas.pin_items[PinRef(node_id, side, name)]
    label = dpg.get_item_children(attr, 1)[0]
    ty = dpg.get_item_rect_min(label)[1] + dpg.get_item_rect_size(label)[1] / 2
    nx, _ = dpg.get_item_rect_min(ed.canvas.node_items[node_id])
    nw, _ = dpg.get_item_rect_size(ed.canvas.node_items[node_id])
    return (nx if side == "in" else nx + nw, ty)


def title_point(ed, node_id):
    x, y = dpg.get_item_rect_min(ed.canvas.node_items[node_id])
    return (x + 12, y + 9)


def send_close_request(wid: str) -> None:
    """Send WM_DELETE_WINDOW, what a window manager's close button sends (Xvfb runs none)."""
    import ctypes
    import ctypes.util

    x11 = ctypes.CDLL(ctypes.util.find_library("X11"))
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XInternAtom.restype = ctypes.c_ulong
    x11.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]

    class ClientMessage(ctypes.Structure):
        _fields_ = [("type", ctypes.c_int), ("serial", ctypes.c_ulong), ("send_event", ctypes.c_int),
                    ("display", ctypes.c_void_p), ("window", ctypes.c_ulong), ("message_type", ctypes.c_ulong),
                    ("format", ctypes.c_int), ("data", ctypes.c_long * 5)]

    class Event(ctypes.Union):
        _fields_ = [("xclient", ClientMessage), ("pad", ctypes.c_long * 24)]

    x11.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.POINTER(Event)]
    x11.XFlush.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    display = x11.XOpenDisplay(None)
    assert display, "cannot open the X display"
    ev = Event()
    ev.xclient.type = 33  # ClientMessage
    ev.xclient.window = int(wid)
    ev.xclient.message_type = x11.XInternAtom(display, b"WM_PROTOCOLS", 0)
    ev.xclient.format = 32
    ev.xclient.data[0] = x11.XInternAtom(display, b"WM_DELETE_WINDOW", 0)
    x11.XSendEvent(display, int(wid), 0, 0, ctypes.byref(ev))
    x11.XFlush(display)
    x11.XCloseDisplay(display)
