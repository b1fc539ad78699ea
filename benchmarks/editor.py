"""Editor frame time against graph size: 20, 200 and 500 nodes, measured side by side in one run.

``python -m benchmarks editor`` (or ``make bench``). Needs an X display; with
none it starts Xvfb itself. The goal: a frame with 200 nodes takes at most
1.5 times a frame with 20 nodes.

Each graph is generated from one repeated group of five nodes (uniform ->
function -> output <- pass2d, output -> texture) with four links, laid out on
a grid, so the canvas draws nodes, pins and links in proportion. The mouse
rests over the canvas, where the node editor resolves hovering every frame.
A frame is one ``Editor.step()``: Dear PyGui's render, the callbacks and the
editor's own per-frame work. The live preview is off, so the figures are the
editor's and not the renderer's.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import time
from pathlib import Path

from nodegraph.document import Document, Link, Node

SIZES = (20, 200, 500)
WARMUP = 30
FRAMES = 120


def make_graph(n_nodes: int) -> Document:
    """A graph of ``n_nodes`` nodes (groups of five) in a grid; links inside each group."""
    doc = Document(f"{n_nodes} nodes")
    groups = max(1, n_nodes // 5)
    per_row = 4
    for g in range(groups):
        x0 = 40 + (g % per_row) * 900
        y0 = 40 + (g // per_row) * 330
        doc.add_node(Node(f"u{g}", "uniform", {"type": "float", "value": 0.5}, (x0, y0)))
        doc.add_node(Node(f"f{g}", "function", {"code": f"vec3 f{g}(float x)\n{{\n    return vec3(x);\n}}"},
                          (x0 + 200, y0)))
        doc.add_node(Node(f"p{g}", "pass2d", {}, (x0 + 200, y0 + 110)))
        doc.add_node(Node(f"o{g}", "output", {}, (x0 + 440, y0)))
        doc.add_node(Node(f"t{g}", "texture", {}, (x0 + 640, y0)))
        for a, b in ((f"u{g}.value", f"f{g}.x"), (f"f{g}.result", f"o{g}.value"),
                     (f"p{g}.outputs", f"o{g}.pass"), (f"o{g}.target", f"t{g}.write")):
            doc.add_link(Link.parse(a, b))
    return doc


def _display() -> subprocess.Popen | None:
    if os.environ.get("DISPLAY"):
        return None
    exe = shutil.which("Xvfb")
    if exe is None:
        raise SystemExit("no DISPLAY and no Xvfb: install xvfb or run under an X server")
    for num in range(140, 180):
        if not Path(f"/tmp/.X11-unix/X{num}").exists() and not Path(f"/tmp/.X{num}-lock").exists():
            break
    proc = subprocess.Popen([exe, f":{num}", "-screen", "0", "1600x1000x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        if Path(f"/tmp/.X11-unix/X{num}").exists():
            break
        time.sleep(0.05)
    os.environ["DISPLAY"] = f":{num}"
    return proc


def measure(ed, doc: Document) -> list[float]:
    """Frame times in milliseconds for ``doc`` shown in the editor."""
    ed.set_document(doc)
    ed.step(WARMUP)
    times = []
    for _ in range(FRAMES):
        t0 = time.perf_counter()
        ed.step()
        times.append((time.perf_counter() - t0) * 1000.0)
    return times


def main() -> None:
    """Measure and print the editor's frame times at 20, 200 and 500 nodes."""
    import tempfile

    import dearpygui.dearpygui as dpg

    from nodegraph.editor.app import Editor

    xvfb = _display()
    try:
        if shutil.which("xdotool"):
            subprocess.run(["xdotool", "mousemove", "1590", "990"], check=False)
        dpg.create_context()
        dpg.configure_app(manual_callback_management=True)
        dpg.create_viewport(title="passgraph benchmark", width=1400, height=900, x_pos=0, y_pos=0,
                            vsync=False, disable_close=True)
        with tempfile.TemporaryDirectory() as cfg:
            ed = Editor(None, config=Path(cfg), preview=False, offer_recovery=False)
            dpg.setup_dearpygui()
            dpg.show_viewport()
            ed.step(5)
            cx, cy = ed.canvas.view_centre()
            if shutil.which("xdotool"):
                subprocess.run(["xdotool", "mousemove", str(int(cx)), str(int(cy))], check=False)
            docs = {n: make_graph(n) for n in SIZES}
            results = {n: measure(ed, docs[n]) for n in SIZES}
            # a second round, interleaved, so a slow spell of a shared machine hits every size alike
            for n in SIZES:
                results[n] += measure(ed, docs[n])
            ed.set_document(Document())
            ed.step(3)
            if shutil.which("xdotool"):
                subprocess.run(["xdotool", "mousemove", "1590", "990"], check=False)
                ed.step(3)
            ed.shutdown()
        dpg.destroy_context()
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait(timeout=10)
    base = statistics.median(results[SIZES[0]])
    # the fastest tenth of the frames: the cost when no other job shares the cores
    best_base = _fast(results[SIZES[0]])
    print(f"editor frame time, {FRAMES * 2} frames per size (Editor.step: render + callbacks + per-frame work)")
    print(f"{'nodes':>6} {'links':>6} {'median ms':>10} {'fast ms':>8} {'median vs 20':>13} {'fast vs 20':>11}")
    for n in SIZES:
        med = statistics.median(results[n])
        fast = _fast(results[n])
        links = len(docs[n].links)
        print(f"{n:>6} {links:>6} {med:>10.2f} {fast:>8.2f} {med / base:>12.2f}x {fast / best_base:>10.2f}x")
    ratio = statistics.median(results[200]) / base
    fast_ratio = _fast(results[200]) / best_base
    print(f"goal: 200-node frame <= 1.5x the 20-node frame: median {ratio:.2f}x, fast {fast_ratio:.2f}x, "
          f"{'met' if max(ratio, fast_ratio) <= 1.5 else 'NOT met'}")


def _fast(times: list[float]) -> float:
    """Mean of the fastest tenth of the frames."""
    t = sorted(times)
    k = max(1, len(t) // 10)
    return statistics.fmean(t[:k])


if __name__ == "__main__":
    main()
