"""Benchmark: compile time from a graph document to GLSL (not a test; prints, asserts nothing).

Two figures, measured side by side in one run: a generated graph of 1000
nodes and 100 passes (a 3D pass, then a chain of 99 2D passes, each with a
composed output of nested functions, uniforms and constants), and the
thesis tutorial ``examples/shadow_mapping.json``. Goals: under 100 ms and
under 5 ms. Headless: no OpenGL.

Then 10 000 and 100 000 loose nodes (linked to nothing) through the
document checks and the whole compile; shapes that once cost time
growing with the square of their size: 1 000 blur macros in a chain (macro
expansion), 1 000 passes blending onto one texture (scheduling) and a
10 000-node chain read from its file (loading), the same chain written as
its file's text (what every save and the editor's autosave copy write),
a chain of 20 000 links made one ``Document.add_link`` at a time (the
duplicate test); and last how compile time
grows: the generated graph at 1 000, 10 000 and 100 000 nodes, each
compiled with new code every run, and the growth factor per tenfold size
(goal: at most 12x, and under 10 s for 100 000 nodes). These figures give
wall and CPU time (on a shared machine the wall clock counts other jobs
too). A figure of which one run takes more than 60 s of CPU time is
reported as not finished, and larger sizes are not tried, so the figures of
an older, slower version can be printed too: run this file with that
version first on ``PYTHONPATH``.

The compile path caches what it reads from a piece of GLSL by the code
itself (a function's signature, the words it uses, its layout), as an
editor recompiling after each edit benefits from. So the big graph is also
timed with new code in every run (each function renamed), where none of
those caches can help: the first compile of a graph never seen before.

Run with ``python -m benchmarks compile`` (or ``python -m benchmarks.compile``);
``python benchmarks/compile.py growth`` prints only how compile time grows.
"""

from __future__ import annotations

import gc
import signal
import statistics
import sys
import tempfile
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
from nodegraph.fileformat import dumps, load, save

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
    # The chain's textures would need about 1.7 MiB each at render: far past the default memory
    # budget at 10^4 passes. This benchmark times the compile, so it raises the budget.
    doc.settings["memory_budget_mb"] = 1_000_000

    def add(nid, typ, params=None):
        doc.add_node(Node(nid, typ, params or {}))

    seen: set[Link] = set()

    def link(a, b):
        # Appended here rather than by Document.add_link: its duplicate test scanned every link
        # so far in versions before the document's link index, and this file times them too.
        k = Link.parse(a, b)
        if k in seen or k.src not in doc.nodes or k.dst not in doc.nodes:
            raise ValueError(f"benchmark graph: bad link {k}")
        seen.add(k)
        doc.links.append(k)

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


def loose_graph(loose: int) -> Document:
    """A one-pass effect and ``loose`` more nodes linked to nothing (uniforms, constants, textures,
    functions and cameras in turn), ``loose + 5`` nodes in all."""
    doc = Document("loose", "benchmark graph: one 2D pass and many nodes linked to nothing")
    for nid, typ, params in [("p", "pass2d", {}), ("o", "output", {}), ("t", "texture", {}), ("screen", "screen", {}),
                             ("f", "function", {"code": "vec4 f() { return vec4(1.0); }"})]:
        doc.add_node(Node(nid, typ, params))
    for a, b in [("p.outputs", "o.pass"), ("o.target", "t.write"), ("t.read", "screen.image"), ("f.result", "o.value")]:
        doc.add_link(Link.parse(a, b))
    kinds = [("uniform", {"type": "float", "value": 0.5}), ("constant", {"type": "vec3", "value": [1, 2, 3]}),
             ("texture", {}), ("function", {"code": "float g(float x) { return x; }"}), ("camera", {})]
    for i in range(loose):
        typ, params = kinds[i % len(kinds)]
        doc.add_node(Node(f"n{i}", typ, dict(params), (float(i), 0.0)))
    return doc


def blur_chain(blurs: int) -> Document:
    """A 2D pass whose texture goes through ``blurs`` blur macros in a row to the screen."""
    doc = Document("blurs", "benchmark graph: a chain of blur macros")
    for nid, typ, params in [("p", "pass2d", {}), ("o", "output", {}), ("t", "texture", {}), ("screen", "screen", {}),
                             ("f", "function", {"code": "vec4 f() { return vec4(1.0); }"})]:
        doc.add_node(Node(nid, typ, params))
    refs = [("p.outputs", "o.pass"), ("o.target", "t.write"), ("f.result", "o.value")]
    previous = "t"
    for i in range(blurs):
        doc.add_node(Node(f"blur{i}", "blur", {"radius": 2}))
        refs.append((f"{previous}.read", f"blur{i}.image"))
        previous = f"blur{i}"
    refs.append((f"{previous}.read", "screen.image"))
    doc.links = [Link.parse(a, b) for a, b in refs]  # all different: no duplicate test needed
    return doc


def blending_graph(lights: int) -> Document:
    """A pass that fills texture 'accum', ``lights`` passes adding onto it, and one pass reading it for the screen."""
    doc = Document("blending", "benchmark graph: many passes blending onto one texture")
    for nid, typ, params in [("fill", "function", {"code": "vec4 fill() { return vec4(0.1); }"}),
                             ("tone_fn", "function", {"code": "vec4 tone(sampler2D s) { return texture(s, vec2(0.5)); }"}),
                             ("accum", "texture", {}), ("final", "texture", {}), ("screen", "screen", {}),
                             ("tone", "pass2d", {}), ("tone_out", "output", {})]:
        doc.add_node(Node(nid, typ, params))
    refs = [("tone.outputs", "tone_out.pass"), ("tone_out.target", "final.write"), ("accum.read", "tone_fn.s"),
            ("tone_fn.result", "tone_out.value"), ("final.read", "screen.image")]
    for pid in ["base", *(f"light{i}" for i in range(lights))]:
        doc.add_node(Node(pid, "pass2d"))
        doc.add_node(Node(f"{pid}_out", "output", {} if pid == "base" else {"blend": {"src": "one", "dst": "one"}}))
        refs += [(f"{pid}.outputs", f"{pid}_out.pass"), (f"{pid}_out.target", "accum.write"),
                 ("fill.result", f"{pid}_out.value")]
    doc.links = [Link.parse(a, b) for a, b in refs]
    return doc


def unlinked_chain(links: int) -> Document:
    """``links + 1`` function nodes, none linked yet: :func:`link_chain` links them in a row."""
    doc = Document("linking", "benchmark graph: a chain linked one edit at a time")
    for i in range(links + 1):
        doc.add_node(Node(f"f{i}", "function", {"code": "vec4 f(vec4 c) { return c; }"}))
    return doc


def link_chain(doc: Document) -> Document:
    """Link the nodes of :func:`unlinked_chain` in a row through ``Document.add_link``, as edits do."""
    for i in range(1, len(doc.nodes)):
        doc.add_link(Link(f"f{i - 1}", "result", f"f{i}", "c"))
    return doc


#: CPU seconds one run may take before that figure (and those of larger sizes) is given up
SCALE_LIMIT_S = 60.0


class _TooSlow(Exception):
    pass


def _limited(fn, limit_s: float):
    """``fn()``, or raise _TooSlow once it has used ``limit_s`` seconds of CPU time.

    CPU time rather than wall time: on a shared machine the wall clock also
    counts the other jobs' turns.
    """
    def stop(signum, frame):
        raise _TooSlow

    previous = signal.signal(signal.SIGPROF, stop)
    signal.setitimer(signal.ITIMER_PROF, limit_s)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, previous)


def _seconds(make, run, repeat: int) -> tuple[float, float] | None:
    """Median (wall, CPU) seconds of ``run(make(k))`` for k in range(repeat), each subject made untimed;
    None when a run passes :data:`SCALE_LIMIT_S`."""
    walls, cpus = [], []
    for k in range(repeat):
        subject = make(k)
        gc.collect()  # the last run's garbage is not this run's cost
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            _limited(lambda: run(subject), SCALE_LIMIT_S)
        except _TooSlow:
            return None
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
        del subject
    return statistics.median(walls), statistics.median(cpus)


def _figure(found: tuple[float, float] | None) -> str:
    if found is None:
        return f"did not finish in {SCALE_LIMIT_S:g} s of CPU time"
    return f"{found[0]:8.3f} s wall, {found[1]:8.3f} s CPU"


def _growth(sizes, found) -> list[str]:
    """Each figure's line tail: how many times the previous size's it is, in wall and CPU time."""
    tails = [""]
    for i in range(1, len(sizes)):
        prev, now = found[i - 1], found[i]
        tails.append("" if prev is None or now is None else
                     f"  ({now[0] / prev[0]:.1f}x wall, {now[1] / prev[1]:.1f}x CPU "
                     f"for {sizes[i] // sizes[i - 1]}x the nodes)")
    return tails


def scaling(sizes=(1_000, 10_000, 100_000), repeats=(7, 5, 3), loose=(10_000, 100_000)) -> None:
    """Print the loose-node figures, the shapes that once grew quadratically, and :func:`growth`
    (last: its biggest graph leaves the most behind)."""
    print("loose nodes (a one-pass effect and nodes linked to nothing), medians of 3 runs:")
    for name, fn in (("checks (check_document)", check_document), ("whole compile (compile_document)", compile_document)):
        figures = []
        for n in loose:
            graph = loose_graph(n)  # the same graph every run: its two pieces of code are read once anyway
            figures.append(None if figures and figures[-1] is None else _seconds(lambda k: graph, fn, 3))
            del graph
        print(f"  {name}:")
        for n, figure, tail in zip(loose, figures, _growth(list(loose), figures)):
            print(f"    {n:>7} nodes: {_figure(figure)}{tail}")
    print("shapes once quadratic, medians of 3 runs:")
    with tempfile.TemporaryDirectory() as tmp:
        chain_doc = big_graph(1000)
        chain_file = save(chain_doc, Path(tmp) / "chain.json")
        for name, make, fn in (("1000 blur macros in a chain, macro expansion", lambda k: blur_chain(1000), expand_macros),
                               ("1000 passes blending onto one texture, scheduling", lambda k: blending_graph(1000),
                                schedule),
                               ("a 10000-node chain, loading its file", lambda k: chain_file, load),
                               ("a 10000-node chain, its file's text (fileformat.dumps)", lambda k: chain_doc, dumps),
                               ("a 20000-link chain built through Document.add_link", lambda k: unlinked_chain(20_000),
                                link_chain)):
            print(f"  {name}: {_figure(_seconds(make, fn, 3)).strip()}")
    growth(sizes, repeats)


def growth(sizes=(1_000, 10_000, 100_000), repeats=(7, 5, 3)) -> None:
    """Print how compile time grows with the size of the generated chain, new code every run.

    Alone, ``python benchmarks/compile.py growth``, it also times older
    versions put first on ``PYTHONPATH`` whose loader refuses a setting that
    the shapes above save (``memory_budget_mb`` is newer than some of them):
    it asks only for ``compile_document``.
    """
    print(f"scaling: the generated chain, 10 nodes a pass, new code every run "
          f"(medians of {'/'.join(map(str, repeats))} runs):")
    found: list[tuple[float, float] | None] = []
    for n, repeat in zip(sizes, repeats):
        gave_up = bool(found) and found[-1] is None
        found.append(None if gave_up else _seconds(lambda k, n=n: big_graph(n // 10, tag=f"scale{k}_"),
                                                   compile_document, repeat))
    for n, figure, tail in zip(sizes, found, _growth(sizes, found)):
        print(f"  {n:>7} nodes, {n // 10:>6} passes: {_figure(figure)}{tail}")
    print("  goal: at most 12x per 10x the nodes; 100000 nodes under 10 s")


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
    del big, expanded, sched, effect, found, phases
    scaling()


if __name__ == "__main__":
    if sys.argv[1:] == ["growth"]:
        growth()
    else:
        main()
