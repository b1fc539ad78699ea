"""The editor's cost: frame time against graph size, CPU use when idle, and edit-to-image latency.

``python -m benchmarks editor`` (or ``make bench``). Needs an X display; with
none it starts Xvfb itself. Three figures:

* **frame time** at 20, 200 and 500 nodes, side by side in one run. The goal:
  a frame with 200 nodes takes at most 1.5 times a frame with 20 nodes.
* **idle CPU**: CPU seconds per wall second of the whole editor process (Dear
  PyGui's GL threads and the preview worker's included) over 30 s with the
  tutorial (``examples/shadow_mapping.json``) open, the live preview on and
  the mouse still. Goal: at most 0.05.
* **edit to image**: from a GLSL edit of the tutorial's ``shading_fn`` (the
  inspector's own call, made while the editor idles) until the frame that
  shows the new preview image has been drawn. Goal: at most 300 ms on an
  idle machine.

The last two run twice, each in a fresh process: with the editor's frame
pacing (``nodegraph.editor.pacing``) and, for comparison, the loop the
editor had before it (a frame after a frame, 0.3 s build delay).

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
IDLE_SECONDS = float(os.environ.get("PASSGRAPH_BENCH_IDLE", 30.0))
EDITS = 5
OLD_BUILD_DELAY = 0.3   # the editor's build delay before it paced its frames
TUTORIAL = Path(__file__).resolve().parent.parent / "examples" / "shadow_mapping.json"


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


def start_display(size: tuple[int, int] = (1600, 1000)) -> subprocess.Popen | None:
    """Start Xvfb on a free display and point DISPLAY at it, unless there is a display already."""
    if os.environ.get("DISPLAY"):
        return None
    exe = shutil.which("Xvfb")
    if exe is None:
        raise SystemExit("no DISPLAY and no Xvfb: install xvfb or run under an X server")
    for num in range(140, 180):
        if not Path(f"/tmp/.X11-unix/X{num}").exists() and not Path(f"/tmp/.X{num}-lock").exists():
            break
    proc = subprocess.Popen([exe, f":{num}", "-screen", "0", f"{size[0]}x{size[1]}x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        if Path(f"/tmp/.X11-unix/X{num}").exists():
            break
        time.sleep(0.05)
    os.environ["DISPLAY"] = f":{num}"
    return proc


def stop_display(xvfb: subprocess.Popen) -> None:
    """Stop a display :func:`start_display` started."""
    # the next figure starts a display of its own: it must not find this one's name
    xvfb.terminate()
    xvfb.wait(timeout=10)
    os.environ.pop("DISPLAY", None)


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
    """Measure and print frame times at 20, 200 and 500 nodes, then idle CPU and edit latency."""
    frame_times()
    pacing_figures()


def frame_times() -> None:
    """Measure and print the editor's frame times at 20, 200 and 500 nodes."""
    import tempfile

    import dearpygui.dearpygui as dpg

    from nodegraph.editor.app import Editor

    xvfb = start_display()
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
            stop_display(xvfb)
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


def pacing_figures() -> None:
    """Idle CPU and edit-to-image latency, paced and unpaced, each in its own process."""
    import json
    import sys

    xvfb = start_display()
    try:
        runs = {}
        for mode in ("unpaced", "paced"):
            out = subprocess.run([sys.executable, "-m", "benchmarks.editor", "--pacing", mode],
                                 capture_output=True, text=True, timeout=300, check=False)
            line = [t for t in out.stdout.splitlines() if t.startswith("{")]
            if out.returncode != 0 or not line:
                raise SystemExit(f"the {mode} editor run failed:\n{out.stdout}\n{out.stderr}")
            runs[mode] = json.loads(line[-1])
    finally:
        if xvfb is not None:
            stop_display(xvfb)
    print(f"editor on {TUTORIAL.name}, live preview on, mouse still; {IDLE_SECONDS:.0f} s idle, {EDITS} edits")
    print(f"{'loop':<32}{'idle CPU s/s':>13}{'frames/s':>10}{'edit→image ms':>15}{'min':>6}"
          f"{'UI frames':>10}{'worker ms':>10}")
    names = {"unpaced": "before (a frame after a frame)", "paced": "paced"}
    for mode, r in runs.items():
        lat = r["latency_ms"]
        print(f"{names[mode]:<32}{r['cpu_per_s']:>13.3f}{r['fps']:>10.1f}{statistics.median(lat):>15.0f}"
              f"{min(lat):>6.0f}{statistics.median(r['frames_between']):>10.0f}"
              f"{statistics.median(r['worker_ms']):>10.0f}")
    print("edit→image: median of the edits; UI frames: drawn from the edit to the image (medians); "
          "worker ms: its build and the frame it rendered")
    paced = runs["paced"]
    print(f"goals: idle <= 0.05 CPU s/s: {paced['cpu_per_s']:.3f} "
          f"{'met' if paced['cpu_per_s'] <= 0.05 else 'NOT met'}; edit to image <= 300 ms: "
          f"{statistics.median(paced['latency_ms']):.0f} ms "
          f"{'met' if statistics.median(paced['latency_ms']) <= 300 else 'NOT met'}")


def _pacing_run(mode: str) -> dict:
    """One editor process: ``mode`` "paced" or "unpaced"; returns idle CPU and edit latencies."""
    import resource
    import tempfile

    import dearpygui.dearpygui as dpg

    from nodegraph.editor.app import BUILD_DELAY, Editor

    paced = mode == "paced"

    def cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime

    dpg.create_context()
    dpg.configure_app(manual_callback_management=True)
    dpg.create_viewport(title="passgraph benchmark", width=1560, height=940, x_pos=0, y_pos=0,
                        disable_close=True)
    with tempfile.TemporaryDirectory() as cfg:
        ed = Editor(TUTORIAL, config=Path(cfg), offer_recovery=False,
                    build_delay=BUILD_DELAY if paced else OLD_BUILD_DELAY)
        dpg.setup_dearpygui()
        dpg.show_viewport()
        frames = [0]
        drawn = [0.0]      # when the last frame was drawn
        result: dict = {}

        def script():
            """Runs between the loop's frames (``run_loop``'s ``until``): one yield per frame."""
            yield from wait_for(lambda: ed.preview.frames > 0, 60.0)
            if shutil.which("xdotool"):
                cx, cy = ed.canvas.view_centre()
                subprocess.run(["xdotool", "mousemove", str(int(cx)), str(int(cy))], check=False)
            yield from wait_for(lambda: False, 3.0)
            c0, f0, t0 = cpu(), frames[0], time.monotonic()
            yield from wait_for(lambda: False, IDLE_SECONDS)
            wall = time.monotonic() - t0
            result.update(cpu_per_s=(cpu() - c0) / wall, fps=(frames[0] - f0) / wall, latency_ms=[],
                          frames_between=[], worker_ms=[])
            code = ed.doc.nodes["shading_fn"].params["code"]
            for k in range(EDITS):
                yield from wait_for(lambda: False, 1.5)   # idle again: the edit finds the loop asleep
                shown = ed.preview.frames
                t_edit = time.monotonic()
                ed.set_param("shading_fn", "code", code.replace("0.1 * color", f"0.{k + 2} * color"),
                             from_inspector=True)
                if pacer is not None:
                    pacer.note_activity()   # what the edit's key press does to the paced loop
                # the step that takes the new image draws it (new images are taken before drawing)
                f_edit = frames[0]
                yield from wait_for(lambda: ed.preview.frames != shown, 20.0)
                result["latency_ms"].append((drawn[0] - t_edit) * 1000.0)
                # UI frames drawn from the edit to the image, and the worker's build plus its frame
                result["frames_between"].append(frames[0] - f_edit)
                result["worker_ms"].append(ed.last_result.seconds * 1000.0 + (ed.worker.frame_ms or 0.0))

        def wait_for(cond, seconds):
            end = time.monotonic() + seconds
            while not cond() and time.monotonic() < end:
                yield

        steps = script()

        def until() -> bool:
            return next(steps, True) is True

        step = ed.step

        def timed_step(n: int = 1) -> None:
            step(n)
            drawn[0] = time.monotonic()
            frames[0] += n

        ed.step = timed_step   # run_loop calls it: note when each frame was drawn

        if paced:
            from nodegraph.editor.pacing import FramePacer

            pacer = FramePacer()
            ed.run_loop(pacer, until)
        else:
            pacer = None
            while not until():      # the loop as it was: a frame after a frame
                timed_step()
        ed.shutdown()
    dpg.destroy_context()
    return result


def _fast(times: list[float]) -> float:
    """Mean of the fastest tenth of the frames."""
    t = sorted(times)
    k = max(1, len(t) // 10)
    return statistics.fmean(t[:k])


if __name__ == "__main__":
    import json
    import sys

    if len(sys.argv) == 3 and sys.argv[1] == "--pacing":
        print(json.dumps(_pacing_run(sys.argv[2])))
    else:
        main()
