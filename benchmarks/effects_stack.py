"""The Effects panel's switches as the preview thread runs them: combine_lighting + combine_shadow.

``python -m benchmarks effects_stack`` drives a ``StackHost`` (what the
editor's preview worker owns for the Effects panel) on a headless context at
the preview's 400x300: adding the two effects (their GLSL and programs),
switching them on (the first shows make the renderer; the second is a cache
miss that compiles the merged pass), then switching the shadow effect off
and on again 20 times (the library's cache hit: no program compiled). Each
figure is the whole command as the worker runs it, the first frame of the
result included.
"""

from __future__ import annotations

import statistics
import time


def main(size=(400, 300), repeats: int = 20) -> dict:
    """Print and return the milliseconds of each kind of switch (medians for the repeated ones)."""
    from nodegraph.editor.stack_host import StackHost
    from nodegraph.examples import example_path
    from renderer.context import create_headless

    ctx = create_headless()
    host = StackHost(ctx, size)
    out: dict[str, float] = {}

    def run(label, name, *args, expect=None):
        t0 = time.perf_counter()
        view = host.run([(name, args)], 0)
        ms = (time.perf_counter() - t0) * 1000.0
        if expect is not None:
            assert (view.cache, view.compiled) == expect, (label, view.cache, view.compiled)
        return ms, view

    try:
        for name in ("combine_lighting", "combine_shadow"):
            ms, view = run(name, "add_file", str(example_path(name)), False)
            out[f"add {name}"] = ms
            print(f"add {name:<18} {ms:7.1f} ms  programs compiled: {', '.join(view.compiled)}")
        out["first on"], _ = run("first on", "set_enabled", "combine_lighting", True)
        print(f"on  combine_lighting   {out['first on']:7.1f} ms  (the renderer is made)")
        out["miss"], view = run("miss", "set_enabled", "combine_shadow", True, expect=("miss", ("lit+surface",)))
        print(f"on  combine_shadow     {out['miss']:7.1f} ms  cache miss, compiled: lit+surface")
        offs, hits = [], []
        for _ in range(repeats):
            offs.append(run("off", "set_enabled", "combine_shadow", False, expect=("n/a", ()))[0])
            hits.append(run("hit", "set_enabled", "combine_shadow", True, expect=("hit", ()))[0])
        out["off"], out["hit"] = statistics.median(offs), statistics.median(hits)
        print(f"off combine_shadow     {out['off']:7.1f} ms  median of {repeats}")
        print(f"on  combine_shadow     {out['hit']:7.1f} ms  median of {repeats}, cache hit, nothing compiled")
    finally:
        host.release()
        ctx.release()
    return out


if __name__ == "__main__":
    main()
