"""Zoom and framing on the canvas: every document opens framed, F and Home frame, the wheel zooms.

Zoom is a view: document positions never change by zooming or framing.
Real input (xdotool on Xvfb) where input is the point.
"""

from __future__ import annotations

import shutil
import time

import pytest

from nodegraph import fileformat
from nodegraph.document import Document, Node
from nodegraph.editor.navigation import ZOOM_STEPS, View, fit_zoom
from nodegraph.examples import example_path, list_examples
from xinput import Driver, title_point

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")
needs_xdotool = pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")


def visible(ed, node_ids=None):
    """Which of ``node_ids`` (default: all) lie wholly inside the visible canvas."""
    x, y, w, h = ed.canvas.screen_rect()
    out = []
    for nid in node_ids or list(ed.canvas.node_items):
        item = ed.canvas.node_items[nid]
        rx, ry = dpg.get_item_rect_min(item)
        sw, sh = dpg.get_item_rect_size(item)
        if rx >= x and ry >= y and rx + sw <= x + w and ry + sh <= y + h:
            out.append(nid)
    return out


def test_view_maps_document_positions_both_ways_and_fit_zoom_picks_a_step():
    v = View(0.5, (100.0, -20.0))
    assert v.to_grid((1054, -151)) == (627, -96)
    assert v.to_doc((627, -96)) == (1054.0, -152.0)  # a grid pixel is two units at zoom 0.5
    assert View().to_doc(View().to_grid((13, 7))) == (13.0, 7.0)
    assert fit_zoom((2400, 2400), (600, 600)) == 0.25
    assert fit_zoom((100, 100), (600, 600)) == 1.0  # framing never zooms in past 100 %
    assert fit_zoom((1000, 500), (600, 600)) in ZOOM_STEPS and fit_zoom((1000, 500), (600, 600)) <= 0.6


@pytest.mark.parametrize("name", list_examples())
def test_every_example_opens_with_every_node_visible(editor, name):
    ed = editor
    ed.session.open_example(name)
    ed.step(5)
    assert sorted(visible(ed)) == sorted(ed.doc.nodes), f"{name}: nodes off the canvas at {ed.navigator.zoom}"
    assert ed.doc == fileformat.load(example_path(name))  # framing moved no document position


def test_a_graph_saved_far_off_reopens_visible_and_without_the_previous_pan(editor, tmp_path):
    ed = editor
    doc = Document("far")
    doc.add_node(Node("a", "screen", {}, (1054, -151)))
    doc.add_node(Node("b", "texture", {}, (1354, -151)))
    fileformat.save(doc, tmp_path / "far.json")
    ed.session.open_path(tmp_path / "far.json")
    ed.step(5)
    assert sorted(visible(ed)) == ["a", "b"]
    assert ed.doc.nodes["a"].pos == (1054.0, -151.0)
    ed.navigator.zoom_step(-3)
    ed.step(2)
    ed.session.new_document()
    ed.step(2)
    assert ed.navigator.zoom == 1.0 and ed.canvas.view.offset == (0.0, 0.0)


def test_zoom_out_fits_the_34_node_deferred_graph_and_a_step_is_quick(editor):
    ed = editor
    ed.session.open_example("deferred")
    ed.step(5)
    assert len(ed.doc.nodes) == 34
    assert sorted(visible(ed)) == sorted(ed.doc.nodes) and ed.navigator.zoom < 1.0
    before = {k: n.pos for k, n in ed.doc.nodes.items()}
    # zoomed-out nodes really are smaller: a smaller font and scaled padding
    w_small = dpg.get_item_rect_size(ed.canvas.node_items["gbuffer_pass"])[0]
    start = time.perf_counter()
    ed.navigator.zoom_to(1.0)
    ed.step(2)
    took = time.perf_counter() - start
    w_full = dpg.get_item_rect_size(ed.canvas.node_items["gbuffer_pass"])[0]
    assert w_small < 0.7 * w_full
    assert took < 3.0  # two frames on a loaded 2-core machine; docs/performance.md has the figure
    ed.step(1)
    ed.actions.record_moves()
    assert {k: n.pos for k, n in ed.doc.nodes.items()} == before and len(ed.stack) == 0


@needs_xdotool
def test_wheel_zooms_around_the_mouse_and_keys_frame(editor):
    ed = editor
    ed.session.open_example("blur")
    ed.step(5)
    d = Driver(ed)
    node = "surface"
    px, py = title_point(ed, node)
    d.move(px, py)
    zoom = ed.navigator.zoom
    d.xd("click", 5)  # wheel down: zoom out around the mouse
    ed.step(4)
    assert ed.navigator.zoom < zoom
    nx, ny = title_point(ed, node)
    assert abs(nx - px) < 12 and abs(ny - py) < 12  # the point under the mouse stayed put
    d.xd("click", 4)
    ed.step(4)
    assert ed.navigator.zoom == zoom
    # Ctrl+minus / Ctrl+plus zoom too
    d.key("ctrl+minus")
    assert ed.navigator.zoom < zoom
    d.key("ctrl+plus")
    assert ed.navigator.zoom == zoom
    # pan everything off screen, then Home brings it all back
    x, y, w, h = ed.canvas.screen_rect()
    d.drag((x + w - 30, y + h / 2), (x + 30, y + h / 2), button=2)
    d.drag((x + w - 30, y + h / 2), (x + 30, y + h / 2), button=2)
    assert len(visible(ed)) < len(ed.doc.nodes)
    d.move(x + w / 2, y + h / 2)
    d.key("Home")
    ed.step(2)
    assert sorted(visible(ed)) == sorted(ed.doc.nodes)
    # F with one node selected frames that node at 100 %
    d.click(*title_point(ed, "screen"))
    assert ed.canvas.selected_nodes() == ["screen"]
    d.key("f")
    ed.step(2)
    assert ed.navigator.zoom == 1.0 and visible(ed, ["screen"]) == ["screen"]
    sx, sy = dpg.get_item_rect_min(ed.canvas.node_items["screen"])
    sw, sh = dpg.get_item_rect_size(ed.canvas.node_items["screen"])
    assert abs(sx + sw / 2 - (x + w / 2)) < 20 and abs(sy + sh / 2 - (y + h / 2)) < 20
    # nothing selected: F frames all
    d.click(x + 10, y + h - 10)
    d.key("f")
    ed.step(2)
    assert sorted(visible(ed)) == sorted(ed.doc.nodes)
    assert ed.doc == fileformat.load(example_path("blur"))


def test_pasted_nodes_that_land_off_screen_are_brought_into_view_and_selected(editor):
    ed = editor
    ed.session.open_example("blur")
    ed.step(5)
    ed.pick(["screen"])
    assert ed.actions.copy() == 1
    # the view far away from the nodes, the mouse off the canvas: the paste goes beside the originals
    ed.navigator.apply(1.0, (5000.0, 5000.0))
    ed.step(2)
    assert visible(ed) == []
    ids = ed.picking.paste()
    ed.step(5)
    (new,) = ids.values()
    assert ed.selection() == [new] and new in visible(ed)


def test_a_restored_recovery_copy_opens_framed(editor):
    ed = editor
    doc = fileformat.load(example_path("shadow_mapping"))
    ed.navigator.apply(0.5, (-3000.0, 900.0))
    ed.set_document(doc, dirty=True)  # what restoring a recovery copy does
    ed.step(5)
    assert sorted(visible(ed)) == sorted(ed.doc.nodes) and ed.stack.dirty


@needs_xdotool
def test_a_node_dragged_while_zoomed_out_moves_by_the_mouse_scaled_back_to_document_units(editor):
    ed = editor
    ed.session.open_example("blur")
    ed.step(5)
    ed.navigator.zoom_to(0.5, ed.canvas.view_centre())
    ed.step(3)
    d = Driver(ed)
    before = ed.doc.nodes["screen"].pos
    start = title_point(ed, "screen")
    start = (start[0] - 6, start[1] - 4)  # the title bar is half as tall at 50 %
    d.drag(start, (start[0] - 60, start[1] + 40))
    after = ed.doc.nodes["screen"].pos
    assert abs(after[0] - (before[0] - 120)) <= 2 and abs(after[1] - (before[1] + 80)) <= 2
    assert ed.stack.undo_label == "move 'screen'"
    # zooming back in shows it where the document now has it, and changes nothing
    ed.navigator.zoom_to(1.0, ed.canvas.view_centre())
    ed.step(2)
    ed.actions.record_moves()
    assert ed.doc.nodes["screen"].pos == after and ed.stack.undo_label == "move 'screen'"
