"""The editor's menu bar: File, Edit, View and Help, and the entries that change.

:class:`MenuBar` builds the menus in the window being built and keeps the
changing entries current: the recent files, the examples, and the labels of
Undo and Redo ("Undo move 'a'"). Each entry only calls an action of the
editor (through its guard); the menus hold no state of their own.
"""

from __future__ import annotations

from pathlib import Path

import dearpygui.dearpygui as dpg

from nodegraph.editor.shortcuts import SHORTCUTS
from nodegraph.examples import list_examples
from nodegraph.templates import list_templates, template_label
from nodegraph.undo import UndoStack


class MenuBar:
    """The menu bar of the editor window (build it inside the window).

    Parameters
    ----------
    editor : Editor
        The window whose ``session``, ``actions`` and own requests the
        entries call.
    """

    def __init__(self, editor):
        self.ed = editor
        g, session, actions = editor.guard, editor.session, editor.actions
        with dpg.menu_bar():
            with dpg.menu(label="File"):
                dpg.add_menu_item(label="New", shortcut="Ctrl+N", callback=g(session.new_document))
                with dpg.menu(label="New from template"):
                    for name in list_templates():
                        dpg.add_menu_item(label=template_label(name), user_data=name,
                                          callback=g(lambda s, a, u: session.new_from_template(u)))
                dpg.add_menu_item(label="Open...", shortcut="Ctrl+O", callback=g(session.open_dialog))
                with dpg.menu(label="Open example") as self.examples_menu:
                    pass
                with dpg.menu(label="Open recent") as self.recent_menu:
                    pass
                dpg.add_separator()
                dpg.add_menu_item(label="Save", shortcut="Ctrl+S", callback=g(session.save))
                dpg.add_menu_item(label="Save as...", shortcut="Ctrl+Shift+S", callback=g(session.save_as))
                dpg.add_separator()
                dpg.add_menu_item(label="Quit", callback=g(session.request_quit))
            with dpg.menu(label="Edit"):
                self.undo_item = dpg.add_menu_item(label="Undo", shortcut="Ctrl+Z", callback=g(actions.undo))
                self.redo_item = dpg.add_menu_item(label="Redo", shortcut="Ctrl+Shift+Z", callback=g(actions.redo))
                dpg.add_separator()
                dpg.add_menu_item(label="Cut", shortcut="Ctrl+X", callback=g(actions.cut))
                dpg.add_menu_item(label="Copy", shortcut="Ctrl+C", callback=g(actions.copy))
                dpg.add_menu_item(label="Paste", shortcut="Ctrl+V", callback=g(lambda: editor.picking.paste()))
                dpg.add_menu_item(label="Duplicate", shortcut="Ctrl+D", callback=g(lambda: editor.picking.duplicate()))
                dpg.add_menu_item(label="Delete", shortcut="Del", callback=g(actions.delete_selection))
            with dpg.menu(label="View"):
                dpg.add_menu_item(label="Problems", callback=g(lambda: dpg.set_value(editor.bottom_tabs, editor.problems_tab)))
                dpg.add_menu_item(label="GLSL", callback=g(lambda: dpg.set_value(editor.bottom_tabs, editor.glsl_tab)))
                dpg.add_menu_item(label="Log", callback=g(lambda: dpg.set_value(editor.bottom_tabs, editor.log_tab)))
                dpg.add_menu_item(label="Frame inspector", callback=g(lambda: editor.frame_inspector.open()))
                dpg.add_menu_item(label="Effects", callback=g(lambda: editor.effects.open()))
                dpg.add_separator()
                dpg.add_menu_item(label="Frame selection", shortcut="F", callback=g(lambda: editor.navigator.frame_selection()))
                dpg.add_menu_item(label="Frame all", shortcut="Home", callback=g(lambda: editor.navigator.frame_all()))
                dpg.add_menu_item(label="Zoom in", shortcut="Ctrl+plus", callback=g(lambda: editor.navigator.zoom_in()))
                dpg.add_menu_item(label="Zoom out", shortcut="Ctrl+minus", callback=g(lambda: editor.navigator.zoom_out()))
                dpg.add_menu_item(label="Zoom 100%", shortcut="Ctrl+0", callback=g(lambda: editor.navigator.reset_zoom()))
                dpg.add_separator()
                dpg.add_menu_item(label="Arrange nodes", shortcut="Ctrl+L", callback=g(editor.placement.arrange))
                dpg.add_menu_item(label="Rebuild now", callback=g(lambda: editor.schedule_build(0.0)))
                dpg.add_separator()
                # the model is shown as `passgraph render --scene FILE` shows it; the graph is unchanged
                dpg.add_menu_item(label="Preview scene file...", callback=g(lambda: editor.preview.choose_scene()))
                dpg.add_menu_item(label="Preview the graph's scenes", callback=g(lambda: editor.preview.set_scene(None)))
            with dpg.menu(label="Help"):
                for keys, what in SHORTCUTS:
                    dpg.add_menu_item(label=f"{keys:<24} {what}", enabled=False)
        self.show_examples(list_examples())
        self.show_recent(session.recent.items())

    def show_examples(self, names: list[str]) -> None:
        """List the bundled examples ``names`` under File > Open example."""
        dpg.delete_item(self.examples_menu, children_only=True)
        for name in names:
            dpg.add_menu_item(label=name.replace("_", " "), parent=self.examples_menu, user_data=name,
                              callback=self.ed.guard(lambda s, a, u: self.ed.session.open_example(u)))
        if not names:
            dpg.add_menu_item(label="(no examples found)", parent=self.examples_menu, enabled=False)

    def show_recent(self, paths: list[Path]) -> None:
        """List ``paths`` under File > Open recent."""
        dpg.delete_item(self.recent_menu, children_only=True)
        for p in paths:
            dpg.add_menu_item(label=f"{p.name}   ({p.parent})", parent=self.recent_menu, user_data=str(p),
                              callback=self.ed.guard(lambda s, a, u: self.ed.session.open_path_asking(u)))
        if not paths:
            dpg.add_menu_item(label="(none yet)", parent=self.recent_menu, enabled=False)

    def show_undo(self, stack: UndoStack) -> None:
        """Name what Undo and Redo would do, and grey out the one that has nothing to do."""
        u, r = stack.undo_label, stack.redo_label
        dpg.configure_item(self.undo_item, label=f"Undo {u}" if u else "Undo", enabled=u is not None)
        dpg.configure_item(self.redo_item, label=f"Redo {r}" if r else "Redo", enabled=r is not None)
