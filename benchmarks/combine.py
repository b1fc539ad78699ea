"""Benchmark: combining effects, the thesis's Tables 6.3 and 6.4 (not a test; prints, asserts nothing).

Ten synthetic effects of five passes each (1-2 inputs, 1-2 outputs, 2
varyings, 2 uniforms, 2 functions per pass, seeded random mergeability), as
in the thesis's measurement. Effects 0..4 are activated in order and then
deactivated in reverse, with a cache of 5 combinations (Table 6.3) and with
none (Table 6.4); each row prints the time, cache result, merged effects
(SE), merged passes (SP), active effects (AE) and active passes (AP) beside
the thesis's row. Time is split into merging and GLSL generation; the GL
build is a hook (``gl_build``) the renderer side fills in: it is called as
``gl_build(effect, sources)`` after generation and its time gets a column.

The build hook regenerates only the passes a combination created
(:class:`codegen.library.PassCache`), as the thesis compiles only new passes.

Goals: a cached toggle under 50 µs; combining two 5-pass effects without
the GL build under 1 ms. Headless: no OpenGL.

Run with ``python -m benchmarks combine``.
"""

from __future__ import annotations

import gc
import random
import statistics
import time
from collections.abc import Callable

from codegen.combine import combine_effects
from codegen.glsl import generate_effect, generate_pass
from codegen.ir import (
    SEMANTICS,
    CameraSpec,
    Effect,
    FunctionSpec,
    InputSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)
from codegen.library import EffectLibrary, PassCache

#: The GL build the renderer side adds: ``gl_build(effect, sources) -> object``
#: (None: not measured). ``main(gl_build=...)`` takes one too.
GL_BUILD: Callable | None = None

# The thesis's rows (Intel i7-2630QM, GeForce GT 525M; time includes GLSL
# compile, link and framebuffer creation): id, action, cache, seconds, SE, SP, AE, AP.
TABLE_6_3 = [
    (0, "activate", "n/a", 3.0788e-6, 0, 0, 1, 5),
    (1, "activate", "miss", 6.1536e-3, 1, 4, 2, 6),
    (2, "activate", "partial", 3.6213e-3, 1, 3, 3, 8),
    (3, "activate", "partial", 4.0847e-3, 1, 3, 4, 10),
    (4, "activate", "partial", 2.8680e-3, 1, 3, 5, 12),
    (4, "deactivate", "hit", 2.0526e-6, 0, 0, 4, 10),
    (3, "deactivate", "hit", 2.0526e-6, 0, 0, 3, 8),
    (2, "deactivate", "hit", 1.5394e-6, 0, 0, 2, 6),
    (1, "deactivate", "n/a", 1.0263e-6, 0, 0, 1, 5),
    (0, "deactivate", "n/a", 513e-9, 0, 0, 0, 0),
]
TABLE_6_4 = [
    (0, "activate", "n/a", 513e-9, 0, 0, 1, 5),
    (1, "activate", "miss", 6.9059e-3, 1, 4, 2, 6),
    (2, "activate", "miss", 9.6913e-3, 2, 7, 3, 8),
    (3, "activate", "miss", 13.9006e-3, 3, 10, 4, 10),
    (4, "activate", "miss", 17.0411e-3, 4, 13, 5, 12),
    (4, "deactivate", "miss", 15.0501e-3, 3, 10, 4, 10),
    (3, "deactivate", "miss", 10.3989e-3, 2, 7, 3, 8),
    (2, "deactivate", "miss", 5.2464e-3, 1, 4, 2, 6),
    (1, "deactivate", "n/a", 9.2367e-6, 0, 0, 1, 5),
    (0, "deactivate", "n/a", 513e-9, 0, 0, 0, 0),
]

CLASSES = ("float", "vec2", "vec3")


def synthetic_effects(n: int = 10, passes: int = 5, seed: int = 2014,
                      weights: tuple[int, int, int] = (7, 2, 1)) -> list[Effect]:
    """``n`` effects like the thesis's: each pass has 1-2 inputs, 1-2 outputs,
    2 varyings, 2 uniforms and 2 functions; its semantics and a shared
    uniform's type (which decides what it can merge with) are drawn at random."""
    rng = random.Random(seed)
    effects = []
    for e in range(n):
        plan = sorted((rng.choice(SEMANTICS) for _ in range(passes)), key=SEMANTICS.index)
        prev: list[TextureSpec] = []
        ps = []
        for j, sem in enumerate(plan):
            cls = rng.choices(CLASSES, weights=weights)[0]
            n_in, n_out = rng.randint(1, 2), rng.randint(1, 2)
            images = [TextureSpec(f"e{e}_img{m}", image=f"/images/e{e}_{m}.png") for m in range(2)]
            reads = (prev + images)[:n_in]
            outs = [TextureSpec(f"e{e}p{j}o{m}") for m in range(n_out)]
            tag = f"e{e}p{j}"
            three_d = sem != "post"
            ps.append(Pass(
                name=f"p{j}", kind="3d" if three_d else "2d", semantics=sem,
                state=RenderState() if three_d else RenderState(cull="none", depth_test=False, depth_write=False),
                camera=CameraSpec(f"cam{e}") if three_d else None,
                scene=SceneSpec(f"scene{e}", models=(ModelSpec("builtin:default"),)) if three_d else None,
                attributes=("normal",) if three_d else (),
                inputs=tuple(InputSpec(t) for t in reads),
                outputs=tuple(OutputSpec(t, f"{t.name} = vec4({tag}f0() + {tag}f1() + {tag}v1.y + "
                                            f"texture({reads[0].name}, vec2(0.5)).r);") for t in outs),
                uniforms=(UniformSpec("k", cls), UniformSpec(f"{tag}u", "float")),
                varyings=tuple(VaryingSpec(f"{tag}v{m}", "vec3", f"vec3 tout_{tag}v{m}() {{ return vec3({m}.0); }}")
                               for m in range(2)),
                functions=tuple(FunctionSpec(f"{tag}f{m}", f"float {tag}f{m}() {{ return dot(k, k) + {tag}u; }}",
                                             "float") for m in range(2)),
                origin=f"{tag}_node"))
            prev = outs
        effects.append(Effect(f"fx{e}", tuple(ps), screen=prev[0].name))
    return effects


class _Builder:
    """The library's build hook: GLSL for the new passes, then the GL hook; keeps the split."""

    def __init__(self, target: str = "330", gl_build: Callable | None = None):
        self.target = target
        self.gl_build = gl_build
        self.glsl = PassCache()
        self.last = (0.0, 0.0)

    def __call__(self, effect: Effect):
        t0 = time.perf_counter()
        sources = [self.glsl.get(p, lambda p: generate_pass(p, self.target)) for p in effect.passes]
        t1 = time.perf_counter()
        built = self.gl_build(effect, sources) if self.gl_build is not None else None
        t2 = time.perf_counter()
        self.last = (t1 - t0, t2 - t1)
        return sources, built


def run_table(effects: list[Effect], cache_size: int, ids: range, gl_build=None) -> list[dict]:
    """One run: activate ``ids`` in order, deactivate in reverse; one dict per action."""
    builder = _Builder(gl_build=gl_build)
    lib = EffectLibrary(cache_size=cache_size, build=builder)
    for i, e in enumerate(effects):
        lib.add(i, e)
    rows = []
    actions = [("activate", i) for i in ids] + [("deactivate", i) for i in reversed(ids)]
    gc.disable()
    try:
        for kind, i in actions:
            builder.last = (0.0, 0.0)
            getattr(lib, kind)(i)
            a = lib.last_action
            rows.append(dict(id=i, action=kind, cache=a.cache, total=a.total_s, merge=a.combine_s,
                             glsl=builder.last[0], gl=builder.last[1], se=a.merged_effects,
                             sp=a.merged_passes, ae=a.active_effects, ap=a.active_passes))
    finally:
        gc.enable()
    return rows


def best_rows(runs: list[list[dict]]) -> list[dict]:
    """Each row's times from its fastest run: other processes only ever add time
    (the advice of Python's timeit), and every run does the same work."""
    out = []
    for rows in zip(*runs):
        best = min(rows, key=lambda r: r["total"])
        out.append(dict(best))
    return out


def fmt_time(s: float) -> str:
    if s == 0:
        return "-"
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    return f"{s * 1e3:.2f} ms"


def print_table(title: str, rows: list[dict], thesis: list[tuple], gl: bool) -> None:
    print(title)
    print(f"{'id':>2} {'action':<10} {'cache':<7} {'time':>9} {'merge':>9} {'GLSL':>9} {'GL':>9} "
          f"{'SE':>2} {'SP':>2} {'AE':>2} {'AP':>2}   | thesis: {'cache':<7} {'time':>9} SE SP AE AP")
    for r, t in zip(rows, thesis):
        print(f"{r['id']:>2} {r['action']:<10} {r['cache']:<7} {fmt_time(r['total']):>9} {fmt_time(r['merge']):>9} "
              f"{fmt_time(r['glsl']):>9} {fmt_time(r['gl']) if gl else 'hook':>9} "
              f"{r['se']:>2} {r['sp']:>2} {r['ae']:>2} {r['ap']:>2}   |         {t[2]:<7} {fmt_time(t[3]):>9} "
              f"{t[4]:>2} {t[5]:>2} {t[6]:>2} {t[7]:>2}")


def time_pair(a: Effect, b: Effect, repeat: int = 300) -> tuple[float, float]:
    """Best seconds to combine two effects, and to generate the GLSL of every pass of the result."""
    for _ in range(20):
        combine_effects([a, b])
    merge_t, gen_t = [], []
    gc.disable()
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            combined, _ = combine_effects([a, b])
            t1 = time.perf_counter()
            generate_effect(combined)
            t2 = time.perf_counter()
            merge_t.append(t1 - t0)
            gen_t.append(t2 - t1)
    finally:
        gc.enable()
    return min(merge_t), min(gen_t)


def time_cached_toggle(effects: list[Effect], repeat: int = 2000) -> float:
    """Median seconds of one deactivate or activate that is a full cache hit."""
    lib = EffectLibrary(cache_size=5)
    for i, e in enumerate(effects[:3]):
        lib.add(i, e)
        lib.activate(i)
    lib.deactivate(2)
    lib.activate(2)   # both {0,1} and {0,1,2} are cached now
    times = []
    gc.disable()
    try:
        for _ in range(repeat):
            for call in (lib.deactivate, lib.activate):
                t0 = time.perf_counter()
                call(2)
                times.append(time.perf_counter() - t0)
    finally:
        gc.enable()
    assert all(a.cache == "hit" for a in list(lib.history)[-10:]), "the toggle must hit the cache"
    return statistics.median(times)


def main(gl_build: Callable | None = None, repeat: int = 25) -> dict:
    """Print Tables 6.3 and 6.4 beside the thesis's, and the two goals; return the figures."""
    gl_build = gl_build if gl_build is not None else GL_BUILD
    effects = synthetic_effects()
    ids = range(5)
    print(f"10 synthetic effects x 5 passes (seed 2014); each row is the best of {repeat} runs; "
          f"GL build: {'measured' if gl_build else 'not here (renderer hook)'}")
    figures = {}
    for title, cache, thesis in (("Table 6.3: activate 0..4, deactivate 4..0, cache of 5", 5, TABLE_6_3),
                                 ("Table 6.4: the same without a cache", 0, TABLE_6_4)):
        rows = best_rows([run_table(effects, cache, ids, gl_build) for _ in range(repeat)])
        print()
        print_table(title, rows, thesis, gl_build is not None)
        figures[cache] = rows
    pairs = [r for rows in figures.values() for r in rows if r["sp"]]
    per_pair = sum(r["merge"] + r["glsl"] + r["gl"] for r in pairs) / sum(r["sp"] for r in pairs)
    merge_s, gen_s = time_pair(effects[0], effects[1])
    toggle_s = time_cached_toggle(effects)
    print()
    print(f"per merged pair of passes (merge + GLSL{' + GL' if gl_build else ''}): {fmt_time(per_pair)}   "
          f"(thesis: about 1.4 ms with GL compile and link)")
    print(f"cached toggle (full hit, median of 4000): {fmt_time(toggle_s)}   goal < 50 µs: "
          f"{'met' if toggle_s < 50e-6 else 'NOT met'}   (thesis: 1.5-2.1 µs)")
    print(f"combining two 5-pass effects: merging {fmt_time(merge_s)}, GLSL of all "
          f"{len(combine_effects(effects[:2])[0].passes)} passes {fmt_time(gen_s)}, "
          f"together {fmt_time(merge_s + gen_s)}   goal < 1 ms: merging "
          f"{'met' if merge_s < 1e-3 else 'NOT met'}, with GLSL {'met' if merge_s + gen_s < 1e-3 else 'NOT met'}")
    figures.update(per_pair=per_pair, toggle=toggle_s, pair_merge=merge_s, pair_glsl=gen_s)
    return figures


if __name__ == "__main__":
    main()
