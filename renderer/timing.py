"""Per-pass timing: GPU time from timer queries, CPU time from the process clock.

:class:`PassTimer` wraps each pass of a frame in a ``GL_TIME_ELAPSED``
query (``moderngl.Context.query(time=True)``) and a ``perf_counter_ns``
span. Reading a query waits for the GPU, so timing is off unless the
renderer is built with ``profile=True``. :func:`format_profile` prints the
table the command line shows.

No GUI here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass


@dataclass(frozen=True)
class PassTiming:
    """The cost of one pass in the last frame.

    ``gpu_ms`` is the GPU time of its commands (None when the driver gave
    none); ``cpu_us`` the time Python spent issuing them.
    """

    name: str
    origin: str
    gpu_ms: float | None
    cpu_us: float


class PassTimer:
    """Timer queries and CPU spans for the passes of one frame.

    Parameters
    ----------
    ctx : moderngl.Context
    enabled : bool
        When False every method is a no-op and :attr:`timings` stays empty.
    """

    def __init__(self, ctx, enabled: bool = True):
        self.ctx = ctx
        self.enabled = enabled
        self._queries: list = []
        self._open: list[tuple[str, str, object, int]] = []
        self.timings: list[PassTiming] = []

    def begin_frame(self) -> None:
        """Start collecting a new frame."""
        self._open = []

    def begin(self, index: int, name: str, origin: str = "") -> None:
        """Start timing pass ``index``."""
        if not self.enabled:
            return
        while len(self._queries) <= index:
            self._queries.append(self.ctx.query(time=True))
        query = self._queries[index]
        query.mglo.begin()
        self._open.append((name, origin, query, time.perf_counter_ns()))

    def end(self) -> None:
        """Stop timing the pass begun last."""
        if not self.enabled:
            return
        name, origin, query, start = self._open[-1]
        query.mglo.end()
        self._open[-1] = (name, origin, query, time.perf_counter_ns() - start)

    def end_frame(self) -> list[PassTiming]:
        """Wait for the queries of this frame and return its timings."""
        if not self.enabled:
            return []
        out = []
        for name, origin, query, cpu_ns in self._open:
            elapsed = query.elapsed   # nanoseconds; waits for the GPU
            # moderngl reads the result as 32 bits; llvmpipe answers 0xFFFFFFFF for a
            # pass whose shaders it compiled on the spot. Neither is a time.
            valid = elapsed is not None and 0 < elapsed < 0xFFFFFFFF
            out.append(PassTiming(name, origin, elapsed / 1e6 if valid else None, cpu_ns / 1e3))
        self.timings = out
        return out

    def release(self) -> None:
        # moderngl queries have no release(); dropping them deletes the GL objects.
        self._queries = []
        self._open = []


def timings_table(timings: list[PassTiming]) -> dict:
    """The timings as plain data: one row per pass and the totals."""
    rows = [{"pass": t.name, "node": t.origin, "gpu_ms": t.gpu_ms, "cpu_us": t.cpu_us} for t in timings]
    return {"passes": rows,
            "total_gpu_ms": sum(t.gpu_ms or 0.0 for t in timings),
            "total_cpu_us": sum(t.cpu_us for t in timings)}


def format_profile(timings) -> str:
    """A text table of per-pass times: pass, GPU ms, CPU µs, then the totals.

    Parameters
    ----------
    timings : list of PassTiming, or the dict of :func:`timings_table` (or of ``render_png``)

    Examples
    --------
    >>> print(format_profile([PassTiming("shadow_pass", "shadow_pass", 1.25, 80.0)]))
    pass            GPU ms    CPU µs
    shadow_pass      1.250      80.0
    total            1.250      80.0
    """
    if isinstance(timings, dict):
        rows = [(r["pass"], r["gpu_ms"], r["cpu_us"]) for r in timings.get("passes", [])]
    else:
        rows = [(t.name, t.gpu_ms, t.cpu_us) for t in timings]
    width = max([len("total"), len("pass")] + [len(name) for name, _, _ in rows]) + 2
    lines = [f"{'pass':<{width}}{'GPU ms':>9} {'CPU µs':>9}"]
    for name, gpu, cpu in rows:
        gpu_text = f"{gpu:9.3f}" if gpu is not None else f"{'n/a':>9}"
        lines.append(f"{name:<{width}}{gpu_text} {cpu:9.1f}")
    total_gpu = sum(g or 0.0 for _, g, _ in rows)
    total_cpu = sum(c for _, _, c in rows)
    lines.append(f"{'total':<{width}}{total_gpu:9.3f} {total_cpu:9.1f}")
    return "\n".join(lines)
