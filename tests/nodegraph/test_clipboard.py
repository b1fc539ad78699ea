"""Copy, paste and duplicate of node selections."""

from __future__ import annotations

import json

import pytest

from nodegraph import clipboard
from nodegraph.document import Document, Link, Node
from nodegraph.undo import UndoStack
from nodes.errors import GraphFormatError


@pytest.fixture()
def doc():
    d = Document("g")
    d.add_node(Node("bias", "uniform", {"type": "float", "value": 0.005, "name": "shadow_bias"}, (0, 0)))
    d.add_node(Node("shade", "function", {"code": "float shade(float b) { return b; }"}, (200, 50)))
    d.add_node(Node("out", "output", {"name": "out"}, (400, 50)))
    d.add_node(Node("p", "pass2d", {}, (400, 200)))
    d.add_link(Link.parse("bias.value", "shade.b"))
    d.add_link(Link.parse("shade.result", "out.value"))
    d.add_link(Link.parse("p.outputs", "out.pass"))
    return d


def test_copy_keeps_only_internal_links_and_is_json(doc):
    data = clipboard.copy_nodes(doc, ["bias", "shade"])
    assert set(data["nodes"]) == {"bias", "shade"}
    assert data["links"] == [{"from": "bias.value", "to": "shade.b"}]
    assert clipboard.from_text(clipboard.to_text(data)) == json.loads(json.dumps(data))


def test_paste_gives_fresh_ids_and_keeps_internal_links(doc):
    stack = UndoStack(doc)
    data = clipboard.copy_nodes(doc, ["bias", "shade"])
    cmd, ids = clipboard.paste_command(doc, data, offset=(10, 20))
    stack.push(cmd)
    assert ids == {"bias": "bias_2", "shade": "shade_2"}
    assert doc.nodes["shade_2"].pos == (210.0, 70.0)
    assert Link.parse("bias_2.value", "shade_2.b") in doc.links
    assert len(doc.links) == 4
    # a GLSL name that would collide gets a suffix too
    assert doc.nodes["bias_2"].params["name"] == "shadow_bias_2"
    assert doc.nodes["shade_2"].params["code"] == doc.nodes["shade"].params["code"]


def test_name_equal_to_old_id_is_dropped_so_it_follows_the_new_id(doc):
    cmd, ids = clipboard.paste_command(doc, clipboard.copy_nodes(doc, ["out"]))
    UndoStack(doc).push(cmd)
    assert ids == {"out": "out_2"}
    assert "name" not in doc.nodes["out_2"].params


def test_paste_at_puts_the_groups_top_left_corner_there(doc):
    cmd, ids = clipboard.paste_command(doc, clipboard.copy_nodes(doc, ["shade", "out"]), at=(1000, 500))
    UndoStack(doc).push(cmd)
    assert doc.nodes[ids["shade"]].pos == (1000.0, 500.0)
    assert doc.nodes[ids["out"]].pos == (1200.0, 500.0)


def test_paste_is_one_undo_step(doc):
    stack = UndoStack(doc)
    snap = doc.snapshot()
    cmd, _ = clipboard.paste_command(doc, clipboard.copy_nodes(doc, list(doc.nodes)))
    stack.push(cmd)
    assert len(doc.nodes) == 8 and len(doc.links) == 6
    stack.undo()
    assert doc.snapshot() == snap


def test_paste_twice_gives_distinct_ids(doc):
    stack = UndoStack(doc)
    data = clipboard.copy_nodes(doc, ["p"])
    stack.push(clipboard.paste_command(doc, data)[0])
    _, ids = clipboard.paste_command(doc, data)
    assert ids == {"p": "p_3"}


def test_paste_into_another_document_keeps_free_ids(doc):
    other = Document()
    cmd, ids = clipboard.paste_command(other, clipboard.copy_nodes(doc, ["bias", "shade"]))
    UndoStack(other).push(cmd)
    assert ids == {"bias": "bias", "shade": "shade"}
    assert other.nodes["bias"].params["name"] == "shadow_bias"


def test_duplicate_places_copies_beside_the_originals(doc):
    stack = UndoStack(doc)
    cmd, ids = clipboard.duplicate_command(doc, ["shade"], offset=(30, 30))
    stack.push(cmd)
    assert ids == {"shade": "shade_2"}
    assert cmd.label == "duplicate 'shade_2'"
    assert doc.nodes["shade_2"].pos == (230.0, 80.0)
    # a link from outside the selection is not copied
    assert doc.links_into("shade_2") == []


@pytest.mark.parametrize(("text", "message"), [
    ("not json", "not JSON"),
    ('{"nodes": {}}', "expected an object with \"passgraph_clipboard\": 1"),
    ('{"passgraph_clipboard": 1, "nodes": {"1x": {"type": "uniform"}}}', "'1x' is not a valid identifier"),
    ('{"passgraph_clipboard": 1, "nodes": {"a": {"type": "uniform", "pos": [1]}}}', "expected \\[x, y\\]"),
    ('{"passgraph_clipboard": 1, "nodes": {"a": {"type": "uniform", "pos": [0, 1e999]}}}', "\\[0, inf\\], expected \\[x, y\\]"),
    ('{"passgraph_clipboard": 1, "nodes": {"a": {"type": "uniform", "pos": [true, 0]}}}', "True, 0\\], expected"),
    ('{"passgraph_clipboard": 1, "nodes": {"a": {"type": "uniform"}}, "links": [{"from": "a.value", "to": "b.x"}]}',
     "names node 'b', which is not in the clipboard"),
])
def test_bad_clipboard_text_is_refused_with_the_reason(text, message):
    with pytest.raises(GraphFormatError, match=message):
        clipboard.from_text(text)


def test_pasted_name_that_is_no_identifier_is_left_for_the_checks(doc):
    data = clipboard.copy_nodes(doc, ["bias"])
    data["nodes"]["bias"]["params"]["name"] = "not a name"
    macro, id_map = clipboard.paste_command(doc, data)
    macro.do(doc)
    assert doc.nodes[id_map["bias"]].params["name"] == "not a name"


def _clip(params_text: str) -> str:
    return '{"passgraph_clipboard": 1, "nodes": {"a": {"type": "uniform", "params": {"value": %s}}}}' % params_text


@pytest.mark.parametrize("depth", [900, 100_000])
def test_deeply_nested_clipboard_text_is_refused_not_a_recursion_error(depth):
    with pytest.raises(GraphFormatError, match="nested") as info:
        clipboard.from_text(_clip("[" * depth + "]" * depth))
    assert "\n" not in info.value.diagnostics[0].format()


def test_deep_nesting_is_refused_before_the_shape_is_looked_at():
    deep = "[" * 900 + "]" * 900
    text = '{"passgraph_clipboard": 1, "nodes": {"a": {"type": "uniform", "pos": [%s, 0]}}}' % deep
    with pytest.raises(GraphFormatError) as info:
        clipboard.from_text(text)
    assert info.value.message == ("clipboard 'pos[0][0][0][0][0][0]...' is nested too deeply: graph data nests at "
                                  "most 64 levels, counted from the outermost object")
    assert info.value.diagnostics[0].node == "a"


@pytest.mark.parametrize(("raw", "message"), [
    ("NaN", "clipboard parameter 'value' is NaN, which is not JSON: a graph holds only finite numbers"),
    ("1" + "0" * 400, "clipboard parameter 'value' is a whole number of 401 digits, larger than any number a graph "
                      "can hold (about 1.8e308)"),
    ('"\\ud800"', "clipboard parameter 'value' holds U+D800 (character 1)"),
])
def test_clipboard_values_no_graph_can_hold_are_refused_naming_node_and_parameter(raw, message):
    with pytest.raises(GraphFormatError) as info:
        clipboard.from_text(_clip(raw))
    assert info.value.message.startswith(message)
    assert info.value.diagnostics[0].node == "a"


def test_a_paste_whose_shift_would_reach_infinity_is_refused_and_changes_nothing(doc):
    data = clipboard.copy_nodes(doc, ["bias"])
    data["nodes"]["bias"]["pos"] = [1.7e308, 0.0]
    macro, _ = clipboard.paste_command(doc, data, offset=(1.7e308, 0.0))
    before = doc.snapshot()
    with pytest.raises(GraphFormatError, match="x is inf"):
        UndoStack(doc).push(macro)
    assert doc.snapshot() == before


def test_clipboard_nodes_that_are_a_deep_list_are_refused_with_the_place():
    text = '{"passgraph_clipboard": 1, "nodes": %s}' % ("[" * 900 + "]" * 900)
    with pytest.raises(GraphFormatError) as info:
        clipboard.from_text(text)
    assert info.value.message.startswith("clipboard 'nodes[0][0][0][0][0][0]...' is nested too deeply")


@pytest.mark.parametrize("at", [(float("nan"), 0.0), (0.0, float("inf")), (1, 2, 3)])
def test_pasting_at_a_place_off_every_canvas_is_refused(doc, at):
    with pytest.raises(GraphFormatError, match="position|a position"):
        clipboard.paste_command(doc, clipboard.copy_nodes(doc, ["bias"]), at=at)
