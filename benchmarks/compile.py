"""Benchmark: compile time from a graph document to GLSL (not a test; prints, asserts nothing).

Two figures, measured side by side in one run: a generated graph of 1000
nodes and 100 passes (a 3D pass, then a chain of 99 2D passes, each with a
composed output of nested functions, uniforms and constants), and the
thesis tutorial ``examples/shadow_mapping.json``. Goals: under 100 ms and
under 5 ms. Headless: no OpenGL.

The compile path caches what it reads from a piece of GLSL by the code
itself (a function's signature, the words it uses, its layout), as an
editor recompiling after each edit benefits from. So the big graph is also
timed with new code in every run (each function renamed), where none of
those caches can help: the first compile of a graph never seen before.

Run with ``python -m benchmarks compile`` (or ``python -m benchmarks.compile``).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from codegen.glsl import generate_effect
from codegen.validate import validate_effect
from nodegraph.checks import check_document
from nodegraph.compiler import compile_document
from nodegraph.expand import expand_macros
from nodegraph.lower import lower
from nodegraph.schedule import schedule
from nodegraph.document import Document, Link, Node
from nodegraph.fileformat import load

ROOT = Path(__file__).resolve().parents[1]

_F_SAMPLE = "vec4 {name}(sampler2D src, vec2 uv) {{ return texture(src, uv); }}"
_F_SCALE = "vec4 {name}(vec4 c, float k) {{ return c * k; }}"
_F_TINT = "vec4 {name}(vec4 c, vec3 t) {{ return vec4(c.rgb * t, c.a); }}"
_F_MIX = "vec4 {name}(vec4 a, vec4 b, float t) {{ return mix(a, b, t); }}"


def big_graph(passes: int = 100, tag: str = "") -> Document:
    """A graph of exactly ``10 * passes`` nodes and ``passes`` live passes.

    ``tag`` starts the name of every 2D pass's functions (node ids stay), so
    each tag gives GLSL code that no cache has seen.
    """
    doc = Document("generated", "benchmark graph: one 3D pass, then a chain of 2D passes")

    def add(nid, typ, params=None):
        doc.add_node(Node(nid, typ, params or {}))

    def link(a, b):
        doc.add_link(Link.parse(a, b))

    # the 3D unit: 10 nodes with the screen
    add("scene", "scene")
    add("light", "light")
    add("cam", "camera")
    add("p0", "pass3d", {"lights": 1, "attributes": ["position", "normal"]})
    add("shade0", "function", {"code": "vec3 shade0(vec3 k) { return k * max(dot(normal, "
                                        "normalize(lights[0].position - position)), 0.0); }"})
    add("albedo0", "uniform", {"type": "vec3", "value": [0.8, 0.7, 0.6]})
    add("o0", "output")
    add("t0", "texture")
    add("gain0", "uniform", {"type": "float", "value": 1.0})  # listed by the pass, used by no code
    add("screen", "screen")
    for a, b in [("light.light", "scene.lights"), ("scene.scene", "p0.scene"), ("cam.camera", "p0.camera"),
                 ("albedo0.value", "shade0.k"), ("shade0.result", "o0.value"), ("p0.outputs", "o0.pass"),
                 ("o0.target", "t0.write"), ("gain0.value", "p0.uniforms")]:
        link(a, b)

    # 2D units of 10 nodes: pass, output, texture, 4 functions, 2 uniforms, 1 constant
    for i in range(1, passes):
        prev = f"t{i - 1}"
        add(f"p{i}", "pass2d")
        add(f"o{i}", "output")
        add(f"t{i}", "texture", {"size": {"scale": 0.5}} if i % 10 == 0 else {})
        add(f"sample{i}", "function", {"code": _F_SAMPLE.format(name=f"{tag}sample{i}"),
                                       "defaults": {"uv": "texcoord"}})
        add(f"scale{i}", "function", {"code": _F_SCALE.format(name=f"{tag}scale{i}")})
        add(f"tint{i}", "function", {"code": _F_TINT.format(name=f"{tag}tint{i}")})
        add(f"mix{i}", "function", {"code": _F_MIX.format(name=f"{tag}mix{i}")})
        add(f"k{i}", "uniform", {"type": "float", "value": 0.9, "ui_range": [0, 1]})
        add(f"tcol{i}", "uniform", {"type": "vec3", "value": [1.0, 0.95, 0.9]})
        add(f"w{i}", "constant", {"type": "float", "value": 0.5})
        for a, b in [
            (f"{prev}.read", f"sample{i}.src"),
            (f"sample{i}.result", f"scale{i}.c"), (f"k{i}.value", f"scale{i}.k"),
            (f"sample{i}.result", f"tint{i}.c"), (f"tcol{i}.value", f"tint{i}.t"),
            (f"scale{i}.result", f"mix{i}.a"), (f"tint{i}.result", f"mix{i}.b"), (f"w{i}.value", f"mix{i}.t"),
            (f"mix{i}.result", f"o{i}.value"), (f"p{i}.outputs", f"o{i}.pass"), (f"o{i}.target", f"t{i}.write"),
        ]:
            link(a, b)
    link(f"t{passes - 1}.read", "screen.image")
    return doc


def _time(fn, repeat: int) -> tuple[float, float]:
    """(median, best) wall time of ``fn()`` in milliseconds over ``repeat`` runs, after one warm-up."""
    fn()
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        runs.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(runs), min(runs)


def _time_fresh(repeat: int) -> tuple[float, float]:
    """(median, best) ms of compiling the big graph with new GLSL code in each run."""
    runs = []
    for k in range(repeat):
        doc = big_graph(tag=f"run{k}_")  # built untimed, one at a time: many graphs alive would slow the collector
        start = time.perf_counter()
        compile_document(doc)
        runs.append((time.perf_counter() - start) * 1000.0)
        del doc
    return statistics.median(runs), min(runs)


def main() -> None:
    """Print the compile times of the generated graph and of the tutorial, with their goals."""
    big = big_graph()
    start = time.perf_counter()
    result = compile_document(big)
    first = (time.perf_counter() - start) * 1000.0
    tutorial = load(ROOT / "examples" / "shadow_mapping.json")
    lines = sum(s.vertex.text.count("\n") + s.fragment.text.count("\n") for s in result.sources)
    print(f"generated graph: {len(big.nodes)} nodes, {len(big.links)} links, {len(result.sources)} passes, "
          f"{lines} lines of GLSL")
    big_med, big_best = _time(lambda: compile_document(big), 15)
    fresh_med, fresh_best = _time_fresh(15)
    tut_med, tut_best = _time(lambda: compile_document(tutorial), 200)
    print(f"compile 1000-node/100-pass graph: median {big_med:.1f} ms, best {big_best:.1f} ms (goal < 100 ms)")
    print(f"  the same, new code each run:    median {fresh_med:.1f} ms, best {fresh_best:.1f} ms "
          f"(the first compile of this process: {first:.1f} ms)")
    print(f"compile shadow-mapping tutorial:  median {tut_med:.2f} ms, best {tut_best:.2f} ms (goal < 5 ms)")
    print(f"ratio big / tutorial (medians): {big_med / tut_med:.1f}")
    expanded = expand_macros(big)
    sched = schedule(expanded)
    effect = lower(expanded, sched)
    found = validate_effect(effect)
    phases = [
        ("check", lambda: check_document(big)),
        ("expand", lambda: expand_macros(big)),
        ("schedule", lambda: schedule(expanded)),
        ("lower", lambda: lower(expanded, sched)),
        ("validate", lambda: validate_effect(effect)),
        ("generate", lambda: generate_effect(effect, diagnostics=found)),  # as the compiler calls it
    ]
    parts = ", ".join(f"{name} {_time(fn, 9)[0]:.1f}" for name, fn in phases)
    print(f"big graph by phase, median ms: {parts}")


if __name__ == "__main__":
    main()
