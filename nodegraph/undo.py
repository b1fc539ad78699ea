"""The undo stack: runs edit commands on a document and keeps them for undo and redo.

:class:`UndoStack` applies the commands of ``nodegraph.commands``, merges
consecutive edits of one parameter (a slider drag, typing in a code field)
into one step, drops the oldest steps beyond its limit, and knows whether the
document differs from the last saved state.

This module works on the model only: no GUI, no OpenGL and no reading or
writing of files. It never changes a document itself, only through the
commands it is given; a command that fails is not recorded.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from nodegraph.commands import Command
from nodegraph.document import Document
from nodegraph.signal import Signal

__all__ = ["UndoStack"]


class UndoStack:
    """Runs commands on a document and keeps them for undo and redo.

    Parameters
    ----------
    doc : Document
        The document every command is applied to.
    limit : int
        How many steps are kept; the oldest are dropped beyond it.
    merge_window : float
        Seconds within which a command may merge into the previous one
        (when both have the same ``merge_key``).
    clock : callable
        Time source, for tests.

    Notes
    -----
    ``changed`` is emitted after every push, undo, redo, clear and save mark,
    so a view can update its undo menu and the unsaved-changes mark.

    Example
    -------
    >>> from nodegraph.commands import AddNode
    >>> from nodegraph.document import Document, Node
    >>> doc = Document()
    >>> stack = UndoStack(doc)
    >>> _ = stack.push(AddNode(Node("a", "constant")))
    >>> "a" in doc.nodes, stack.dirty
    (True, True)
    >>> _ = stack.undo()
    >>> "a" in doc.nodes, stack.dirty
    (False, False)
    """

    def __init__(self, doc: Document, limit: int = 500, merge_window: float = 1.0,
                 clock: Callable[[], float] = time.monotonic):
        if limit < 1:
            raise ValueError(f"undo limit must be at least 1, got {limit}")
        self.doc = doc
        self.limit = limit
        self.merge_window = merge_window
        self.clock = clock
        self._done: list[Command] = []
        self._undone: list[Command] = []
        self._last_time = float("-inf")
        self._sealed = True
        # Index into _done of the saved state; None when it can no longer be reached.
        self._clean: int | None = 0
        self.changed = Signal()

    # ---- running commands -------------------------------------------------
    def push(self, command: Command) -> Command | None:
        """Do ``command`` and record it; return it, or None when it changed nothing.

        Raises whatever the command raises; the document is then unchanged
        and nothing is recorded.
        """
        if command.is_noop():
            return None
        command.do(self.doc)
        now = self.clock()
        top = self._done[-1] if self._done else None
        if (top is not None and not self._sealed and command.merge_key is not None
                and top.merge_key == command.merge_key and now - self._last_time <= self.merge_window
                and self._clean != len(self._done) and top.merge(command)):
            self._undone.clear()
            if top.is_noop():
                # the burst of edits ended where it started
                self._done.pop()
                self._sealed = True
        else:
            self._done.append(command)
            self._undone.clear()
            if self._clean is not None and self._clean >= len(self._done):
                self._clean = None  # the saved state was on the redo branch, now gone
            self._sealed = False
            if len(self._done) > self.limit:
                drop = len(self._done) - self.limit
                del self._done[:drop]
                if self._clean is not None:
                    self._clean = self._clean - drop if self._clean >= drop else None
        self._last_time = now
        self.changed.emit()
        return command

    def seal(self) -> None:
        """Stop the next command from merging into the last one (e.g. a field lost focus)."""
        self._sealed = True

    def undo(self) -> Command | None:
        """Undo the last step; return it, or None when there is nothing to undo."""
        if not self._done:
            return None
        command = self._done[-1]
        command.undo(self.doc)
        self._done.pop()
        self._undone.append(command)
        self._sealed = True
        self.changed.emit()
        return command

    def redo(self) -> Command | None:
        """Redo the last undone step; return it, or None when there is none."""
        if not self._undone:
            return None
        command = self._undone[-1]
        command.do(self.doc)
        self._undone.pop()
        self._done.append(command)
        self._sealed = True
        self.changed.emit()
        return command

    def clear(self) -> None:
        """Forget every step; the current state counts as saved."""
        self._done.clear()
        self._undone.clear()
        self._clean = 0
        self._sealed = True
        self.changed.emit()

    # ---- state ------------------------------------------------------------
    @property
    def can_undo(self) -> bool:
        """Whether there is a step to undo."""
        return bool(self._done)

    @property
    def can_redo(self) -> bool:
        """Whether there is an undone step to redo."""
        return bool(self._undone)

    @property
    def undo_label(self) -> str | None:
        """What Undo would undo ("move 'a'"), or None."""
        return self._done[-1].label if self._done else None

    @property
    def redo_label(self) -> str | None:
        """What Redo would redo, or None."""
        return self._undone[-1].label if self._undone else None

    @property
    def top(self) -> Command | None:
        """The step Undo would undo, or None."""
        return self._done[-1] if self._done else None

    def __len__(self) -> int:
        return len(self._done)

    @property
    def redo_count(self) -> int:
        """How many undone steps can be redone."""
        return len(self._undone)

    def mark_clean(self) -> None:
        """Record the current state as saved."""
        self._clean = len(self._done)
        self._sealed = True
        self.changed.emit()

    def mark_dirty(self) -> None:
        """Record that the document no longer matches any saved state (a restored backup)."""
        self._clean = None
        self.changed.emit()

    @property
    def dirty(self) -> bool:
        """True when the document differs from the last saved (or cleared) state."""
        return self._clean != len(self._done)
