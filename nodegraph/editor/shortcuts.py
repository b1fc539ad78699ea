"""Keyboard shortcuts: the list shown under Help, the key table and the key dispatch.

:data:`KEY_BINDINGS` maps a key press to the editor action it runs, named by
its path from the editor (``"actions.undo"``, ``"session.save"``), so the
table is made once for every editor. :class:`Shortcuts` runs them, but never
while a text field is being edited (Dear PyGui's key handlers fire then too,
and typing must not delete nodes) or while a question is open.
"""

from __future__ import annotations

from operator import attrgetter

import dearpygui.dearpygui as dpg

# Dear PyGui names no "=" key (the unshifted plus); its Dear ImGui key number
_KEY_EQUAL = getattr(dpg, "mvKey_Equal", 602)
NUDGE = 10  # grid pixels an arrow key moves the selected nodes (Shift: five times that)
TEXT_FIELDS_KEPT = 400  # beyond this many noted fields, forget the ones that no longer exist

# What the Help menu lists.
SHORTCUTS = (
    ("Ctrl+N", "new graph"), ("Tab / Space / right-click", "quick add at the mouse"), ("Ctrl+O", "open"), ("Ctrl+S", "save"), ("Ctrl+Shift+S", "save as"),
    ("Ctrl+Z", "undo"), ("Ctrl+Shift+Z / Ctrl+Y", "redo"), ("Ctrl+X / C / V", "cut, copy, paste"),
    ("Ctrl+D", "duplicate"), ("F / .", "frame the selection (all when none)"), ("Home", "frame all nodes"),
    ("wheel, Ctrl+plus / minus", "zoom around the mouse"), ("Ctrl+0", "zoom 100%"), ("Ctrl+L", "arrange nodes in columns"), ("arrows (+Shift)", "nudge selected nodes"), ("Delete / Backspace", "delete selected nodes and links"),
    ("Ctrl+drag a link end", "detach a link"), ("middle drag", "pan the canvas"),
)

# (key, Ctrl held, Shift held) -> (action name, path of the editor's method, its arguments).
KEY_BINDINGS: dict[tuple[int, bool, bool], tuple[str, str, tuple]] = {
    (dpg.mvKey_Delete, False, False): ("delete", "actions.delete_selection", ()),
    (dpg.mvKey_Z, True, False): ("undo", "actions.undo", ()),
    (dpg.mvKey_Z, True, True): ("redo", "actions.redo", ()),
    (dpg.mvKey_Y, True, False): ("redo", "actions.redo", ()),
    (dpg.mvKey_C, True, False): ("copy", "actions.copy", ()),
    (dpg.mvKey_X, True, False): ("cut", "actions.cut", ()),
    (dpg.mvKey_V, True, False): ("paste", "picking.paste", ()),
    (dpg.mvKey_D, True, False): ("duplicate", "picking.duplicate", ()),
    (dpg.mvKey_S, True, False): ("save", "session.save", ()),
    (dpg.mvKey_S, True, True): ("save as", "session.save_as", ()),
    (dpg.mvKey_O, True, False): ("open", "session.open_dialog", ()),
    (dpg.mvKey_N, True, False): ("new", "session.new_document", ()),
    (dpg.mvKey_L, True, False): ("arrange", "placement.arrange", ()),
    (dpg.mvKey_Back, False, False): ("delete", "actions.delete_selection", ()),
    (dpg.mvKey_F, False, False): ("frame selection", "navigator.frame_selection", ()),
    (dpg.mvKey_Period, False, False): ("frame selection", "navigator.frame_selection", ()),
    (dpg.mvKey_Home, False, False): ("frame all", "navigator.frame_all", ()),
    (dpg.mvKey_0, True, False): ("zoom 100%", "navigator.reset_zoom", ()),
}
# Ctrl with plus or minus, on the main keys (with or without Shift, as keyboards differ) or the keypad
KEY_BINDINGS.update({
    (key, True, shift): (name, f"navigator.{name.replace(' ', '_')}", ())
    for name, keys in (("zoom in", (dpg.mvKey_Plus, _KEY_EQUAL, dpg.mvKey_Add, dpg.mvKey_NumPadEqual)),
                       ("zoom out", (dpg.mvKey_Minus, dpg.mvKey_Subtract)))
    for key in keys for shift in (False, True)
})
KEY_BINDINGS.update({
    (key, False, shift): ("nudge", "actions.nudge", (dx * step, dy * step))
    for key, dx, dy in ((dpg.mvKey_Left, -1, 0), (dpg.mvKey_Right, 1, 0), (dpg.mvKey_Up, 0, -1), (dpg.mvKey_Down, 0, 1))
    for shift, step in ((False, NUDGE), (True, NUDGE * 5))
})


def _down(*keys) -> bool:
    return any(dpg.is_key_down(k) for k in keys)


class Shortcuts:
    """Runs the editor's key bindings, and keeps them quiet while text is typed.

    Parameters
    ----------
    editor : Editor
        The editor whose actions the keys run; its ``files.asking`` says
        whether a question is open.
    """

    def __init__(self, editor):
        self.ed = editor
        self.text_fields: set[int] = set()

    def register_text_field(self, item: int) -> None:
        """Note a text field: shortcuts do nothing while it is being edited."""
        self.text_fields.add(item)
        if len(self.text_fields) > TEXT_FIELDS_KEPT:
            self.text_fields = {i for i in self.text_fields if dpg.does_item_exist(i)}

    def text_field_active(self) -> bool:
        """True while the user is typing in any text field (shortcuts must not fire)."""
        for item in list(self.text_fields):
            if not dpg.does_item_exist(item):
                self.text_fields.discard(item)
            elif dpg.is_item_active(item):
                return True
        return False

    def on_key(self, sender, key, user_data=None) -> None:
        """The key-press handler's callback: run the binding of ``key`` with the modifiers held now."""
        self.press(int(key), ctrl=_down(dpg.mvKey_LControl, dpg.mvKey_RControl),
                   shift=_down(dpg.mvKey_LShift, dpg.mvKey_RShift))

    def press(self, key: int, ctrl: bool = False, shift: bool = False) -> str | None:
        """Run the action bound to a key press; return its name, or None when nothing ran.

        Nothing runs while a text field is being edited (the field's own
        Ctrl+Z, Ctrl+C and Delete apply there) or while a question is open.
        """
        if self.text_field_active() or self.ed.files.asking:
            return None
        found = KEY_BINDINGS.get((key, ctrl, shift))
        if found is None:
            return None
        name, method, args = found
        attrgetter(method)(self.ed)(*args)
        return name
