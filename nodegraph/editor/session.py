"""The document session: the open graph's life on disk.

:class:`DocumentSession` opens, saves and saves as, asks before unsaved
changes are lost, marks them in the title, autosaves a recovery copy while
there are any, offers a crashed editor's copy for restoring, and keeps the
recent-files list. Files are read and written by ``nodegraph.fileformat``,
the settings folder by ``nodegraph.editor.files``; the questions and file
dialogs are the window's (:class:`Dialogs`), and so is showing a new
document (:class:`SessionWindow`).

No Dear PyGui here: the session runs, and can be tested, without a window.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

from codegen.diagnostics import PassgraphError
from nodegraph import fileformat
from nodegraph.document import Document
from nodegraph.editor.actions import EditActions
from nodegraph.editor.files import Recovery, RecentFiles
from nodegraph.examples import example_path, examples_dir
from nodegraph.templates import load_template
from nodes.errors import GraphFormatError

AUTOSAVE_EVERY = 20.0  # seconds between recovery copies while there are unsaved changes


def is_example(path) -> bool:
    """Whether ``path`` is one of the bundled example graphs."""
    try:
        return Path(path).resolve().parent == examples_dir().resolve()
    except OSError:
        return False


def graph_path_for_save(path: str) -> Path:
    """The file a "Save as" answer means: ``.json`` added when the name has no extension.

    Raises
    ------
    GraphFormatError
        The answer is a folder.
    """
    p = Path(path)
    if p.is_dir():
        raise GraphFormatError(f"'{p}' is a folder: give a file name to save the graph to")
    if not p.suffix or p.suffix == ".*":
        p = p.with_suffix(".json")
    return p


class Dialogs(Protocol):
    """The window's questions and file dialogs; each answer arrives through a callback."""

    def ask(self, title: str, text: str, answers: dict[str, Callable[[], None]]) -> None:
        """A question; each answer label runs its callable when chosen."""

    def choose_open(self, on_chosen: Callable[[str], None]) -> None:
        """Ask for a graph file to open."""

    def choose_save(self, on_chosen: Callable[[str], None]) -> None:
        """Ask where to save the graph."""


class SessionWindow(Protocol):
    """What the session tells the window."""

    def log(self, message: str, level: str = "info") -> None:
        """Add a line to the log."""

    def set_status(self, message: str, level: str = "info") -> None:
        """Say what was done."""

    def refuse(self, reason: str) -> None:
        """Say why something was not done."""

    def show_document(self, doc: Document, dirty: bool) -> None:
        """Show and edit ``doc`` in place of the current document."""

    def show_recent(self, paths: list[Path]) -> None:
        """Offer ``paths`` as the recent files."""

    def show_title(self, title: str) -> None:
        """Put ``title`` on the window."""


class DocumentSession:
    """Open, save, autosave and recover the document that ``actions`` edits.

    Parameters
    ----------
    window : SessionWindow
        Where the session reports to.
    dialogs : Dialogs
        The window's questions and file dialogs.
    actions : EditActions
        Holds the document and its undo stack (whose dirty mark is the
        unsaved-changes mark).
    config : Path
        Folder for the recent list and the recovery copies.
    autosave_every : float
        Seconds between recovery copies while there are unsaved changes.
    """

    def __init__(self, window: SessionWindow, dialogs: Dialogs, actions: EditActions, config: Path,
                 autosave_every: float = AUTOSAVE_EVERY):
        self.window = window
        self.dialogs = dialogs
        self.actions = actions
        self.config = Path(config)
        self.recent = RecentFiles(self.config / "recent.json")
        self.recovery = Recovery(self.config)
        self.autosave_every = autosave_every
        self.autosave_due: float | None = None
        # a bundled example is open: saving asks for a new file rather than overwrite it
        self.example = False
        self.quit_requested = False

    @property
    def doc(self) -> Document:
        """The open document."""
        return self.actions.doc

    def title(self) -> str:
        """The window title: file name, an unsaved-changes mark, the program."""
        doc = self.doc
        name = doc.path.name if doc.path else "untitled"
        if self.example:
            name += " (example)"
        mark = " *" if self.actions.stack.dirty else ""
        # the graph's name only when it says more than the file name ("untitled - untitled" said nothing)
        shown = doc.name.strip()
        stems = {"untitled", doc.path.stem.lower() if doc.path else "untitled"}
        if not shown or shown.lower() in stems:
            return f"{name}{mark} - passgraph"
        return f"{name}{mark} - {shown} - passgraph"

    def replace(self, doc: Document, dirty: bool = False) -> None:
        """Edit ``doc`` in place of the open document (no question asked: see :meth:`ensure_saved`).

        ``dirty``: it holds unsaved work (a restored recovery copy).
        """
        self.window.show_document(doc, dirty)
        self.autosave_due = None
        if not dirty:
            self.recovery.clear()

    # ---- asking first ---------------------------------------------------------------
    def ensure_saved(self, then: Callable[[], None], what: str = "continue") -> None:
        """Run ``then`` now, or after asking whether to save unsaved changes first."""
        if not self.actions.stack.dirty:
            then()
            return
        name = self.doc.path.name if self.doc.path else "the untitled graph"

        def save_then():
            if self.save():
                then()
        self.dialogs.ask("Unsaved changes", f"{name} has unsaved changes. Save them before you {what}?",
                         {"Save": save_then, "Discard": then, "Cancel": lambda: None})

    def new_document(self) -> None:
        """Start an empty graph (asking about unsaved changes first)."""
        def then():
            self.replace(Document())
            self.example = False
            self.window.show_title(self.title())
            self.window.set_status("new graph")
        self.ensure_saved(then, "start a new graph")

    def new_from_template(self, name: str) -> None:
        """Start a new, untitled graph from template ``name`` (asking about unsaved changes first)."""
        def then():
            try:
                doc = load_template(name)
            except PassgraphError as exc:
                self.window.refuse(exc.message)
                return
            self.replace(doc)
            self.example = False
            self.window.show_title(self.title())
            self.window.set_status(f"new graph from the template '{name}': {len(doc.nodes)} nodes", "ok")
        self.ensure_saved(then, "start a new graph")

    def open_dialog(self) -> None:
        """Ask for a graph file and open it (asking about unsaved changes first)."""
        self.ensure_saved(lambda: self.dialogs.choose_open(self.open_path), "open another graph")

    def open_path_asking(self, path) -> None:
        """Open ``path`` after asking about unsaved changes (the recent-files menu)."""
        self.ensure_saved(lambda: self.open_path(path), "open another graph")

    def open_example(self, name: str) -> None:
        """Open a bundled example; saving it asks for a new file."""
        path = example_path(name)
        self.ensure_saved(lambda: self.open_path(path, remember=False), "open the example")

    def request_quit(self) -> None:
        """Quit, asking first about unsaved changes."""
        self.ensure_saved(self._quit, "quit")

    def _quit(self) -> None:
        self.quit_requested = True

    # ---- reading and writing -------------------------------------------------------------
    def open_path(self, path, remember: bool = True) -> bool:
        """Open a graph file now (unsaved changes are not asked about: see :meth:`open_path_asking`)."""
        try:
            doc = fileformat.load(path)
        except PassgraphError as exc:
            self.window.refuse(f"cannot open {path}: {exc.message}")
            return False
        except OSError as exc:
            self.window.refuse(f"cannot open {path}: {exc.strerror or exc}")
            return False
        self.replace(doc)
        # Save must not overwrite a bundled example: it asks for a new file instead
        self.example = is_example(doc.path)
        self.window.show_title(self.title())
        if remember and not self.example:
            self.recent.add(doc.path)
            self.window.show_recent(self.recent.items())
        self.window.log(f"opened {doc.path}", "ok")
        self.window.set_status(f"opened {doc.path.name}: {len(doc.nodes)} nodes, {len(doc.links)} links", "ok")
        return True

    def save(self) -> bool:
        """Save to the document's file (asks for one when it has none); True when written."""
        if self.doc.path is None or self.example:
            self.save_as()
            return False
        return self.save_to(self.doc.path)

    def save_as(self) -> None:
        """Ask for a file and save the graph there."""
        self.dialogs.choose_save(self.save_to)

    def save_to(self, path) -> bool:
        """Write the document to ``path`` (atomically) and make it the document's file."""
        self.actions.record_moves()
        target = graph_path_for_save(str(path))
        try:
            written = fileformat.save(self.doc, target)
        except PassgraphError as exc:
            self.window.refuse(f"cannot save: {exc.message}")
            return False
        except OSError as exc:
            self.window.refuse(f"cannot save {target}: {exc.strerror or exc}")
            return False
        self.example = False
        self.actions.stack.mark_clean()
        self.recent.add(written)
        self.window.show_recent(self.recent.items())
        self.recovery.clear()
        self.autosave_due = None
        self.window.log(f"saved {written}", "ok")
        self.window.set_status(f"saved {written.name}", "ok")
        self.window.show_title(self.title())
        return True

    # ---- autosave and recovery ------------------------------------------------------------
    def edited(self) -> None:
        """The document changed: write a recovery copy within ``autosave_every`` seconds."""
        if self.autosave_due is None:
            self.autosave_due = time.monotonic() + self.autosave_every

    def autosave_if_due(self, now: float) -> None:
        """Write the recovery copy when its time (``time.monotonic()``) has come."""
        if self.autosave_due is not None and now >= self.autosave_due:
            self.autosave()

    def autosave(self) -> Path | None:
        """Write the recovery copy now (when there are unsaved changes)."""
        self.autosave_due = None
        if not self.actions.stack.dirty:
            self.recovery.clear()
            return None
        try:
            return self.recovery.write(self.doc)
        except (PassgraphError, OSError) as exc:
            self.window.log(f"autosave failed: {exc}", "warning")
            return None

    def offer_recovery(self) -> None:
        """Offer to restore a recovery copy left by an editor that crashed (when there is one)."""
        orphans = self.recovery.orphans()
        if not orphans:
            return
        copy_path = orphans[0]
        info = self.recovery.describe(copy_path)
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(info["time"]))
        source = info["source"] or "an untitled graph"

        def restore():
            try:
                doc = self.recovery.restore(copy_path)
            except PassgraphError as exc:
                self.window.refuse(f"the recovery copy is damaged: {exc.message}")
                return
            self.replace(doc, dirty=True)
            self.recovery.discard(copy_path)
            self.autosave()
            self.window.log(f"restored unsaved work on {source} from {copy_path}", "ok")
            self.window.set_status("restored unsaved work: save it to keep it", "ok")

        self.dialogs.ask("Restore unsaved work?",
                         f"passgraph did not close properly last time. Unsaved work on {source} "
                         f"(autosaved {when}) can be restored.",
                         {"Restore": restore, "Discard": lambda: self.recovery.discard(copy_path),
                          "Later": lambda: None})

    def close(self) -> None:
        """A clean exit: remove this editor's recovery copy."""
        self.recovery.clear()
