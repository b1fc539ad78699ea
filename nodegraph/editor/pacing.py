"""Frame pacing: draw at the display rate while something changes, rarely when nothing does.

Dear PyGui draws its whole window with OpenGL every frame. Under Xvfb or a
software GL (Mesa llvmpipe) there is no vsync to slow the loop down, so a
loop that simply calls ``render_dearpygui_frame`` keeps the CPU busy
(measured: 1.9 of 2 cores with an idle editor, docs/performance.md).
Dear PyGui's own ``vsync`` (on by default in ``create_viewport``) does not
help there: with and without it, a frame of an empty window took the same
time under Xvfb.

:class:`FramePacer` decides after each frame how long to wait before the
next one:

* while something changes (input arrived, a build or a camera move is under
  way, a new preview image came, the preview animates) and for a short
  linger after it, frames follow each other at ``active_fps``;
* otherwise the loop sleeps until the window's next timer is due (a toast
  to take away, an autosave), at most ``1 / idle_fps`` seconds. A frame of
  the whole window costs about 120 ms of CPU on llvmpipe at 1560x940, so
  even one idle frame a second would cost 0.12 CPU seconds a second.

While the preview worker builds or renders the image the window will show
next, the loop draws nothing unless input comes (``hold``): on a software
GL every frame of the UI takes the cores the worker renders with, and the
worker's wake starts the frame that shows its image.

The idle sleep is not blind: it waits in GLFW's event queue
(``glfwWaitEventsTimeout``, which the Dear PyGui library exports), so a key
press, a click or a mouse move ends it at once and the frame that handles
the input follows without delay. Events taken from the queue while waiting
stay in Dear ImGui's input queue for that frame. Other threads (the preview
worker) end the wait with :meth:`FramePacer.wake` (``glfwPostEmptyEvent``,
safe from any thread). Where the library does not export GLFW's functions
the wait is a plain sleep in short slices.

No widgets here; the pacer only reads the time and GLFW's queue.
"""

from __future__ import annotations

import ctypes
import threading
import time
from collections.abc import Callable

ACTIVE_FPS = 60.0     # frames a second while something changes (the usual display rate)
IDLE_FPS = 0.2        # frames a second when nothing does and no timer is due (a safety net)
LINGER = 0.35         # seconds of full-rate frames after the last change (hover, popups settle)
HOLD_LIMIT = 3.0      # seconds a wait for the preview worker may last in all before frames go on


def _glfw_functions():
    """``(wait_timeout, post_empty)`` from the Dear PyGui library's GLFW, or ``(None, None)``."""
    try:
        import dearpygui._dearpygui as core

        lib = ctypes.CDLL(core.__file__)
        wait = lib.glfwWaitEventsTimeout
        wait.argtypes = [ctypes.c_double]
        wait.restype = None
        post = lib.glfwPostEmptyEvent
        post.argtypes = []
        post.restype = None
        return wait, post
    except (ImportError, OSError, AttributeError):
        return None, None


class FramePacer:
    """When to draw the next frame.

    Call :meth:`note_activity` for anything that changes what the window
    shows, :meth:`frame_done` after each frame (with whether that frame saw a
    change) and :meth:`wait` before the next one.

    Parameters
    ----------
    active_fps : float
        Frame rate while something changes.
    idle_fps : float
        Frame rate when nothing does.
    linger : float
        Seconds of full-rate frames after the last change.
    use_glfw : bool
        Wait in GLFW's event queue (woken by input); False: sleep only (tests).
    clock : callable
        The monotonic clock (injected for tests).
    """

    def __init__(self, active_fps: float = ACTIVE_FPS, idle_fps: float = IDLE_FPS, linger: float = LINGER,
                 use_glfw: bool = True, clock: Callable[[], float] = time.monotonic):
        self.active_interval = 1.0 / active_fps
        self.idle_interval = 1.0 / idle_fps
        self.linger = linger
        self.clock = clock
        self._wait_events, self._post_empty = _glfw_functions() if use_glfw else (None, None)
        self._active_until = 0.0
        self._last_frame = clock()
        self._due: float | None = None
        self._hold_since: float | None = None
        self._woken = threading.Event()
        self.frames = 0
        self.idle_frames = 0
        self.woken_by_events = 0

    @property
    def waits_on_events(self) -> bool:
        """True when an idle wait ends at the first input event (GLFW found)."""
        return self._wait_events is not None

    def note_activity(self) -> None:
        """Something changed: draw at the full rate for at least ``linger`` seconds."""
        self._active_until = max(self._active_until, self.clock() + self.linger)

    def wake(self) -> None:
        """End a wait early and note activity; callable from any thread."""
        self._woken.set()
        if self._post_empty is not None:
            try:
                self._post_empty()
            except OSError:  # GLFW already shut down at exit: nothing to wake
                pass

    def active(self) -> bool:
        """Whether the next frame comes at the full rate."""
        return self.clock() < self._active_until

    def frame_done(self, changed: bool, due: float | None = None, hold: bool = False) -> None:
        """A frame was drawn; ``changed``: it showed or handled something new.

        ``due``: when (on the pacer's clock) the window next needs a frame
        even if nothing happens, or None. ``hold``: the next frame waits for
        a :meth:`wake` (the preview worker's image) or input, for at most
        ``HOLD_LIMIT`` seconds in all.
        """
        self.frames += 1
        self._due = due
        now = self.clock()
        if not hold:
            self._hold_since = None
        elif self._hold_since is None:
            self._hold_since = now
        if changed:
            self.note_activity()
        elif not self.active():
            self.idle_frames += 1
        self._last_frame = self.clock()

    def holding(self) -> bool:
        """Whether the next frame waits for the preview worker (or input)."""
        return self._hold_since is not None and self.clock() - self._hold_since < HOLD_LIMIT

    def next_delay(self) -> float:
        """Seconds from now until the next frame is due."""
        if self.holding():
            return max(0.0, self._hold_since + HOLD_LIMIT - self.clock())
        interval = self.active_interval if self.active() else self.idle_interval
        at = self._last_frame + interval
        if self._due is not None:
            at = min(at, max(self._due, self._last_frame + self.active_interval))
        return max(0.0, at - self.clock())

    def wait(self) -> bool:
        """Wait until the next frame is due, or input or :meth:`wake` comes first (when idle).

        Returns
        -------
        bool
            True when the wait ended early because of an event or a wake.
        """
        if self._woken.is_set():
            self._woken.clear()
            self.note_activity()
            return True
        delay = self.next_delay()
        if delay <= 0.0:
            return False
        if self.active() and not self.holding():
            # at the display rate: input waits for the next frame like it would for vsync
            time.sleep(delay)
            return False
        start = self.clock()
        if self._wait_events is not None:
            self._wait_events(delay)
            # glfwWaitEventsTimeout does not say why it returned: early means an event (or a wake)
            early = self.clock() - start < delay * 0.9
        else:
            early = self._woken.wait(delay)
        if early or self._woken.is_set():
            self._woken.clear()
            self.woken_by_events += 1
            self.note_activity()
            return True
        return False
