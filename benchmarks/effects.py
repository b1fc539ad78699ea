"""Benchmark: GPU time per pass of every catalogue example (not a test; prints, asserts nothing).

Each example graph is compiled, built once by the renderer with profiling on
(what ``passgraph render --profile`` prints), drawn for a few warm-up frames
(Mesa llvmpipe compiles shaders on their first draw) and then for ``FRAMES``
measured frames. The table gives, per pass, the median at 800x600 and at
1920x1080 of the two figures the renderer's profiling records
(:class:`renderer.timing.PassTiming`):

* **query**: the timer query around the pass (``query_ms``);
* **finished**: the wall time from the start of the pass until the GL has
  finished it (``finished_ms``: profiling waits for the GL before each pass
  and before its query closes). On llvmpipe the "GPU" is the CPU and its
  timer query covers only part of a pass's rasterisation; this column is
  the cost the frame really pays for the pass, and what the renderer
  reports as GPU ms there.

Run with ``python -m benchmarks effects`` (every example) or
``python -m benchmarks.effects [NAME ...]`` (only the examples named: the
benchmark runner takes benchmark names, not example names). The figures are
in docs/performance.md, section "Effects".
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

from nodegraph.compiler import compile_file

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES_DIR = ROOT / "examples"
SIZES = ((800, 600), (1920, 1080))
WARMUP = 2
FRAMES = 7

# The catalogue's examples, in the order of the effect catalogue.
EXAMPLES: list[str] = [
    "phong", "shadow_mapping", "shadow_pcf", "shadow_vsm", "ssao", "hbao", "glow", "bloom",
    "fxaa", "mlaa", "msaa", "ssaa", "dof", "deferred", "zprepass", "toon", "oren_nayar", "cook_torrance",
]

Row = tuple[str, float | None, float | None]   # pass, query ms, finished ms


def measure(ctx, name: str, size: tuple[int, int], frames: int = FRAMES, warmup: int = WARMUP) -> list[Row]:
    """Median query and finished milliseconds of each pass of example ``name`` at ``size``, in pass order."""
    from renderer.effect_renderer import EffectRenderer

    path = EXAMPLES_DIR / f"{name}.json"
    effect = compile_file(path).effect
    r = EffectRenderer(ctx, effect, size=size, base_dir=path.parent, profile=True)
    query: dict[str, list[float]] = {}
    finished: dict[str, list[float]] = {}
    order: list[str] = []
    try:
        r.build()
        for k in range(warmup + frames):
            r.frame(k / 60.0)
            if k < warmup:
                continue
            for t in r.timings:
                if t.name not in query:
                    query[t.name], finished[t.name] = [], []
                    order.append(t.name)
                if t.query_ms is not None:         # the renderer drops queries that never ran
                    query[t.name].append(t.query_ms)
                finished[t.name].append(t.finished_ms)
    finally:
        r.release()
    return [(p, _median(query[p]), _median(finished[p])) for p in order]


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _cell(ms: float | None) -> str:
    return "n/a" if ms is None else f"{ms:.1f}"


def table(results: dict[str, dict[tuple[int, int], list[Row]]]) -> str:
    """A Markdown table: example, pass, query and finished ms per size; a total row per example."""
    heads = [f"{w}x{h} {kind}" for w, h in SIZES for kind in ("query", "finished")]
    lines = ["| example | pass | " + " | ".join(heads) + " |", "|---|---|" + "---:|" * len(heads)]
    for name, by_size in results.items():
        rows = {s: {p: (q, f) for p, q, f in by_size[s]} for s in SIZES}
        for p, _, _ in by_size[SIZES[0]]:
            cells = [_cell(rows[s].get(p, (None, None))[i]) for s in SIZES for i in (0, 1)]
            lines.append(f"| {name} | {p} | " + " | ".join(cells) + " |")
        totals = [_cell(sum(v[i] for v in rows[s].values() if v[i] is not None)) for s in SIZES for i in (0, 1)]
        lines.append(f"| **{name}** | **total** | " + " | ".join(f"**{t}**" for t in totals) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Measure the examples named in ``argv`` (all of them by default) and print the table."""
    from renderer.context import create_headless, release

    names = list(argv) if argv else list(EXAMPLES)
    ctx = create_headless()
    try:
        print(f"renderer: {ctx.info.get('GL_RENDERER', '?')}; milliseconds, median of {FRAMES} frames "
              f"after {WARMUP} warm-up frames")
        results = {}
        for name in names:
            results[name] = {size: measure(ctx, name, size) for size in SIZES}
            print(f"  measured {name}", file=sys.stderr)
        print(table(results))
    finally:
        release(ctx)


if __name__ == "__main__":
    main(sys.argv[1:])
