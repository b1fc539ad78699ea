"""Macro expansion: replace every macro node (``role == "macro"``) by the primitives it stands for.

Works on a copy of the document, so the user's graph (and the editor showing
it) never changes; everything after this step (scheduling, lowering) sees
primitive nodes only. Macros may expand into other macros; expansion repeats
until none is left, with a bound so a macro that expands into itself is an
error rather than a hang. Every node an expansion makes is recorded with the
node of the user's document it stands for (:attr:`ExpandedDocument.origins`),
so a problem found on an inner node can be shown on its macro whatever the
inner node's id. No OpenGL, no GUI and no code generation here.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import nodes  # noqa: F401  (registers the node types)
from codegen.errors import Diagnostic, GraphFormatError
from nodegraph.checks import check_params
from nodegraph.document import Document, Link, Node
from nodes.registry import get_type

MAX_DEPTH = 16


def copy_document(doc: Document) -> Document:
    """A deep copy of ``doc``'s content (nodes, links, settings, path), with fresh signals."""
    out = Document(doc.name, doc.description, copy.deepcopy(doc.settings))
    out.path = doc.path
    for node in doc.nodes.values():
        out.nodes[node.id] = Node(node.id, node.type, _copied(node.params), tuple(node.pos))
    out.links = list(doc.links)
    return out


_ATOMS = (str, int, float, bool, type(None))


def _copied(value):
    """A deep copy of parameter data: JSON's shapes by hand, anything else by ``copy.deepcopy``.

    Every compile copies every node's parameters; ``copy.deepcopy`` took most
    of the time of expanding a graph without macros.
    """
    if isinstance(value, _ATOMS):
        return value
    if isinstance(value, dict):
        return {k: _copied(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copied(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_copied(v) for v in value)
    return copy.deepcopy(value)


def _is_macro(node: Node) -> bool:
    try:
        return get_type(node.type, node=node.id).role == "macro"
    except GraphFormatError:
        return False  # unknown types are reported by the checks, not here


@dataclass
class ExpandedDocument:
    """A document with its macros expanded, and which node of the user's document each new node stands for.

    Attributes
    ----------
    document : Document
        The expanded copy: primitive nodes only.
    origins : dict of str to str
        Every node of ``document`` that expansion made -> the id of the macro
        node of the user's document it was expanded from (for a macro made
        by another macro's expansion, the outermost one). A macro's id may
        live on as one of its inner nodes (a blur's result texture): that
        node is here too, pointing at itself.
    document_ids : frozenset of str
        The ids of the user's document's nodes, macros included.
    """

    document: Document
    origins: dict[str, str]
    document_ids: frozenset[str]

    def document_node(self, node_id: str | None) -> str | None:
        """The id of the user's document's node that node ``node_id`` belongs to.

        ``node_id`` itself for a node of the user's document, the macro node
        for a node an expansion made, None for an id neither has (or None).

        Example
        -------
        >>> expanded = expand_document(doc)                  # doctest: +SKIP
        >>> expanded.document_node("soft_h_fn"), expanded.document_node("screen")   # doctest: +SKIP
        ('soft', 'screen')
        """
        if node_id is None:
            return None
        owner = self.origins.get(node_id)
        if owner is not None:
            return owner
        return node_id if node_id in self.document_ids else None


def expand_macros(doc: Document) -> Document:
    """A copy of ``doc`` with every macro node replaced by primitive nodes: :func:`expand_document`'s document.

    For what only the expanded graph is needed for (scheduling a graph
    with macros); the compiler, which attributes problems, takes the whole
    record.
    """
    return expand_document(doc).document


def expand_document(doc: Document) -> ExpandedDocument:
    """A copy of ``doc`` with every macro node replaced by primitive nodes, and where each new node came from.

    Links into a macro's input pins are moved to the inner pins of its
    ``input_map``; links from its output pins now leave from the inner pin of
    its ``output_map``.

    Parameters
    ----------
    doc : Document
        The graph; it is not changed.

    Returns
    -------
    ExpandedDocument
        The expanded copy (a copy even when ``doc`` has no macros) and the
        origin of every node expansion made.

    Raises
    ------
    GraphFormatError
        A macro node's parameters are wrong (the graph layer's checks of
        each parameter, then the type's own), an expansion creates a node id that already exists, names an inner
        pin of a node it did not create, leaves a linked macro pin unmapped,
        or macros keep expanding past ``MAX_DEPTH`` rounds. Its diagnostics
        carry the ``owner``, the node of ``doc`` they belong to.
    """
    out = copy_document(doc)
    origins: dict[str, str] = {}
    links: _Links | None = None  # made when there is a macro to expand
    for depth in range(MAX_DEPTH + 1):
        macros = [n for n in out.nodes.values() if _is_macro(n)]
        if not macros:
            if links is not None:
                out.links = links.alive()
            return ExpandedDocument(out, origins, frozenset(doc.nodes))
        if depth == MAX_DEPTH:
            ids = ", ".join(sorted(n.id for n in macros))
            message = (f"macros still expanding after {MAX_DEPTH} rounds (left: {ids}); "
                       f"does a macro expand into itself?")
            first = macros[0].id
            raise GraphFormatError(message, [Diagnostic(message, node=first, owner=origins.get(first, first))])
        if links is None:
            links = _Links(out.links)
        for node in sorted(macros, key=lambda n: n.id):
            _expand_one(out, links, node, origins)
    return ExpandedDocument(out, origins, frozenset(doc.nodes))  # pragma: no cover - the loop always returns or raises


class _Links:
    """The links of a document being expanded, found by the nodes they join.

    Rewiring a macro then costs its own links, not a scan of all of them
    (a graph of a thousand blurs made a million link comparisons). Removed
    links leave a hole, so :meth:`alive` gives the rest in their order, with
    the added ones after them, as rewriting a list would.
    """

    def __init__(self, links) -> None:
        self._slots: list[Link | None] = []
        self._count: dict[Link, int] = {}          # equal links are one link, but a list may hold both
        self._at: dict[str, list[int]] = {}        # node id -> slots of the links to or from it
        for link in links:
            self._append(link)

    def _append(self, link: Link) -> None:
        slot = len(self._slots)
        self._slots.append(link)
        self._count[link] = self._count.get(link, 0) + 1
        self._at.setdefault(link.src, []).append(slot)
        if link.dst != link.src:
            self._at.setdefault(link.dst, []).append(slot)

    def take(self, node_id: str) -> list[Link]:
        """Remove the links to or from ``node_id`` and return them, in order."""
        taken = []
        for slot in self._at.pop(node_id, ()):
            link = self._slots[slot]
            if link is not None:  # a hole: taken with the node at its other end
                taken.append(link)
                self._slots[slot] = None
                self._count[link] -= 1
        return taken

    def add(self, link: Link) -> None:
        """Add ``link`` at the end, unless an equal link is there."""
        if not self._count.get(link):
            self._append(link)

    def alive(self) -> list[Link]:
        return [k for k in self._slots if k is not None]


def _expand_one(doc: Document, links: _Links, node: Node, origins: dict[str, str]) -> None:
    # The user's document's node this macro stands for: itself, or the macro whose expansion made it.
    owner = origins.pop(node.id, node.id)
    # The same checks as the document's (ParamSpec kinds and limits, then the
    # type's own), because a macro made by another macro's expansion was never
    # in the checked document, and a type's check() assumes the generic ones passed.
    problems = [dataclasses.replace(d, owner=owner) for d in check_params(node) if d.severity == "error"]
    if problems:
        raise GraphFormatError(f"node '{node.id}' ({node.type}): {problems[0].message}", problems)
    mtype = get_type(node.type, node=node.id)
    params = mtype.resolved_params(node.params)
    new_nodes, inner_links, input_map, output_map = mtype.expand(node.id, params)

    def fail(message: str) -> GraphFormatError:
        return GraphFormatError(f"macro node '{node.id}' ({node.type}): {message}",
                                [Diagnostic(message, node=node.id, node_type=node.type, owner=owner)])

    outer = links.take(node.id)
    outer_in = [k for k in outer if k.dst == node.id]
    outer_out = [k for k in outer if k.src == node.id]
    del doc.nodes[node.id]
    for nid, spec in new_nodes.items():
        if nid in doc.nodes:
            raise fail(f"its expansion creates node '{nid}', but the graph already has a node with that id; "
                       f"rename one of them")
        doc.nodes[nid] = Node(nid, spec["type"], copy.deepcopy(spec.get("params", {})), tuple(node.pos))
        origins[nid] = owner

    def inner(ref: str) -> tuple[str, str]:
        nid, pin = ref.split(".")
        if nid not in new_nodes:
            raise fail(f"its expansion refers to '{ref}', a node it did not create")
        return nid, pin

    added: list[Link] = []
    for a, b in inner_links:
        (sn, sp), (dn, dp) = inner(a), inner(b)
        added.append(Link(sn, sp, dn, dp))
    for link in outer_in:
        targets = input_map.get(link.dst_pin)
        if not targets:
            raise fail(f"pin '{link.dst_pin}' is linked (from '{link.src_ref}') but leads nowhere inside the macro")
        for ref in targets:
            dn, dp = inner(ref)
            added.append(Link(link.src, link.src_pin, dn, dp))
    for link in outer_out:
        ref = output_map.get(link.src_pin)
        if not ref:
            raise fail(f"pin '{link.src_pin}' is linked (to '{link.dst_ref}') but leads nowhere inside the macro")
        sn, sp = inner(ref)
        added.append(Link(sn, sp, link.dst, link.dst_pin))
    for link in added:
        links.add(link)
