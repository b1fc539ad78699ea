"""Edit commands and the undo stack, on the document model alone."""

from __future__ import annotations

import pytest

from nodegraph.commands import (
    AddLink,
    AddNode,
    Macro,
    MoveNodes,
    RemoveLink,
    RemoveNodes,
    SetMeta,
    SetParam,
    UndoStack,
    remove_selection,
)
from nodegraph.document import Document, Link, Node
from nodes.errors import GraphFormatError


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def make_doc() -> Document:
    doc = Document("g")
    doc.add_node(Node("a", "function", {"code": "float a() { return 1.0; }"}, (0, 0)))
    doc.add_node(Node("b", "pass2d", {}, (200, 0)))
    doc.add_node(Node("c", "texture", {"format": "rgba8"}, (400, 0)))
    doc.add_node(Node("d", "texture", {}, (400, 100)))
    doc.add_link(Link.parse("a.result", "b.functions"))
    doc.add_link(Link.parse("b.outputs", "c.write"))
    doc.add_link(Link.parse("b.outputs", "d.write"))
    return doc


@pytest.fixture()
def doc():
    return make_doc()


@pytest.fixture()
def clock():
    return FakeClock()


@pytest.fixture()
def stack(doc, clock):
    return UndoStack(doc, clock=clock)


def test_add_node_undo_redo(doc, stack):
    before = doc.snapshot()
    stack.push(AddNode(Node("e", "constant", {"value": 2.0}, (5, 6))))
    assert doc.nodes["e"].params == {"value": 2.0}
    after = doc.snapshot()
    stack.undo()
    assert doc.snapshot() == before
    stack.redo()
    assert doc.snapshot() == after


def test_added_node_is_a_copy_so_later_edits_do_not_leak_into_redo(doc, stack):
    n = Node("e", "constant", {"value": 2.0})
    stack.push(AddNode(n))
    doc.nodes["e"].params["value"] = 9.0
    stack.undo()
    stack.redo()
    assert doc.nodes["e"].params == {"value": 2.0}


def test_remove_nodes_restores_nodes_links_and_link_order(doc, stack):
    before = list(doc.links)
    snap = doc.snapshot()
    stack.push(RemoveNodes(["c"]))
    assert "c" not in doc.nodes
    assert Link.parse("b.outputs", "c.write") not in doc.links
    stack.undo()
    assert doc.snapshot() == snap
    # the order of links out of a multi pin decides attachment locations
    assert doc.links == before
    stack.redo()
    assert set(doc.nodes) == {"a", "b", "d"}
    assert doc.links == [Link.parse("a.result", "b.functions"), Link.parse("b.outputs", "d.write")]


def test_remove_unknown_node_changes_nothing(doc, stack):
    snap = doc.snapshot()
    with pytest.raises(GraphFormatError, match="no node with id 'zz'"):
        stack.push(RemoveNodes(["a", "zz"]))
    assert doc.snapshot() == snap
    assert not stack.can_undo


def test_link_and_unlink_undo_redo(doc, stack):
    link = Link.parse("a.result", "c.write")
    stack.push(AddLink(link))
    assert link in doc.links
    stack.undo()
    assert link not in doc.links
    stack.redo()
    assert doc.links[-1] == link
    first = doc.links[0]
    stack.push(RemoveLink(first))
    assert first not in doc.links
    stack.undo()
    assert doc.links[0] == first


def test_duplicate_link_is_refused_and_not_recorded(doc, stack):
    with pytest.raises(GraphFormatError, match="duplicate link"):
        stack.push(AddLink(Link.parse("a.result", "b.functions")))
    assert len(stack) == 0


def test_set_param_undo_returns_to_default_when_param_was_unset(doc, stack):
    stack.push(SetParam.of(doc, "b", "cull", "front"))
    assert doc.nodes["b"].params == {"cull": "front"}
    stack.undo()
    assert doc.nodes["b"].params == {}
    stack.redo()
    assert doc.nodes["b"].params == {"cull": "front"}


def test_consecutive_edits_of_one_param_merge_into_one_step(doc, stack, clock):
    code0 = doc.nodes["a"].params["code"]
    for i in range(1, 6):
        clock.t += 0.2
        stack.push(SetParam.of(doc, "a", "code", code0 + " " * i))
    assert len(stack) == 1
    assert doc.nodes["a"].params["code"] == code0 + "     "
    stack.undo()
    assert doc.nodes["a"].params["code"] == code0


def test_param_edits_do_not_merge_after_a_pause_another_key_or_a_seal(doc, stack, clock):
    stack.push(SetParam.of(doc, "c", "format", "rgba16f"))
    clock.t += 5.0
    stack.push(SetParam.of(doc, "c", "format", "r32f"))
    assert len(stack) == 2
    clock.t += 0.1
    stack.push(SetParam.of(doc, "c", "filter", "nearest"))
    assert len(stack) == 3
    stack.seal()
    stack.push(SetParam.of(doc, "c", "filter", "linear"))
    assert len(stack) == 4


def test_merged_edit_that_returns_to_start_leaves_no_step(doc, stack, clock):
    stack.push(SetParam.of(doc, "c", "format", "rgba16f"))
    clock.t += 0.1
    stack.push(SetParam.of(doc, "c", "format", "rgba8"))
    assert len(stack) == 0
    assert not stack.dirty


def test_noop_edit_is_not_recorded(doc, stack):
    assert stack.push(SetParam.of(doc, "c", "format", "rgba8")) is None
    assert stack.push(MoveNodes.to(doc, {"a": (0, 0)})) is None
    assert len(stack) == 0


def test_move_undo_redo_and_drags_do_not_merge(doc, stack, clock):
    stack.push(MoveNodes.to(doc, {"a": (10, 20), "b": (210, 20)}))
    clock.t += 0.1
    stack.push(MoveNodes.to(doc, {"a": (30, 20)}))
    assert len(stack) == 2
    assert doc.nodes["a"].pos == (30.0, 20.0)
    stack.undo()
    assert doc.nodes["a"].pos == (10.0, 20.0)
    stack.undo()
    assert doc.nodes["a"].pos == (0.0, 0.0) and doc.nodes["b"].pos == (200.0, 0.0)
    stack.redo()
    assert doc.nodes["b"].pos == (210.0, 20.0)


def test_mergeable_moves_of_the_same_nodes_merge(doc, stack, clock):
    for i in range(1, 4):
        clock.t += 0.1
        stack.push(MoveNodes.to(doc, {"a": (10 * i, 0)}, mergeable=True))
    assert len(stack) == 1
    stack.undo()
    assert doc.nodes["a"].pos == (0.0, 0.0)


def test_set_meta_undo_redo(doc, stack):
    stack.push(SetMeta.of(doc, "name", "Bloom"))
    stack.push(SetMeta.of(doc, "settings.size", [640, 480]))
    assert doc.name == "Bloom" and doc.settings["size"] == [640, 480]
    stack.undo()
    stack.undo()
    assert doc.name == "g" and doc.settings["size"] == [800, 600]
    stack.redo()
    stack.redo()
    assert doc.name == "Bloom" and doc.settings["size"] == [640, 480]


def test_undoing_a_setting_the_file_did_not_have_removes_it_and_says_so():
    doc = Document("g", settings={})
    stack = UndoStack(doc)
    seen = []
    doc.meta_changed.connect(seen.append)
    stack.push(SetMeta.of(doc, "settings.glsl", "450"))
    assert doc.settings == {"glsl": "450"}
    stack.undo()
    assert doc.settings == {}  # not {"glsl": None}
    assert seen == ["settings.glsl", "settings.glsl"]
    assert not stack.dirty


def test_remove_selection_deletes_nodes_and_selected_links_in_one_step(doc, stack):
    snap = doc.snapshot()
    links = [Link.parse("b.outputs", "d.write"), Link.parse("a.result", "b.functions")]
    stack.push(remove_selection(doc, ["a"], links))
    assert set(doc.nodes) == {"b", "c", "d"}
    assert doc.links == [Link.parse("b.outputs", "c.write")]
    assert len(stack) == 1
    stack.undo()
    assert doc.snapshot() == snap
    assert [str(k) for k in doc.links] == ["a.result -> b.functions", "b.outputs -> c.write", "b.outputs -> d.write"]


def test_failing_macro_rolls_back_what_it_did(doc, stack):
    snap = doc.snapshot()
    bad = Macro("two", [AddNode(Node("e", "constant")), AddLink(Link.parse("e.value", "missing.pin"))])
    with pytest.raises(GraphFormatError, match="missing node 'missing'"):
        stack.push(bad)
    assert doc.snapshot() == snap
    assert len(stack) == 0


def test_stack_keeps_at_least_200_steps_and_drops_the_oldest_beyond_its_limit(clock):
    doc = Document()
    stack = UndoStack(doc, limit=250, clock=clock)
    for i in range(300):
        stack.push(AddNode(Node(f"n{i}", "constant")))
    assert len(stack) == 250
    for _ in range(250):
        assert stack.undo() is not None
    assert stack.undo() is None
    assert sorted(doc.nodes, key=lambda k: int(k[1:])) == [f"n{i}" for i in range(50)]
    assert UndoStack(Document()).limit >= 200


def test_dirty_follows_undo_to_the_saved_state_and_a_new_branch(doc, stack):
    assert not stack.dirty
    stack.push(MoveNodes.to(doc, {"a": (1, 1)}))
    assert stack.dirty
    stack.mark_clean()
    assert not stack.dirty
    stack.undo()
    assert stack.dirty
    stack.redo()
    assert not stack.dirty
    stack.undo()
    stack.push(MoveNodes.to(doc, {"a": (2, 2)}))
    assert stack.dirty  # same depth as the saved state, different content
    stack.undo()
    assert stack.dirty


def test_new_edit_clears_redo(doc, stack):
    stack.push(MoveNodes.to(doc, {"a": (1, 1)}))
    stack.undo()
    assert stack.can_redo and stack.redo_label == "move 'a'"
    stack.push(MoveNodes.to(doc, {"b": (1, 1)}))
    assert not stack.can_redo


def test_changed_signal_fires_on_push_undo_redo(doc, stack):
    seen = []
    stack.changed.connect(lambda: seen.append((len(stack), stack.redo_count)))
    stack.push(AddNode(Node("e", "constant")))
    stack.undo()
    stack.redo()
    assert seen == [(1, 0), (0, 1), (1, 0)]


def test_signals_let_a_view_follow_undo(doc, stack):
    events = []
    doc.node_added.connect(lambda n: events.append(("add", n.id)))
    doc.node_removed.connect(lambda n: events.append(("remove", n.id)))
    doc.link_added.connect(lambda k: events.append(("link", str(k))))
    stack.push(RemoveNodes(["a"]))
    stack.undo()
    assert events == [("remove", "a"), ("add", "a"), ("link", "a.result -> b.functions")]


def test_rename_keeps_links_in_order_and_undo_restores_everything(doc, stack):
    from nodegraph.commands import RenameNode

    doc.set_param("c", "name", "c")
    snap = doc.snapshot()
    order = [str(k) for k in doc.links]
    stack.push(RenameNode("c", "color"))
    assert "c" not in doc.nodes and doc.nodes["color"].type == "texture"
    assert [str(k) for k in doc.links] == [s.replace("c.write", "color.write") for s in order]
    # a name equal to the old id is dropped so the GLSL name follows the id
    assert "name" not in doc.nodes["color"].params
    stack.undo()
    assert doc.snapshot() == snap
    assert [str(k) for k in doc.links] == order


def test_rename_to_a_taken_or_invalid_id_is_refused(doc, stack):
    from nodegraph.commands import RenameNode

    with pytest.raises(GraphFormatError, match="that id is taken"):
        stack.push(RenameNode("c", "d"))
    with pytest.raises(GraphFormatError, match="not a valid identifier"):
        stack.push(RenameNode("c", "2c"))
    assert set(doc.nodes) == {"a", "b", "c", "d"} and len(stack) == 0
