"""A line on each pass node of the canvas: where the pass runs in the frame and what it costs.

``pass 2 of 5 · 3.41 ms`` on a pass node; a node that makes several passes
(a macro such as bloom) reads ``passes 2-4 of 9 · 5.20 ms`` with their
times added up. The times are GPU milliseconds of the frame the preview
worker timed after the last build (``frame_probe``); until then, or where
the driver gave none, only the order is shown.

It only adds and updates text items inside the canvas's nodes; a node the
canvas drew anew gets its line again on the next :meth:`PassBadges.show`.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from nodegraph.editor.theme import TEXT_DIM


def badge_text(indices: list[int], total: int, ms: float | None) -> str:
    """``pass 2 of 5 · 3.41 ms`` for 0-based ``indices`` of ``total`` passes (no time when ``ms`` is None)."""
    first, last = min(indices) + 1, max(indices) + 1
    where = f"pass {first} of {total}" if len(indices) == 1 else f"passes {first}-{last} of {total}"
    return where if ms is None else f"{where} · {ms:.2f} ms"


class PassBadges:
    """The pass lines of one canvas."""

    def __init__(self, canvas):
        self.canvas = canvas
        self.items: dict[str, tuple[int, int, int]] = {}   # node id -> (node item, attribute, text)
        self.texts: dict[str, str] = {}
        self._ms: dict[str, float] = {}

    def show(self, passes: list, timings: list | None = None) -> None:
        """Label the nodes that made ``passes`` (``frame_probe.PassInfo``); ``timings`` (PassTiming) when new."""
        if timings is not None:
            self._ms = {t.name: t.gpu_ms for t in timings if t.gpu_ms is not None}
        by_node: dict[str, list] = {}
        for p in passes:
            by_node.setdefault(p.origin, []).append(p)
        for node_id in [n for n in self.items if n not in by_node]:
            self._remove(node_id)
        for node_id, made in by_node.items():
            node_item = self.canvas.node_items.get(node_id)
            if node_item is None:
                continue
            times = [self._ms.get(p.name) for p in made]
            ms = sum(times) if times and all(t is not None for t in times) else None
            text = badge_text([p.index for p in made], len(passes), ms)
            self.texts[node_id] = text
            held = self.items.get(node_id)
            if held is not None and held[0] == node_item and dpg.does_item_exist(held[2]):
                dpg.set_value(held[2], text)
                continue
            with dpg.node_attribute(parent=node_item, attribute_type=dpg.mvNode_Attr_Static) as attr:
                label = dpg.add_text(text, color=TEXT_DIM)
            self.items[node_id] = (node_item, attr, label)

    def _remove(self, node_id: str) -> None:
        node_item, attr, _ = self.items.pop(node_id)
        self.texts.pop(node_id, None)
        if dpg.does_item_exist(attr):
            dpg.delete_item(attr)
