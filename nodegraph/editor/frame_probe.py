"""The preview worker's side of the frame inspector: captures asked for, made on the worker's thread.

The window asks (:meth:`FrameProbe.ask`) for the textures of one pass as
they are right after that pass; the preview worker, which owns the OpenGL
context, makes the capture (``renderer.capture``) when it is asked and again
after each frame it renders while the question stands, and the window takes
the newest answer (:meth:`FrameProbe.take`). After each build the worker
also times one frame pass by pass (:meth:`FrameProbe.time_frame`).

What passes the effect has, in order, with the node each came from and the
textures each writes, comes with every build (:func:`pass_list`), so the
window can map the nodes of its document to passes without OpenGL.

Plain data and a lock: no Dear PyGui, no document.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass


@dataclass(frozen=True)
class PassInfo:
    """A pass of the built effect: its position in the frame, name, node and the textures it writes."""

    index: int
    name: str
    origin: str
    writes: tuple[str, ...]
    kinds: tuple[str, ...]      # "color" or "depth" for each of ``writes``


def pass_list(effect, document_node=None) -> list[PassInfo]:
    """The passes of a compiled effect (``codegen.ir.Effect``) in frame order.

    ``document_node`` (``CompileResult.document_node``) maps the node a pass
    came from to the document's node: the passes a macro expands into
    belong to the macro's node.
    """
    from renderer.capture import written_by

    out = []
    for i, p in enumerate(getattr(effect, "passes", ())):
        names = tuple(written_by(effect, i))
        kinds = tuple("color" if effect.textures[n].kind == "color" else "depth" for n in names)
        origin = p.origin or p.name
        if document_node is not None:
            origin = document_node(origin) or origin
        out.append(PassInfo(i, p.name, origin, names, kinds))
    return out


@dataclass(frozen=True)
class ProbeAnswer:
    """What a question got: ``captures`` (``renderer.capture.Capture``) or the reason there are none."""

    serial: int
    pass_index: int
    captures: tuple = ()
    error: str | None = None


class FrameProbe:
    """Questions from the window and the worker's answers, behind one lock."""

    def __init__(self):
        self._lock = threading.Lock()
        self._question: tuple[int, int, tuple[str, ...] | None] | None = None   # (serial, pass, textures)
        self._asked = False          # a question the worker has not answered yet
        self._answer: ProbeAnswer | None = None
        self._serial = 0
        self._timings: list | None = None
        self.timings: list = []      # the last frame timed (PassTiming), taken by the window

    # ---- the window's side ------------------------------------------------------
    def ask(self, pass_index: int | None, textures: tuple[str, ...] | None = None) -> int:
        """Capture the textures of pass ``pass_index`` after it (None: stop capturing); the question's serial."""
        with self._lock:
            self._serial += 1
            self._question = None if pass_index is None else (self._serial, int(pass_index), textures)
            self._asked = self._question is not None
            return self._serial

    @property
    def pending(self) -> bool:
        """Whether a question waits for the worker."""
        with self._lock:
            return self._asked

    def take(self) -> ProbeAnswer | None:
        """The newest answer not taken yet, or None."""
        with self._lock:
            answer, self._answer = self._answer, None
        return answer

    def take_timings(self) -> list | None:
        """Per-pass times of the last timed frame, once each (None when no new ones)."""
        with self._lock:
            timings, self._timings = self._timings, None
        return timings

    # ---- the worker's side ----------------------------------------------------------
    def answer(self, renderer, time: float, rendered: bool) -> bool:
        """Capture for the standing question when it is new or a frame was just drawn; True if answered."""
        with self._lock:
            question, asked = self._question, self._asked
            self._asked = False
        if question is None or not (asked or rendered):
            return False
        serial, index, textures = question
        from renderer.capture import capture

        try:
            found = ProbeAnswer(serial, index, tuple(capture(renderer, index, list(textures) if textures else None,
                                                             time)))
        except Exception as exc:  # a capture must not stop the worker: tell the window why
            found = ProbeAnswer(serial, index, error=f"{type(exc).__name__}: {exc}")
        with self._lock:
            if self._question is not None and self._question[0] == serial:
                self._answer = found
        return True

    def time_frame(self, renderer, time: float) -> None:
        """Draw one frame with every pass timed and keep the times for the window.

        A renderer that cannot time its passes (no ``timer``) draws an untimed frame.
        """
        from renderer.capture import profile_frame

        if getattr(renderer, "timer", None) is None:
            renderer.frame(time)
            return
        timings = list(profile_frame(renderer, time))
        with self._lock:
            self._timings = timings
            self.timings = timings
