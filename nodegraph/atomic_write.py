"""Atomic file writing: readers see a file's old content or its new, never half of one.

The text goes to a temporary file beside the target, reaches the disk, and
replaces the target in one rename; a later write of the same file removes the
temporaries that interrupted writes left. Used for graph files
(``nodegraph.fileformat.save``) and the editor's recovery copies and lists.

This module knows nothing of graphs or JSON: it never parses, checks or shapes
what it writes, and never leaves a temporary file anywhere but beside its target.
"""

from __future__ import annotations

import os
import re
import secrets
import time
from pathlib import Path

from nodes.errors import GraphFormatError

#: A temporary file that an interrupted save left beside its target is removed
#: by a later save of that file at once when its writing process is gone, else
#: when it is this many seconds old (the pid may be reused, or unknown): long
#: enough that a live writer still flushing a big file to a slow disk keeps it.
STALE_TEMP_SECONDS = 30.0


def write_atomic(path, text: str, *, make_folder: bool = False) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the new, never half of one.

    The text goes to a temporary file in the same folder (a rename across
    file systems would not be atomic), is flushed to disk, takes the old
    file's permissions, and replaces the target in one step; on any failure
    the temporary file is removed and the old file is left untouched.

    A write cut short where no code runs (a kill, a power cut) leaves its
    temporary file, ``.NAME.PID.RANDOM.tmp``; each later write of the same
    file removes those whose writing process is gone or that are older than
    :data:`STALE_TEMP_SECONDS`, and never one that a live writer may still
    be filling.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (UTF-8, ``\\n`` line endings).
    text : str
        Its whole new content.
    make_folder : bool
        Create the missing folders above ``path`` first.

    Raises
    ------
    OSError
        The file cannot be written; the old one is unchanged.
    GraphFormatError
        The path holds a NUL character.
    """
    path = checked_path(path)
    if make_folder:
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _create_beside(path)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        try:
            os.chmod(tmp, path.stat().st_mode & 0o7777)
        except FileNotFoundError:
            pass  # a new file keeps the permissions it was created with
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(path.parent)
    _remove_stale_temporaries(path)


def _create_beside(path: Path) -> tuple[int, Path]:
    """A new temporary file in ``path``'s folder, open for writing, as (descriptor, path).

    It is created with mode 0o666 less the umask, as any new file, rather
    than mkstemp's private 0o600 (asking for the umask would change it for
    every thread for a moment).
    """
    while True:
        # the writer's pid in the name tells a later save whether the file is still being written
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(6)}.tmp")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp
        except FileExistsError:
            continue


def _remove_stale_temporaries(path: Path) -> None:
    """Remove the temporary files that interrupted writes of ``path`` left (see :func:`write_atomic`).

    Names without a pid (``.NAME.RANDOM.tmp``) come from before pids were
    written and go by age alone. Failing to list or remove is no error of
    the save that just succeeded.
    """
    pattern = re.compile(rf"\.{re.escape(path.name)}\.(?:(\d+)\.)?[0-9a-f]{{12}}\.tmp\Z")
    now = time.time()
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return
    for entry in entries:
        match = pattern.match(entry.name)
        if match is None:
            continue
        try:
            info = entry.stat(follow_symlinks=False)
            pid = int(match.group(1)) if match.group(1) else None
            if now - info.st_mtime > STALE_TEMP_SECONDS or (pid is not None and not _process_alive(pid)):
                os.unlink(entry.path)
        except OSError:
            continue  # gone already (another save cleaned it), or not ours to remove


def _process_alive(pid: int) -> bool:
    """Whether process ``pid`` runs; when that cannot be told, True (so only age removes its file)."""
    if pid <= 0 or os.name != "posix":
        return True  # 0 would signal our process group; elsewhere os.kill would end the process
    if pid == os.getpid():
        return True  # another thread of this process may be writing the file
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):
        return True  # someone else's process, or no valid pid: leave it to the age rule
    return True


def checked_path(path) -> Path:
    """``path`` as a Path, refused when it holds a NUL character (which no file name can hold).

    Parameters
    ----------
    path : str or os.PathLike
        A file's path.

    Returns
    -------
    Path
        The same path.

    Raises
    ------
    GraphFormatError
        The path holds a NUL character.
    """
    path = Path(path)
    if "\0" in str(path):
        raise GraphFormatError(f"the path {str(path)!r} holds a NUL character, which no file name can hold")
    return path


def _fsync_dir(folder: Path) -> None:
    # The rename itself must reach the disk too; not every system can open a folder.
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
