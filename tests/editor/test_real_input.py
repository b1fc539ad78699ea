"""The editor driven by real mouse and keyboard input (xdotool on Xvfb), end to end.

Drag node types from the palette onto the canvas (also after panning),
connect two pins, move a node, select and delete with the keyboard, check
that typing in a text field does not trigger shortcuts, save, and check the
saved file.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from nodegraph.document import Link

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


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


@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")
def test_drag_drop_connect_move_delete_and_save_with_real_input(editor, tmp_path):
    ed = editor
    d = Driver(ed)
    cx, cy, cw, ch = ed.canvas.screen_rect()

    # 1. drag two node types from the palette: each lands with its corner under the mouse
    d.drag(centre(ed.palette.buttons["texture"]), (cx + 80, cy + 60))
    assert list(ed.doc.nodes) == ["texture"]
    ed.step(2)
    assert tuple(dpg.get_item_rect_min(ed.canvas.node_items["texture"])) == (cx + 80, cy + 60)
    d.drag(centre(ed.palette.buttons["screen"]), (cx + 420, cy + 90))
    assert "screen" in ed.doc.nodes

    # 2. connect texture.read to screen.image
    d.drag(pin_point(ed, "texture", "out", "read"), pin_point(ed, "screen", "in", "image"))
    assert ed.doc.links == [Link.parse("texture.read", "screen.image")]

    # 3. move the texture node by its title bar: one Move step with the exact offset
    before = ed.doc.nodes["texture"].pos
    start = title_point(ed, "texture")
    d.drag(start, (start[0] + 60, start[1] + 140))
    assert ed.doc.nodes["texture"].pos == (before[0] + 60, before[1] + 140)
    assert ed.stack.undo_label == "move 'texture'"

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

    # 6. save with Ctrl+S: the file dialog's answer is given as Dear PyGui would give it
    d.click(cx + 600, cy + 480)
    d.key("ctrl+s")
    assert ed.files.dialog is not None
    out = tmp_path / "scene.json"
    ed.files.dialog_result({"file_path_name": str(out), "file_name": out.name,
                            "current_path": str(tmp_path), "selections": {out.name: str(out)}})
    data = json.loads(out.read_text())
    assert sorted(data["nodes"]) == ["light", "screen", "texture"]
    assert data["links"] == [{"from": "texture.read", "to": "screen.image"}]
    moved = ed.doc.nodes["texture"].pos
    assert data["nodes"]["texture"]["pos"] == [moved[0], moved[1]]
    assert data["nodes"]["texture"]["type"] == "texture"
    assert "*" not in ed.title() and ed.title().startswith("scene.json")
