"""Document queries other modules build on (unique ids, node types for diagnostics); edits refuse what no file can hold."""

import pytest

from codegen.diagnostics import Diagnostic
from nodegraph import jsondata
from nodegraph.document import Document, Node, with_node_types
from nodes.errors import GraphFormatError


def _doc(*ids):
    doc = Document("t")
    for nid in ids:
        doc.add_node(Node(nid, "constant"))
    return doc


def test_unique_id_keeps_a_free_base_and_numbers_a_taken_one():
    doc = _doc("blur", "blur_2")
    assert doc.unique_id("glow") == "glow"
    assert doc.unique_id("blur") == "blur_3"
    assert doc.unique_id("blur_2") == "blur_3"  # the suffix is replaced, not extended


def test_unique_id_counts_also_taken_names_as_used():
    doc = _doc("blur")
    assert doc.unique_id("blur", also_taken={"blur_2", "blur_3"}) == "blur_4"
    assert doc.unique_id("glow", also_taken=["glow"]) == "glow_2"


def test_unique_id_of_a_non_identifier_starts_from_node():
    doc = _doc("node")
    assert doc.unique_id("2 bad") == "node_2"


def test_with_node_types_takes_the_type_from_the_first_document_holding_the_node():
    doc = _doc("blur", "glow")
    expanded = Document("expanded")
    expanded.add_node(Node("blur", "pass2d"))
    found = with_node_types([Diagnostic("a", node="blur"), Diagnostic("b", node="glow"),
                             Diagnostic("c", node="gone"), Diagnostic("d"),
                             Diagnostic("e", node="glow", node_type="texture")], expanded, None, doc)
    assert [(d.message, d.node_type) for d in found] == [
        ("a", "pass2d"), ("b", "constant"), ("c", None), ("d", None), ("e", "texture")]
    assert found[0].format("g.json") == "g.json: node 'blur' (pass2d): error: a"


# ---- edits refuse what no graph file can hold ---------------------------------

def _refused(edit, *args) -> GraphFormatError:
    with pytest.raises(GraphFormatError) as info:
        edit(*args)
    return info.value


@pytest.mark.parametrize(("pos", "message"), [
    ((float("nan"), 0.0), "position [nan, 0.0]: x is nan (not a number), and a graph holds only finite numbers"),
    ((0, float("-inf")), "position [0, -inf]: y is -inf (infinite), and a graph holds only finite numbers"),
    ((10**400, 0), "position [a 401-digit number, 0]: x is larger than any number a graph can hold (about 1.8e308)"),
    (("1", 0), "position ['1', 0]: x must be a number, got '1'"),
    ((1, 2, 3), "a position is two numbers [x, y], got 3 values"),
])
def test_moving_a_node_to_a_position_no_file_can_hold_is_refused_and_changes_nothing(pos, message):
    doc = _doc("a")
    doc.move_node("a", (5, 6))
    error = _refused(doc.move_node, "a", pos)
    assert (error.diagnostics[0].node, error.message) == ("a", message)
    assert doc.nodes["a"].pos == (5.0, 6.0)


@pytest.mark.parametrize(("value", "message"), [
    (float("inf"), "parameter 'value' is inf (infinite), and a graph holds only finite numbers"),
    ([1, [2, 10**400]], "parameter 'value[1][1]' is larger than any number a graph can hold (about 1.8e308)"),
    ("x\ud800", "parameter 'value' holds U+D800 (character 2), half of a UTF-16 surrogate pair and no Unicode text: "
                "it cannot be written as UTF-8"),
    ({1: 2}, "parameter 'value' has the key 1, and JSON keys are strings"),
    ({"a", "b"}, "parameter 'value' holds set, which JSON cannot hold"),
])
def test_setting_a_param_no_file_can_hold_is_refused_naming_node_and_parameter(value, message):
    doc = _doc("a")
    doc.set_param("a", "value", 1.5)
    error = _refused(doc.set_param, "a", "value", value)
    assert (error.diagnostics[0].node, error.message) == ("a", message)
    assert doc.nodes["a"].params == {"value": 1.5}


def test_a_param_may_nest_as_deep_as_a_file_allows_there_and_no_deeper():
    doc = _doc("a")
    doc.set_param("a", "value", _nested(jsondata.PARAM_MAX_DEPTH))
    error = _refused(doc.set_param, "a", "value", _nested(jsondata.PARAM_MAX_DEPTH + 1))
    assert error.message.endswith("is nested too deeply: a parameter value nests at most 60 levels "
                                  "(64 in the whole file)")


def test_a_param_name_must_be_an_identifier():
    doc = _doc("a")
    assert _refused(doc.set_param, "a", "my value", 1).message.startswith("parameter name 'my value' is not a valid")


def test_adding_a_node_checks_its_type_params_and_position():
    doc = _doc()
    assert _refused(doc.add_node, Node("a", "no type")).message.startswith("node type 'no type' is not a valid")
    assert "is nan" in _refused(doc.add_node, Node("a", "constant", {"value": float("nan")})).message
    assert "x is inf" in _refused(doc.add_node, Node("a", "constant", {}, (float("inf"), 0))).message
    assert doc.nodes == {}


@pytest.mark.parametrize(("key", "value", "message"), [
    ("name", None, "the document's name must be a string, got NoneType"),
    ("description", "\udc80", "the document's description holds U+DC80 (character 1)"),
    ("settings.size", [float("nan"), 1], "settings 'size[0]' is nan (not a number)"),
    ("title", "x", "unknown document field 'title'"),
])
def test_set_meta_refuses_what_no_file_can_hold(key, value, message):
    doc = _doc()
    assert _refused(doc.set_meta, key, value).message.startswith(message)
    assert (doc.name, doc.description, doc.settings) == ("t", "", {"size": [800, 600], "glsl": "330"})


def _nested(depth: int):
    value: list = []
    for _ in range(depth - 1):
        value = [value]
    return value


def test_a_link_whose_pins_are_no_identifiers_is_refused():
    # the saved "node.pin" would not load again
    from nodegraph.document import Link

    doc = _doc("a", "b")
    assert _refused(doc.add_link, Link("a", "va lue", "b", "x")).message.startswith("pin name 'va lue' is not")
    assert doc.links == []


def test_asking_for_a_node_that_is_not_there_names_the_id_on_one_line():
    doc = _doc("a")
    error = _refused(doc.node, "b")
    assert (error.message, error.diagnostics[0].node) == ("no node with id 'b'", "b")
    error = _refused(doc.node, "")  # no id at all: the diagnostic names no node
    assert (error.message, error.diagnostics[0].node) == ("no node with id ''", None)
    assert _refused(doc.node, "x\ny").message == 'no node with id "x\\ny"'
