"""Where nodes go on the canvas: screen positions turned into grid positions for the edit actions.

Dear PyGui's node editor tells neither its panning nor where the mouse is
in grid space, so :class:`Placement` measures them against a node already
drawn: grid = screen - the node's screen corner + its grid position. A node
dropped before any node was drawn is added at (0, 0) and moved under the
mouse once it has been drawn, as part of adding it (one undo step).

It places a palette drop, a double-click (the view's centre), a paste (the
mouse, when it is over the canvas) and an arrangement (from the visible
top-left corner); the edits themselves are ``nodegraph.editor.actions``'.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

# a double-clicked type goes this far up and left of the view's centre, so the node's middle lands there
CENTRE_OFFSET = (70, 40)
ARRANGE_MARGIN = 30  # grid pixels between the visible corner and an arrangement


class Placement:
    """Grid positions for new and arranged nodes, measured on the editor's canvas.

    Parameters
    ----------
    editor : Editor
        The window: its ``canvas`` measures, its ``actions`` edit.
    """

    def __init__(self, editor):
        self.ed = editor
        self.pending: tuple[str, tuple[float, float]] | None = None

    def drop(self, type_name: str, screen_pos) -> str | None:
        """A palette item dropped at ``screen_pos``: add the node with its corner under the mouse."""
        grid = self.ed.canvas.screen_to_grid(*screen_pos)
        if grid is not None:
            return self.ed.actions.add_node(type_name, grid)
        # nothing drawn yet to measure the panning with: place it after the next frame
        node_id = self.ed.actions.add_node(type_name, (0, 0))
        if node_id:
            self.pending = (node_id, tuple(screen_pos))
        return node_id

    def at_centre(self, type_name: str) -> str | None:
        """Add a node in the middle of the visible canvas (a palette double-click)."""
        cx, cy = self.ed.canvas.view_centre()
        return self.drop(type_name, (cx - CENTRE_OFFSET[0], cy - CENTRE_OFFSET[1]))

    def forget(self, node_id: str | None = None) -> None:
        """Stop placing ``node_id`` (it was removed), or any node when None (a new document)."""
        if node_id is None or (self.pending and self.pending[0] == node_id):
            self.pending = None

    def on_frame(self) -> None:
        """Move a node dropped before anything was drawn under the mouse, once it is drawn itself."""
        if not self.pending:
            return
        node_id, (sx, sy) = self.pending
        if self.ed.canvas.node_screen_origin(node_id) is None:
            return
        self.pending = None
        pos = self.ed.canvas.screen_to_grid(sx, sy)
        if node_id in self.ed.doc.nodes and pos is not None:
            self.ed.actions.place_new_node(node_id, (round(pos[0]), round(pos[1])))

    def paste(self) -> dict[str, str]:
        """Paste the clipboard under the mouse (or beside the originals); return old -> new ids."""
        canvas = self.ed.canvas
        mx, my = dpg.get_mouse_pos(local=False)
        at = canvas.screen_to_grid(mx, my) if canvas.contains_screen_point(mx, my) else None
        return self.ed.actions.paste(at)

    def arrange(self) -> None:
        """Lay all nodes out in columns along their links, from the visible top-left corner."""
        canvas = self.ed.canvas
        # start at the visible top-left corner: the canvas cannot be panned from code
        x, y, _, _ = canvas.screen_rect()
        corner = canvas.screen_to_grid(x, y)
        origin = (corner[0] + ARRANGE_MARGIN, corner[1] + ARRANGE_MARGIN) if corner else (40, 40)
        self.ed.actions.arrange(canvas.drawn_sizes(), origin)
