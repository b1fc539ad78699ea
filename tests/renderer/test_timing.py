"""Per-pass timing without OpenGL: when the timer waits for the GL, which results it drops,
and where ``gpu_ms`` comes from on a GPU and on a software rasteriser."""

from __future__ import annotations

import pytest

from renderer.timing import (
    PassTimer,
    PassTiming,
    format_profile,
    is_software_renderer,
    timings_table,
)


class _Query:
    def __init__(self, elapsed):
        self.elapsed = elapsed
        self.mglo = self
        self.calls = []

    def begin(self):
        self.calls.append("begin")

    def end(self):
        self.calls.append("end")


class _Ctx:
    """Stands in for a moderngl context: records glFinish calls and hands out queries."""

    def __init__(self, results, renderer="NVIDIA GeForce"):
        self.results = list(results)
        self.queries = []
        self.log = []
        self.info = {"GL_RENDERER": renderer}

    def query(self, time=False):
        assert time
        q = _Query(self.results[len(self.queries)])
        q.calls = self.log            # one log for queries and finish calls, in order
        self.queries.append(q)
        return q

    def finish(self):
        self.log.append("finish")


def _frame(timer, names):
    timer.begin_frame()
    for i, name in enumerate(names):
        timer.begin(i, name, f"{name}_node")
        timer.end()
    return timer.end_frame()


def test_each_profiled_pass_is_finished_before_its_query_closes():
    ctx = _Ctx([2_000_000, 3_000_000])
    _frame(PassTimer(ctx), ["a", "b"])
    assert ctx.log == ["finish", "begin", "finish", "end"] * 2


def test_a_disabled_timer_never_waits_and_makes_no_query():
    ctx = _Ctx([1])
    assert _frame(PassTimer(ctx, enabled=False), ["a"]) == []
    assert ctx.log == [] and ctx.queries == []


@pytest.mark.parametrize("elapsed", [0, 0xFFFFFFFF, None])
def test_a_query_that_never_ran_is_dropped(elapsed):
    (t,) = _frame(PassTimer(_Ctx([elapsed])), ["a"])
    assert t.query_ms is None and t.gpu_ms is None
    assert t.finished_ms is not None and t.finished_ms >= 0.0


def test_on_a_gpu_gpu_ms_is_the_timer_query():
    timer = PassTimer(_Ctx([2_500_000]))
    (t,) = _frame(timer, ["a"])
    assert (t.name, t.origin, t.gpu_ms, t.query_ms) == ("a", "a_node", 2.5, 2.5)
    assert timer.gpu_source == "query"


def test_on_llvmpipe_gpu_ms_is_the_finished_time():
    ctx = _Ctx([700_000], renderer="llvmpipe (LLVM 15.0.6, 256 bits)")
    timer = PassTimer(ctx)
    assert timer.software and timer.gpu_source == "finished"
    (t,) = _frame(timer, ["a"])
    assert t.query_ms == pytest.approx(0.7)
    assert t.gpu_ms == t.finished_ms
    assert t.cpu_us / 1e3 <= t.finished_ms


def test_software_renderers_are_recognised_by_name():
    assert is_software_renderer(_Ctx([], "llvmpipe (LLVM 15.0.6, 256 bits)"))
    assert is_software_renderer(_Ctx([], "softpipe"))
    assert not is_software_renderer(_Ctx([], "AMD Radeon RX 6600 (radeonsi, navi23)"))
    assert not is_software_renderer(object())


def test_profile_table_says_when_gpu_ms_are_finished_times():
    rows = [PassTiming("surface", "surface", 24.0, 900.0, 0.7, 24.0)]
    table = timings_table(rows, "finished") | {"renderer": "llvmpipe"}
    assert table["passes"][0] == {"pass": "surface", "node": "surface", "gpu_ms": 24.0, "cpu_us": 900.0,
                                  "query_ms": 0.7, "finished_ms": 24.0}
    lines = format_profile(table).splitlines()
    assert lines[1].split() == ["surface", "24.000", "900.0"]
    assert lines[-1].startswith("GPU ms are wall times until glFinish returned: llvmpipe rasterises on the CPU")
    assert format_profile(timings_table(rows, "query")).splitlines()[-1].split() == ["total", "24.000", "900.0"]
