"""Edit commands: every change to a document as an object.

Each command holds the old and the new state of what it changes and applies
itself with ``do(doc)`` and reverts with ``undo(doc)``, through the
document's own edit methods, so every view follows through the document's
signals. ``nodegraph.undo.UndoStack`` runs them and keeps them for undo and
redo.

This module works on the model only: no GUI, no OpenGL and no reading or
writing of files (only the file format's rule for settings, so that no edit
makes a file that does not load). A command that fails leaves the document as it was. Making a command
never fails: a value that cannot be stored (NaN, nesting too deep to copy,
text that is no Unicode) is refused by ``do``, with a
:class:`nodes.errors.GraphFormatError`, before anything changes.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable

from nodegraph import jsondata
from nodegraph.document import DEFAULT_SETTINGS, Document, Link, Node, check_identifier, check_node, check_position
from nodegraph.fileformat import setting_problem
from nodes.errors import GraphFormatError

__all__ = [
    "AddLink",
    "AddNode",
    "Command",
    "Macro",
    "MoveNodes",
    "RemoveLink",
    "RemoveNodes",
    "RenameNode",
    "SetMeta",
    "SetParam",
    "remove_selection",
]


class Command:
    """One undoable edit.

    Subclasses implement :meth:`do` and :meth:`undo`; ``do`` may be called
    again after ``undo`` (redo). ``merge_key`` is None for commands that never
    merge; two consecutive commands with equal keys may be merged by
    :meth:`merge` when the stack allows it.
    """

    label: str = "edit"
    merge_key: object = None

    def do(self, doc: Document) -> None:
        """Apply the edit to ``doc`` through its edit methods; raise before changing anything when it cannot."""
        raise NotImplementedError

    def undo(self, doc: Document) -> None:
        """Revert what :meth:`do` did (the document is as ``do`` left it)."""
        raise NotImplementedError

    def merge(self, later: Command) -> bool:
        """Absorb ``later`` (already applied) into this command; True when done."""
        return False

    def is_noop(self) -> bool:
        """True when doing the command would change nothing (it is then not recorded)."""
        return False

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.label!r}>"


class AddNode(Command):
    """Add a node (a copy of ``node`` is stored, so later edits of it do not leak in)."""

    def __init__(self, node: Node):
        self.node = Node(node.id, node.type, _copy(node.params, jsondata.PARAM_MAX_DEPTH + 1), node.pos)
        self.label = f"add {node.type} '{node.id}'"

    def do(self, doc: Document) -> None:
        check_node(self.node)  # before copying: a refused node may be too deep to copy
        doc.add_node(self.node.copy())

    def undo(self, doc: Document) -> None:
        doc.remove_node(self.node.id)


class RemoveNodes(Command):
    """Remove nodes with every link that touches them.

    What is removed (node contents and link positions) is recorded when the
    command is done, so undo puts links back in their old order: the order of
    links into a multi pin (a pass's ``outputs``) is meaningful.
    """

    def __init__(self, node_ids: Iterable[str]):
        self.node_ids = list(dict.fromkeys(node_ids))
        self._nodes: list[Node] = []
        self._links: list[tuple[int, Link]] = []
        n = len(self.node_ids)
        self.label = f"delete '{self.node_ids[0]}'" if n == 1 else f"delete {n} nodes"

    def is_noop(self) -> bool:
        return not self.node_ids

    def do(self, doc: Document) -> None:
        for nid in self.node_ids:
            doc.node(nid)  # raise before changing anything when an id is unknown
        gone = set(self.node_ids)
        self._links = doc.links.positions(k for nid in gone for k in doc.links.touching(nid))
        self._nodes = [doc.nodes[nid].copy() for nid in self.node_ids]
        for nid in self.node_ids:
            doc.remove_node(nid)

    def undo(self, doc: Document) -> None:
        for node in self._nodes:
            doc.add_node(node.copy())
        for _, link in self._links:
            doc.add_link(link)
        _restore_link_order(doc, self._links)


class AddLink(Command):
    """Add one link."""

    def __init__(self, link: Link):
        self.link = link
        self.label = f"link {link}"

    def do(self, doc: Document) -> None:
        doc.add_link(self.link)

    def undo(self, doc: Document) -> None:
        doc.remove_link(self.link)


class RemoveLink(Command):
    """Remove one link; undo puts it back at its old place in the link order."""

    def __init__(self, link: Link):
        self.link = link
        self._index = None
        self.label = f"unlink {link}"

    def do(self, doc: Document) -> None:
        if self.link not in doc.links:
            raise GraphFormatError(f"there is no link {str(self.link)!r} to remove")
        self._index = doc.links.index(self.link)
        doc.remove_link(self.link)

    def undo(self, doc: Document) -> None:
        doc.add_link(self.link)
        _restore_link_order(doc, [(self._index, self.link)])


class _Assign(Command):
    """An edit that replaces one value: ``old`` and ``new`` are copies, equal ones change nothing.

    A later edit of the same value (equal ``merge_key``) merges into this
    one, so undoing a burst of edits goes back to the value before it.
    """

    def __init__(self, new, old, merge_key: tuple, label: str):
        self.new = _copy(new)
        self.old = _copy(old)
        self.merge_key = merge_key
        self.label = label

    def is_noop(self) -> bool:
        return self.old == self.new

    def merge(self, later: Command) -> bool:
        if not isinstance(later, _Assign) or later.merge_key != self.merge_key:
            return False
        self.new = _copy(later.new)
        return True


def _copy(value, max_depth: int = jsondata.PARAM_MAX_DEPTH):
    """A deep copy of ``value``; one that no graph can hold is kept as it is.

    Such a value is refused by the document's edit before it is stored, and
    copying it first could end in RecursionError (it may nest too deeply,
    also below a key that is no text and so was not looked into).
    """
    if jsondata.problems(value, max_depth):
        return value
    return copy.deepcopy(value)


class SetParam(_Assign):
    """Set one parameter of one node; ``new`` None returns it to its default.

    Consecutive edits of the same parameter merge into one step: undoing a
    slider drag or a burst of typing goes back to the value before it.
    """

    def __init__(self, node_id: str, key: str, new, old=None):
        super().__init__(new, old, ("param", node_id, key), f"set {node_id}.{key}")
        self.node_id = node_id
        self.key = key

    @classmethod
    def of(cls, doc: Document, node_id: str, key: str, new) -> SetParam:
        """A command that takes the current value of the parameter as ``old``."""
        return cls(node_id, key, new, doc.node(node_id).params.get(key))

    def do(self, doc: Document) -> None:
        doc.set_param(self.node_id, self.key, self.new)

    def undo(self, doc: Document) -> None:
        doc.set_param(self.node_id, self.key, self.old)


class MoveNodes(Command):
    """Move nodes: ``moves`` maps a node id to ``(old_pos, new_pos)``.

    Moves recorded from a mouse drag are one step each; pass ``mergeable``
    for moves that come in bursts (arrow-key nudges) so they merge while the
    same nodes keep moving.
    """

    def __init__(self, moves: dict[str, tuple], mergeable: bool = False):
        self.moves = {k: (_position(a), _position(b)) for k, (a, b) in moves.items()}
        self.merge_key = ("move", frozenset(self.moves)) if mergeable else None
        n = len(self.moves)
        self.label = f"move '{next(iter(self.moves))}'" if n == 1 else f"move {n} nodes"

    @classmethod
    def to(cls, doc: Document, positions: dict[str, tuple], mergeable: bool = False) -> MoveNodes:
        """Moves from the nodes' current positions to ``positions``."""
        return cls({k: (doc.node(k).pos, p) for k, p in positions.items()}, mergeable)

    def is_noop(self) -> bool:
        return all(a == b for a, b in self.moves.values())

    def do(self, doc: Document) -> None:
        for nid, (_, new) in self.moves.items():
            doc.node(nid)
            check_position(new, nid)  # all of them before any node moves
        for nid, (_, new) in self.moves.items():
            doc.move_node(nid, new)

    def undo(self, doc: Document) -> None:
        for nid, (old, _) in self.moves.items():
            doc.move_node(nid, old)

    def merge(self, later: Command) -> bool:
        if not isinstance(later, MoveNodes) or later.merge_key != self.merge_key:
            return False
        self.moves = {k: (self.moves[k][0], later.moves[k][1]) for k in self.moves}
        return True


def _position(pos) -> tuple:
    """``pos`` as floats when it is a position at all; anything else is kept for ``do`` to refuse."""
    try:
        return check_position(pos)
    except GraphFormatError:
        return tuple(pos) if isinstance(pos, (list, tuple)) else pos


class RenameNode(Command):
    """Give a node a new id, keeping its links (and their order) and its place.

    The node's ``name`` parameter, when it equals the old id, is dropped so
    the GLSL name keeps following the id.
    """

    def __init__(self, old_id: str, new_id: str):
        self.old_id = old_id
        self.new_id = new_id
        self._before: list[Link] = []
        self._node: Node | None = None
        self.label = f"rename '{old_id}' to '{new_id}'"

    def is_noop(self) -> bool:
        return self.old_id == self.new_id

    def do(self, doc: Document) -> None:
        check_identifier(self.new_id, "node id")
        node = doc.node(self.old_id)
        if self.new_id in doc.nodes:
            raise GraphFormatError(f"cannot rename '{self.old_id}' to '{self.new_id}': that id is taken",
                                   node=self.old_id)
        self._node = node.copy()
        self._before = list(doc.links)
        self._swap(doc, self._node, self.old_id, self.new_id, self._before, follow_id=True)

    def undo(self, doc: Document) -> None:
        renamed = [_rename_link(k, self.old_id, self.new_id) for k in self._before]
        current = doc.node(self.new_id).copy()
        current.id = self.old_id
        current.params = copy.deepcopy(self._node.params)
        # the params as they were, exactly: a 'name' equal to the new id is the user's, not one to drop
        self._swap(doc, current, self.new_id, self.old_id, renamed, follow_id=False)

    @staticmethod
    def _swap(doc: Document, node: Node, old: str, new: str, links_before: list[Link], follow_id: bool) -> None:
        fresh = Node(new, node.type, copy.deepcopy(node.params), tuple(node.pos))
        if follow_id and fresh.params.get("name") == old:
            del fresh.params["name"]
        doc.remove_node(old)
        doc.add_node(fresh)
        target = [_rename_link(k, old, new) for k in links_before]
        for k in target:
            if k not in doc.links:
                doc.add_link(k)
        doc.links[:] = target  # same set, original order


def _rename_link(k: Link, old: str, new: str) -> Link:
    return Link(new if k.src == old else k.src, k.src_pin, new if k.dst == old else k.dst, k.dst_pin)


class SetMeta(_Assign):
    """Change the document's name, description or a settings entry (``settings.size``).

    ``new`` None removes a settings entry, or returns one that a loaded
    document always holds (``size``, ``glsl``) to its default.
    """

    def __init__(self, key: str, new, old):
        name = key.split(".", 1)[1] if key.startswith("settings.") else None
        if new is None and name in DEFAULT_SETTINGS:
            new = DEFAULT_SETTINGS[name]  # absent, it would come back as the default on loading
        super().__init__(new, old, ("meta", key), f"set {key}")
        self.key = key

    @classmethod
    def of(cls, doc: Document, key: str, new) -> SetMeta:
        """A command that takes the document's current value as ``old``."""
        if key.startswith("settings."):
            old = doc.settings.get(key.split(".", 1)[1])
        else:
            old = getattr(doc, key, None)
        return cls(key, new, old)

    def do(self, doc: Document) -> None:
        if self.key.startswith("settings."):
            name = self.key.split(".", 1)[1]
            if self.new is not None:
                # as the document would, first: the rule's message quotes the value
                jsondata.check_value(self.new, None, f"settings '{name}'", jsondata.SETTING_MAX_DEPTH)
                why = setting_problem(name, self.new)
                if why:
                    raise GraphFormatError(why)
        self._set(doc, self.new)

    def undo(self, doc: Document) -> None:
        self._set(doc, self.old)

    def _set(self, doc: Document, value) -> None:
        if self.key.startswith("settings.") and value is None:
            # None stands for an absent entry (a graph file holds no null setting):
            # drop it, so a burst of edits merged into one step can end where it began
            doc.remove_setting(self.key.split(".", 1)[1])
        else:
            doc.set_meta(self.key, value)


class Macro(Command):
    """Several commands as one step, done in order and undone in reverse.

    When one of them fails, the ones already done are undone before the
    error propagates, so the document is left as it was.
    """

    def __init__(self, label: str, commands: Iterable[Command]):
        self.label = label
        self.commands = [c for c in commands if not c.is_noop()]

    def is_noop(self) -> bool:
        return not self.commands

    def do(self, doc: Document) -> None:
        done: list[Command] = []
        try:
            for c in self.commands:
                c.do(doc)
                done.append(c)
        except Exception:
            for c in reversed(done):
                c.undo(doc)
            raise

    def undo(self, doc: Document) -> None:
        undone: list[Command] = []
        try:
            for c in reversed(self.commands):
                c.undo(doc)
                undone.append(c)
        except Exception:
            for c in reversed(undone):
                c.do(doc)
            raise


def remove_selection(doc: Document, node_ids: Iterable[str] = (), links: Iterable[Link] = ()) -> Command:
    """The command that deletes selected nodes and selected links in one step.

    Links that go away with a deleted node are not removed twice.
    """
    ids = [n for n in dict.fromkeys(node_ids) if n in doc.nodes]
    gone = set(ids)
    cmds: list[Command] = [RemoveLink(k) for k in dict.fromkeys(links)
                           if k in doc.links and k.src not in gone and k.dst not in gone]
    if ids:
        cmds.append(RemoveNodes(ids))
    if len(cmds) == 1:
        return cmds[0]
    return Macro(f"delete {len(ids)} nodes, {len(cmds) - bool(ids)} links", cmds)


def _restore_link_order(doc: Document, placed: list[tuple[int, Link]]) -> None:
    """Move re-added links back to their old indices (``add_link`` appends).

    Only the order of ``doc.links`` changes, which no signal describes; the
    content is already right. One rebuild of the links for all of them.
    """
    doc.links.place(placed)
