"""Files for the editor: recent files, autosave and crash recovery, file dialogs and questions.

:class:`RecentFiles` and :class:`Recovery` are plain file handling (no GUI):
the recent list lives in ``$XDG_CONFIG_HOME/passgraph/recent.json`` (default
``~/.config``); a running editor autosaves to ``recovery-PID.json`` beside
it, removed on a clean exit, so a file left by an editor that is no longer
running means that editor crashed and is offered for restoring.

:class:`FileDialogs` is the Dear PyGui part: open and save dialogs, and the
modal questions (unsaved changes, restore). Reading and writing graphs is
``nodegraph.fileformat``'s job; this module never writes a graph file itself
except the recovery copy.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path

from codegen.errors import GraphFormatError
from nodegraph import fileformat
from nodegraph.document import Document


def config_dir() -> Path:
    """``$XDG_CONFIG_HOME/passgraph``, or ``~/.config/passgraph``."""
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "passgraph"


class RecentFiles:
    """The most recently opened or saved graph files, newest first.

    Parameters
    ----------
    path : Path, optional
        The JSON file holding the list (default ``config_dir() / "recent.json"``).
    limit : int
        How many are kept.
    """

    def __init__(self, path: Path | None = None, limit: int = 10):
        self.path = Path(path) if path is not None else config_dir() / "recent.json"
        self.limit = limit
        self._items: list[str] = self._read()

    def _read(self) -> list[str]:
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return []  # no list yet, or a damaged one: start afresh rather than fail to open
        files = data.get("files", []) if isinstance(data, dict) else []
        return [f for f in files if isinstance(f, str)][: self.limit]

    def items(self) -> list[Path]:
        """The recent files that still exist, newest first."""
        return [Path(p) for p in self._items if Path(p).is_file()]

    def add(self, path) -> None:
        """Put ``path`` first and write the list."""
        p = str(Path(path).resolve())
        self._items = [p] + [q for q in self._items if q != p]
        self._items = self._items[: self.limit]
        self._write()

    def clear(self) -> None:
        """Forget every recent file."""
        self._items = []
        self._write()

    def _write(self) -> None:
        try:
            fileformat.write_atomic(self.path, json.dumps({"files": self._items}, indent=2) + "\n", make_folder=True)
        except OSError:
            pass  # a read-only config folder must not stop saving the graph itself


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, killed but not yet reaped, does not)."""
    if pid == os.getpid():
        return True
    if os.path.exists("/proc/self/stat"):
        try:
            with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
                # the state letter follows the command name in brackets
                return fh.read().rsplit(")", 1)[-1].split()[:1] not in (["Z"], ["X"])
        except FileNotFoundError:
            return False
        except OSError:
            pass  # unreadable: ask the process itself
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's live process
    except OSError:
        return False
    return True


class Recovery:
    """Autosave copies of the open document, for restoring after a crash.

    Each running editor writes ``recovery-PID.json`` (the graph, in the
    normal file format) and ``recovery-PID.meta.json`` (where the graph came
    from and when it was written). :meth:`orphans` lists copies whose editor
    is gone.
    """

    def __init__(self, folder: Path | None = None, pid: int | None = None):
        self.folder = Path(folder) if folder is not None else config_dir()
        self.pid = os.getpid() if pid is None else pid

    @property
    def path(self) -> Path:
        """This editor's recovery copy."""
        return self.folder / f"recovery-{self.pid}.json"

    def _meta(self, graph: Path) -> Path:
        return graph.with_name(graph.name[: -len(".json")] + ".meta.json")

    def write(self, doc: Document) -> Path:
        """Write the autosave copy of ``doc`` (atomically) and return its path."""
        text = fileformat.dumps(doc)
        fileformat.write_atomic(self.path, text, make_folder=True)
        meta = {"source": str(doc.path) if doc.path else None, "time": time.time(), "name": doc.name}
        fileformat.write_atomic(self._meta(self.path), json.dumps(meta, indent=2) + "\n", make_folder=True)
        return self.path

    def clear(self) -> None:
        """Remove this editor's copy (a clean exit, or the user declined to restore)."""
        self.discard(self.path)

    def orphans(self) -> list[Path]:
        """Copies left by editors that are no longer running, newest first."""
        found = []
        for p in self.folder.glob("recovery-*.json"):
            if p.name.endswith(".meta.json"):
                continue
            try:
                pid = int(p.stem.split("-", 1)[1])
            except ValueError:
                continue
            if pid != self.pid and not _pid_alive(pid):
                found.append(p)
        return sorted(found, key=lambda q: q.stat().st_mtime, reverse=True)

    def describe(self, copy_path: Path) -> dict:
        """``{"source": path or None, "time": seconds, "name": str}`` of a recovery copy."""
        try:
            meta = json.loads(self._meta(copy_path).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            meta = {}
        return {"source": meta.get("source"), "time": meta.get("time", copy_path.stat().st_mtime),
                "name": meta.get("name", "")}

    def restore(self, copy_path: Path) -> Document:
        """Load a recovery copy; its ``path`` is the file it was a copy of (or None).

        Raises
        ------
        GraphFormatError
            The copy is damaged.
        """
        doc = fileformat.load(copy_path)    # the same checks as any graph file, UTF-8 included
        source = self.describe(copy_path)["source"]
        doc.path = Path(source) if source else None
        return doc

    def discard(self, copy_path: Path) -> None:
        """Remove a recovery copy (and its description) the user chose not to restore."""
        for p in (copy_path, self._meta(copy_path)):
            try:
                p.unlink()
            except FileNotFoundError:
                pass


class FileDialogs:
    """Open/save dialogs and modal questions, in Dear PyGui.

    Every answer arrives through a callback; the methods return at once.
    Tests call :meth:`dialog_result` with the dictionary Dear PyGui would
    pass (``file_path_name``, ``file_name``, ``current_path``, ``selections``).
    """

    def __init__(self, editor):
        # imported here: the rest of this module is plain file handling, usable without a GUI
        import dearpygui.dearpygui as dpg

        self.dpg = dpg
        self.ed = editor
        self._on_chosen: Callable[[str], None] | None = None
        self.dialog = None
        self.question = None
        self._answers: dict[str, Callable[[], None]] = {}

    # ---- file dialogs -------------------------------------------------------
    def _open_dialog(self, title: str, on_chosen: Callable[[str], None], extensions=(".json",),
                     default_name: str = "", folder: str | None = None) -> None:
        dpg = self.dpg
        if self.dialog is not None and dpg.does_item_exist(self.dialog):
            dpg.delete_item(self.dialog)
        self._on_chosen = on_chosen
        kw = {}
        if folder:
            kw["default_path"] = folder
        if default_name:
            kw["default_filename"] = default_name
        with dpg.file_dialog(label=title, width=720, height=460, modal=True, show=True,
                             directory_selector=False, callback=self.ed.guard(self._dialog_cb),
                             cancel_callback=self.ed.guard(self._dialog_cancel), **kw) as self.dialog:
            for ext in extensions:
                dpg.add_file_extension(ext, color=(120, 200, 255, 255))
            dpg.add_file_extension(".*")

    def _dialog_cb(self, sender, app_data, user_data=None) -> None:
        self.dialog_result(app_data)

    def _dialog_cancel(self, sender, app_data, user_data=None) -> None:
        self.close_dialog()

    def close_dialog(self) -> None:
        """Take the file dialog away (it is modal: left open it would block the window)."""
        self._on_chosen = None
        if self.dialog is not None and self.dpg.does_item_exist(self.dialog):
            self.dpg.delete_item(self.dialog)
        self.dialog = None

    def dialog_result(self, app_data: dict) -> None:
        """Act on a file dialog's answer (the dictionary Dear PyGui passes); empty means cancelled."""
        on_chosen = self._on_chosen
        self.close_dialog()
        path = (app_data or {}).get("file_path_name") or ""
        selections = (app_data or {}).get("selections") or {}
        if selections and not path:
            path = next(iter(selections.values()))
        if on_chosen is not None and path:
            on_chosen(path)

    def choose_open(self, on_chosen: Callable[[str], None]) -> None:
        """Ask for a graph file to open; ``on_chosen(path)`` runs with the answer."""
        folder = str(self.ed.doc.path.parent) if self.ed.doc and self.ed.doc.path else os.getcwd()
        self._open_dialog("Open graph", on_chosen, folder=folder)

    def choose_save(self, on_chosen: Callable[[str], None]) -> None:
        """Ask where to save the graph; ``on_chosen(path)`` runs with the answer."""
        doc = self.ed.doc
        # a copy of a bundled example goes to the working folder, not among the examples
        folder = str(doc.path.parent) if doc and doc.path and not self.ed.example else os.getcwd()
        name = doc.path.stem if doc and doc.path else _file_stem(doc.name if doc else "graph")
        self._open_dialog("Save graph as", on_chosen, default_name=name, folder=folder)

    def choose_file(self, title: str, on_chosen: Callable[[str], None]) -> None:
        """Ask for an image or model file for a path parameter."""
        doc = self.ed.doc
        folder = str(doc.path.parent) if doc and doc.path else os.getcwd()
        self._open_dialog(title, on_chosen, extensions=(".png", ".jpg", ".obj", ".glb", ".gltf", ".ply", ".stl"),
                          folder=folder)

    # ---- questions ------------------------------------------------------------
    def ask(self, title: str, text: str, answers: dict[str, Callable[[], None]]) -> None:
        """A modal question; each answer label runs its callable when clicked."""
        dpg = self.dpg
        if self.question is not None and dpg.does_item_exist(self.question):
            dpg.delete_item(self.question)
        self._answers = dict(answers)
        vw, vh = dpg.get_viewport_client_width(), dpg.get_viewport_client_height()
        # no close button: a question closed without an answer would block the shortcuts
        with dpg.window(label=title, modal=True, no_collapse=True, no_resize=True, no_close=True, width=460,
                        pos=(max(0, vw // 2 - 230), max(0, vh // 2 - 90))) as self.question:
            dpg.add_text(text, wrap=440)
            dpg.add_spacer(height=8)
            with dpg.group(horizontal=True):
                for label in answers:
                    dpg.add_button(label=label, width=130, user_data=label, callback=self.ed.guard(self._answer_cb))

    def _answer_cb(self, sender, app_data, user_data=None) -> None:
        self.answer(user_data)

    def answer(self, label: str) -> None:
        """Give the answer ``label`` to the open question (what clicking its button does)."""
        action = self._answers.pop(label, None)
        self._answers = {}
        if self.question is not None and self.dpg.does_item_exist(self.question):
            self.dpg.delete_item(self.question)
        self.question = None
        if action is not None:
            action()

    @property
    def asking(self) -> str | None:
        """The title of the open question, or None."""
        q = self.question
        if q is not None and self.dpg.does_item_exist(q) and self.dpg.is_item_shown(q):
            return self.dpg.get_item_label(q)
        return None


def _file_stem(name: str) -> str:
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in name.strip().lower()).strip("_")
    return stem or "graph"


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
