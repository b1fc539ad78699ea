"""A document's links: an ordered set, indexed by the node at either end.

``Document.links`` is one of these. It behaves as the list it replaces
(iteration in document order, ``len``, indexing, ``append``, ``remove``,
``insert``, slice assignment, equality with a list), and it also answers
in time proportional to what it returns rather than to the whole graph:

* ``link in links``: a hash lookup, where a list compared every link;
* :meth:`Links.into` and :meth:`Links.out_of`: the links into or out of one
  node (optionally one pin), in document order, from an index by node
  (built when first asked for, so a copy made for a compile builds none);
* ``append`` and ``remove``: constant time, the index kept in step;
* ``index`` and :meth:`Links.positions`: a binary search among the numbers
  that keep the order, no comparison of links.

So adding a link (which refuses a duplicate) and removing a node with its
links cost the node's degree, not the number of links: building a 20 000-link
chain through ``Document.add_link`` took minutes when each addition scanned
every link before it.

What changes the order (``insert``, assigning a slice, deleting by index)
rebuilds the whole set, once per call: only undo (putting links back
where they were) and renaming a node use it. A link appears at most once; appending one that is
already there raises ``ValueError`` (``Document.add_link`` says which link).

Plain data: no signals here (the document emits them), no node vocabulary.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Iterable, Iterator, MutableSequence


class Links(MutableSequence):
    """The links of a document, in order, each once.

    Parameters
    ----------
    links : iterable of Link, optional
        The links in document order; ValueError when one appears twice.

    Examples
    --------
    >>> from nodegraph.document import Link
    >>> links = Links([Link.parse("a.read", "b.src"), Link.parse("b.result", "c.value")])
    >>> Link.parse("a.read", "b.src") in links, [str(k) for k in links.into("c")]
    (True, ['b.result -> c.value'])
    """

    __slots__ = ("_order", "_next", "_nodes", "_list")

    def __init__(self, links: Iterable = ()):
        self._order: dict = {}        # link -> a number rising in document order
        self._next = 0
        # node id -> (links into it, links out of it), each a dict link -> None in document order;
        # None until first asked for: a copy made for a compile never asks, and builds none.
        self._nodes: dict[str, tuple[dict, dict]] | None = None
        self._list: list | None = None  # the links as a list, kept until the next change
        self._replace(links)

    # ---- the index -------------------------------------------------------
    def _by_node(self) -> dict[str, tuple[dict, dict]]:
        nodes = self._nodes
        if nodes is None:
            nodes = self._nodes = {}
            for link in self._order:
                self._index(nodes, link)
        return nodes

    @staticmethod
    def _index(nodes: dict, link) -> None:
        entry = nodes.get(link.dst)
        if entry is None:
            entry = nodes[link.dst] = ({}, {})
        entry[0][link] = None
        entry = nodes.get(link.src)
        if entry is None:
            entry = nodes[link.src] = ({}, {})
        entry[1][link] = None

    def into(self, node_id: str, pin: str | None = None) -> list:
        """The links into node ``node_id`` (into its pin ``pin`` only, when given), in document order."""
        entry = self._by_node().get(node_id)
        if entry is None:
            return []
        return list(entry[0]) if pin is None else [k for k in entry[0] if k.dst_pin == pin]

    def out_of(self, node_id: str, pin: str | None = None) -> list:
        """The links out of node ``node_id`` (out of its pin ``pin`` only, when given), in document order."""
        entry = self._by_node().get(node_id)
        if entry is None:
            return []
        return list(entry[1]) if pin is None else [k for k in entry[1] if k.src_pin == pin]

    def touching(self, node_id: str) -> list:
        """Every link into or out of ``node_id``, each once, in document order."""
        entry = self._by_node().get(node_id)
        if entry is None:
            return []
        ins, outs = entry
        if not ins or not outs:
            return list(ins or outs)
        return sorted(ins.keys() | outs.keys(), key=self._order.__getitem__)

    # ---- changes -----------------------------------------------------------
    def append(self, link) -> None:
        """Add ``link`` at the end; ValueError when it is there already."""
        if link in self._order:
            raise ValueError(f"duplicate link {link}")
        self._order[link] = self._next
        self._next += 1
        if self._nodes is not None:
            self._index(self._nodes, link)
        self._list = None

    def extend(self, links: Iterable) -> None:
        for link in links:
            self.append(link)

    def remove(self, link) -> None:
        """Remove ``link``; ValueError when it is not there (as ``list.remove``)."""
        try:
            del self._order[link]
        except KeyError:
            raise ValueError(f"link {link} is not in the document") from None
        nodes = self._nodes
        if nodes is not None:
            for nid, side in ((link.dst, 0), (link.src, 1)):
                entry = nodes[nid]
                del entry[side][link]
                if not entry[0] and not entry[1]:
                    del nodes[nid]
        self._list = None

    def clear(self) -> None:
        self._replace(())

    def _replace(self, links: Iterable) -> None:
        # all at once, the numbers by zip: building a document's links is no loop of appends
        items = list(links)
        order = dict(zip(items, range(len(items))))
        if len(order) != len(items):
            seen = set()
            twice = next(k for k in items if k in seen or seen.add(k))
            raise ValueError(f"duplicate link {twice}")
        self._order, self._next, self._nodes, self._list = order, len(items), None, None

    def insert(self, index: int, link) -> None:
        """Put ``link`` at ``index`` (as ``list.insert``); rebuilds the set."""
        items = self._as_list().copy()
        items.insert(index, link)
        self._replace(items)

    def __setitem__(self, index, value) -> None:
        items = self._as_list().copy()
        items[index] = value
        self._replace(items)

    def __delitem__(self, index) -> None:
        items = self._as_list().copy()
        del items[index]
        self._replace(items)

    def reverse(self) -> None:
        self._replace(self._as_list()[::-1])

    def sort(self, *, key=None, reverse: bool = False) -> None:
        self._replace(sorted(self._order, key=key, reverse=reverse))

    def pop(self, index: int = -1):
        link = self._as_list()[index]
        self.remove(link)
        return link

    # ---- the sequence ------------------------------------------------------
    def _as_list(self) -> list:
        if self._list is None:
            self._list = list(self._order)
        return self._list

    def __contains__(self, link) -> bool:
        return link in self._order

    def __iter__(self) -> Iterator:
        return iter(self._order)

    def __reversed__(self) -> Iterator:
        return reversed(self._order)

    def __len__(self) -> int:
        return len(self._order)

    def __getitem__(self, index):
        return self._as_list()[index]

    def index(self, link) -> int:
        """The position of ``link``; ValueError when it is not there."""
        key = self._order.get(link)
        if key is None:
            raise ValueError(f"link {link} is not in the document")
        # the numbers rise in document order: a search among them, not a comparison of links
        return bisect_left(list(self._order.values()), key)

    def positions(self, links: Iterable) -> list[tuple[int, object]]:
        """``(index, link)`` for each of ``links`` (all here), lowest index first."""
        keys = list(self._order.values())
        return sorted((bisect_left(keys, self._order[k]), k) for k in set(links))

    def place(self, placed: Iterable[tuple[int, object]]) -> None:
        """Move links already here to the given positions (lowest first, as ``insert`` after
        ``remove`` one by one would), rebuilding the set once for them all."""
        placed = sorted(placed, key=lambda p: p[0])
        moving = {link for _, link in placed}
        items = [k for k in self._order if k not in moving]
        for index, link in placed:
            items.insert(min(index, len(items)), link)
        self._replace(items)

    def count(self, link) -> int:
        return int(link in self._order)

    def __eq__(self, other) -> bool:
        if isinstance(other, Links):
            return list(self._order) == list(other._order)
        if isinstance(other, (list, tuple)):
            return self._as_list() == list(other)
        return NotImplemented

    __hash__ = None

    def __repr__(self) -> str:
        return f"Links({self._as_list()!r})"

    def __copy__(self) -> Links:
        return Links(self._order)

    def __deepcopy__(self, memo) -> Links:
        return Links(self._order)  # links are frozen: sharing them is copying them
