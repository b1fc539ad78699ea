"""Zooming the editor's canvas: how far a 33-node graph must zoom out to fit, and what a zoom step costs.

``python -m benchmarks editor_zoom``. Needs an X display; with none it starts
Xvfb itself. Opens ``examples/deferred.json`` (34 nodes, 37 links) in a
1600x1000 editor window with the live preview off, and reports:

* the zoom at which opening framed the whole graph, and whether every node
  is inside the visible canvas;
* the median frame (``Editor.step()``) at that zoom and at 100 %;
* a zoom step: restyling the canvas (font, sizes, node positions) plus the
  frame that shows it, and the restyle alone, median over steps in and out between 25 % and 100 %,
  first after each font size was used once (the first use of a size loads
  the font: reported apart).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from benchmarks.editor import start_display, stop_display

FRAMES = 40
STEPS = 24
WINDOW = (1600, 1000)


def _median_frame(ed, frames: int = FRAMES) -> float:
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        ed.step()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def measure() -> dict:
    """Open deferred.json, frame it, time frames and zoom steps; return the figures (seconds)."""
    import dearpygui.dearpygui as dpg

    from nodegraph.editor.app import Editor
    from nodegraph.editor.navigation import ZOOM_STEPS
    from nodegraph.examples import example_path

    dpg.create_context()
    dpg.configure_app(manual_callback_management=True)
    dpg.create_viewport(title="passgraph", width=WINDOW[0], height=WINDOW[1], x_pos=0, y_pos=0,
                        disable_close=True)
    ed = Editor(example_path("deferred"), config=Path("/tmp/passgraph-bench-zoom"), preview=False,
                offer_recovery=False)
    dpg.setup_dearpygui()
    dpg.show_viewport()
    try:
        ed.step(8)
        canvas, nav = ed.canvas, ed.navigator
        x, y, w, h = canvas.screen_rect()
        inside = 0
        for item in canvas.node_items.values():
            rx, ry = dpg.get_item_rect_min(item)
            sw, sh = dpg.get_item_rect_size(item)
            inside += rx >= x and ry >= y and rx + sw <= x + w and ry + sh <= y + h
        fitted = nav.zoom
        frame_fitted = _median_frame(ed)
        centre = canvas.view_centre()
        lo, hi = ZOOM_STEPS.index(0.25), ZOOM_STEPS.index(1.0)
        first, steps, restyles = [], [], []
        seen = {round(15 * fitted), 15}
        direction = 1
        while len(steps) < STEPS:
            i = ZOOM_STEPS.index(min(ZOOM_STEPS, key=lambda z: abs(z - nav.zoom)))
            if i >= hi:
                direction = -1
            elif i <= lo:
                direction = 1
            new_size = round(15 * ZOOM_STEPS[i + direction])
            t = time.perf_counter()
            nav.zoom_step(direction, centre)
            restyled = time.perf_counter()
            ed.step()
            took = time.perf_counter() - t
            (steps if new_size in seen else first).append(took)
            restyles.append(restyled - t)
            seen.add(new_size)
        nav.zoom_to(1.0, centre)
        ed.step(3)
        frame_full = _median_frame(ed)
        return {"nodes": len(ed.doc.nodes), "links": len(ed.doc.links), "inside": inside, "fitted": fitted,
                "frame_fitted": frame_fitted, "frame_full": frame_full, "step": statistics.median(steps), "restyle": statistics.median(restyles),
                "first_use": statistics.median(first) if first else float("nan"), "steps": len(steps)}
    finally:
        ed.shutdown()
        dpg.destroy_context()


def main() -> None:
    """Print the zoom figures for examples/deferred.json."""
    xvfb = start_display(WINDOW)
    try:
        r = measure()
    finally:
        if xvfb is not None:
            stop_display(xvfb)
    print(f"examples/deferred.json: {r['nodes']} nodes, {r['links']} links; window {WINDOW[0]}x{WINDOW[1]}")
    print(f"opened framed at zoom {r['fitted']:.2f}: {r['inside']} of {r['nodes']} nodes inside the canvas")
    print(f"frame at zoom {r['fitted']:.2f}: {r['frame_fitted'] * 1000:.1f} ms median; "
          f"at 1.00: {r['frame_full'] * 1000:.1f} ms")
    print(f"zoom step (restyle + the frame showing it): {r['step'] * 1000:.1f} ms median of {r['steps']}; "
          f"first use of a font size: {r['first_use'] * 1000:.1f} ms")
    print(f"  of which the restyle itself (Python and Dear PyGui calls): {r['restyle'] * 1000:.2f} ms median")


if __name__ == "__main__":
    main()
