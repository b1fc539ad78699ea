"""The catalogue combined: passes merged against the sum, GPU ms merged against one after another.

``python -m benchmarks combine_matrix`` (and, at its end, ``python -m
benchmarks combine``) combines every surface effect of ``examples/`` with
every post effect, and the larger sets of the combination matrix test, and
prints for each the passes of the effects alone (summed), of the
combination, and, for a chosen subset, the GPU milliseconds per frame of
the combination against the same effects one after another (every pass
marked not mergeable and nothing culled: each effect's passes all run,
post effects chained as in the combination). Timer queries, median of
the frames, the two drawn in alternating frames so a change of load touches
both.

Not a test: it asserts nothing and prints ratios measured side by side.
"""

from __future__ import annotations

import statistics
from dataclasses import replace
from pathlib import Path

from codegen.combine import combine_effects

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

# The combination matrix test (tests/renderer/test_combination_matrix.py) checks the images of these sets.
SURFACE = ("shadow_mapping", "shadow_pcf", "shadow_vsm", "ssao", "hbao", "cook_torrance", "oren_nayar",
           "phong", "toon", "deferred", "zprepass", "msaa", "ssaa")
POST = ("fxaa", "mlaa", "dof", "bloom")
LARGER = (
    ("shadow_pcf", "ssao", "bloom", "fxaa"),
    ("deferred", "dof", "fxaa"),
    ("toon", "dof", "fxaa"),
    ("cook_torrance", "hbao", "mlaa"),
    ("shadow_vsm", "cook_torrance", "dof", "mlaa"),
    ("shadow_pcf", "hbao", "oren_nayar", "bloom", "dof"),
)
#: the sets whose frame time is measured (the rest only count passes)
TIMED = (("shadow_pcf", "fxaa"), ("toon", "fxaa"), ("deferred", "fxaa"), ("shadow_vsm", "dof"),
         ("ssao", "bloom"), ("cook_torrance", "mlaa")) + LARGER


def _effects():
    from nodegraph.compiler import compile_file

    return {n: compile_file(EXAMPLES / f"{n}.json").effect for n in SURFACE + POST}


def one_after_another(effects):
    """Every pass of every effect runs: none merged, nothing culled, post effects chained.

    This is what the effects cost run one after another. For the surface
    hooks it is a cost, not the same frame: shadow() and occlusion() of two
    effects only meet in a merged pass.
    """
    fixed = [replace(e, passes=tuple(replace(p, mergeable=False) for p in e.passes)) for e in effects]
    return combine_effects(fixed, name="+".join(e.name for e in effects) + " (apart)", cull=False)[0]


def pass_counts(effects) -> list[tuple[str, int, int, int]]:
    """(label, passes alone summed, combined, lost effects) for every pair and larger set."""
    rows = []
    for names in [(s, p) for s in SURFACE for p in POST] + list(LARGER):
        group = [effects[n] for n in names]
        combined, _ = combine_effects(group)
        rows.append(("+".join(names), sum(len(e.passes) for e in group), len(combined.passes), len(combined.lost)))
    return rows


def frame_ms(ctx, effects, names, size, frames: int, warmup: int = 3) -> tuple[float, float, int, int]:
    """GPU ms per frame merged and one after another (medians), and the two pass counts."""
    from renderer.effect_renderer import EffectRenderer

    group = [effects[n] for n in names]
    variants = {"merged": combine_effects(group)[0], "apart": one_after_another(group)}
    renderers = {}
    try:
        for k, e in variants.items():
            r = EffectRenderer(ctx, e, size=size, base_dir=EXAMPLES)
            r.build()
            renderers[k] = r
        query = ctx.query(time=True)
        gpu = {k: [] for k in renderers}
        for i in range(warmup + frames):
            for k, r in renderers.items():
                ctx.finish()
                with query:
                    r.frame(i / 60.0)
                ctx.finish()
                if i >= warmup and query.elapsed < 0xFFFFFFFF:
                    gpu[k].append(query.elapsed / 1e6)
        return (statistics.median(gpu["merged"]), statistics.median(gpu["apart"]),
                len(variants["merged"].passes), len(variants["apart"].passes))
    finally:
        for r in renderers.values():
            r.release()


def main(ctx=None, size: tuple[int, int] = (320, 240), frames: int = 8) -> dict:
    """Print the pass counts of the whole matrix and the frame times of :data:`TIMED`; return them."""
    effects = _effects()
    rows = pass_counts(effects)
    print("passes: the effects alone, summed -> combined (lost effects)")
    for label, alone, combined, lost in rows:
        print(f"  {label:<48} {alone:>3} -> {combined:>3}{'   LOST ' + str(lost) if lost else ''}")
    fewer = sum(1 for _, a, c, _ in rows if c < a)
    print(f"  {fewer} of {len(rows)} combinations need fewer passes than their effects alone; "
          f"{sum(a for _, a, _, _ in rows)} passes in all became {sum(c for _, _, c, _ in rows)}")
    figures = {"passes": rows, "frames": {}}
    own = ctx is None
    if own:
        from renderer.context import create_headless

        ctx = create_headless()
    try:
        print()
        print(f"GPU ms per frame at {size[0]}x{size[1]} (timer queries, median of {frames} frames, alternating)")
        print(f"  {'effects':<48} {'merged':>16} {'one after another':>22} {'ratio':>6}")
        for names in TIMED:
            m, a, pm, pa = frame_ms(ctx, effects, names, size, frames)
            figures["frames"]["+".join(names)] = (m, a, pm, pa)
            print(f"  {'+'.join(names):<48} {m:7.2f} ms ({pm:>2}) {a:12.2f} ms ({pa:>2}) {m / a:6.2f}")
    finally:
        if own:
            from renderer.context import release

            release(ctx)
    return figures


if __name__ == "__main__":
    main()
