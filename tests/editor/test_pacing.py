"""Frame pacing: full rate while something changes, almost no frames when nothing does.

The pacer's rules on a fake clock, then the real editor loop under Xvfb:
an idle window draws almost nothing and uses almost no CPU, real mouse
input (xdotool) ends the idle wait at once, and a GLSL edit reaches the
preview with the loop waiting for the worker instead of drawing.
"""

from __future__ import annotations

import resource
import shutil
import threading
import time

import pytest

from nodegraph.editor.pacing import HOLD_LIMIT, FramePacer


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_full_rate_while_changing_then_the_idle_rate_after_the_linger():
    clock = Clock()
    p = FramePacer(active_fps=50, idle_fps=0.5, linger=0.3, use_glfw=False, clock=clock)
    p.frame_done(changed=True)
    assert p.active() and p.next_delay() == pytest.approx(0.02)
    clock.t += 0.29
    p.frame_done(changed=False)
    assert p.active()                       # still inside the linger
    clock.t += 0.02
    p.frame_done(changed=False)
    assert not p.active() and p.next_delay() == pytest.approx(2.0)
    assert p.idle_frames == 1


def test_a_timer_due_brings_the_next_idle_frame_forward_but_not_past_the_display_rate():
    clock = Clock()
    p = FramePacer(active_fps=50, idle_fps=0.2, linger=0.0, use_glfw=False, clock=clock)
    p.frame_done(changed=False, due=clock.t + 1.5)
    assert p.next_delay() == pytest.approx(1.5)
    p.frame_done(changed=False, due=clock.t - 3.0)    # overdue: the next frame, at the display rate
    assert p.next_delay() == pytest.approx(0.02)


def test_holding_for_the_worker_waits_for_a_wake_and_gives_up_after_the_limit():
    clock = Clock()
    p = FramePacer(active_fps=50, idle_fps=0.2, use_glfw=False, clock=clock)
    p.frame_done(changed=True, hold=True)
    assert p.holding() and p.next_delay() == pytest.approx(HOLD_LIMIT)
    clock.t += HOLD_LIMIT + 0.01
    p.frame_done(changed=False, hold=True)
    assert not p.holding()                  # a worker that never answers does not stop the window
    p.frame_done(changed=False, hold=False)
    assert not p.holding()


def test_a_wake_from_another_thread_ends_an_idle_wait_at_once():
    p = FramePacer(idle_fps=0.1, linger=0.5, use_glfw=False)
    p.frame_done(changed=False)
    assert not p.active()
    threading.Timer(0.1, p.wake).start()
    t0 = time.monotonic()
    assert p.wait() is True
    assert 0.05 < time.monotonic() - t0 < 2.0
    assert p.active()                       # a wake counts as a change


# ---- the real loop -------------------------------------------------------------
def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


@pytest.mark.gui
@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")
def test_idle_loop_draws_almost_nothing_and_real_input_wakes_it_at_once(editor):
    from xinput import Driver

    ed = editor
    d = Driver(ed)
    cx, cy, cw, ch = ed.canvas.screen_rect()
    d.move(cx + cw / 2, cy + ch / 2)
    pacer = FramePacer()
    assert pacer.waits_on_events
    stamps: list[float] = []
    moved_at: list[float] = []

    def until() -> bool:
        stamps.append(time.monotonic())
        return stamps[-1] - stamps[0] > 6.0

    def move_mouse():
        moved_at.append(time.monotonic())
        d.xd("mousemove", "--window", d.wid, int(cx + 40), int(cy + 40))

    threading.Timer(4.5, move_mouse).start()
    c0 = _cpu()
    ed.run_loop(pacer, until)
    # 2 s to settle (the linger, the first build), then idle until the move at 4.5 s
    idle = [t for t in stamps if stamps[0] + 2.0 < t < moved_at[0]]
    assert len(idle) <= 2, f"{len(idle)} frames while idle"
    after = [t for t in stamps if t > moved_at[0]]
    assert after and after[0] - moved_at[0] < 0.5, "the mouse move did not wake the loop"
    assert len(after) >= 3                  # then frames follow at the display rate for a while
    assert ed.worker.on_ready is None       # the loop let go of the worker
    # whole test process, 6 s of which about 2.5 s idle: far below a busy loop's 1 to 2 cores
    assert (_cpu() - c0) / (stamps[-1] - stamps[0]) < 0.6


@pytest.mark.gui
def test_a_glsl_edit_reaches_the_preview_while_the_loop_waits_for_the_worker(editor):
    from nodegraph.editor.preview import PreviewWorker
    from nodegraph.examples import example_path

    ed = editor
    old = ed.worker
    worker = PreviewWorker(size=ed.preview.size, render=True)
    ed.worker = ed.preview.worker = worker
    try:
        assert ed.session.open_path(example_path("shadow_mapping"), remember=False)
        pacer = FramePacer()
        state = {"edited": None, "frames_at_edit": 0, "drawn": []}
        code = ed.doc.nodes["shading_fn"].params["code"]

        def until() -> bool:
            now = time.monotonic()
            if state["edited"] is None and ed.preview.frames > 0 and not ed.loop.awaiting_preview():
                state["edited"], state["frames_at_edit"] = now, ed.preview.frames
                ed.set_param("shading_fn", "code", code.replace("0.1 * color", "0.3 * color"), from_inspector=True)
                pacer.note_activity()
            elif state["edited"] is not None:
                state["drawn"].append(now)
                if ed.preview.frames > state["frames_at_edit"]:
                    return True
            return now - (state["edited"] or now) > 20.0

        ed.run_loop(pacer, until)
        assert ed.preview.frames > state["frames_at_edit"], "the edit never reached the preview"
        assert ed.last_result.rendered and ed.shown_serial == ed.build_serial
        # frames between the edit and the new image: the edit's own, then the one the worker's wake
        # started (a busy loop draws one after another meanwhile)
        assert len(state["drawn"]) <= 3
    finally:
        worker.stop()
        ed.worker = ed.preview.worker = old
