"""Per-pass timing: GPU time from timer queries, CPU time from the process clock.

:class:`PassTimer` wraps each pass of a frame in a ``GL_TIME_ELAPSED``
query (``moderngl.Context.query(time=True)``) and ``perf_counter_ns``
spans. Timing is off unless the renderer is built with ``profile=True``:
a profiled pass is bracketed by two ``glFinish`` calls (one before it
starts, so earlier work is not charged to it, and one before its query
closes, so its own work is inside the query), which stalls the pipeline
and is never done for normal frames.

Three figures per pass come out of it (:class:`PassTiming`): the timer
query's milliseconds, the milliseconds until the GL had *finished* the pass
(wall time from its start to the second ``glFinish`` returning) and the
microseconds Python spent issuing it. ``gpu_ms`` is the timer query on a
GPU. On a software rasteriser (Mesa llvmpipe, softpipe) the "GPU" is the
CPU, and llvmpipe's timer query covers only the last tile each thread drew
(it reads 0.7 ms for a pass that took 24 ms): there ``gpu_ms`` is the
finished time, which is what the pass really cost with nothing else
running. A query that never ran or failed reads as 0 or all bits set
(4294.967 ms through moderngl's 32-bit read) and is dropped.
:func:`format_profile` prints the table the command line shows.

No GUI here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

# GL_RENDERER substrings of drivers that rasterise on the CPU.
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "swiftshader")
# What moderngl's 32-bit read of a query that never produced a result gives.
_INVALID_QUERY = 0xFFFFFFFF


def is_software_renderer(ctx) -> bool:
    """True when the context's ``GL_RENDERER`` is a CPU rasteriser (llvmpipe, softpipe, ...)."""
    try:
        renderer = str(ctx.info.get("GL_RENDERER", ""))
    except AttributeError:        # a context without info (a stand-in in tests)
        return False
    return any(name in renderer.lower() for name in SOFTWARE_RENDERERS)


@dataclass(frozen=True)
class PassTiming:
    """The cost of one pass in the last frame.

    ``gpu_ms`` is the device time of the pass: the timer query on a GPU, the
    finished time on a software rasteriser (see the module notes); None when
    the driver gave no valid result. ``cpu_us`` is the time Python spent
    issuing the pass's commands; ``query_ms`` the timer query itself (None
    when invalid) and ``finished_ms`` the wall time from the pass's start
    until the GL had finished it.
    """

    name: str
    origin: str
    gpu_ms: float | None
    cpu_us: float
    query_ms: float | None = None
    finished_ms: float | None = None


class PassTimer:
    """Timer queries and CPU spans for the passes of one frame.

    Parameters
    ----------
    ctx : moderngl.Context
    enabled : bool
        When False every method is a no-op (no query, no ``glFinish``) and
        :attr:`timings` stays empty.
    software : bool, optional
        Whether the context rasterises on the CPU, so that ``gpu_ms`` is the
        finished time; by default read from ``GL_RENDERER``.
    """

    def __init__(self, ctx, enabled: bool = True, software: bool | None = None):
        self.ctx = ctx
        self.enabled = enabled
        self.software = (is_software_renderer(ctx) if enabled else False) if software is None else bool(software)
        self._queries: list = []
        # [name, origin, query, start ns, issued ns, finished ns] per pass begun this frame
        self._open: list[list] = []
        self.timings: list[PassTiming] = []

    @property
    def gpu_source(self) -> str:
        """Where ``gpu_ms`` comes from: ``"query"`` or ``"finished"`` (software rasterisers)."""
        return "finished" if self.software else "query"

    def begin_frame(self) -> None:
        """Start collecting a new frame."""
        self._open = []

    def begin(self, index: int, name: str, origin: str = "") -> None:
        """Start timing pass ``index`` once the GL has finished everything issued before it."""
        if not self.enabled:
            return
        while len(self._queries) <= index:
            self._queries.append(self.ctx.query(time=True))
        query = self._queries[index]
        self.ctx.finish()
        start = time.perf_counter_ns()
        query.mglo.begin()
        self._open.append([name, origin, query, start, start, start])

    def end(self) -> None:
        """Stop timing the pass begun last, after the GL has finished its work."""
        if not self.enabled:
            return
        entry = self._open[-1]
        entry[4] = time.perf_counter_ns()
        # A GL may run a pass's work after its commands were issued (llvmpipe
        # rasterises when it flushes): finish it before the query closes.
        self.ctx.finish()
        entry[5] = time.perf_counter_ns()
        entry[2].mglo.end()

    def end_frame(self) -> list[PassTiming]:
        """Read the queries of this frame and return its timings."""
        if not self.enabled:
            return []
        out = []
        for name, origin, query, start, issued, finished in self._open:
            elapsed = query.elapsed   # nanoseconds
            query_ms = elapsed / 1e6 if elapsed is not None and 0 < elapsed < _INVALID_QUERY else None
            finished_ms = (finished - start) / 1e6
            gpu_ms = finished_ms if self.software else query_ms
            out.append(PassTiming(name, origin, gpu_ms, (issued - start) / 1e3, query_ms, finished_ms))
        self.timings = out
        return out

    def release(self) -> None:
        # moderngl queries have no release(); dropping them deletes the GL objects.
        self._queries = []
        self._open = []


def timings_table(timings: list[PassTiming], gpu_source: str | None = None) -> dict:
    """The timings as plain data: one row per pass and the totals.

    Parameters
    ----------
    timings : list of PassTiming
    gpu_source : str, optional
        :attr:`PassTimer.gpu_source`, kept in the table for :func:`format_profile`.
    """
    rows = [{"pass": t.name, "node": t.origin, "gpu_ms": t.gpu_ms, "cpu_us": t.cpu_us, "query_ms": t.query_ms,
             "finished_ms": t.finished_ms} for t in timings]
    table = {"passes": rows,
             "total_gpu_ms": sum(t.gpu_ms or 0.0 for t in timings),
             "total_cpu_us": sum(t.cpu_us for t in timings)}
    if gpu_source is not None:
        table["gpu_source"] = gpu_source
    return table


def format_profile(timings) -> str:
    """A text table of per-pass times: pass, GPU ms, CPU µs, then the totals.

    Parameters
    ----------
    timings : list of PassTiming, or the dict of :func:`timings_table` (or of ``render_png``)
        A dict whose ``gpu_source`` is ``"finished"`` gets a last line saying
        that GPU ms are finished times.

    Examples
    --------
    >>> print(format_profile([PassTiming("shadow_pass", "shadow_pass", 1.25, 80.0)]))
    pass            GPU ms    CPU µs
    shadow_pass      1.250      80.0
    total            1.250      80.0
    """
    note = None
    if isinstance(timings, dict):
        rows = [(r["pass"], r["gpu_ms"], r["cpu_us"]) for r in timings.get("passes", [])]
        if timings.get("gpu_source") == "finished":
            renderer = timings.get("renderer") or "this software rasteriser"
            note = (f"GPU ms are wall times until glFinish returned: {renderer} rasterises on the CPU "
                    f"and its timer queries cover only part of a pass")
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
    if note:
        lines.append(note)
    return "\n".join(lines)
