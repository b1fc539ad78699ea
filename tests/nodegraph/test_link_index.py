"""The document's links as an indexed ordered set: found by node without a scan, kept in step with
every edit, undo and redo, and a long chain built link by link in time proportional to its length."""

from __future__ import annotations

import time

import pytest

from nodegraph.commands import AddLink, RemoveLink, RemoveNodes, RenameNode
from nodegraph.document import Document, Link, Node
from nodegraph.links import Links
from nodegraph.undo import UndoStack
from nodes.errors import GraphFormatError


def _chain(n: int) -> Document:
    """Functions f0 -> f1 -> ... -> f{n-1}, each linked into the next one's 'c', built with add_link."""
    doc = Document("chain")
    for i in range(n):
        doc.add_node(Node(f"f{i}", "function", {"code": f"vec4 f{i}(vec4 c) {{ return c; }}"}))
    for i in range(1, n):
        doc.add_link(Link(f"f{i - 1}", "result", f"f{i}", "c"))
    return doc


def _index_agrees(doc: Document) -> None:
    """Every index answer equals the answer of a scan of the links in order."""
    links = list(doc.links)
    assert len(set(links)) == len(links) == len(doc.links)
    for nid in doc.nodes:
        assert doc.links_into(nid) == [k for k in links if k.dst == nid]
        assert doc.links_from(nid) == [k for k in links if k.src == nid]
        assert doc.links.touching(nid) == [k for k in links if nid in (k.src, k.dst)]
    for i, k in enumerate(links):
        assert doc.links.index(k) == i and doc.links[i] == k and k in doc.links


def test_a_20000_link_chain_builds_through_add_link_in_seconds():
    doc = _chain(2)
    start = time.process_time()
    for i in range(2, 20_001):
        doc.add_node(Node(f"f{i}", "function", {"code": "vec4 g(vec4 c) { return c; }"}))
        doc.add_link(Link(f"f{i - 1}", "result", f"f{i}", "c"))
    took = time.process_time() - start
    assert len(doc.links) == 20_000
    # A scan of every link for the duplicate test made this about 2 * 10^8 comparisons (minutes);
    # with the index it is a few seconds at most even on a busy machine.
    assert took < 10.0, f"{took:.1f} s of CPU time"
    with pytest.raises(GraphFormatError, match="duplicate link"):
        doc.add_link(Link("f0", "result", "f1", "c"))
    assert doc.links_into("f20000") == [Link("f19999", "result", "f20000", "c")]


def test_the_index_answers_as_a_scan_would_after_edits_undo_and_redo():
    doc = _chain(6)
    stack = UndoStack(doc)
    extra = Link("f0", "result", "f3", "c")
    for cmd in (AddLink(extra), RemoveLink(Link("f1", "result", "f2", "c")),
                RemoveNodes(["f4"]), RenameNode("f3", "g3")):
        before = list(doc.links)
        stack.push(cmd)
        _index_agrees(doc)
        stack.undo()
        assert list(doc.links) == before  # the order too: undo puts links back where they were
        _index_agrees(doc)
        stack.redo()
        _index_agrees(doc)
    assert doc.links_into("g3") == [Link("f2", "result", "g3", "c"), Link("f0", "result", "g3", "c")]


def test_assigning_the_links_and_changing_their_order_keep_the_index():
    doc = _chain(5)
    links = list(doc.links)
    doc.links = list(reversed(links))
    _index_agrees(doc)
    doc.links[:] = links
    _index_agrees(doc)
    doc.links.insert(0, doc.links.pop())
    assert doc.links[0] == links[-1]
    _index_agrees(doc)
    del doc.links[1]
    _index_agrees(doc)
    assert doc.links == [links[-1], *links[1:-1]] and doc.links != links


def test_a_link_appears_once_and_removing_an_absent_one_fails_as_for_a_list():
    k = Link.parse("a.read", "b.src")
    links = Links([k])
    with pytest.raises(ValueError, match="duplicate link"):
        links.append(Link.parse("a.read", "b.src"))
    links.remove(k)
    with pytest.raises(ValueError):
        links.remove(k)
    assert links == [] and links.into("b") == [] and links.out_of("a") == []
