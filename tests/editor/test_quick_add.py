"""Quick add (Tab, Space, right-click, a link dragged into empty canvas) and new graphs from templates.

Real input (xdotool on Xvfb) where input is the point.
"""

from __future__ import annotations

import shutil

import pytest

from nodegraph.document import Link
from nodegraph.editor.quick_add import PinEnd, fitting_pins, rank
from nodegraph.templates import list_templates, load_template
from xinput import Driver, centre, pin_point

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")
needs_xdotool = pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")


def test_rank_matches_names_first_then_letters_in_order_then_descriptions():
    assert rank("blur")[0] == "blur"
    assert rank("pss2") == ["pass2d"]            # letters in order
    assert rank("tonem")[0] == "tonemap"
    assert "dof" in rank("focus")                 # found by its description
    assert rank("zzqx") == []
    assert rank("")[:2] == sorted(rank(""))[:2]   # no query: every type, by name


def test_fitting_pins_are_the_types_a_dragged_link_can_join(editor):
    ed = editor
    ed.actions.add_node("texture", (0, 0))
    fits = fitting_pins(ed.doc, PinEnd("tex", "out", "read"))
    assert fits["screen"] == "image" and fits["blur"] == "image" and "camera" not in fits
    into = fitting_pins(ed.doc, PinEnd("tex", "in", "write"))
    assert into == {"output": "target", "pass3d": "depth"}


@needs_xdotool
def test_tab_opens_the_box_at_the_mouse_typing_and_enter_add_the_node_there(editor):
    ed = editor
    d = Driver(ed)
    x, y, w, h = ed.canvas.screen_rect()
    at = (x + 200, y + 150)
    d.move(*at)
    d.key("Tab")
    assert ed.quick_add.is_open
    assert tuple(dpg.get_item_pos(ed.quick_add.window)) == (int(at[0]), int(at[1]))
    d.type("blu")
    assert dpg.get_value(ed.quick_add.search) == "blu" and ed.quick_add.choice() == "blur"
    d.key("Down")
    assert ed.quick_add.choice() == ed.quick_add.results[1]
    d.key("Up")
    d.key("Return")
    assert not ed.quick_add.is_open
    assert list(ed.doc.nodes) == ["blur"] and len(ed.stack) == 1
    ed.step(3)
    rx, ry = dpg.get_item_rect_min(ed.canvas.node_items["blur"])
    assert abs(rx - at[0]) <= 2 and abs(ry - at[1]) <= 2
    # the new node is the selection: the inspector shows it and Backspace deletes it
    assert ed.selection() == ["blur"] and ed.inspector.node_id == "blur"
    d.key("BackSpace")
    assert ed.doc.nodes == {}


@needs_xdotool
def test_space_and_right_click_open_it_and_escape_or_a_click_elsewhere_close_it(editor):
    ed = editor
    d = Driver(ed)
    x, y, w, h = ed.canvas.screen_rect()
    d.move(x + 300, y + 200)
    d.key("space")
    assert ed.quick_add.is_open
    d.key("Escape")
    assert not ed.quick_add.is_open and ed.doc.nodes == {}
    d.move(x + 320, y + 220)
    d.xd("click", 3)
    ed.step(3)
    assert ed.quick_add.is_open
    d.click(x + 20, y + h - 20)
    assert not ed.quick_add.is_open and ed.doc.nodes == {}
    # not over the canvas (the palette's search box): Space types a space there
    d.click(*centre(ed.palette.search))
    d.key("space")
    assert not ed.quick_add.is_open


@needs_xdotool
def test_a_link_dragged_into_empty_canvas_offers_fitting_types_and_links_the_new_node(editor):
    ed = editor
    d = Driver(ed)
    x, y, w, h = ed.canvas.screen_rect()
    ed.drop_type("texture", (x + 60, y + 80))
    ed.step(3)
    start = pin_point(ed, "tex", "out", "read")
    d.drag(start, (start[0] + 260, start[1] + 60))
    ed.step(2)
    assert ed.quick_add.is_open and ed.quick_add.end == PinEnd("tex", "out", "read")
    assert "screen" in ed.quick_add.results and "camera" not in ed.quick_add.results
    d.type("scr")
    d.key("Return")
    assert set(ed.doc.nodes) == {"tex", "screen"}
    assert ed.doc.links == [Link.parse("tex.read", "screen.image")]
    assert ed.stack.undo_label.startswith("add screen 'screen' linked")
    ed.actions.undo()
    assert set(ed.doc.nodes) == {"tex"} and ed.doc.links == []
    # a link made pin to pin opens nothing
    ed.drop_type("screen", (x + 420, y + 80))
    ed.step(3)
    d.drag(pin_point(ed, "tex", "out", "read"), pin_point(ed, "screen", "in", "image"))
    ed.step(2)
    assert not ed.quick_add.is_open and ed.doc.links == [Link.parse("tex.read", "screen.image")]


@pytest.mark.parametrize("name", ["post_effect", "surface_effect"])
def test_templates_open_untitled_framed_and_compile_without_problems(editor, name):
    ed = editor
    assert name in list_templates()
    ed.session.new_from_template(name)
    assert ed.doc.path is None and ed.doc == load_template(name) and not ed.stack.dirty
    assert ed.wait_for_build()
    assert [d.message for d in ed.diagnostics if d.severity == "error"] == []
    assert ed.last_result is not None and len(ed.last_result.sources) == (2 if name == "post_effect" else 1)
    ed.step(4)
    x, y, w, h = ed.canvas.screen_rect()
    for item in ed.canvas.node_items.values():
        rx, ry = dpg.get_item_rect_min(item)
        assert x <= rx and y <= ry
