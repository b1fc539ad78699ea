"""One frame of the editor, and the paced loop of frames until the window closes.

A frame takes a preview image the worker finished while the loop waited
(so this very frame draws it), renders Dear PyGui's window, runs the
callbacks it queued and the editor's per-frame work (``Editor.tick``), and
notes whether anything changed. :meth:`FrameLoop.run` hands that to a
:class:`~nodegraph.editor.pacing.FramePacer`, with the window's next timer
and whether the preview worker is busy with what comes next, and waits as
the pacer says. ``passgraph edit`` runs it; tests step frames one by one.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from nodegraph.editor.pacing import FramePacer


class FrameLoop:
    """The frames of one editor window (``editor.loop``)."""

    def __init__(self, editor):
        self.ed = editor
        self.changed = True        # whether the last frame handled or showed something new
        self.image_serial = 0      # the build whose preview image is on screen
        self._mouse: tuple | None = None

    def step(self) -> None:
        """Render one frame, run the callbacks it queued and the editor's per-frame work."""
        ed = self.ed
        shown = ed.shown_serial
        took = ed.preview.take_frame()
        dpg.render_dearpygui_frame()
        ed.canvas.after_frame()
        jobs = dpg.get_callback_queue()
        if jobs:
            dpg.run_callbacks(jobs)
        frames_seen = ed.preview.frames
        ed.tick()
        took = took or frames_seen != ed.preview.frames
        if took:
            self.image_serial = ed.shown_serial
        self.changed = (bool(jobs) or took or shown != ed.shown_serial or ed.frame_inspector.changed
                        or self.busy())

    def busy(self) -> bool:
        """Whether something under way needs the next frames (the mouse, a drag, an animation, a redraw)."""
        mouse = tuple(dpg.get_mouse_pos(local=False))
        moved, self._mouse = mouse != self._mouse, mouse
        return (moved or self.ed.worker.animate or self.ed.pending_work()
                or any(dpg.is_mouse_button_down(b) for b in (0, 1, 2)))

    def awaiting_preview(self) -> bool:
        """Whether the preview worker is building or rendering what the window will show next.

        The paced loop draws no frames meanwhile (unless input comes): on a
        software GL they would take the cores the worker renders with.
        """
        ed = self.ed
        if ed.build_due is not None or ed.build_serial != ed.shown_serial:
            return True
        result = ed.last_result
        return bool(result is not None and result.rendered and self.image_serial != result.serial)

    def next_due(self) -> float | None:
        """When (``time.monotonic()``) a timer of the window needs a frame: a build, autosave, a toast."""
        ed = self.ed
        times = [t for t in (ed.build_due, ed.session.autosave_due, ed.messages.toast_until) if t]
        return min(times) if times else None

    def run(self, pacer: FramePacer | None = None, until=None) -> None:
        """Step frames until the window closes (or ``until()`` is true), paced by ``pacer``.

        The pacer draws at the display rate while something changes and
        rarely when nothing does; input and a new preview image end its wait
        at once (``nodegraph.editor.pacing``).
        """
        ed = self.ed
        pacer = pacer or FramePacer()
        ed.worker.on_ready = pacer.wake
        try:
            while dpg.is_dearpygui_running() and not ed.session.quit_requested:
                if until is not None and until():
                    break
                ed.step()
                pacer.frame_done(self.changed, self.next_due(), hold=self.awaiting_preview())
                pacer.wait()
        finally:
            ed.worker.on_ready = None
