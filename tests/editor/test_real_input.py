"""The editor driven by real mouse and keyboard input (xdotool on Xvfb), end to end.

Drag node types from the palette onto the canvas (also after panning),
connect two pins, move a node, select and delete with the keyboard, check
that typing in a text field does not trigger shortcuts, save, and check the
saved file.
"""

from __future__ import annotations

import json
import shutil

import pytest

from nodegraph.document import Link
from xinput import Driver, centre, pin_point, send_close_request, title_point

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")
def test_drag_drop_connect_move_delete_and_save_with_real_input(editor, tmp_path):
    ed = editor
    d = Driver(ed)
    cx, cy, cw, ch = ed.canvas.screen_rect()

    # 1. drag two node types from the palette: each lands with its corner under the mouse
    d.drag(centre(ed.palette.buttons["texture"]), (cx + 80, cy + 60))
    assert list(ed.doc.nodes) == ["tex"]
    ed.step(2)
    assert tuple(dpg.get_item_rect_min(ed.canvas.node_items["tex"])) == (cx + 80, cy + 60)
    d.drag(centre(ed.palette.buttons["screen"]), (cx + 420, cy + 90))
    assert "screen" in ed.doc.nodes

    # 2. connect texture.read to screen.image
    d.drag(pin_point(ed, "tex", "out", "read"), pin_point(ed, "screen", "in", "image"))
    assert ed.doc.links == [Link.parse("tex.read", "screen.image")]

    # 3. move the texture node by its title bar: one Move step with the exact offset
    before = ed.doc.nodes["tex"].pos
    start = title_point(ed, "tex")
    d.drag(start, (start[0] + 60, start[1] + 140))
    assert ed.doc.nodes["tex"].pos == (before[0] + 60, before[1] + 140)
    assert ed.stack.undo_label == "move 'tex'"

    # 4. pan the canvas (middle button) and drop again: still under the mouse
    d.drag((cx + 600, cy + 400), (cx + 500, cy + 330), button=2)
    target = (cx + 250, cy + 380)
    d.drag(centre(ed.palette.buttons["light"]), target)
    assert "light" in ed.doc.nodes
    ed.step(2)
    assert tuple(dpg.get_item_rect_min(ed.canvas.node_items["light"])) == target

    # 5. select the light by clicking it; typing in the search box must not delete it
    d.click(*title_point(ed, "light"))
    assert ed.canvas.selected_nodes() == ["light"]
    d.click(*centre(ed.palette.search))
    d.type("lig")
    assert dpg.get_value(ed.palette.search) == "lig"
    d.key("Delete")
    d.key("ctrl+z")
    assert "light" in ed.doc.nodes and len(ed.doc.nodes) == 3
    d.key("Escape")
    d.click(cx + 600, cy + 480)  # out of the text field, onto empty canvas
    d.click(*title_point(ed, "light"))
    assert ed.canvas.selected_nodes() == ["light"]
    d.key("Delete")
    assert "light" not in ed.doc.nodes
    d.key("ctrl+z")
    assert "light" in ed.doc.nodes

    # 6. Ctrl+click adds to the selection; Delete removes both, with their link; undo brings all back
    d.click(cx + 600, cy + 480)
    d.click(*title_point(ed, "light"))
    d.move(*title_point(ed, "screen"), frames=3)
    d.xd("keydown", "ctrl")
    d.xd("click", 1)
    ed.step(3)
    d.xd("keyup", "ctrl")
    ed.step(3)
    assert ed.canvas.selected_nodes() == ["screen", "light"]
    d.key("Delete")
    assert set(ed.doc.nodes) == {"tex"} and ed.doc.links == []
    d.key("ctrl+shift+z")  # nothing to redo: no change
    d.key("ctrl+z")
    assert set(ed.doc.nodes) == {"tex", "screen", "light"}
    assert ed.doc.links == [Link.parse("tex.read", "screen.image")]

    # 7. save with Ctrl+S: the file dialog's answer is given as Dear PyGui would give it
    d.click(cx + 600, cy + 480)
    d.key("ctrl+s")
    assert ed.files.dialog is not None
    out = tmp_path / "scene.json"
    ed.files.dialog_result({"file_path_name": str(out), "file_name": out.name,
                            "current_path": str(tmp_path), "selections": {out.name: str(out)}})
    data = json.loads(out.read_text())
    assert sorted(data["nodes"]) == ["light", "screen", "tex"]
    assert data["links"] == [{"from": "tex.read", "to": "screen.image"}]
    moved = ed.doc.nodes["tex"].pos
    assert data["nodes"]["tex"]["pos"] == [moved[0], moved[1]]
    assert data["nodes"]["tex"]["type"] == "texture"
    assert "*" not in ed.session.title() and ed.session.title().startswith("scene.json")


@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")
def test_closing_the_window_asks_about_unsaved_changes(editor):
    ed = editor
    d = Driver(ed)
    ed.actions.add_node("screen", (10, 10))
    send_close_request(d.wid)
    ed.step(4)
    assert ed.files.asking == "Unsaved changes" and not ed.session.quit_requested
    assert dpg.is_dearpygui_running()
    ed.files.answer("Cancel")
    assert not ed.session.quit_requested and "screen" in ed.doc.nodes
    ed.stack.mark_clean()
    send_close_request(d.wid)
    ed.step(4)
    assert ed.session.quit_requested and ed.files.asking is None
