"""The graph document: nodes, links and settings, with change signals.

Plain data plus the signals views subscribe to. No file format here
(``nodegraph.fileformat``), no GUI and no OpenGL. Checks that need the node
vocabulary (pin names and types) live in ``nodegraph.checks``; the document
itself only keeps ids unique, links pointing at existing nodes, and every
value an edit stores one that a graph file can hold (``nodegraph.jsondata``:
finite numbers, Unicode text, bounded nesting), so that saving never fails
on what an edit let in. Since the document is what knows each node's type,
:func:`with_node_types` is where a diagnostic naming a node gets that node's type.
"""

from __future__ import annotations

import copy
import dataclasses
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from codegen.diagnostics import Diagnostic
from codegen.names import is_identifier
from codegen.targets import DEFAULT_TARGET
from nodegraph import jsondata
from nodegraph.links import Links
from nodegraph.signal import Signal
from nodes.errors import GraphFormatError
from nodes.numbers import is_number, number_problem, shown_number

DEFAULT_SETTINGS = {"size": [800, 600], "glsl": DEFAULT_TARGET}


def check_identifier(name: str, what: str) -> None:
    """Raise GraphFormatError unless ``name`` is a valid node id or pin name."""
    if not is_identifier(name):
        raise GraphFormatError(f"{what} {_shown(name)} is not a valid identifier (letters, digits and '_', not starting with a digit)")


def _shown(value) -> str:
    # escaped, so that a message stays one printable line whatever the value holds
    return jsondata.shown_key(value) if isinstance(value, str) else shown_number(value)


def check_position(pos, node_id: str | None = None) -> tuple[float, float]:
    """``pos`` as an ``(x, y)`` of floats; GraphFormatError unless it is two finite numbers.

    A position of NaN or an infinity cannot be saved (JSON has no such
    numbers), so no edit may make one.
    """
    try:
        x, y = pos
    except (TypeError, ValueError):
        got = f"{len(pos)} values" if isinstance(pos, (list, tuple)) else _shown(pos)
        raise GraphFormatError(f"a position is two numbers [x, y], got {got}", node=node_id) from None
    for axis, v in (("x", x), ("y", y)):
        if not is_number(v):
            why = number_problem(v) or f"must be a number, got {_shown(v)}"
            raise GraphFormatError(f"position [{_shown(x)}, {_shown(y)}]: {axis} {why}", node=node_id)
    return (float(x), float(y))


def check_param(node_id: str, key: str, value) -> None:
    """Raise GraphFormatError unless ``key`` is an identifier and ``value`` is data a graph file can hold.

    Only the JSON side is checked (nesting, numbers, text); whether the
    value fits the node type is ``nodegraph.checks``' to say.
    """
    check_identifier(key, "parameter name")
    jsondata.check_value(value, node_id, f"parameter '{key}'", jsondata.PARAM_MAX_DEPTH)


def check_node(node: Node) -> None:
    """Raise GraphFormatError unless ``node``'s id, type, parameters and position can be saved and loaded."""
    check_identifier(node.id, "node id")
    check_identifier(node.type, "node type")
    if not isinstance(node.params, dict):
        raise GraphFormatError(f"params must be a dict, got {type(node.params).__name__}", node=node.id)
    for key, value in node.params.items():
        check_param(node.id, key, value)
    check_position(node.pos, node.id)


@dataclass(slots=True)
class Node:
    """One node: its id, type name, parameter values and editor position.

    ``params`` holds only what the user set; defaults come from the node type.
    """

    id: str
    type: str
    params: dict = field(default_factory=dict)
    pos: tuple[float, float] = (0.0, 0.0)

    def copy(self) -> Node:
        return Node(self.id, self.type, copy.deepcopy(self.params), tuple(self.pos))


@dataclass(frozen=True, slots=True)
class Link:
    """A link from an output pin to an input pin: ``src.src_pin -> dst.dst_pin``."""

    src: str
    src_pin: str
    dst: str
    dst_pin: str

    @classmethod
    def parse(cls, src_ref: str, dst_ref: str) -> Link:
        """Make a link from ``"node.pin"`` references."""
        a = _split_ref(src_ref)
        b = _split_ref(dst_ref)
        return cls(a[0], a[1], b[0], b[1])

    @property
    def src_ref(self) -> str:
        return f"{self.src}.{self.src_pin}"

    @property
    def dst_ref(self) -> str:
        return f"{self.dst}.{self.dst_pin}"

    def __str__(self) -> str:
        return f"{self.src_ref} -> {self.dst_ref}"


def _split_ref(ref: str) -> tuple[str, str]:
    if not isinstance(ref, str) or ref.count(".") != 1:
        raise GraphFormatError(f"pin reference {ref!r} is not of the form 'node.pin'")
    node, pin = ref.split(".")
    check_identifier(node, "node id")
    check_identifier(pin, "pin name")
    return node, pin


class Document:
    """A graph being edited or compiled.

    Signals (arguments in brackets):
    ``node_added(node)``, ``node_removed(node)``, ``param_changed(node_id, key,
    old, new)`` (``new`` is None when a param returns to its default),
    ``node_moved(node_id, pos)``, ``link_added(link)``, ``link_removed(link)``,
    ``meta_changed(key)`` for name, description and settings, and
    ``changed()`` after any edit.
    """

    def __init__(self, name: str = "untitled", description: str = "", settings: dict | None = None):
        self.name = name
        self.description = description
        self.settings = dict(DEFAULT_SETTINGS if settings is None else settings)
        self.nodes: dict[str, Node] = {}
        self.links = []
        self.path: Path | None = None
        self.node_added = Signal()
        self.node_removed = Signal()
        self.param_changed = Signal()
        self.node_moved = Signal()
        self.link_added = Signal()
        self.link_removed = Signal()
        self.meta_changed = Signal()
        self.changed = Signal()

    @property
    def links(self) -> Links:
        """The links in document order: a :class:`nodegraph.links.Links`, which acts as a list
        and also finds a link, or the links of one node, without scanning them all."""
        return self._links

    @links.setter
    def links(self, links: Iterable[Link]) -> None:
        self._links = Links(links)

    # ---- queries -------------------------------------------------------
    def node(self, node_id: str) -> Node:
        try:
            return self.nodes[node_id]
        except KeyError:
            named = node_id if is_identifier(node_id) else None
            raise GraphFormatError(f"no node with id {_shown(node_id)}", node=named) from None

    def links_into(self, node_id: str, pin: str | None = None) -> list[Link]:
        """The links into ``node_id`` (into its pin ``pin`` only, when given), in document order."""
        return self._links.into(node_id, pin)

    def links_from(self, node_id: str, pin: str | None = None) -> list[Link]:
        """The links out of ``node_id`` (out of its pin ``pin`` only, when given), in document order."""
        return self._links.out_of(node_id, pin)

    def unique_id(self, base: str, also_taken: Iterable[str] = ()) -> str:
        """An id not yet used: ``base``, else ``base_2``, ``base_3`` ...

        Parameters
        ----------
        base : str
            The wanted id; a trailing ``_N`` is replaced rather than extended
            (``blur_2`` taken gives ``blur_3``). Not an identifier: ``node``.
        also_taken : iterable of str
            Names that count as used besides the document's node ids (ids
            handed out for a paste not yet done, GLSL names of other nodes).
        """
        base = base if is_identifier(base) else "node"
        taken = set(also_taken)
        if base not in self.nodes and base not in taken:
            return base
        stem = re.sub(r"_\d+\Z", "", base)
        i = 2
        while f"{stem}_{i}" in self.nodes or f"{stem}_{i}" in taken:
            i += 1
        return f"{stem}_{i}"

    # ---- edits (each emits its signal, then ``changed``) ----------------
    def add_node(self, node: Node) -> Node:
        """Add ``node``; GraphFormatError for a taken id or anything :func:`check_node` refuses."""
        check_node(node)
        if node.id in self.nodes:
            raise GraphFormatError(f"duplicate node id '{node.id}'", node=node.id)
        self.nodes[node.id] = node
        self.node_added.emit(node)
        self.changed.emit()
        return node

    def remove_node(self, node_id: str) -> tuple[Node, list[Link]]:
        """Remove a node and its links; return both so the edit can be undone."""
        node = self.node(node_id)
        removed = self._links.touching(node_id)
        for k in removed:
            self.links.remove(k)
            self.link_removed.emit(k)
        del self.nodes[node_id]
        self.node_removed.emit(node)
        self.changed.emit()
        return node, removed

    def set_param(self, node_id: str, key: str, value) -> None:
        """Set a parameter; ``value`` None returns it to the type's default.

        Raises
        ------
        GraphFormatError
            Before any change: an unknown node, a key that is no identifier, or
            a value no graph file can hold (:func:`check_param`).
        """
        node = self.node(node_id)
        check_param(node_id, key, value)
        old = node.params.get(key)
        if value is None:
            node.params.pop(key, None)
        else:
            node.params[key] = copy.deepcopy(value)
        self.param_changed.emit(node_id, key, old, value)
        self.changed.emit()

    def move_node(self, node_id: str, pos) -> None:
        """Move a node; GraphFormatError, before any change, unless ``pos`` is two finite numbers."""
        node = self.node(node_id)
        node.pos = check_position(pos, node_id)
        self.node_moved.emit(node_id, node.pos)
        self.changed.emit()

    def add_link(self, link: Link) -> Link:
        check_identifier(link.src, "node id")
        check_identifier(link.dst, "node id")
        check_identifier(link.src_pin, "pin name")
        check_identifier(link.dst_pin, "pin name")
        for nid in (link.src, link.dst):
            if nid not in self.nodes:
                raise GraphFormatError(f"link {link} names missing node '{nid}'", node=nid)
        if link in self.links:
            raise GraphFormatError(f"duplicate link {link}", node=link.dst, pin=link.dst_pin)
        self.links.append(link)
        self.link_added.emit(link)
        self.changed.emit()
        return link

    def remove_link(self, link: Link) -> None:
        self.links.remove(link)
        self.link_removed.emit(link)
        self.changed.emit()

    def set_meta(self, key: str, value) -> None:
        """Change ``name``, ``description`` or a ``settings`` entry (``settings.size``).

        Raises
        ------
        GraphFormatError
            Before any change: an unknown field, a name or description that is
            no Unicode string, or a settings value no graph file can hold.
            Which settings exist and what they take is the file format's to
            check (``nodegraph.commands.SetMeta`` asks it).
        """
        if key.startswith("settings."):
            name = key.split(".", 1)[1]
            jsondata.check_value(name, None, "a settings name", 0)
            jsondata.check_value(value, None, f"settings '{name}'", jsondata.SETTING_MAX_DEPTH)
            self.settings[name] = copy.deepcopy(value)
        elif key in ("name", "description"):
            if not isinstance(value, str):
                raise GraphFormatError(f"the document's {key} must be a string, got {type(value).__name__}")
            jsondata.check_value(value, None, f"the document's {key}", 0)
            setattr(self, key, value)
        else:
            raise GraphFormatError(f"unknown document field {_shown(key)}")
        self.meta_changed.emit(key)
        self.changed.emit()

    def remove_setting(self, name: str) -> None:
        """Drop the ``settings`` entry ``name`` (undoing an edit that added it); signals as :meth:`set_meta`."""
        self.settings.pop(name, None)
        self.meta_changed.emit(f"settings.{name}")
        self.changed.emit()

    # ---- whole-document helpers ------------------------------------------
    def snapshot(self) -> dict:
        """A deep, comparable copy of the content (no path, no signals)."""
        return {
            "name": self.name,
            "description": self.description,
            "settings": copy.deepcopy(self.settings),
            "nodes": {k: (n.type, copy.deepcopy(n.params), tuple(n.pos)) for k, n in self.nodes.items()},
            "links": sorted(str(k) for k in self.links),
        }

    def __eq__(self, other) -> bool:
        return isinstance(other, Document) and self.snapshot() == other.snapshot()

    __hash__ = None


def with_node_types(diagnostics: Iterable[Diagnostic], *docs: Document | None) -> list[Diagnostic]:
    """The diagnostics, each naming a node given the type of that node.

    A diagnostic that names a node but no type gets the type from the first
    of ``docs`` holding that node (an expanded copy before the document it
    came from, so a macro's inner node shows its own type); the others are
    kept as they are. The command line and the compile driver both fill
    types in here, so a problem prints the same whichever reported it.

    Example
    -------
    >>> doc = Document("g")
    >>> _ = doc.add_node(Node("blur", "pass2d"))
    >>> [d.format() for d in with_node_types([Diagnostic("too wide", node="blur")], doc)]
    ["node 'blur' (pass2d): error: too wide"]
    """
    out = []
    for d in diagnostics:
        if d.node is not None and not d.node_type:
            for doc in docs:
                if doc is not None and d.node in doc.nodes:
                    d = dataclasses.replace(d, node_type=doc.nodes[d.node].type)
                    break
        out.append(d)
    return out
