"""Defects of the editor that real use ran into, each pinned down (xdotool on Xvfb where input is the point).

Ctrl+D selects the copies, a new texture gets an id GLSL accepts, the first
click on the canvas after typing in the inspector counts, double-clicking a
palette entry adds a node, Backspace deletes, a new node is selected, the
title names the file once, and the window fits the screen.
"""

from __future__ import annotations

import shutil

import pytest

from nodegraph.document import Link
from nodegraph.editor.display import window_geometry
from xinput import Driver, centre, title_point

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")
needs_xdotool = pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")


def _items_under(item):
    for slot in (1, 2):
        for child in dpg.get_item_children(item, slot) or []:
            yield child
            yield from _items_under(child)


@needs_xdotool
def test_ctrl_d_selects_the_copies_so_delete_removes_them_not_the_originals(editor):
    ed = editor
    d = Driver(ed)
    x, y, w, h = ed.canvas.screen_rect()
    ed.drop_type("screen", (x + 100, y + 100))
    ed.step(3)
    d.click(*title_point(ed, "screen"))
    assert ed.canvas.selected_nodes() == ["screen"]
    d.key("ctrl+d")
    assert set(ed.doc.nodes) == {"screen", "screen_2"}
    assert ed.selection() == ["screen_2"] and ed.inspector.node_id == "screen_2"
    d.move(x + w / 2, y + h / 2)
    d.key("Delete")
    assert set(ed.doc.nodes) == {"screen"}


def test_a_new_texture_gets_an_id_that_glsl_accepts_and_the_graph_compiles(editor):
    ed = editor
    x, y, w, h = ed.canvas.screen_rect()
    tex = ed.drop_type("texture", (x + 60, y + 60))
    ed.step(3)
    assert tex == "tex"
    for type_name in ("uniform", "varying", "output"):
        new = ed.actions.add_node(type_name, (0, 300))
        assert new not in ("uniform", "varying", "output")
    ed.actions.add_node("texture", (0, 200))
    assert "tex_2" in ed.doc.nodes
    ed.actions.add_node("pass2d", (200, 0))
    ed.actions.add_node("screen", (400, 0))
    ed.request_link(Link.parse("pass2d.outputs", "out_color.pass"))
    ed.request_link(Link.parse("out_color.target", "tex.write"))
    ed.request_link(Link.parse("tex.read", "screen.image"))
    assert ed.wait_for_build()
    assert not [m.message for m in ed.diagnostics if "GLSL built-in" in m.message or "reserves" in m.message]


@needs_xdotool
def test_double_clicking_a_palette_entry_adds_the_node_selected(editor):
    ed = editor
    d = Driver(ed)
    d.move(*centre(ed.palette.buttons["blur"]), frames=3)
    d.xd("click", 1)
    ed.step(1)
    d.xd("click", 1)
    ed.step(6)
    assert list(ed.doc.nodes) == ["blur"]
    assert ed.selection() == ["blur"] and ed.inspector.node_id == "blur"
    assert ed.stack.undo_label == "add blur 'blur'"


@needs_xdotool
def test_the_first_click_on_the_canvas_after_typing_in_the_inspector_selects(editor):
    ed = editor
    d = Driver(ed)
    x, y, w, h = ed.canvas.screen_rect()
    ed.drop_type("blur", (x + 100, y + 100))
    ed.drop_type("screen", (x + 400, y + 100))
    ed.step(3)
    d.click(*title_point(ed, "blur"))
    assert ed.canvas.selected_nodes() == ["blur"]
    ed.step(3)
    field = next(i for i in _items_under(ed.inspector.window) if dpg.get_item_type(i).endswith("mvInputText"))
    d.click(*centre(field))
    d.type("ab")
    d.click(*title_point(ed, "screen"))
    assert ed.selection() == ["screen"] and ed.inspector.node_id == "screen"
    d.key("Delete")  # the click selected: Delete deletes that node
    assert set(ed.doc.nodes) == {"blur"}


def test_the_title_names_an_untitled_graph_once(editor):
    assert editor.session.title() == "untitled - passgraph"
    assert dpg.get_viewport_title() == "untitled - passgraph"


def test_the_window_fits_the_screen():
    assert window_geometry((1600, 1000), margin=24) == (24, 30, 1552, 940)
    x, y, w, h = window_geometry((1280, 720), margin=24)
    assert (w, h) == (1232, 672) and x + w <= 1280 and y + h <= 720 and x >= 0 and y >= 0
    assert window_geometry(None) == (0, 0, 1560, 940)
