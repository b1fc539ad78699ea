"""Quick add: a search box at the mouse that adds a node by typing a few letters of it.

Tab, Space or a right-click over the canvas opens it; dragging a link from
a pin into empty canvas opens it too, listing only the node types with a
pin that fits, and the node chosen is added already linked. Typing filters
(:func:`rank` matches type names first, then categories and descriptions,
letters in order: ``pss2`` finds ``pass2d``), the arrow keys move the
choice, Enter or a click adds it under where the box was opened, Esc or a
click elsewhere closes it.

Dear PyGui reports no dropped link (imnodes' ``IsLinkDropped`` is not
exposed), so a link dragged into nowhere is recognised by the canvas's own
evidence: the left button went down on a pin, came up away from every pin
and node, and no link was made (:class:`LinkDrag`).

The box only asks the edit actions to add and link; it never edits the
document itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import dearpygui.dearpygui as dpg

from codegen.diagnostics import PassgraphError
from nodegraph.checks import check_link
from nodegraph.document import Document, Link, Node
from nodegraph.editor.actions import new_node_id, starter_params
from nodegraph.editor.theme import TEXT_DIM
from nodes.registry import all_types

BOX_W, BOX_H = 400, 400   # the box's width, and the height it may take at most (kept on screen)
ROW_NAME_W = 96
SHOWN = 12           # rows listed at most
DRAG_MIN = 12.0      # screen pixels the mouse must travel for a pin press to count as a link drag


@dataclass(frozen=True)
class PinEnd:
    """The pin a link was dragged from: node id, ``"in"`` or ``"out"``, pin name."""

    node: str
    side: str
    pin: str


def _subsequence_score(query: str, text: str) -> float | None:
    """How well the letters of ``query`` appear in order in ``text`` (None: they do not)."""
    if not query:
        return 0.0
    if text.startswith(query):
        return 100.0 - len(text) * 0.1
    at = text.find(query)
    if at >= 0:
        return 80.0 - at - len(text) * 0.1
    score, pos, prev = 50.0, 0, -2
    for ch in query:
        found = text.find(ch, pos)
        if found < 0:
            return None
        if found != prev + 1:
            score -= 3.0   # a gap between matched letters
        prev, pos = found, found + 1
    return score - len(text) * 0.1


def score(cls, query: str) -> float | None:
    """How well node type ``cls`` matches ``query``; None when it does not match at all.

    Every word of the query must match somewhere: the type name (letters in
    order, best), an alias, the category, or a word of the description or
    of a parameter's choices (as a prefix).
    """
    words = query.lower().split()
    if not words:
        return 0.0
    name = cls.type_name.lower()
    names = [name] + [a.lower() for a in cls.aliases]
    extra = f"{cls.category} {cls.doc} " + " ".join(
        f"{p.name} {' '.join(map(str, p.choices))}" for p in cls.params)
    extra_words = extra.lower().replace(",", " ").replace(".", " ").replace("(", " ").replace(")", " ").split()
    total = 0.0
    for w in words:
        best = max((s for s in (_subsequence_score(w, n) for n in names) if s is not None), default=None)
        if best is None and any(e.startswith(w) for e in extra_words):
            best = 20.0 if cls.category.lower().startswith(w) else 10.0
        if best is None:
            return None
        total += best
    return total


def rank(query: str, types=None) -> list[str]:
    """Names of the node types matching ``query``, best first (all types, by name, for an empty query)."""
    types = all_types() if types is None else types
    scored = [(s, name) for name, cls in types.items() if (s := score(cls, query)) is not None]
    scored.sort(key=lambda t: (-t[0], t[1]))
    return [name for _, name in scored]


def fitting_pins(doc: Document, end: PinEnd, types=None) -> dict[str, str]:
    """Node types with a pin a link dragged from ``end`` can join: type name -> that pin.

    Each type is tried as it would be added (its starting parameters), with
    the same check the editor makes for a link drawn by hand.
    """
    types = all_types() if types is None else types
    if end.node not in doc.nodes:
        return {}
    here = doc.nodes[end.node]
    found: dict[str, str] = {}
    for name, cls in types.items():
        scratch = Document()
        scratch.add_node(Node(here.id, here.type, dict(here.params), here.pos))
        new_id = new_node_id(scratch, name)
        params = starter_params(name, new_id)
        scratch.add_node(Node(new_id, name, params, (0.0, 0.0)))
        try:
            pins = cls.inputs(params) if end.side == "out" else cls.outputs(params)
        except Exception:  # a type whose pins cannot be worked out is not offered
            continue
        for p in pins:
            link = (Link(here.id, end.pin, new_id, p.name) if end.side == "out"
                    else Link(new_id, p.name, here.id, end.pin))
            try:
                ok = check_link(scratch, link) is None
            except PassgraphError:
                ok = False
            if ok:
                found[name] = p.name
                break
    return found


class QuickAdd:
    """The quick-add box of the editor window.

    Parameters
    ----------
    editor : Editor
        Its ``canvas`` measures where the box opened, its ``actions`` add
        and link the node, ``register_text_field`` keeps shortcuts quiet
        while the box is typed in.
    """

    def __init__(self, editor):
        self.ed = editor
        self.results: list[str] = []
        self.chosen = 0
        self.at: tuple[float, float] = (0.0, 0.0)     # screen point the box opened at
        self.end: PinEnd | None = None                # the pin a dragged link came from
        self.fits: dict[str, str] = {}
        self._rows: list[int] = []
        self._opened_frame = -1
        with dpg.window(label="Add node", show=False, no_title_bar=True, no_resize=True, no_move=True,
                        width=BOX_W, autosize=True, no_scrollbar=True, no_collapse=True) as self.window:
            self.title = dpg.add_text("Add node", color=TEXT_DIM)
            self.search = dpg.add_input_text(hint="type to search node types", width=-1,
                                             callback=editor.guard(self._on_type))
            self.list = dpg.add_group()
            self.hint = dpg.add_text("Enter adds, arrows choose, Esc closes", color=TEXT_DIM)
        editor.register_text_field(self.search)
        self._quiet = self.search  # typing here must not run the editor's shortcuts

    @property
    def is_open(self) -> bool:
        """Whether the box is showing."""
        return bool(dpg.is_item_shown(self.window))

    def open(self, screen_pos=None, end: PinEnd | None = None) -> None:
        """Show the box at ``screen_pos`` (default: the mouse); with ``end``, for a link dragged from that pin."""
        if screen_pos is None:
            screen_pos = tuple(dpg.get_mouse_pos(local=False))
        self.at = (float(screen_pos[0]), float(screen_pos[1]))
        self.end = end
        self.fits = fitting_pins(self.ed.doc, end) if end is not None else {}
        if end is not None:
            what = "input" if end.side == "out" else "output"
            dpg.set_value(self.title, f"Add a node linked to {end.node}.{end.pin} ({len(self.fits)} types with an {what} that fits)")
        else:
            dpg.set_value(self.title, "Add node")
        vw, vh = dpg.get_viewport_client_width(), dpg.get_viewport_client_height()
        x = min(max(self.at[0], 0), max(vw - BOX_W, 0))
        y = min(max(self.at[1], 0), max(vh - BOX_H, 0))
        dpg.set_value(self.search, "")
        self._fill("")
        dpg.configure_item(self.window, show=True, pos=(int(x), int(y)))
        dpg.focus_item(self.window)
        dpg.focus_item(self.search)
        self._opened_frame = dpg.get_frame_count()

    def close(self) -> None:
        """Hide the box without adding anything."""
        dpg.configure_item(self.window, show=False)
        self.end = None

    # ---- the list ----------------------------------------------------------------
    def _candidates(self) -> dict:
        types = all_types()
        if self.end is None:
            return types
        return {n: c for n, c in types.items() if n in self.fits}

    def _on_type(self, sender, app_data, user_data=None) -> None:
        self._fill(app_data or "")

    def _fill(self, query: str) -> None:
        types = self._candidates()
        self.results = rank(query, types)
        self.chosen = 0
        dpg.delete_item(self.list, children_only=True)
        self._rows = []
        with dpg.table(parent=self.list, header_row=False, policy=dpg.mvTable_SizingFixedFit):
            dpg.add_table_column(width_fixed=True, init_width_or_weight=ROW_NAME_W)
            dpg.add_table_column(width_stretch=True)
            for name in self.results[:SHOWN]:
                cls = types[name]
                doc = " ".join((cls.doc or "").split())
                with dpg.table_row():
                    # span_columns: the whole row is the choice, and the two columns share one line
                    row = dpg.add_selectable(label=name, span_columns=True, user_data=name,
                                             callback=self.ed.guard(lambda s, a, u: self.add(u)))
                    dpg.add_text(f"{cls.category}  {doc[:32]}{'…' if len(doc) > 32 else ''}", color=TEXT_DIM)
                self._rows.append(row)
        if not self.results:
            dpg.add_text("no node type matches", parent=self.list, color=TEXT_DIM)
        self._show_choice()

    def _show_choice(self) -> None:
        for i, row in enumerate(self._rows):
            dpg.set_value(row, i == self.chosen)

    def move(self, delta: int) -> None:
        """Move the choice ``delta`` rows down (negative: up), within the list shown."""
        if self._rows:
            self.chosen = (self.chosen + delta) % len(self._rows)
            self._show_choice()

    def choice(self) -> str | None:
        """The node type Enter would add."""
        return self.results[self.chosen] if self.results else None

    # ---- adding ----------------------------------------------------------------
    def add(self, type_name: str | None = None) -> str | None:
        """Add ``type_name`` (default: the choice) where the box opened, linked when a link was dragged."""
        type_name = type_name or self.choice()
        end = self.end
        self.close()
        if type_name is None:
            return None
        grid = self.ed.canvas.screen_to_grid(*self.at)
        if grid is None:
            return self.ed.drop_type(type_name, self.at)
        if end is not None and type_name in self.fits:
            pin = self.fits[type_name]
            if end.side == "out":
                # the new node's input pin goes where the link was dropped: its left edge, a little up
                grid = (grid[0], grid[1] - 40)
            else:
                grid = (grid[0] - 160, grid[1] - 40)
            node_id = self.ed.actions.add_linked_node(type_name, grid, end.node, end.side, end.pin, pin)
        else:
            node_id = self.ed.actions.add_node(type_name, grid)
        if node_id:
            self.ed.select_new_node(node_id)
        return node_id

    # ---- keys ----------------------------------------------------------------------
    def on_key(self, key: int) -> bool:
        """A key press while the box is open: True when the box used it."""
        if not self.is_open:
            return False
        if key == dpg.mvKey_Escape:
            self.close()
        elif key in (dpg.mvKey_Return, dpg.mvKey_NumPadEnter):
            self.add()
        elif key == dpg.mvKey_Down:
            self.move(1)
        elif key == dpg.mvKey_Up:
            self.move(-1)
        else:
            return False
        return True

    def on_click(self) -> None:
        """A mouse click: one outside the open box closes it."""
        if not self.is_open or dpg.get_frame_count() <= self._opened_frame + 1:
            return
        mx, my = dpg.get_mouse_pos(local=False)
        x, y = dpg.get_item_pos(self.window)
        w, h = dpg.get_item_rect_size(self.window)
        if not (x <= mx < x + w and y <= my < y + h):
            self.close()


class LinkDrag:
    """Notices a link dragged from a pin and let go over empty canvas (Dear PyGui has no event for it).

    Parameters
    ----------
    editor : Editor
        Its ``canvas`` (pins and nodes, hovered or not) and ``quick_add``.
    """

    def __init__(self, editor):
        self.ed = editor
        self.start: tuple[PinEnd, tuple[float, float]] | None = None
        self.released: tuple[PinEnd, tuple[float, float]] | None = None
        self.linked = False

    def on_press(self) -> None:
        """Left button down: remember the pin under the mouse, if any."""
        self.released = None
        canvas = self.ed.canvas
        mx, my = dpg.get_mouse_pos(local=False)
        if not canvas.contains_screen_point(mx, my) or dpg.is_key_down(dpg.mvKey_LControl):
            self.start = None
            return
        for ref, item in canvas.pin_items.items():
            if dpg.is_item_hovered(item):
                self.start = (PinEnd(ref.node, ref.side, ref.pin), (mx, my))
                self.linked = False
                return
        self.start = None

    def on_link_made(self) -> None:
        """The canvas made (or was asked for) a link: the drag ended on a pin."""
        self.linked = True

    def on_release(self) -> None:
        """Left button up: a drag from a pin that ended in empty canvas is judged on the next frame."""
        if self.start is None:
            return
        end, (sx, sy) = self.start
        self.start = None
        mx, my = dpg.get_mouse_pos(local=False)
        canvas = self.ed.canvas
        if abs(mx - sx) + abs(my - sy) < DRAG_MIN or not canvas.contains_screen_point(mx, my):
            return
        if any(dpg.is_item_hovered(item) for item in canvas.node_items.values()):
            return  # let go over a node: imnodes links or refuses it
        self.released = (end, (mx, my))

    def on_frame(self) -> None:
        """After the link callbacks of the release frame ran: open the box when no link was made."""
        if self.released is None:
            return
        end, at = self.released
        self.released = None
        if not self.linked and end.node in self.ed.doc.nodes:
            self.ed.quick_add.open(at, end)
