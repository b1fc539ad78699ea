"""Benchmark: combining effects, the thesis's Tables 6.3 and 6.4 (not a test; prints, asserts nothing).

Ten synthetic effects of five passes each (1-2 inputs, 1-2 outputs, 2
varyings, 2 uniforms, 2 functions per pass, seeded random mergeability), as
in the thesis's measurement. Effects 0..4 are activated in order and then
deactivated in reverse, with a cache of 5 combinations (Table 6.3) and with
none (Table 6.4); each row prints the time, cache result, merged effects
(SE), merged passes (SP), active effects (AE) and active passes (AP) beside
the thesis's row. Time is split into merging, GLSL generation and the GL
build: :class:`GLBuild` is the ``gl_build`` hook, a real
:class:`renderer.effect_renderer.EffectRenderer` on a headless EGL context
(:class:`renderer.library.LibraryRenderer`): the library's build hook
compiles and links the programs of the passes a combination created, and
each switch rebuilds the renderer (textures, framebuffers, bindings) and
draws a first frame, waiting for the GPU to finish it.

The build hook regenerates only the passes a combination created
(:class:`codegen.library.PassCache`) and compiles only programs whose source
is new, as the thesis compiles only new passes. Mesa's on-disk shader cache
is turned off (``MESA_SHADER_CACHE_DISABLE``) before the context is made, so
every compile is real.

Then GPU time per frame, from timer queries (median of many frames, the
merged and the unmerged effect measured in alternating frames): each
combination merged against the same effects run one after another without
merging (every pass marked not mergeable, so the passes of each effect run
in sequence): the combination examples (spot lighting + shadow mapping, and
lamp glow on top) and the synthetic effects 0..4.

Goals: a cached toggle under 50 µs; combining two 5-pass effects without
the GL build under 1 ms; fewer GPU ms per frame merged than unmerged.

Run with ``python -m benchmarks combine`` (``main(gl=False)``: headless only).
"""

from __future__ import annotations

import gc
import os
import random
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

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
from codegen.targets import DEFAULT_TARGET

ROOT = Path(__file__).resolve().parents[1]

#: A GL build hook to use instead of :class:`GLBuild`: ``gl_build(effect, sources) -> object``
#: (``main(gl_build=...)`` takes one too).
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
                      weights: tuple[int, int, int] = (7, 2, 1), image_dir: str = "/images") -> list[Effect]:
    """``n`` effects like the thesis's: each pass has 1-2 inputs, 1-2 outputs,
    2 varyings, 2 uniforms and 2 functions; its semantics and a shared
    uniform's type (which decides what it can merge with) are drawn at random.

    Each effect may read two image files, ``{image_dir}/e{E}_{M}.png``
    (:func:`write_images` makes them for a GL run)."""
    rng = random.Random(seed)
    effects = []
    for e in range(n):
        plan = sorted((rng.choice(SEMANTICS) for _ in range(passes)), key=SEMANTICS.index)
        prev: list[TextureSpec] = []
        ps = []
        for j, sem in enumerate(plan):
            cls = rng.choices(CLASSES, weights=weights)[0]
            n_in, n_out = rng.randint(1, 2), rng.randint(1, 2)
            images = [TextureSpec(f"e{e}_img{m}", image=f"{image_dir}/e{e}_{m}.png") for m in range(2)]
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


def write_images(folder, n: int = 10) -> str:
    """The image files :func:`synthetic_effects` reads (4x4 grey PNGs); returns the folder."""
    from PIL import Image

    for e in range(n):
        for m in range(2):
            Image.new("RGBA", (4, 4), (40 * m + 20, 90, 160, 255)).save(Path(folder) / f"e{e}_{m}.png")
    return str(folder)


class GLBuild:
    """The GL part of the build: a real EffectRenderer on a headless EGL context.

    As the library's build hook (``gl_build(effect, sources)``) it compiles and
    links the programs of the passes whose source is new
    (:meth:`renderer.library.LibraryRenderer.build`); :meth:`release` is the
    release hook; :meth:`switch` rebuilds the renderer for the library's new
    current combination (textures, framebuffers, bindings) and draws a first
    frame, waiting for the GPU. One instance per run: its program cache starts
    empty.

    Parameters
    ----------
    ctx : moderngl.Context
    size : (int, int)
        The viewport.
    """

    name = "effect library"

    def __init__(self, ctx, size: tuple[int, int] = (800, 600)):
        from renderer.library import LibraryRenderer

        self.ctx = ctx
        self.lr = LibraryRenderer(ctx, size=size, cache_size=0, name=self.name)

    def __call__(self, effect: Effect, sources):
        return self.lr.build(effect, sources)

    def release(self, built) -> None:
        """The library's release hook: drop the programs built for a combination."""
        self.lr.release_built(built)

    def switch(self, built) -> tuple[float, float]:
        """Show ``built`` (None: nothing) and draw one frame; seconds (rebuild, first draw)."""
        t0 = time.perf_counter()
        self.lr.show(built)
        t1 = time.perf_counter()
        if built is not None:
            self.lr.frame(0.0)
            self.ctx.finish()
        return t1 - t0, time.perf_counter() - t1

    def close(self) -> None:
        """Release the renderer and everything it built."""
        self.lr.release()


class _Builder:
    """The library's build hook: GLSL for the new passes, then the GL hook; keeps the split."""

    def __init__(self, target: str = DEFAULT_TARGET, gl_build: Callable | None = None):
        self.target = target
        self.gl_build = gl_build
        # the renderer names the effect in every shader's header; generate the same text
        self.effect_name = getattr(gl_build, "name", "")
        self.glsl = PassCache()
        self.last = (0.0, 0.0)

    def __call__(self, effect: Effect):
        t0 = time.perf_counter()
        sources = [self.glsl.get(p, lambda p: generate_pass(p, self.target, self.effect_name))
                   for p in effect.passes]
        t1 = time.perf_counter()
        built = self.gl_build(effect, sources) if self.gl_build is not None else None
        t2 = time.perf_counter()
        self.last = (t1 - t0, t2 - t1)
        return sources, built


def run_table(effects: list[Effect], cache_size: int, ids: range, gl_build=None) -> list[dict]:
    """One run: activate ``ids`` in order, deactivate in reverse; one dict per action.

    ``gl_build`` is None (no GL), a plain ``gl_build(effect, sources)`` hook,
    or a :class:`GLBuild` (or anything with its ``release`` and ``switch``),
    whose switch after every action is timed too: the ``gl`` column is then
    compile and link in the build hook plus the renderer's rebuild, and
    ``draw`` the first frame, which ``total`` leaves out (the thesis's times
    end with the framebuffers).
    """
    builder = _Builder(gl_build=gl_build)
    release = getattr(gl_build, "release", None)
    switch = getattr(gl_build, "switch", None)
    lib = EffectLibrary(cache_size=cache_size, build=builder,
                        release=(lambda built: release(built[1])) if release is not None else None)
    for i, e in enumerate(effects):
        lib.add(i, e)
    if switch is not None:
        # an application whose renderer is running already: its scene is loaded
        spare = len(effects) - 1
        lib.activate(spare)
        switch(lib.current_built[1])
        lib.deactivate(spare)
        switch(None)
    rows = []
    actions = [("activate", i) for i in ids] + [("deactivate", i) for i in reversed(ids)]
    gc.disable()
    try:
        for kind, i in actions:
            builder.last = (0.0, 0.0)
            getattr(lib, kind)(i)
            a = lib.last_action
            rebuild = draw = 0.0
            if switch is not None:
                rebuild, draw = switch(lib.current_built[1] if lib.current_built is not None else None)
            # the thesis's time: merging, GLSL, compile, link and framebuffers; the first draw apart
            rows.append(dict(id=i, action=kind, cache=a.cache, total=a.total_s + rebuild, merge=a.combine_s,
                             glsl=builder.last[0], gl=builder.last[1] + rebuild, draw=draw,
                             se=a.merged_effects, sp=a.merged_passes, ae=a.active_effects, ap=a.active_passes))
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
    """Seconds in the unit that suits them (``"-"`` for none at all)."""
    if s == 0:
        return "-"
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    return f"{s * 1e3:.2f} ms"


def print_table(title: str, rows: list[dict], thesis: list[tuple], gl: bool) -> None:
    """Print the rows of one run beside the thesis's rows of the same table."""
    print(title)
    print(f"{'id':>2} {'action':<10} {'cache':<7} {'time':>9} {'merge':>9} {'GLSL':>9} {'GL':>9} {'draw':>9} "
          f"{'SE':>2} {'SP':>2} {'AE':>2} {'AP':>2}   | thesis: {'cache':<7} {'time':>9} SE SP AE AP")
    for r, t in zip(rows, thesis):
        gl_text = fmt_time(r['gl']) if gl else 'no GL'
        draw_text = fmt_time(r.get('draw', 0.0)) if gl else 'no GL'
        print(f"{r['id']:>2} {r['action']:<10} {r['cache']:<7} {fmt_time(r['total']):>9} {fmt_time(r['merge']):>9} "
              f"{fmt_time(r['glsl']):>9} {gl_text:>9} {draw_text:>9} "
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


def unmerged(effects: list[Effect]) -> Effect:
    """The effects run one after another: every pass marked not mergeable, so combining
    only puts their passes in sequence (textures shared by semantic as in the merged effect)."""
    fixed = [replace(e, passes=tuple(replace(p, mergeable=False) for p in e.passes)) for e in effects]
    return combine_effects(fixed, name="+".join(e.name for e in effects) + " (unmerged)", cull=False)[0]


def gpu_frame_ms(ctx, effects: dict[str, Effect], size=(800, 600), frames: int = 60, warmup: int = 5,
                 base_dir=None) -> dict[str, tuple[float, float, int]]:
    """GPU and wall milliseconds per frame of each effect: medians over ``frames`` frames.

    Every effect gets its own built renderer; frames are drawn in turn (one of
    each effect, then the next round), so a change in the machine's load
    touches them alike. GPU time is a ``GL_TIME_ELAPSED`` query around the
    frame; wall time covers the frame and ``ctx.finish()``.

    Returns
    -------
    dict
        name -> (GPU ms, wall ms, passes).
    """
    from renderer.effect_renderer import EffectRenderer

    renderers = {}
    try:
        for name, effect in effects.items():
            r = EffectRenderer(ctx, effect, size=size, base_dir=base_dir)
            r.build()
            renderers[name] = r
        query = ctx.query(time=True)
        gpu: dict[str, list[float]] = {n: [] for n in renderers}
        wall: dict[str, list[float]] = {n: [] for n in renderers}
        for k in range(warmup + frames):
            for name, r in renderers.items():
                ctx.finish()
                t0 = time.perf_counter()
                with query:
                    r.frame(k / 60.0)
                ctx.finish()
                t1 = time.perf_counter()
                elapsed = query.elapsed
                # a query that never ran reads as all bits set: drop it with the warm-up frames
                if k >= warmup and elapsed < 0xFFFFFFFF:
                    gpu[name].append(elapsed / 1e6)
                    wall[name].append((t1 - t0) * 1e3)
        return {n: (statistics.median(gpu[n]), statistics.median(wall[n]), len(renderers[n].effect.passes))
                for n in renderers}
    finally:
        for r in renderers.values():
            r.release()


def _gl_context():
    """A headless EGL context with Mesa's shader cache off, or (None, reason)."""
    # before the first context of the process: every compile in the tables is then real
    os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")
    try:
        from renderer.context import create_headless
    except ImportError as exc:
        return None, f"no renderer ({exc})"
    from renderer.errors import RenderError

    try:
        return create_headless(), ""
    except RenderError as exc:
        return None, exc.message


def print_frames(title: str, pairs: list[tuple[str, dict]]) -> None:
    """Print GPU and wall time per frame, merged against one after another, for each case."""
    print(title)
    print(f"{'effects':<34} {'merged':>22} {'one after another':>22} {'GPU ratio':>10}")
    for label, t in pairs:
        (mg, mw, mp), (ug, uw, up) = t["merged"], t["unmerged"]
        print(f"{label:<34} {mg:8.2f} ms ({mp:>2} passes) {ug:8.2f} ms ({up:>2} passes) {mg / ug:>10.2f}")
        print(f"{'   wall ms (frame + finish)':<34} {mw:8.2f} ms {'':>11} {uw:8.2f} ms {'':>11}")


def main(gl_build: Callable | None = None, repeat: int = 25, gl: bool = True, gl_repeat: int = 3,
         frames: int = 40, size: tuple[int, int] = (800, 600)) -> dict:
    """Print Tables 6.3 and 6.4 beside the thesis's, the goals and GPU ms per frame; return the figures.

    Parameters
    ----------
    gl_build : callable, optional
        A GL build hook to use instead of :class:`GLBuild`.
    repeat : int
        Runs per table without GL (each row is the fastest run's).
    gl : bool
        Measure the GL build and GPU time on a headless EGL context.
    gl_repeat : int
        Runs per table with GL.
    frames : int
        Frames per effect for the GPU time.
    size : (int, int)
        The viewport (the thesis measured at 800x600).
    """
    gl_build = gl_build if gl_build is not None else GL_BUILD
    ctx, why = (None, "not asked for")
    if gl and gl_build is None:
        ctx, why = _gl_context()
    with tempfile.TemporaryDirectory(prefix="passgraph-bench-") as images:
        effects = synthetic_effects(image_dir=write_images(images) if ctx is not None else "/images")
        ids = range(5)
        if ctx is not None:
            runs, make = gl_repeat, (lambda: GLBuild(ctx, size))
            renderer_text = ctx.info.get("GL_RENDERER", "?")
            what = f"measured on {renderer_text} at {size[0]}x{size[1]}, Mesa shader cache off"
        elif gl_build is not None:
            runs, make, what = repeat, (lambda: gl_build), "measured by the given hook"
        else:
            runs, make, what = repeat, (lambda: None), f"not measured ({why})"
        has_gl = ctx is not None or gl_build is not None
        print(f"10 synthetic effects x 5 passes (seed 2014); each row is the best of {runs} runs; GL build: {what}")
        figures: dict = {}
        for title, cache, thesis in (("Table 6.3: activate 0..4, deactivate 4..0, cache of 5", 5, TABLE_6_3),
                                     ("Table 6.4: the same without a cache", 0, TABLE_6_4)):
            results = []
            for _ in range(runs):
                hook = make()
                try:
                    results.append(run_table(effects, cache, ids, hook))
                finally:
                    if isinstance(hook, GLBuild):
                        hook.close()
            rows = best_rows(results)
            print()
            print_table(title, rows, thesis, has_gl)
            figures[cache] = rows
        pairs = [r for rows in figures.values() for r in rows if r["sp"]]
        per_pair = sum(r["merge"] + r["glsl"] + r["gl"] for r in pairs) / sum(r["sp"] for r in pairs)
        merge_s, gen_s = time_pair(effects[0], effects[1])
        toggle_s = time_cached_toggle(effects)
        print()
        print(f"per merged pair of passes (merge + GLSL{' + GL build' if has_gl else ''}): {fmt_time(per_pair)}   "
              f"(thesis: about 1.4 ms with GL compile and link)")
        print(f"cached toggle (full hit, median of 4000, library only): {fmt_time(toggle_s)}   goal < 50 µs: "
              f"{'met' if toggle_s < 50e-6 else 'NOT met'}   (thesis: 1.5-2.1 µs)")
        print(f"combining two 5-pass effects: merging {fmt_time(merge_s)}, GLSL of all "
              f"{len(combine_effects(effects[:2])[0].passes)} passes {fmt_time(gen_s)}, "
              f"together {fmt_time(merge_s + gen_s)}   goal < 1 ms: merging "
              f"{'met' if merge_s < 1e-3 else 'NOT met'}, with GLSL {'met' if merge_s + gen_s < 1e-3 else 'NOT met'}")
        figures.update(per_pair=per_pair, toggle=toggle_s, pair_merge=merge_s, pair_glsl=gen_s)

        if ctx is not None:
            from nodegraph.compiler import compile_file

            ex = {n: compile_file(ROOT / "examples" / f"combine_{n}.json").effect
                  for n in ("lighting", "shadow", "glow")}
            cases = [("spot lighting + shadow mapping", [ex["lighting"], ex["shadow"]], ROOT / "examples"),
                     ("... + lamp glow", [ex["lighting"], ex["shadow"], ex["glow"]], ROOT / "examples"),
                     ("synthetic effects 0..4", effects[:5], None)]
            timed = []
            for label, group, base in cases:
                t = gpu_frame_ms(ctx, {"merged": combine_effects(group)[0], "unmerged": unmerged(group)},
                                 size=size, frames=frames, base_dir=base)
                timed.append((label, t))
            print()
            print_frames(f"GPU time per frame at {size[0]}x{size[1]} (timer queries, median of {frames} frames, "
                         f"merged and unmerged in alternating frames)", timed)
            figures["frames"] = {label: t for label, t in timed}
            print()
            from benchmarks import combine_matrix  # the catalogue's effects, pair by pair

            figures["catalogue"] = combine_matrix.main(ctx)
    if ctx is not None:
        from renderer.context import release

        release(ctx)
    return figures


if __name__ == "__main__":
    main()
