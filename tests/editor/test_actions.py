"""The editor's edit actions without a window: each action's effect on the document, and its undo.

``fakes.FakeWindow`` stands in for the window through the actions' Feedback
protocol: the test sets what is selected and dragged and reads back what the
actions said. No Dear PyGui is imported here.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from nodegraph import clipboard
from nodegraph.commands import AddNode
from nodegraph.document import Document, Link, Node
from nodegraph.editor.actions import EditActions, starter_params
from nodes.errors import GraphFormatError

from fakes import FakeWindow

ROOT = Path(__file__).resolve().parents[2]
TEX_SCREEN = Link.parse("tex.read", "screen.image")


@pytest.fixture()
def win():
    return FakeWindow()


@pytest.fixture()
def actions(win):
    return EditActions(win)


@pytest.fixture()
def linked(actions):
    """A texture linked into a screen, as two adds and a link (three undo steps)."""
    actions.execute(AddNode(Node("tex", "texture", {"format": "r32f"}, (0, 0))))
    actions.execute(AddNode(Node("screen", "screen", {}, (300, 0))))
    assert actions.request_link(TEX_SCREEN)
    return actions


def test_the_actions_import_no_gui():
    probe = ("import sys, nodegraph.editor.actions, nodegraph.editor.session, nodegraph.editor.files, "
             "nodegraph.editor.guard, nodegraph.editor.display\n"
             "print(sorted(m for m in sys.modules if m.split('.')[0] == 'dearpygui'))")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_add_node_makes_a_unique_id_with_starter_params_and_undo_removes_it(actions, win):
    assert actions.add_node("function", (10.4, 20.6)) == "function"
    node = actions.doc.nodes["function"]
    assert node.pos == (10.0, 21.0) and node.params == starter_params("function", "function")
    assert node.params["code"].startswith("vec3 function()")
    assert actions.add_node("function", (0, 0), params={}) == "function_2"
    assert actions.doc.nodes["function_2"].params == {}
    assert win.statuses[-1] == "added function 'function_2'"
    actions.undo()
    actions.undo()
    assert actions.doc.nodes == {} and win.statuses[-1] == "undid add function 'function'"
    actions.redo()
    assert list(actions.doc.nodes) == ["function"]


def test_add_node_of_an_unknown_type_raises_before_making_anything(actions):
    with pytest.raises(GraphFormatError, match="unknown node type 'no_such_type'"):
        actions.add_node("no_such_type")
    assert actions.doc.nodes == {} and len(actions.stack) == 0


def test_a_refused_command_is_reported_and_changes_nothing(linked, win):
    before = linked.doc.snapshot()
    assert linked.execute(AddNode(Node("tex", "texture"))) is None
    assert "tex" in win.refusals[-1]
    assert linked.doc.snapshot() == before and len(linked.stack) == 3


def test_placing_a_new_node_is_part_of_adding_it_and_later_a_move_of_its_own(actions):
    actions.add_node("texture", (0, 0))
    actions.place_new_node("tex", (120, 80))
    assert actions.doc.nodes["tex"].pos == (120.0, 80.0) and len(actions.stack) == 1
    actions.add_node("screen", (0, 0))
    actions.place_new_node("tex", (10, 10))
    assert len(actions.stack) == 3 and actions.stack.undo_label == "move 'tex'"
    actions.undo()
    assert actions.doc.nodes["tex"].pos == (120.0, 80.0)
    actions.undo()
    actions.undo()
    assert actions.doc.nodes == {}
    actions.redo()
    assert actions.doc.nodes["tex"].pos == (120.0, 80.0)  # redone where it was placed


def test_request_link_links_fitting_pins_and_refuses_others_with_the_reason(linked, win):
    assert linked.doc.links == [TEX_SCREEN] and win.statuses[-1] == "linked tex.read -> screen.image"
    linked.execute(AddNode(Node("light", "light", {}, (0, 300))))
    assert not linked.request_link(Link.parse("light.position", "screen.image"))
    assert "image" in win.refusals[-1] and "vec3" in win.refusals[-1]
    assert linked.doc.links == [TEX_SCREEN] and len(linked.stack) == 4
    linked.undo()
    linked.undo()
    assert linked.doc.links == []


def test_a_second_link_into_a_one_link_pin_replaces_the_first_in_one_step(linked):
    linked.execute(AddNode(Node("other", "texture", {}, (0, 200))))
    assert linked.request_link(Link.parse("other.read", "screen.image"))
    assert linked.doc.links == [Link.parse("other.read", "screen.image")]
    assert linked.stack.undo_label == "relink screen.image"
    linked.undo()
    assert linked.doc.links == [TEX_SCREEN]


def test_request_unlink_removes_the_link_and_undo_puts_it_back(linked, win):
    linked.request_unlink(TEX_SCREEN)
    assert linked.doc.links == [] and win.statuses[-1] == "unlinked tex.read -> screen.image"
    steps = len(linked.stack)
    linked.request_unlink(TEX_SCREEN)  # no such link any more: nothing happens
    assert len(linked.stack) == steps
    linked.undo()
    assert linked.doc.links == [TEX_SCREEN]


def test_set_param_sets_resets_and_merges_a_typing_burst_into_one_step(linked):
    for code in ("r8", "r16f", "rgba16f"):
        linked.set_param("tex", "format", code)
    assert linked.doc.nodes["tex"].params["format"] == "rgba16f" and len(linked.stack) == 4
    linked.set_param("missing", "format", "r8")  # an id no longer there: ignored
    linked.set_param(None, "format", "r8")
    assert len(linked.stack) == 4
    linked.undo()
    assert linked.doc.nodes["tex"].params["format"] == "r32f"
    linked.set_param("tex", "format", None)
    assert "format" not in linked.doc.nodes["tex"].params
    linked.undo()
    assert linked.doc.nodes["tex"].params["format"] == "r32f"


def test_set_meta_changes_the_graph_name_and_undo_restores_it(actions):
    old = actions.doc.name
    actions.set_meta("name", "Glow")
    assert actions.doc.name == "Glow" and len(actions.stack) == 1
    actions.undo()
    assert actions.doc.name == old


def test_rename_keeps_links_and_focuses_the_node_and_a_refusal_refreshes_the_fields(linked, win):
    assert linked.rename_node("tex", "color")
    assert set(linked.doc.nodes) == {"color", "screen"} and linked.doc.links == [Link.parse("color.read", "screen.image")]
    assert win.focused == ["color"]
    refreshes = win.refreshes
    assert not linked.rename_node("color", "screen")  # taken
    assert win.refusals and win.refreshes == refreshes + 1
    assert set(linked.doc.nodes) == {"color", "screen"}
    linked.undo()
    assert set(linked.doc.nodes) == {"tex", "screen"} and linked.doc.links == [TEX_SCREEN]


def test_delete_selection_removes_nodes_and_links_in_one_step_and_undo_restores(linked, win):
    linked.execute(AddNode(Node("light", "light", {}, (0, 300))))
    before = linked.doc.snapshot()
    linked.delete_selection()
    assert win.statuses[-1] == "nothing selected to delete" and linked.doc.snapshot() == before
    win.selected = ["tex", "light"]
    linked.delete_selection()
    assert set(linked.doc.nodes) == {"screen"} and linked.doc.links == []
    assert win.selected == [] and win.statuses[-1] == "deleted 2 nodes, 0 links"
    linked.undo()
    assert linked.doc.snapshot() == before
    win.links = [TEX_SCREEN]
    linked.delete_selection()
    assert linked.doc.links == [] and set(linked.doc.nodes) == {"tex", "screen", "light"}
    linked.undo()
    assert linked.doc.snapshot() == before


def test_copy_then_paste_adds_renamed_copies_with_their_links_as_one_step(linked, win):
    assert linked.copy() == 0 and win.statuses[-1] == "nothing selected to copy"
    win.selected = ["tex", "screen"]
    assert linked.copy() == 2
    assert clipboard.from_text(win.clipboard)["nodes"].keys() == {"tex", "screen"}
    ids = linked.paste()
    assert ids == {"tex": "tex_2", "screen": "screen_2"}
    assert Link.parse("tex_2.read", "screen_2.image") in linked.doc.links
    assert linked.doc.nodes["tex_2"].params == {"format": "r32f"}
    assert linked.doc.nodes["tex_2"].pos == (40.0, 40.0)  # beside the original
    assert linked.stack.undo_label == "paste 2 nodes"
    linked.undo()
    assert set(linked.doc.nodes) == {"tex", "screen"}
    linked.paste(at=(500, 600))
    assert linked.doc.nodes["tex_2"].pos == (500.0, 600.0) and linked.doc.nodes["screen_2"].pos == (800.0, 600.0)


def test_paste_falls_back_on_its_own_copy_and_says_when_there_is_nothing(actions, win):
    assert actions.paste() == {} and win.statuses[-1] == "the clipboard holds no nodes"
    actions.add_node("texture", (0, 0))
    win.selected = ["tex"]
    actions.copy()
    win.clipboard = "some text copied elsewhere"
    assert actions.paste() == {"tex": "tex_2"}


def test_cut_copies_then_deletes_and_paste_brings_the_same_ids_back(linked, win):
    win.selected = ["tex", "screen"]
    linked.cut()
    assert linked.doc.nodes == {}
    assert linked.paste() == {"tex": "tex", "screen": "screen"}  # the ids are free again
    assert linked.doc.links == [TEX_SCREEN]
    linked.undo()
    linked.undo()
    assert set(linked.doc.nodes) == {"tex", "screen"} and linked.doc.links == [TEX_SCREEN]


def test_duplicate_copies_the_selection_beside_itself_as_one_step(linked, win):
    assert linked.duplicate() == {} and win.statuses[-1] == "nothing selected to duplicate"
    win.selected = ["tex", "screen"]
    assert linked.duplicate() == {"tex": "tex_2", "screen": "screen_2"}
    assert linked.doc.nodes["screen_2"].pos == (340.0, 40.0)
    assert Link.parse("tex_2.read", "screen_2.image") in linked.doc.links
    assert linked.stack.undo_label == "duplicate 2 nodes"
    linked.undo()
    assert set(linked.doc.nodes) == {"tex", "screen"}


def test_a_run_of_nudges_moves_the_selection_in_one_step(linked, win):
    linked.nudge(10, 0)  # nothing selected: nothing moves
    assert len(linked.stack) == 3
    win.selected = ["tex", "screen"]
    for _ in range(3):
        linked.nudge(10, 0)
    linked.nudge(0, 50)
    assert linked.doc.nodes["tex"].pos == (30.0, 50.0) and linked.doc.nodes["screen"].pos == (330.0, 50.0)
    assert len(linked.stack) == 4
    linked.undo()
    assert linked.doc.nodes["tex"].pos == (0.0, 0.0) and linked.doc.nodes["screen"].pos == (300.0, 0.0)


def test_arrange_puts_linked_nodes_in_columns_from_the_origin_as_one_step(linked, win):
    linked.place_new_node("screen", (0, 0))  # both at the same spot
    linked.arrange({"tex": (150.0, 90.0), "screen": (120.0, 60.0)}, origin=(100, 200))
    tx, ty = linked.doc.nodes["tex"].pos
    sx, sy = linked.doc.nodes["screen"].pos
    assert (tx, ty) == (100.0, 200.0) and sx >= tx + 150 and sy == ty
    assert win.statuses[-1] == "arranged 2 nodes"
    linked.undo()
    assert linked.doc.nodes["tex"].pos == (0.0, 0.0) and linked.doc.nodes["screen"].pos == (0.0, 0.0)


def test_a_drag_is_recorded_as_its_own_step_before_the_next_action(linked, win):
    win.moved = {"tex": (110.0, 70.0)}
    linked.undo()  # undoes the drag, not the link
    assert linked.doc.nodes["tex"].pos == (0.0, 0.0) and linked.doc.links == [TEX_SCREEN]
    assert win.statuses[-1] == "undid move 'tex'"
    win.moved = {"tex": (5.0, 6.0)}
    linked.record_moves()
    assert linked.stack.undo_label == "move 'tex'" and linked.doc.nodes["tex"].pos == (5.0, 6.0)


def test_undo_and_redo_say_what_they_did_and_refresh_the_fields(actions, win):
    actions.undo()
    assert win.statuses[-1] == "nothing to undo" and win.refreshes == 1
    actions.redo()
    assert win.statuses[-1] == "nothing to redo" and win.refreshes == 2
    actions.add_node("screen")
    actions.undo()
    actions.redo()
    assert win.statuses[-1] == "redid add screen 'screen'" and list(actions.doc.nodes) == ["screen"]


def test_set_document_edits_the_new_document_with_a_fresh_stack(linked):
    doc = Document("other")
    stack = linked.set_document(doc)
    assert linked.doc is doc and linked.stack is stack and len(stack) == 0
    linked.add_node("screen")
    assert list(doc.nodes) == ["screen"]
