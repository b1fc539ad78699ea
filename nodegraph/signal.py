"""A minimal observer: the document emits, views subscribe.

The model never imports a view; views call ``connect`` on the model's signals.
"""

from __future__ import annotations


class Signal:
    """A list of callbacks called in order with the emitted arguments.

    Example
    -------
    >>> s = Signal()
    >>> seen = []
    >>> s.connect(seen.append)
    >>> s.emit(3)
    >>> seen
    [3]
    """

    def __init__(self) -> None:
        self._slots: list = []

    def connect(self, slot) -> None:
        if slot not in self._slots:
            self._slots.append(slot)

    def disconnect(self, slot) -> None:
        if slot in self._slots:
            self._slots.remove(slot)

    def emit(self, *args) -> None:
        for slot in list(self._slots):
            slot(*args)
