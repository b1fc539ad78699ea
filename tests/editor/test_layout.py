"""The automatic layout: columns follow the links, rows follow the neighbours."""

from __future__ import annotations

from nodegraph.document import Link
from nodegraph.editor.layout import layered_layout


def links(*pairs):
    return [Link.parse(a, b) for a, b in pairs]


def test_columns_follow_link_depth_and_widths():
    sizes = {"a": (100, 50), "b": (200, 50), "c": (100, 50)}
    pos = layered_layout(["c", "b", "a"], links(("a.o", "b.i"), ("b.o", "c.i")), sizes, gap=(10, 10), origin=(0, 0))
    assert pos == {"a": (0, 0), "b": (110, 0), "c": (320, 0)}


def test_a_node_that_only_feeds_moves_next_to_its_consumer():
    pos = layered_layout(["a", "b", "c", "u"], links(("a.o", "b.i"), ("b.o", "c.i"), ("u.o", "c.j")),
                         {}, gap=(10, 10), origin=(0, 0))
    assert pos["u"][0] == pos["b"][0]  # one column before c, not in the first column


def test_order_in_a_column_follows_the_neighbours():
    # x1 feeds y2 and x2 feeds y1: the second column is reordered to uncross the links
    pos = layered_layout(["x1", "x2", "y1", "y2"], links(("x1.o", "y2.i"), ("x2.o", "y1.i")), {},
                         current={"x1": (0, 0), "x2": (0, 100), "y1": (0, 0), "y2": (0, 100)})
    assert pos["y2"][1] < pos["y1"][1]


def test_cycles_and_unlinked_nodes_still_get_places():
    pos = layered_layout(["a", "b", "lone"], links(("a.o", "b.i"), ("b.o", "a.i")), {})
    assert set(pos) == {"a", "b", "lone"}
    assert len(set(pos.values())) == 3
