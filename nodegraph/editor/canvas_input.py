"""The mouse and keys over the canvas: who gets a click, a wheel turn or a key press.

:class:`CanvasInput` is the window's global mouse and key handlers. It
hands each event to the first that wants it: the open quick-add box (its
arrow keys, Enter and Esc; a click outside closes it), then quick add
itself (Tab, Space or a right-click over the free canvas open it), the link
drag watch (a link let go in empty canvas), the zoom (the wheel over the
canvas), and last the key bindings (``nodegraph.editor.shortcuts``) and
the preview (the wheel over the image).

It also rescues a click Dear PyGui's node editor drops: imnodes ignores a
click made while a text field is still active (the field lets go of the
keyboard later in the same frame, and imnodes does no hovering on that
frame either), so the first click on the canvas after typing in the
inspector would be lost. The node under such a click is selected here.

No edits here: everything ends in a request to the editor.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg


class CanvasInput:
    """The window's handlers for keys, clicks, the wheel and mouse releases.

    Parameters
    ----------
    editor : Editor
        Its ``quick_add``, ``link_drag``, ``navigator``, ``shortcuts``,
        ``preview``, ``canvas`` and ``actions``.
    """

    def __init__(self, editor):
        self.ed = editor
        self.was_typing = False  # a text field was active on the last frame

    def install(self) -> None:
        """Add the handlers (inside a handler registry being built)."""
        g = self.ed.guard
        dpg.add_key_press_handler(callback=g(self.on_key))
        dpg.add_mouse_click_handler(button=dpg.mvMouseButton_Left, callback=g(self.on_left_click))
        dpg.add_mouse_click_handler(button=dpg.mvMouseButton_Right, callback=g(self.on_right_click))
        dpg.add_mouse_release_handler(button=dpg.mvMouseButton_Left, callback=g(self.on_left_release))
        dpg.add_mouse_wheel_handler(callback=g(self.on_wheel))

    def over_free_canvas(self) -> bool:
        """The mouse is over the canvas, no text is being typed, no question and no quick add is open."""
        ed = self.ed
        mx, my = dpg.get_mouse_pos(local=False)
        return (ed.canvas.contains_screen_point(mx, my) and not ed.shortcuts.text_field_active()
                and not ed.files.asking and not ed.quick_add.is_open)

    def on_key(self, sender, key, user_data=None) -> None:
        """A key press: the quick-add box first, then Tab/Space over the canvas, then the key bindings."""
        key = int(key)
        if self.ed.quick_add.on_key(key):
            return
        if key in (dpg.mvKey_Tab, dpg.mvKey_Spacebar) and self.over_free_canvas():
            self.ed.quick_add.open()
            return
        self.ed.shortcuts.on_key(sender, key, user_data)

    def on_left_click(self, sender, app_data=None, user_data=None) -> None:
        """Left button down: close quick add when outside it, watch for a link drag, rescue a dropped click."""
        ed = self.ed
        ed.quick_add.on_click()
        ed.link_drag.on_press()
        mx, my = dpg.get_mouse_pos(local=False)
        if self.was_typing and ed.canvas.contains_screen_point(mx, my) and not ed.quick_add.is_open:
            hit = nodes_at(ed.canvas, mx, my)
            ed.pick(hit[-1:])
            if not hit:
                ed.inspector.show(None)

    def on_right_click(self, sender, app_data=None, user_data=None) -> None:
        """Right button down: open quick add over the free canvas (or close an open one when outside it)."""
        if self.ed.quick_add.is_open:
            self.ed.quick_add.on_click()
        elif self.over_free_canvas():
            self.ed.quick_add.open()

    def on_left_release(self, sender, app_data=None, user_data=None) -> None:
        """Left button up: a drag on the canvas ended (record moves; a link let go in empty canvas?)."""
        self.ed.actions.record_moves()
        self.ed.link_drag.on_release()

    def on_wheel(self, sender, app_data, user_data=None) -> None:
        """The wheel zooms the canvas under the mouse, else the preview camera."""
        if not self.ed.navigator.on_wheel(app_data):
            self.ed.preview.on_wheel(app_data)

    def after_frame(self) -> None:
        """Per frame, after the callbacks: remember whether text was being typed (for the next click)."""
        self.was_typing = self.ed.shortcuts.text_field_active()


def nodes_at(canvas, x: float, y: float) -> list[str]:
    """Ids of the drawn nodes whose box holds the screen point (x, y), in drawing order."""
    found = []
    for nid in canvas.node_items:
        origin = canvas.node_screen_origin(nid)
        if origin is None:
            continue
        w, h = dpg.get_item_rect_size(canvas.node_items[nid])
        if origin[0] <= x < origin[0] + w and origin[1] <= y < origin[1] + h:
            found.append(nid)
    return found
