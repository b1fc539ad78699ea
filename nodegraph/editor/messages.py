"""What the editor tells its user: the status bar, a toast above the canvas, and the Log tab.

:class:`Messages` writes into widgets the window made. A refusal (an edit
that was not made, with its reason) goes to all three; an unexpected error
goes to the log with where it happened. It only shows text: it never
changes the document and never raises into a callback.
"""

from __future__ import annotations

import time
import traceback

import dearpygui.dearpygui as dpg

from nodegraph.editor.theme import TEXT, TEXT_DIM, TEXT_ERROR, TEXT_OK, TEXT_WARNING

TOAST_SECONDS = 6.0
LOG_LINES = 400  # the oldest lines of the Log tab go beyond this


class Messages:
    """The status bar, the toast and the Log tab of one window.

    Parameters
    ----------
    status : int
        The status bar's text item.
    hint : int
        The text item above the canvas that shows toasts.
    log_window : int
        The Log tab's child window.
    """

    def __init__(self, status: int, hint: int, log_window: int):
        self.status = status
        self.hint = hint
        self.log_window = log_window
        self.last_refusal: str | None = None
        self.errors_logged = 0
        self._items: list[int] = []
        self._toast_until = 0.0

    def log(self, message: str, level: str = "info") -> None:
        """Add a line to the Log tab (``level``: "info", "ok", "warning", "error", "dim")."""
        color = {"error": TEXT_ERROR, "warning": TEXT_WARNING, "ok": TEXT_OK, "dim": TEXT_DIM}.get(level)
        kw = {"color": color} if color else {}
        stamp = time.strftime("%H:%M:%S")
        # follow the last line unless the user scrolled up to read an older one
        following = dpg.get_y_scroll(self.log_window) >= dpg.get_y_scroll_max(self.log_window) - 2.0
        self._items.append(dpg.add_text(f"{stamp}  {message}", parent=self.log_window, wrap=0, **kw))
        while len(self._items) > LOG_LINES:
            dpg.delete_item(self._items.pop(0))
        if following:
            dpg.set_y_scroll(self.log_window, -1.0)   # -1: to the bottom once the new line is laid out

    def log_text(self) -> str:
        """Everything in the Log tab, one line each (for tests and bug reports)."""
        return "\n".join(dpg.get_value(i) for i in self._items)

    def set_status(self, message: str, level: str = "info", toast: bool = False) -> None:
        """Show ``message`` in the status bar (and above the canvas for a while when ``toast``)."""
        color = {"error": TEXT_ERROR, "warning": TEXT_WARNING, "ok": TEXT_OK}.get(level, TEXT)
        dpg.set_value(self.status, message)
        dpg.configure_item(self.status, color=color)
        if toast:
            dpg.set_value(self.hint, message)
            dpg.configure_item(self.hint, color=color)
            self._toast_until = time.monotonic() + TOAST_SECONDS

    def refuse(self, reason: str) -> None:
        """Tell the user why an edit was not made (above the canvas, in the status bar and the log)."""
        self.last_refusal = reason
        self.log(f"refused: {reason}", "warning")
        self.set_status(f"refused: {reason}", "error", toast=True)

    def report_exception(self, exc: BaseException) -> None:
        """Show an unexpected error in the log (with where it happened) and the status bar."""
        self.errors_logged += 1
        tb = traceback.format_exception(type(exc), exc, exc.__traceback__, limit=6)
        self.log(f"internal error: {type(exc).__name__}: {exc}", "error")
        for line in "".join(tb).rstrip().splitlines()[-8:]:
            self.log(f"    {line}", "dim")
        self.set_status(f"internal error: {type(exc).__name__}: {exc} (details in the Log tab)", "error")

    @property
    def toast_until(self) -> float | None:
        """When (``time.monotonic()``) the toast shown goes away; None when none is shown."""
        return self._toast_until or None

    def on_frame(self, now: float) -> None:
        """Take a toast away once its time (``time.monotonic()``) is over."""
        if self._toast_until and now > self._toast_until:
            self._toast_until = 0.0
            dpg.set_value(self.hint, "")
