"""The editor's own files: its settings folder, the recent-files list and recovery copies.

The recent list lives in ``$XDG_CONFIG_HOME/passgraph/recent.json`` (default
``~/.config``); a running editor autosaves to ``recovery-PID.json`` beside
it, removed on a clean exit, so a file left by an editor that is no longer
running means that editor crashed and is offered for restoring
(``nodegraph.editor.session`` decides when).

Plain file handling, no GUI. Reading and writing graphs is
``nodegraph.fileformat``'s job; this module never writes a graph file itself
except the recovery copy.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from nodegraph import fileformat
from nodegraph.atomic_write import write_atomic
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
            write_atomic(self.path, json.dumps({"files": self._items}, indent=2) + "\n", make_folder=True)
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
        write_atomic(self.path, text, make_folder=True)
        meta = {"source": str(doc.path) if doc.path else None, "time": time.time(), "name": doc.name}
        write_atomic(self._meta(self.path), json.dumps(meta, indent=2) + "\n", make_folder=True)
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
