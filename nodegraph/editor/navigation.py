"""Finding your way on the canvas: zoom, framing, and the view that maps the document onto the canvas.

Dear PyGui's node editor (imnodes) has no zoom, and no way to read or set
its panning from Python. This module gives both, as a *view*: the canvas
draws each node at ``round(doc_pos * zoom + offset)`` in the node editor's
grid, and every position the canvas reports back is turned into document
units again. Zooming or framing never edits the document: positions in the
file stay what they were (:class:`View`).

How the zoom-out is made, and why this way. Three ways were weighed:

* a canvas of our own on a drawlist (``draw_*`` items under a scale
  transform) scales exactly, but loses imnodes' pins, link dragging, box
  selection and minimap, which the editor is built on;
* the global font scale (``set_global_font_scale``) scales the whole
  window, palette and inspector included;
* a smaller font bound to the canvas's child window (``bind_item_font``)
  with node positions, node padding, pin sizes, grid spacing and the
  output pins' indents scaled by the same factor. This is what Dear
  ImGui's author suggests for node editors; imnodes then still draws and
  hit-tests everything itself, so linking, selecting and dragging keep
  working at every zoom. It is the one used here.

Fonts come in whole pixel sizes, so the zoom takes fixed steps
(:data:`ZOOM_STEPS`) and each step's font is loaded once, when first used.
Measured under Xvfb with llvmpipe on ``examples/deferred.json`` (33 nodes):
see docs/performance.md ("Editor zoom") for the step time and the zoom at
which the graph fits.

The panning imnodes keeps is measured, never assumed: the screen corner of
any node already drawn minus its grid position is where grid (0, 0) is on
screen now (``Canvas.grid_origin``). Framing then chooses the offset that
puts the wanted nodes in the middle of the visible canvas.

No document edits here, and no edit commands: only the view.
"""

from __future__ import annotations

import math

import dearpygui.dearpygui as dpg

# Zoom factors the wheel and Ctrl+plus/minus step through. Below about 0.3
# the text is unreadable (a 4 px font) and the nodes are boxes with their
# links: an overview, still good for selecting, moving and framing. The
# smallest steps let a tall graph (examples/zprepass.json, 2 400 units high)
# fit a 600-pixel canvas.
ZOOM_STEPS = (0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.15, 1.3, 1.5, 1.75, 2.0)
FRAME_MARGIN = 40          # screen pixels kept free around framed nodes
DEFAULT_NODE_SIZE = (170.0, 90.0)  # document units assumed for a node not drawn yet

# imnodes' and Dear ImGui's sizes at zoom 1 (their defaults), scaled with the zoom.
_NODE_PADDING = (8.0, 8.0)
_ITEM_SPACING = (8.0, 4.0)
_FRAME_PADDING = (4.0, 3.0)
_NODE_STYLE = {
    "GridSpacing": 24.0, "NodeCornerRounding": 4.0, "PinCircleRadius": 4.0, "PinQuadSideLength": 7.0,
    "PinHoverRadius": 10.0, "LinkThickness": 3.0, "LinkHoverDistance": 10.0,
}


class View:
    """The map from document positions to the node editor's grid: ``grid = doc * zoom + offset``.

    Parameters
    ----------
    zoom : float
        Screen pixels per document unit.
    offset : (float, float)
        Grid position of the document's origin.
    """

    def __init__(self, zoom: float = 1.0, offset=(0.0, 0.0)):
        self.zoom = zoom
        self.offset = (float(offset[0]), float(offset[1]))

    def reset(self) -> None:
        """Zoom 1 and no offset: grid positions equal document positions."""
        self.zoom = 1.0
        self.offset = (0.0, 0.0)

    def to_grid(self, pos) -> tuple[int, int]:
        """The whole-pixel grid position where document position ``pos`` is drawn."""
        return (round(pos[0] * self.zoom + self.offset[0]), round(pos[1] * self.zoom + self.offset[1]))

    def to_doc(self, grid) -> tuple[float, float]:
        """The document position drawn at grid position ``grid``.

        Rounded to whole units up to zoom 1 (a grid pixel is a unit or more
        there), to halves up to zoom 2, and so on: files keep tidy numbers.
        """
        k = max(1, math.ceil(self.zoom - 1e-9))
        x = round((grid[0] - self.offset[0]) / self.zoom * k) / k
        y = round((grid[1] - self.offset[1]) / self.zoom * k) / k
        return (float(x), float(y))


def nearest_step(zoom: float) -> int:
    """Index of the zoom step closest to ``zoom``."""
    return min(range(len(ZOOM_STEPS)), key=lambda i: abs(ZOOM_STEPS[i] - zoom))


def fit_zoom(size, room) -> float:
    """The largest zoom step (at most 1) at which a box of ``size`` document units fits in ``room`` pixels."""
    w, h = max(size[0], 1.0), max(size[1], 1.0)
    want = min(room[0] / w, room[1] / h, 1.0)
    fitting = [z for z in ZOOM_STEPS if z <= want + 1e-9]
    return fitting[-1] if fitting else ZOOM_STEPS[0]


def bounding_box(rects) -> tuple[float, float, float, float] | None:
    """(x0, y0, x1, y1) around ``(x, y, w, h)`` rectangles, or None for none."""
    rects = list(rects)
    if not rects:
        return None
    return (min(r[0] for r in rects), min(r[1] for r in rects),
            max(r[0] + r[2] for r in rects), max(r[1] + r[3] for r in rects))


class Navigator:
    """Zooms and frames the editor's canvas, and keeps the canvas's look at the zoom.

    Parameters
    ----------
    editor : Editor
        Its ``canvas`` (with the canvas's :class:`View`), ``doc`` and ``theme``.
    font_path : str or Path, optional
        The UI font, loaded at smaller and larger sizes for the zoom
        (default: the theme's font file; without one the text keeps its
        size and only the layout scales).
    base_font_size : int
        The UI font's size at zoom 1.
    """

    def __init__(self, editor, font_path=None, base_font_size: int = 15):
        self.ed = editor
        self.font_path = font_path
        self.base_font_size = base_font_size
        self._fonts: dict[int, int] = {}
        self._themes: dict[float, int] = {}
        self._pending: list[str] | None = None   # nodes to frame once they have been drawn
        self._pending_frames = 0

    @property
    def view(self) -> View:
        """The canvas's view (zoom and offset)."""
        return self.ed.canvas.view

    @property
    def zoom(self) -> float:
        """The current zoom factor."""
        return self.view.zoom

    # ---- framing ---------------------------------------------------------------
    def frame_all(self) -> bool:
        """Fit every node into the visible canvas; True when done now (False: after the next frames)."""
        return self.frame(list(self.ed.doc.nodes))

    def frame_selection(self) -> bool:
        """Fit the selected nodes (every node when none is selected) into the visible canvas."""
        sel = self.ed.selection()
        return self.frame(sel or list(self.ed.doc.nodes))

    def frame_later(self, node_ids=None) -> None:
        """Frame ``node_ids`` (None: every node) as soon as they have been drawn (a document just shown)."""
        self._pending = ["*"] if node_ids is None else list(node_ids)
        self._pending_frames = 2

    def ensure_visible(self, node_ids) -> None:
        """Frame ``node_ids`` unless they are all on screen already (nodes just pasted)."""
        node_ids = [n for n in node_ids if n in self.ed.doc.nodes]
        if node_ids and not self._all_visible(node_ids):
            self.frame_later(node_ids)

    def frame(self, node_ids) -> bool:
        """Zoom (to at most 1) and pan so that ``node_ids`` fill the middle of the visible canvas.

        Returns False, and tries again after the next frame, when no node
        has been drawn yet to measure the panning against.
        """
        canvas, doc = self.ed.canvas, self.ed.doc
        node_ids = [n for n in node_ids if n in doc.nodes]
        if not node_ids:
            return True
        origin = canvas.grid_origin()
        if origin is None:
            self._pending, self._pending_frames = node_ids, 2
            return False
        box = bounding_box(self._doc_rect(n) for n in node_ids)
        x, y, w, h = canvas.screen_rect()
        room = (w - 2 * FRAME_MARGIN, h - 2 * FRAME_MARGIN)
        zoom = fit_zoom((box[2] - box[0], box[3] - box[1]), room)
        centre = ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)
        # grid = doc * zoom + offset and screen = origin + grid: put the box's centre at the view's centre
        offset = (x + w / 2 - origin[0] - centre[0] * zoom, y + h / 2 - origin[1] - centre[1] * zoom)
        self.apply(zoom, offset)
        return True

    def _doc_rect(self, node_id: str) -> tuple[float, float, float, float]:
        node = self.ed.doc.nodes[node_id]
        size = self.ed.canvas.drawn_sizes().get(node_id, DEFAULT_NODE_SIZE)
        return (node.pos[0], node.pos[1], size[0], size[1])

    def _all_visible(self, node_ids) -> bool:
        canvas = self.ed.canvas
        origin = canvas.grid_origin()
        if origin is None:
            return False
        x, y, w, h = canvas.screen_rect()
        z = self.zoom
        for nid in node_ids:
            gx, gy = self.view.to_grid(self.ed.doc.nodes[nid].pos)
            _, _, nw, nh = self._doc_rect(nid)
            sx, sy = origin[0] + gx, origin[1] + gy
            if sx < x or sy < y or sx + nw * z > x + w or sy + nh * z > y + h:
                return False
        return True

    # ---- zooming ---------------------------------------------------------------
    def zoom_step(self, steps: int, screen_point=None) -> None:
        """Zoom ``steps`` steps in (positive) or out, keeping the document point under ``screen_point`` still.

        ``screen_point`` defaults to the mouse when it is over the canvas,
        else the centre of the visible canvas.
        """
        i = max(0, min(len(ZOOM_STEPS) - 1, nearest_step(self.zoom) + steps))
        self.zoom_to(ZOOM_STEPS[i], screen_point)

    def zoom_to(self, zoom: float, screen_point=None) -> None:
        """Set the zoom to ``zoom``, keeping the point under ``screen_point`` where it is on screen."""
        canvas = self.ed.canvas
        if screen_point is None:
            mx, my = dpg.get_mouse_pos(local=False)
            screen_point = (mx, my) if canvas.contains_screen_point(mx, my) else canvas.view_centre()
        origin = canvas.grid_origin()
        if origin is None:  # nothing drawn yet: nothing to keep still
            self.apply(zoom, self.view.offset)
            return
        sx, sy = screen_point
        v = self.view
        doc_x = (sx - origin[0] - v.offset[0]) / v.zoom
        doc_y = (sy - origin[1] - v.offset[1]) / v.zoom
        self.apply(zoom, (sx - origin[0] - doc_x * zoom, sy - origin[1] - doc_y * zoom))

    def on_wheel(self, delta: float) -> bool:
        """A mouse-wheel turn: zoom around the mouse when it is over the canvas; True when it was."""
        mx, my = dpg.get_mouse_pos(local=False)
        if not delta or not self.ed.canvas.contains_screen_point(mx, my):
            return False
        self.zoom_step(1 if delta > 0 else -1, (mx, my))
        return True

    def zoom_in(self) -> None:
        """One step in, around the mouse (or the view's centre)."""
        self.zoom_step(1)

    def zoom_out(self) -> None:
        """One step out, around the mouse (or the view's centre)."""
        self.zoom_step(-1)

    def reset_zoom(self) -> None:
        """Back to zoom 1 around the mouse (or the view's centre)."""
        self.zoom_to(1.0)

    # ---- applying a view -------------------------------------------------------------
    def apply(self, zoom: float, offset) -> None:
        """Show the canvas at ``zoom`` with grid offset ``offset``: font, sizes and node positions."""
        v = self.view
        restyle = abs(zoom - v.zoom) > 1e-9 or not self._themes
        # whole grid pixels: at zoom 1 document positions then stay whole numbers
        v.zoom, v.offset = zoom, (float(round(offset[0])), float(round(offset[1])))
        if restyle:
            self._style(zoom)
        self._place_all()

    def _place_all(self) -> None:
        """Put every node where the view now draws its document position."""
        canvas = self.ed.canvas
        nodes = canvas.doc.nodes if canvas.doc is not None else {}
        for nid, item in canvas.node_items.items():
            dpg.set_item_pos(item, list(self.view.to_grid(nodes[nid].pos)))

    def restyle(self) -> None:
        """Give a canvas just rebuilt (a new document) the look of the current zoom."""
        self._style(self.zoom)

    def _style(self, zoom: float) -> None:
        canvas = self.ed.canvas
        font = self._font(round(self.base_font_size * zoom)) if abs(zoom - 1.0) > 1e-9 else 0
        dpg.bind_item_font(canvas.window, font)
        dpg.bind_item_theme(canvas.window, self._theme(zoom))
        # the output pins are right-aligned by an indent in pixels
        for txt, indent in list(canvas.indents.items()):
            if dpg.does_item_exist(txt):
                dpg.configure_item(txt, indent=max(round(indent * zoom), 1))
            else:
                del canvas.indents[txt]

    def _font(self, size: int) -> int:
        if self.font_path is None:
            return 0
        size = max(size, 2)
        if size not in self._fonts:
            registry = dpg.add_font_registry()
            self._fonts[size] = dpg.add_font(str(self.font_path), size, parent=registry)
        return self._fonts[size]

    def _theme(self, zoom: float) -> int:
        if zoom not in self._themes:
            with dpg.theme() as theme:
                with dpg.theme_component(dpg.mvAll):
                    n = dpg.mvThemeCat_Nodes
                    dpg.add_theme_style(dpg.mvNodeStyleVar_NodePadding, _NODE_PADDING[0] * zoom,
                                        _NODE_PADDING[1] * zoom, category=n)
                    for name, value in _NODE_STYLE.items():
                        dpg.add_theme_style(getattr(dpg, f"mvNodeStyleVar_{name}"), value * zoom, category=n)
                    dpg.add_theme_style(dpg.mvStyleVar_ItemSpacing, _ITEM_SPACING[0] * zoom, _ITEM_SPACING[1] * zoom)
                    dpg.add_theme_style(dpg.mvStyleVar_FramePadding, _FRAME_PADDING[0] * zoom,
                                        _FRAME_PADDING[1] * zoom)
            self._themes[zoom] = theme
        return self._themes[zoom]

    def on_frame(self) -> None:
        """Frame what a document or paste brought, once its nodes have been drawn."""
        if self._pending is None:
            return
        self._pending_frames -= 1
        if self._pending_frames > 0:
            return
        ids = list(self.ed.doc.nodes) if self._pending == ["*"] else self._pending
        self._pending = None
        self.frame(ids)  # when nothing is drawn yet it asks again itself

    def show_new_document(self) -> None:
        """A document was just shown: back to zoom 1, then frame all its nodes once they are drawn."""
        self.apply(1.0, (0.0, 0.0))
        self.frame_later()
