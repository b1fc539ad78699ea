"""Edit commands and the undo stack, on the document model alone."""

from __future__ import annotations

import pytest

from nodegraph import fileformat
from nodegraph.commands import (
    AddLink,
    AddNode,
    Macro,
    MoveNodes,
    RemoveLink,
    RemoveNodes,
    SetMeta,
    SetParam,
    remove_selection,
)
from nodegraph.document import Document, Link, Node
from nodegraph.undo import UndoStack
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


def test_two_quick_edits_of_an_absent_setting_merge_back_to_absent_and_the_text_still_loads(clock):
    doc = Document("g")
    stack = UndoStack(doc, clock=clock)
    stack.push(SetMeta.of(doc, "settings.allow_outside_paths", True))
    clock.t += 0.1
    stack.push(SetMeta.of(doc, "settings.allow_outside_paths", None))  # within the merge window
    assert "allow_outside_paths" not in doc.settings  # not {"allow_outside_paths": None}
    assert len(stack) == 0  # the burst ended where it began
    assert fileformat.loads(fileformat.dumps(doc)) == doc


def test_setting_an_entry_to_none_removes_it_and_undo_puts_it_back(clock):
    doc = Document("g", settings={"size": [800, 600], "glsl": "330", "allow_outside_paths": True})
    stack = UndoStack(doc, clock=clock)
    stack.push(SetMeta.of(doc, "settings.allow_outside_paths", None))
    assert doc.settings == {"size": [800, 600], "glsl": "330"}
    stack.undo()
    assert doc.settings["allow_outside_paths"] is True


@pytest.mark.parametrize(("key", "value", "message"), [
    ("settings.size", [0, 600], "settings 'size' must be [width, height] in whole pixels above 0, got [0, 600]"),
    ("settings.glsl", "460", "settings 'glsl' must be one of 330, 410, 420, 450, 300es, vulkan, got \"460\""),
    ("settings.allow_outside_paths", 1, "settings 'allow_outside_paths' must be true or false, got 1"),
    ("settings.colour", "red", "unknown settings key 'colour' (known keys: size, glsl, allow_outside_paths, memory_budget_mb)"),
])
def test_a_setting_the_loader_would_refuse_is_refused_by_the_edit(doc, stack, key, value, message):
    before = fileformat.dumps(doc)
    with pytest.raises(GraphFormatError) as info:
        stack.push(SetMeta.of(doc, key, value))
    assert info.value.message == message
    assert fileformat.dumps(doc) == before and len(stack) == 0


def test_undoing_a_rename_keeps_a_name_param_equal_to_the_new_id(doc, stack):
    from nodegraph.commands import RenameNode

    doc.set_param("c", "name", "color")  # the GLSL name the user chose, not one following the id
    before = fileformat.dumps(doc)
    stack.push(RenameNode("c", "color"))
    assert doc.nodes["color"].params["name"] == "color"
    stack.undo()
    assert doc.nodes["c"].params == {"format": "rgba8", "name": "color"}
    assert fileformat.dumps(doc) == before
    stack.redo()
    assert doc.nodes["color"].params["name"] == "color"


@pytest.mark.parametrize("bad", [(float("nan"), 0.0), (0.0, float("inf")), (10**400, 0)])
def test_moving_to_a_non_finite_position_is_refused_before_any_node_moves(doc, stack, bad):
    before = fileformat.dumps(doc)
    cmd = MoveNodes.to(doc, {"a": (10, 10), "b": bad})  # making the command never fails
    with pytest.raises(GraphFormatError, match="a graph") as info:
        stack.push(cmd)
    assert info.value.diagnostics[0].node == "b"
    assert fileformat.dumps(doc) == before and len(stack) == 0


@pytest.mark.parametrize("value", [float("nan"), float("-inf"), 10**400, "\ud800", {"k\udfff": 1}])
def test_setting_a_param_to_what_no_file_can_hold_is_refused_and_saving_still_works(doc, stack, value, tmp_path):
    before = fileformat.dumps(doc)
    with pytest.raises(GraphFormatError) as info:
        stack.push(SetParam.of(doc, "a", "priority", value))
    assert info.value.diagnostics[0].node == "a"
    assert "parameter 'priority'" in info.value.message
    assert fileformat.dumps(doc) == before and len(stack) == 0
    assert fileformat.load(fileformat.save(doc, tmp_path / "g.json")) == doc


def test_commands_holding_values_too_deep_to_copy_are_made_and_then_refused(doc, stack):
    deep: list = []
    for _ in range(5000):  # far beyond what copy.deepcopy could recurse through
        deep = [deep]
    before = fileformat.dumps(doc)
    for cmd in (SetParam.of(doc, "a", "priority", deep), AddNode(Node("e", "constant", {"value": deep})),
                SetMeta.of(doc, "settings.size", deep)):
        with pytest.raises(GraphFormatError, match="nested too deeply"):
            stack.push(cmd)
    assert fileformat.dumps(doc) == before and len(stack) == 0


def test_setting_size_or_glsl_to_none_returns_it_to_the_default_a_loaded_file_would_have(doc, stack):
    stack.push(SetMeta.of(doc, "settings.size", [640, 480]))
    stack.push(SetMeta.of(doc, "settings.size", None))
    assert doc.settings["size"] == [800, 600]
    text = fileformat.dumps(doc)
    assert fileformat.dumps(fileformat.loads(text)) == text
    assert stack.push(SetMeta.of(doc, "settings.glsl", None)) is None  # already the default: nothing to do


def test_removing_a_link_that_is_not_there_is_a_format_error(doc, stack):
    with pytest.raises(GraphFormatError, match="there is no link 'a.result -> c.write' to remove"):
        stack.push(RemoveLink(Link.parse("a.result", "c.write")))
    assert len(stack) == 0


def test_a_node_whose_params_nest_too_deeply_under_a_bad_key_is_made_and_then_refused(doc, stack):
    deep: list = []
    for _ in range(5000):
        deep = [deep]
    cmd = AddNode(Node("e", "constant", {"ok": 1, "x\ud800": deep}))  # the bad key hides the nesting below it
    with pytest.raises(GraphFormatError, match="parameter name"):
        stack.push(cmd)
    assert "e" not in doc.nodes
