"""Edit actions: every change the editor makes to a graph, as an undoable command.

:class:`EditActions` holds the document being edited and its undo stack,
and turns each request from the window (add a node, link two pins, set a
parameter, rename, delete, copy and paste, nudge, arrange, undo, redo) into
a command from ``nodegraph.commands`` pushed on the stack
(``nodegraph.undo``). A command that
is refused (a ``PassgraphError``) leaves the document as it was and its
reason is shown.

The actions learn about the window, and report back to it, only through a
:class:`Feedback`: what is selected, which nodes were dragged, the system
clipboard, the status line. So they run, and are tested, without a window.
This module must never import Dear PyGui or draw anything; the views follow
the document through its signals.
"""

from __future__ import annotations

from typing import Protocol

from codegen.diagnostics import PassgraphError
from codegen.names import glsl_owner, project_owner
from nodegraph import clipboard
from nodegraph.checks import check_link
from nodegraph.commands import (
    AddLink,
    AddNode,
    Command,
    Macro,
    MoveNodes,
    RemoveLink,
    RenameNode,
    SetMeta,
    SetParam,
    remove_selection,
)
from nodegraph.document import Document, Link, Node
from nodegraph.editor.layout import layered_layout
from nodegraph.undo import UndoStack
from nodes.errors import GraphFormatError
from nodes.registry import get_type

# Starting parameters for node types that are useless empty; ``{id}`` is the new node's id.
STARTERS = {
    "function": {"code": "vec3 {id}()\n{{\n    return vec3(1.0, 0.5, 0.2);\n}}"},
    "varying": {"type": "vec3", "vertex": "vec3 tout_{id}()\n{{\n    return position;\n}}"},
}


# First choice of id for a new node of these types: the type's own name is a GLSL word, and a
# texture's, uniform's or varying's id becomes a GLSL name, so ``texture`` would be refused.
STARTER_IDS = {"texture": "tex", "uniform": "param", "varying": "vary", "output": "out_color"}


def new_node_id(doc: Document, type_name: str) -> str:
    """The id a new node of ``type_name`` gets: a free name GLSL does not own (``tex``, ``tex_2`` ...)."""
    base = STARTER_IDS.get(type_name, type_name)
    if glsl_owner(base) is not None or project_owner(base) is not None:
        base = f"{base}_node"
    return doc.unique_id(base)


def starter_params(type_name: str, node_id: str) -> dict:
    """Parameters a freshly added node of ``type_name`` starts with."""
    return {k: v.format(id=node_id) for k, v in STARTERS.get(type_name, {}).items()}


def _plural(n: int) -> str:
    return "s" * (n != 1)


class Feedback(Protocol):
    """What the edit actions ask of the window, and tell it.

    The editor window implements it over its canvas, status bar and the
    system clipboard; tests implement it with plain lists.
    """

    def set_status(self, message: str, level: str = "info") -> None:
        """Say what an action did (``level``: "info", "ok", "warning", "error")."""

    def refuse(self, reason: str) -> None:
        """Say why an edit was not made."""

    def selection(self) -> list[str]:
        """The ids of the selected nodes, in document order."""

    def selected_links(self) -> list[Link]:
        """The selected links."""

    def clear_selection(self) -> None:
        """Select nothing (the selected nodes were deleted)."""

    def moved_nodes(self) -> dict[str, tuple[float, float]]:
        """Nodes dragged on screen but not recorded yet: id -> grid position."""

    def focus_node(self, node_id: str) -> None:
        """Select node ``node_id`` alone and show its properties."""

    def refresh_fields(self) -> None:
        """Show the property fields afresh: the document changed under them (undo, a refused rename)."""

    def clipboard_text(self) -> str:
        """The system clipboard's text."""

    def set_clipboard_text(self, text: str) -> None:
        """Put ``text`` on the system clipboard."""


class EditActions:
    """The document being edited, its undo stack, and every edit made to them.

    Parameters
    ----------
    feedback : Feedback
        The window the actions report to.
    doc : Document, optional
        The document to edit (default: a new, empty one).

    Example
    -------
    >>> actions = EditActions(feedback)          # doctest: +SKIP
    >>> actions.add_node("texture", (0, 0))      # doctest: +SKIP
    'texture'
    >>> actions.undo(); list(actions.doc.nodes)  # doctest: +SKIP
    []
    """

    def __init__(self, feedback: Feedback, doc: Document | None = None):
        self.feedback = feedback
        self.doc = doc if doc is not None else Document()
        self.stack = UndoStack(self.doc)
        # our own copy of the last copied nodes, for when the system clipboard holds something else
        self.clipboard_data: dict | None = None

    def set_document(self, doc: Document) -> UndoStack:
        """Edit ``doc`` from now on, with a new undo stack; return the stack."""
        self.doc = doc
        self.stack = UndoStack(doc)
        return self.stack

    # ---- running commands ---------------------------------------------------------
    def execute(self, command: Command) -> Command | None:
        """Do a command through the undo stack; a refused one is reported, the document unchanged."""
        self.record_moves()
        try:
            return self.stack.push(command)
        except PassgraphError as exc:
            self.feedback.refuse(exc.message)
            return None

    def record_moves(self) -> None:
        """Record nodes dragged on screen as one move step (there is no node-moved event)."""
        moved = self.feedback.moved_nodes()
        if moved:
            try:
                self.stack.push(MoveNodes.to(self.doc, moved))
            except PassgraphError as exc:
                self.feedback.refuse(exc.message)

    # ---- nodes and links ----------------------------------------------------------------
    def add_node(self, type_name: str, pos=(0.0, 0.0), params: dict | None = None) -> str | None:
        """Add a node of ``type_name`` at grid position ``pos``; return its id (None when refused).

        Without ``params`` the node starts with :func:`starter_params`.
        """
        get_type(type_name)  # refuse unknown types before making an id
        node_id = new_node_id(self.doc, type_name)
        p = starter_params(type_name, node_id) if params is None else dict(params)
        if self.execute(AddNode(Node(node_id, type_name, p, (round(pos[0]), round(pos[1]))))) is None:
            return None
        self.feedback.set_status(f"added {type_name} '{node_id}'")
        return node_id

    def add_linked_node(self, type_name: str, pos, node: str, side: str, pin: str, new_pin: str) -> str | None:
        """Add a node of ``type_name`` at ``pos`` linked to pin ``node.pin`` as one undoable step.

        ``side`` is the side of the existing pin (``"out"``: the new node's
        input ``new_pin`` is fed from it; ``"in"``: its output ``new_pin``
        feeds it, replacing a link into a one-link pin). Returns the new id,
        or None (and the reason shown) when refused.
        """
        get_type(type_name)
        node_id = new_node_id(self.doc, type_name)
        new = Node(node_id, type_name, starter_params(type_name, node_id), (round(pos[0]), round(pos[1])))
        link = Link(node, pin, node_id, new_pin) if side == "out" else Link(node_id, new_pin, node, pin)
        cmds: list[Command] = [AddNode(new)]
        if side == "in":
            dst = self.doc.nodes.get(node)
            spec = get_type(dst.type).input_pin(dst.params, pin) if dst is not None else None
            if spec is not None and not spec.multi:
                cmds += [RemoveLink(k) for k in self.doc.links_into(node, pin)]
        cmds.append(AddLink(link))
        if self.execute(Macro(f"add {type_name} '{node_id}' linked to {node}.{pin}", cmds)) is None:
            return None
        self.feedback.set_status(f"added {type_name} '{node_id}', linked {link}")
        return node_id

    def place_new_node(self, node_id: str, pos) -> None:
        """Move a node just added to ``pos`` as part of adding it (else as a move step of its own)."""
        top = self.stack.top
        if isinstance(top, AddNode) and top.node.id == node_id:
            # part of adding the node, not a separate step to undo
            top.node.pos = pos
            self.doc.move_node(node_id, pos)
        else:
            self.execute(MoveNodes.to(self.doc, {node_id: pos}))

    def request_link(self, link: Link) -> bool:
        """Link two pins, replacing the link into a one-link pin; refuse with the reason when they do not fit."""
        doc = self.doc
        replaced = []
        dst = doc.nodes.get(link.dst)
        if dst is not None:
            try:
                spec = get_type(dst.type).input_pin(dst.params, link.dst_pin)
            except PassgraphError:
                spec = None
            if spec is not None and not spec.multi:
                replaced = [k for k in doc.links_into(link.dst, link.dst_pin) if k != link]
        why = check_link(doc, link, ignore=replaced)
        if why is not None:
            self.feedback.refuse(why.message)
            return False
        cmds = [RemoveLink(k) for k in replaced] + [AddLink(link)]
        cmd = cmds[0] if len(cmds) == 1 else Macro(f"relink {link.dst_ref}", cmds)
        if self.execute(cmd) is None:
            return False
        self.feedback.set_status(f"linked {link}")
        return True

    def request_unlink(self, link: Link) -> None:
        """Remove a link as one undoable step."""
        if link in self.doc.links:
            self.execute(RemoveLink(link))
            self.feedback.set_status(f"unlinked {link}")

    # ---- properties ---------------------------------------------------------------------
    def set_param(self, node_id: str | None, key: str, value) -> None:
        """Set (or with None reset) a parameter as one undoable step; typing bursts merge."""
        if node_id is None or node_id not in self.doc.nodes:
            return
        self.execute(SetParam.of(self.doc, node_id, key, value))

    def set_meta(self, key: str, value) -> None:
        """Change the graph's name, description or a setting as one undoable step."""
        self.execute(SetMeta.of(self.doc, key, value))

    def rename_node(self, old: str, new: str) -> bool:
        """Give a node a new id, keeping its links; False (and the reason shown) when refused."""
        if self.execute(RenameNode(old, new)) is None:
            self.feedback.refresh_fields()  # the field still shows the refused name
            return False
        self.feedback.focus_node(new)
        return True

    # ---- the selection ------------------------------------------------------------------
    def delete_selection(self) -> None:
        """Delete the selected nodes and links as one undoable step."""
        nodes_ = self.feedback.selection()
        links = self.feedback.selected_links()
        if not nodes_ and not links:
            self.feedback.set_status("nothing selected to delete")
            return
        if self.execute(remove_selection(self.doc, nodes_, links)) is not None:
            self.feedback.clear_selection()
            self.feedback.set_status(f"deleted {len(nodes_)} nodes, {len(links)} links")

    def copy(self) -> int:
        """Copy the selected nodes (and the links between them); return how many."""
        sel = self.feedback.selection()
        if not sel:
            self.feedback.set_status("nothing selected to copy")
            return 0
        self.record_moves()
        self.clipboard_data = clipboard.copy_nodes(self.doc, sel)
        self.feedback.set_clipboard_text(clipboard.to_text(self.clipboard_data))
        self.feedback.set_status(f"copied {len(sel)} node{_plural(len(sel))}")
        return len(sel)

    def cut(self) -> None:
        """Copy the selection, then delete it."""
        if self.copy():
            self.delete_selection()

    def paste(self, at=None) -> dict[str, str]:
        """Paste the clipboard with its top-left corner at grid position ``at`` (None: beside the
        originals); return old -> new ids."""
        try:
            data = clipboard.from_text(self.feedback.clipboard_text() or "")
        except GraphFormatError:
            data = self.clipboard_data  # the system clipboard holds something else: use our own copy
        if not data or not data.get("nodes"):
            self.feedback.set_status("the clipboard holds no nodes")
            return {}
        cmd, ids = clipboard.paste_command(self.doc, data, at=at)
        if self.execute(cmd) is None:
            return {}
        self.feedback.set_status(f"pasted {len(ids)} node{_plural(len(ids))}")
        return ids

    def duplicate(self) -> dict[str, str]:
        """Copy the selected nodes beside themselves, with the links between them; return old -> new ids."""
        sel = self.feedback.selection()
        if not sel:
            self.feedback.set_status("nothing selected to duplicate")
            return {}
        self.record_moves()
        cmd, ids = clipboard.duplicate_command(self.doc, sel)
        if self.execute(cmd) is None:
            return {}
        self.feedback.set_status(f"duplicated {len(ids)} node{_plural(len(ids))}")
        return ids

    def nudge(self, dx: float, dy: float) -> None:
        """Move the selected nodes by (dx, dy); a run of nudges is one undo step."""
        sel = self.feedback.selection()
        if not sel:
            return
        self.record_moves()
        pos = {nid: (self.doc.nodes[nid].pos[0] + dx, self.doc.nodes[nid].pos[1] + dy) for nid in sel}
        self.execute(MoveNodes.to(self.doc, pos, mergeable=True))

    def arrange(self, sizes: dict[str, tuple[float, float]] | None = None, origin=(40.0, 40.0)) -> None:
        """Lay all nodes out in columns along their links, as one undoable move.

        Parameters
        ----------
        sizes : dict, optional
            Node id -> (width, height) as drawn; nodes not in it get a
            default size.
        origin : (float, float)
            Grid position of the first column's top.
        """
        self.record_moves()
        current = {nid: n.pos for nid, n in self.doc.nodes.items()}
        pos = layered_layout(self.doc.nodes, self.doc.links, sizes or {}, current, origin=origin)
        if self.execute(MoveNodes.to(self.doc, pos)) is not None:
            self.feedback.set_status(f"arranged {len(pos)} nodes")

    # ---- history ------------------------------------------------------------------------
    def undo(self) -> None:
        """Undo the last step (after recording a drag that is not recorded yet)."""
        self.record_moves()
        cmd = self.stack.undo()
        self.feedback.set_status(f"undid {cmd.label}" if cmd else "nothing to undo")
        self.feedback.refresh_fields()

    def redo(self) -> None:
        """Redo the last undone step."""
        cmd = self.stack.redo()
        self.feedback.set_status(f"redid {cmd.label}" if cmd else "nothing to redo")
        self.feedback.refresh_fields()
