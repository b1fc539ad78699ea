"""Document queries that other modules build on: unique ids, the node types diagnostics name."""

from codegen.diagnostics import Diagnostic
from nodegraph.document import Document, Node, with_node_types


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
