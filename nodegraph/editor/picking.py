"""The selection the editor makes itself: new nodes, duplicates and pasted nodes.

Dear PyGui's node editor can clear its selection from code but not select
a node. So the nodes the editor chooses, a node just added, the copies
Ctrl+D made, what was pasted, are *picked*: the canvas outlines them, the
inspector shows them, and the editor's selection (what Delete, Ctrl+C,
Ctrl+D and the arrow keys act on) is them until the user selects on the
canvas. Without this, Ctrl+D left the originals selected and a following
Delete deleted those instead of the copies.

No edits here beyond handing on to the edit actions and placement.
"""

from __future__ import annotations


class Picking:
    """Picks nodes for the editor window.

    Parameters
    ----------
    editor : Editor
        Its ``canvas``, ``inspector``, ``actions``, ``placement`` and
        ``navigator``.
    """

    def __init__(self, editor):
        self.ed = editor

    def pick(self, node_ids) -> None:
        """Make ``node_ids`` the selection: outlined on the canvas and shown in the inspector."""
        ed = self.ed
        ids = [n for n in node_ids if n in ed.doc.nodes]
        ed.canvas.clear_selection()
        ed.canvas.set_focus(None)
        ed.canvas.set_picked(ids)
        # the canvas reports its old selection until it has drawn a frame: not a new choice by the user
        ed.note_canvas_selection(ed.canvas.selected_nodes())
        ed.inspector.show(ids[0] if len(ids) == 1 else None, count=len(ids))

    def duplicate(self) -> dict[str, str]:
        """Duplicate the selection and select the copies (so a following Delete deletes those)."""
        ids = self.ed.actions.duplicate()
        if ids:
            self.pick(list(ids.values()))
        return ids

    def paste(self) -> dict[str, str]:
        """Paste under the mouse, select what came and bring it into view."""
        ids = self.ed.placement.paste()
        if ids:
            self.pick(list(ids.values()))
            self.ed.navigator.ensure_visible(list(ids.values()))
        return ids
