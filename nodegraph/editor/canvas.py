"""The node canvas: a Dear PyGui node editor that follows the document's signals.

The document is the truth. The canvas draws what the document holds and
turns what the user does on the canvas (link two pins, detach a link, drop a
palette item, drag nodes) into requests to the editor, which makes commands
of them; the canvas then follows the document's signals like any other view.
It never edits the document itself.

Dear PyGui has no node-moved event and no way to read the editor's panning
(docs/editor.md): moves are found by polling node positions when the mouse is
released, and a screen point is turned into grid space through a node that
has already been drawn (grid = point - rect_min(node) + pos(node)).
"""

from __future__ import annotations

from dataclasses import dataclass

import dearpygui.dearpygui as dpg

from codegen.diagnostics import PassgraphError
from nodegraph.document import Document, Link, Node
from nodegraph.editor.navigation import View
from nodegraph.editor.node_text import ERROR_CHARS_MAX, ERROR_CHARS_MIN, message_lines
from nodes.registry import PinSpec, get_type

PAYLOAD_TYPE = "passgraph_node_type"

# Parameters worth showing under a node's title, in order of preference.
_SUMMARY_KEYS = ("semantics", "format", "kind", "mode", "type", "stage")


@dataclass(frozen=True)
class PinRef:
    """One pin of one node on the canvas: ``side`` is ``"in"`` or ``"out"``."""

    node: str
    side: str
    pin: str


def node_pins(node: Node) -> tuple[tuple[PinSpec, ...], tuple[PinSpec, ...], str, str]:
    """Input pins, output pins, category and the reason when the type is unknown.

    Never raises: a node whose type is unknown or whose pins cannot be
    worked out (code that does not parse) is drawn with no pins, and the
    reason is returned for display.
    """
    try:
        cls = get_type(node.type, node=node.id)
    except PassgraphError as exc:
        return (), (), "", exc.message
    try:
        return tuple(cls.inputs(node.params)), tuple(cls.outputs(node.params)), cls.category, ""
    except Exception as exc:  # a node type's pin logic failing must not break drawing
        return (), (), cls.category, f"cannot work out the pins: {exc}"


def node_category(node: Node) -> str:
    """The palette category of a node's type ("" when the type is unknown)."""
    try:
        return get_type(node.type, node=node.id).category
    except PassgraphError:
        return ""


def node_summary(node: Node) -> str:
    """The dim line under a node's title: its type and its most telling parameter."""
    try:
        cls = get_type(node.type)
    except PassgraphError:
        return f"{node.type} (unknown type)"
    params = cls.params_view(node.params)
    if node.type == "function":
        sig = getattr(cls, "signature", None)
        spec = sig(node.params) if sig else None
        if spec is not None:
            return f"function {spec.name}()"
    for key in _SUMMARY_KEYS:
        if cls.param(key) is not None and isinstance(params.get(key), str) and params[key]:
            return f"{node.type} · {params[key]}"
    return node.type


class Canvas:
    """The node editor view of one document.

    Parameters
    ----------
    editor : Editor
        Receives the user's requests (``request_link``, ``request_unlink``,
        ``drop_type``) and provides ``theme`` and ``guard``.
    parent : int or str
        The container the canvas is added to.
    """

    CHAR_W = 7.6  # average glyph width of the UI font, for right-aligning output pins

    def __init__(self, editor, parent, width: int = -1, height: int = -1):
        self.ed = editor
        self.doc: Document | None = None
        self.node_items: dict[str, int] = {}
        self.item_nodes: dict[int, str] = {}
        self.pin_items: dict[PinRef, int] = {}
        self.item_pins: dict[int, PinRef] = {}
        self.link_items: dict[Link, int] = {}
        self.item_links: dict[int, Link] = {}
        self.summary_items: dict[str, int] = {}
        self.error_items: dict[str, int] = {}
        self.text_chars: dict[str, int] = {}   # node id -> characters a line of a message in it may take
        self.errors: dict[str, str] = {}
        self.focus: str | None = None
        self.picked: list[str] = []        # nodes the editor chose (new ones, copies): outlined like a selection
        self._pin_sig: dict[str, tuple] = {}
        self._drawn: set[str] = set()      # nodes drawn at least once: usable as references
        self._fresh: set[str] = set()      # nodes created since the last frame
        self._slots: dict = {}
        self.view = View()                 # document -> grid positions (zoom and framing: navigation.py)
        self.indents: dict[int, int] = {}   # output pin label -> its indent at zoom 1 (the zoom scales it)
        self.window = dpg.add_child_window(parent=parent, width=width, height=height, border=False,
                                           drop_callback=editor.guard(self._on_drop), payload_type=PAYLOAD_TYPE,
                                           no_scrollbar=True, no_scroll_with_mouse=True)
        self.editor = dpg.add_node_editor(parent=self.window, callback=editor.guard(self._on_link),
                                          delink_callback=editor.guard(self._on_delink), minimap=True,
                                          minimap_location=dpg.mvNodeMiniMap_Location_BottomRight,
                                          width=-1, height=-1)

    # ---- following a document --------------------------------------------
    _SIGNALS = ("node_added", "node_removed", "node_moved", "param_changed", "link_added", "link_removed")

    def attach(self, doc: Document) -> None:
        """Show ``doc`` and follow its signals (detaching from the previous one).

        The slots are guarded: a failure while drawing is reported and the
        canvas is redrawn from the document, while the edit itself stands.
        """
        self.detach()
        self.doc = doc
        self._slots = {name: self.ed.guard_view(getattr(self, f"_{name}")) for name in self._SIGNALS}
        for name, slot in self._slots.items():
            getattr(doc, name).connect(slot)
        for node in doc.nodes.values():
            self._build_node(node)
        for link in doc.links:
            self._link_added(link)

    def detach(self) -> None:
        """Stop following the document and clear the canvas."""
        if self.doc is None:
            return
        for name, slot in self._slots.items():
            getattr(self.doc, name).disconnect(slot)
        dpg.delete_item(self.editor, children_only=True)
        self.node_items.clear()
        self.item_nodes.clear()
        self.pin_items.clear()
        self.item_pins.clear()
        self.link_items.clear()
        self.item_links.clear()
        self.summary_items.clear()
        self.error_items.clear()
        self._pin_sig.clear()
        self._drawn.clear()
        self._fresh.clear()
        self.indents.clear()
        self.focus = None
        self.picked = []
        self.doc = None

    def _node_added(self, node: Node) -> None:
        self._build_node(node)

    def _node_removed(self, node: Node) -> None:
        item = self.node_items.pop(node.id, None)
        if item is None:
            return
        # normally the document removed the links first; delete any left before the node
        self._delete_links_of(node.id)
        self._forget_pins(node.id)
        self.item_nodes.pop(item, None)
        self.summary_items.pop(node.id, None)
        self.error_items.pop(node.id, None)
        self._pin_sig.pop(node.id, None)
        self._drawn.discard(node.id)
        self._fresh.discard(node.id)
        if self.focus == node.id:
            self.focus = None
        if node.id in self.picked:
            self.picked.remove(node.id)
        dpg.delete_item(item)

    def _node_moved(self, node_id: str, pos) -> None:
        item = self.node_items.get(node_id)
        if item is not None and tuple(dpg.get_item_pos(item)) != self.view.to_grid(pos):
            dpg.set_item_pos(item, list(self.view.to_grid(pos)))

    def _param_changed(self, node_id: str, key, old, new) -> None:
        node = self.doc.nodes.get(node_id)
        if node is None:
            return
        ins, outs, _, _ = node_pins(node)
        if self._signature(ins, outs) != self._pin_sig.get(node_id):
            self._rebuild_node(node)
        elif node_id in self.summary_items:
            dpg.set_value(self.summary_items[node_id], node_summary(node))

    def _link_added(self, link: Link) -> None:
        a = self.pin_items.get(PinRef(link.src, "out", link.src_pin))
        b = self.pin_items.get(PinRef(link.dst, "in", link.dst_pin))
        if a is None or b is None:
            # the link names a pin the node no longer has: rebuild with a marked stand-in pin
            for nid in {link.src, link.dst}:
                if nid in self.doc.nodes:
                    self._rebuild_node(self.doc.nodes[nid], relink=False)
            a = self.pin_items.get(PinRef(link.src, "out", link.src_pin))
            b = self.pin_items.get(PinRef(link.dst, "in", link.dst_pin))
            if a is None or b is None:
                return
        item = dpg.add_node_link(a, b, parent=self.editor)
        self.link_items[link] = item
        self.item_links[item] = link

    def _link_removed(self, link: Link) -> None:
        self._delete_link(link)
        # a stand-in pin for a vanished pin goes once its last link is gone
        for nid, ref in ((link.src, PinRef(link.src, "out", link.src_pin)), (link.dst, PinRef(link.dst, "in", link.dst_pin))):
            node = self.doc.nodes.get(nid) if self.doc else None
            if node is not None and ref in self.pin_items and self._is_stand_in(node, ref):
                self._rebuild_node(node)

    # ---- building nodes ----------------------------------------------------
    @staticmethod
    def _signature(ins, outs) -> tuple:
        return tuple((p.name, p.type, p.multi) for p in ins), tuple((p.name, p.type, p.multi) for p in outs)

    def _is_stand_in(self, node: Node, ref: PinRef) -> bool:
        ins, outs, _, _ = node_pins(node)
        names = {p.name for p in (ins if ref.side == "in" else outs)}
        return ref.pin not in names

    def _build_node(self, node: Node, before: int = 0) -> int:
        ins, outs, category, problem = node_pins(node)
        theme = self.ed.theme
        # pins that links still name but the node type no longer offers
        extra_in = [k.dst_pin for k in self.doc.links_into(node.id) if k.dst_pin not in {p.name for p in ins}]
        extra_out = [k.src_pin for k in self.doc.links_from(node.id) if k.src_pin not in {p.name for p in outs}]
        kwargs = {"before": before} if before else {}
        item = dpg.add_node(label=node.id, parent=self.editor, pos=list(self.view.to_grid(node.pos)),
                            user_data=node.id, **kwargs)
        self.node_items[node.id] = item
        self.item_nodes[item] = node.id
        labels = [p.name for p in ins] + [p.name for p in outs] + extra_in + extra_out
        width = max((len(s) for s in labels), default=0) + 2
        summary = node_summary(node)
        # messages shown in the node wrap at about the width its pins and summary give it
        self.text_chars[node.id] = min(ERROR_CHARS_MAX, max(ERROR_CHARS_MIN, 2 * width, len(summary), len(node.id) + 4))
        with dpg.node_attribute(parent=item, attribute_type=dpg.mvNode_Attr_Static):
            self.summary_items[node.id] = dpg.add_text(summary)
            dpg.bind_item_theme(dpg.last_item(), theme.dim_text)
            if problem:
                self._add_message(problem, self.text_chars[node.id])
        for p in ins:
            self._add_pin(item, PinRef(node.id, "in", p.name), p.name, p.type, p.multi, 0)
        for name in dict.fromkeys(extra_in):
            self._add_pin(item, PinRef(node.id, "in", name), f"{name} (missing)", "void", False, 0, missing=True)
        for p in outs:
            indent = int((width - len(p.name)) * self.CHAR_W)
            self._add_pin(item, PinRef(node.id, "out", p.name), p.name, p.type, p.multi, indent)
        for name in dict.fromkeys(extra_out):
            self._add_pin(item, PinRef(node.id, "out", name), f"{name} (missing)", "void", False, 0, missing=True)
        self._pin_sig[node.id] = self._signature(ins, outs) if not (extra_in or extra_out) else None
        self._apply_state(node.id, category)
        self._fresh.add(node.id)
        return item

    def _add_pin(self, node_item, ref: PinRef, label: str, pin_type: str, multi: bool, indent: int,
                 missing: bool = False) -> None:
        kind = dpg.mvNode_Attr_Input if ref.side == "in" else dpg.mvNode_Attr_Output
        shape = dpg.mvNode_PinShape_QuadFilled if multi else dpg.mvNode_PinShape_CircleFilled
        with dpg.node_attribute(parent=node_item, attribute_type=kind, shape=shape, user_data=ref) as attr:
            z = self.view.zoom
            txt = dpg.add_text(label, indent=max(round(indent * z), 0) or -1)
            if indent > 0:
                self.indents[txt] = indent
            if missing:
                dpg.bind_item_theme(txt, self.ed.theme.error_text)
            with dpg.tooltip(txt):
                dpg.add_text(f"{ref.pin}: {pin_type}{' (any number of links)' if multi else ''}")
        dpg.bind_item_theme(attr, self.ed.theme.pin(pin_type))
        self.pin_items[ref] = attr
        self.item_pins[attr] = ref

    def _delete_link(self, link: Link) -> None:
        """Take a link off the canvas (the document's link is not touched)."""
        item = self.link_items.pop(link, None)
        if item is not None:
            self.item_links.pop(item, None)
            if dpg.does_item_exist(item):
                dpg.delete_item(item)

    def _delete_links_of(self, node_id: str) -> None:
        for link in [k for k in self.link_items if node_id in (k.src, k.dst)]:
            self._delete_link(link)

    def _forget_pins(self, node_id: str) -> None:
        for ref in [r for r in self.pin_items if r.node == node_id]:
            self.item_pins.pop(self.pin_items.pop(ref), None)

    def _rebuild_node(self, node: Node, relink: bool = True) -> None:
        """Recreate a node whose pins changed (a function's code was edited), keeping its links."""
        old = self.node_items.get(node.id)
        if old is None:
            return
        pos = dpg.get_item_pos(old)
        # delete links before their node: a node deleted under its links crashed Dear PyGui
        self._delete_links_of(node.id)
        self._forget_pins(node.id)
        self.item_nodes.pop(old, None)
        # keep the node's place in the draw order (nodes drawn later are on top)
        nxt = _next_sibling(old)
        dpg.delete_item(old)
        was_drawn = node.id in self._drawn
        item = self._build_node(node, before=nxt or 0)
        dpg.set_item_pos(item, pos)
        if was_drawn:
            self._drawn.add(node.id)
        if relink:
            for k in self.doc.links:
                if node.id in (k.src, k.dst) and k not in self.link_items:
                    self._link_added(k)

    # ---- node state: category colour, error red, problem focus -----------
    def _apply_state(self, node_id: str, category: str | None = None) -> None:
        item = self.node_items.get(node_id)
        if item is None:
            return
        if category is None:
            category = node_category(self.doc.nodes[node_id])
        focused = node_id == self.focus or node_id in self.picked
        state = "error" if node_id in self.errors else "focus" if focused else "normal"
        dpg.bind_item_theme(item, self.ed.theme.node(category, state))
        text = self.error_items.pop(node_id, None)
        if text is not None and dpg.does_item_exist(text):
            dpg.delete_item(dpg.get_item_parent(text))
        if node_id in self.errors:
            with dpg.node_attribute(parent=item, attribute_type=dpg.mvNode_Attr_Static):
                self.error_items[node_id] = self._add_message(self.errors[node_id],
                                                              self.text_chars.get(node_id, ERROR_CHARS_MIN))

    def _add_message(self, message: str, chars: int) -> int:
        """A red message inside a node: a few lines no wider than the node, the whole text in a tooltip."""
        text = dpg.add_text(message_lines(message, chars))
        dpg.bind_item_theme(text, self.ed.theme.error_text)
        with dpg.tooltip(text):
            dpg.add_text(" ".join(str(message).split()), wrap=460)
        return text

    def set_errors(self, errors: dict[str, str]) -> None:
        """Mark the nodes in ``errors`` (id -> first message) red; clear the others."""
        changed = {k for k in set(errors) | set(self.errors) if errors.get(k) != self.errors.get(k)}
        self.errors = dict(errors)
        for nid in changed:
            if nid in self.node_items:
                self._apply_state(nid)

    def set_focus(self, node_id: str | None) -> None:
        """Outline one node (the one a problem points at); None removes the outline."""
        old, self.focus = self.focus, node_id
        for nid in {old, node_id} - {None}:
            if nid in self.node_items:
                self._apply_state(nid)

    def set_picked(self, node_ids) -> None:
        """Outline ``node_ids`` as the editor's own selection (Dear PyGui cannot select nodes from code)."""
        old, self.picked = set(self.picked), [n for n in node_ids if n in self.node_items]
        for nid in old ^ set(self.picked):
            if nid in self.node_items:
                self._apply_state(nid)

    # ---- user actions on the canvas ---------------------------------------
    def _on_link(self, sender, app_data, user_data=None) -> None:
        a, b = (self._attr(x) for x in app_data)
        if a is None or b is None:
            return
        if a.side == "in" and b.side == "out":
            a, b = b, a
        if a.side != "out" or b.side != "in":
            self.ed.refuse("a link goes from an output pin (right side) to an input pin (left side)")
            return
        self.ed.request_link(Link(a.node, a.pin, b.node, b.pin))

    def _on_delink(self, sender, app_data, user_data=None) -> None:
        link = self.item_links.get(_item_id(app_data))
        if link is not None:
            self.ed.request_unlink(link)

    def _on_drop(self, sender, app_data, user_data=None) -> None:
        x, y = dpg.get_mouse_pos(local=False)
        self.ed.drop_type(str(app_data), (x, y))

    def _attr(self, item) -> PinRef | None:
        return self.item_pins.get(_item_id(item))

    # ---- queries ------------------------------------------------------------
    def selected_nodes(self) -> list[str]:
        """Ids of the nodes selected on the canvas, in document order."""
        items = dpg.get_selected_nodes(self.editor)
        # asked every frame: with nothing selected, do not walk the document's nodes
        if not items or self.doc is None:
            return []
        chosen = {self.item_nodes.get(_item_id(i)) for i in items}
        return [nid for nid in self.doc.nodes if nid in chosen]

    def selected_links(self) -> list[Link]:
        """The links selected on the canvas."""
        return [k for k in (self.item_links.get(_item_id(i)) for i in dpg.get_selected_links(self.editor)) if k]

    def clear_selection(self) -> None:
        """Deselect every node and link on the canvas."""
        dpg.clear_selected_nodes(self.editor)
        dpg.clear_selected_links(self.editor)

    def moved_nodes(self) -> dict[str, tuple[float, float]]:
        """Nodes whose canvas position differs from the document's: id -> new grid position."""
        moved = {}
        for nid, item in self.node_items.items():
            x, y = dpg.get_item_pos(item)
            # compared in grid pixels: a file may hold fractions, and the view rounds
            gx, gy = self.view.to_grid(self.doc.nodes[nid].pos)
            if abs(x - gx) >= 1.0 or abs(y - gy) >= 1.0:
                moved[nid] = self.view.to_doc((x, y))
        return moved

    def grid_origin(self) -> tuple[float, float] | None:
        """Where grid position (0, 0) is on screen now (the panning), or None before any node was drawn."""
        for nid in self._drawn:
            item = self.node_items.get(nid)
            if item is None:
                continue
            rx, ry = dpg.get_item_rect_min(item)
            gx, gy = dpg.get_item_pos(item)
            return (rx - gx, ry - gy)
        return None

    def after_frame(self) -> None:
        """Call after each rendered frame: nodes drawn now can serve as references."""
        if self._fresh:
            self._drawn |= self._fresh
            self._fresh.clear()

    def screen_to_grid(self, x: float, y: float) -> tuple[float, float] | None:
        """Document position under the screen point (x, y), or None before any node was drawn."""
        origin = self.grid_origin()
        if origin is None:
            return None
        return self.view.to_doc((x - origin[0], y - origin[1]))

    def drawn_sizes(self) -> dict[str, tuple[float, float]]:
        """(width, height) in document units of every node drawn at least once."""
        z = self.view.zoom
        return {nid: (w / z, h / z) for nid, item in self.node_items.items() if nid in self._drawn
                for w, h in (dpg.get_item_rect_size(item),)}

    def node_screen_origin(self, node_id: str) -> tuple[float, float] | None:
        """Where a drawn node's top-left corner is on screen, or None if not drawn yet."""
        if node_id not in self._drawn or node_id not in self.node_items:
            return None
        return tuple(dpg.get_item_rect_min(self.node_items[node_id]))

    def screen_rect(self) -> tuple[float, float, float, float]:
        """The canvas's (x, y, width, height) on screen."""
        x, y = window_screen_pos(self.window)
        w, h = dpg.get_item_rect_size(self.window)
        return (x, y, w, h)

    def view_centre(self) -> tuple[float, float]:
        """The centre of the visible canvas, in screen coordinates."""
        x, y, w, h = self.screen_rect()
        return (x + w / 2, y + h / 2)

    def contains_screen_point(self, x: float, y: float) -> bool:
        """Whether the screen point (x, y) lies on the visible canvas."""
        x0, y0, w, h = self.screen_rect()
        return x0 <= x < x0 + w and y0 <= y < y0 + h


def window_screen_pos(item) -> tuple[float, float]:
    """Screen position of a (child) window.

    Child windows report no rect_min; their ``pos`` is relative to the
    window they sit in, so the positions of the enclosing windows add up
    (groups do not start a coordinate space of their own).
    """
    x = y = 0.0
    while item:
        kind = dpg.get_item_type(item)
        if kind.endswith(("mvChildWindow", "mvWindowAppItem")):
            px, py = dpg.get_item_pos(item)
            x += px
            y += py
            if kind.endswith("mvWindowAppItem"):
                break
        item = dpg.get_item_parent(item)
    return (x, y)


def _item_id(item) -> int:
    """Dear PyGui hands back aliases for string tags: normalise to the numeric id."""
    if isinstance(item, str):
        return dpg.get_alias_id(item)
    return item


def _next_sibling(item) -> int | None:
    parent = dpg.get_item_parent(item)
    kids = dpg.get_item_children(parent, 1) or []
    try:
        i = kids.index(item)
    except ValueError:
        return None
    return kids[i + 1] if i + 1 < len(kids) else None
