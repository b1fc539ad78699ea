"""Document queries that other modules build on: unique ids."""

from nodegraph.document import Document, Node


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
