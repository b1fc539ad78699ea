"""The path policy: which files a graph may read, and where the names it writes lead.

A graph names files directly (an image node's ``path``, a scene's model
sources) and through the files those name (a model's MTL library and its
texture maps, glTF buffers and images, a PLY's texture). Every such name goes
through one :class:`PathPolicy`: the lowering (``nodegraph.lower``) for the
graph's own names, the model-file loader (``renderer.model_files``) for the
names inside model files. A policy refuses, with a reason that completes a
sentence about the name:

- a name that can be no file here: empty, holding a NUL character, or a URL
  (``http://``, ``file:``, ``data:`` …): files are named by their paths;
- a file outside the policy's root folder, unless the policy has none
  (``settings.allow_outside_paths``). Symbolic links are followed first, so a
  link inside the folder that points out of it counts as outside.

Relative names are taken from a folder the caller gives: the graph's for its
own names, the model file's for the names inside it. The names of the
built-in models (``builtin:NAME``) live here too, so that checking a graph
needs no renderer.

Nothing here opens a file (only path resolution and ``stat``), and nothing
imports OpenGL, the renderer or the node graph.
"""

from __future__ import annotations

import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

BUILTIN_PREFIX = "builtin:"
PRIMITIVE_MODELS = ("plane", "cube", "sphere", "torus", "cylinder", "cone", "capsule")
BUILTIN_MODELS = ("default", *PRIMITIVE_MODELS)

GRAPH_FOLDER = "the graph's folder"
GRAPH_REMEDY = "keep it inside, or set settings 'allow_outside_paths' to true"

# A scheme of two letters or more (one letter is a Windows drive) followed by
# "//", or a scheme that needs no slashes.
_URL = re.compile(r"([A-Za-z][A-Za-z0-9+.\-]+):(//)?")
_BARE_SCHEMES = frozenset({"file", "data", "http", "https", "ftp", "ftps", "sftp", "smb", "mailto"})


class PathRefused(ValueError):
    """A name the policy does not let through.

    ``reason`` completes a sentence whose subject is the name (``"… leaves
    the graph's folder (/home/ann/fx); keep it inside, …"``); callers say
    what the name is and whose it is through :meth:`describe`.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason

    def describe(self, subject: str) -> str:
        """``subject`` followed by the reason, e.g. ``"image path 'x.png' of node 'pic' is empty"``."""
        return f"{subject} {self.reason}"


def shown(name: str) -> str:
    """``name`` for a one-line message: control characters (NUL, newlines) written as escapes."""
    return "".join(ch if ch.isprintable() or ch == " " else ascii(ch)[1:-1] for ch in name)


def name_problem(name) -> str | None:
    """Why ``name`` cannot name a file on this computer, or None when it can.

    Examples
    --------
    >>> name_problem("textures/wood.png") is None
    True
    >>> name_problem("https://example.com/wood.png")
    "is a URL ('https://'); name a file by its path"
    >>> name_problem("wood\\x00.png")
    'holds a NUL character (no file name can)'
    """
    if not isinstance(name, str):
        return f"is {type(name).__name__}, not a file name"
    if not name.strip():
        return "is empty"
    if "\0" in name:
        return "holds a NUL character (no file name can)"
    url = _URL.match(name)
    if url and (url.group(2) or url.group(1).lower() in _BARE_SCHEMES):
        return f"is a URL ('{url.group(0)}'); name a file by its path"
    try:
        name.encode(sys.getfilesystemencoding(), "surrogateescape")
    except UnicodeEncodeError:
        return "holds characters that no file name on this computer can hold"
    return None


def file_problem(path: str | Path) -> str | None:
    """Why the resolved ``path`` cannot be read as a file (missing, a folder, not a plain file), or None."""
    path = Path(path)
    try:
        if path.is_file():
            return None
        if path.is_dir():
            return "is a folder, not a file"
        if path.exists():
            return "is not a plain file"
    except OSError as exc:
        return f"cannot be looked at: {exc.strerror or exc}"
    return "does not exist"


def builtin_problem(source: str) -> str | None:
    """Why the ``builtin:NAME`` ``source`` names no built-in model, or None when it names one."""
    name = source[len(BUILTIN_PREFIX):] if source.startswith(BUILTIN_PREFIX) else source
    if name in BUILTIN_MODELS:
        return None
    return f"is not a built-in model; expected one of {', '.join(BUILTIN_PREFIX + n for n in BUILTIN_MODELS)}"


@dataclass(frozen=True)
class PathPolicy:
    """Where the files named under this policy may lie.

    Attributes
    ----------
    root : str or None
        The folder every file must lie inside (made absolute, links
        followed); None lets names lead anywhere.
    where : str
        What ``root`` is, for messages (``"the graph's folder"``).
    remedy : str
        What the user can do about a refused name, for messages.

    Examples
    --------
    >>> policy = PathPolicy("/srv/fx")                       # doctest: +SKIP
    >>> policy.resolve("maps/wood.png", "/srv/fx")           # doctest: +SKIP
    PosixPath('/srv/fx/maps/wood.png')
    >>> policy.resolve("../secret.png", "/srv/fx")           # doctest: +SKIP
    Traceback (most recent call last):
    PathRefused: leaves the graph's folder (/srv/fx); keep it inside, or set settings 'allow_outside_paths' to true
    """

    root: str | None = None
    where: str = GRAPH_FOLDER
    remedy: str = GRAPH_REMEDY

    def __post_init__(self):
        if self.root is not None:
            object.__setattr__(self, "root", str(Path(self.root).resolve()))

    @classmethod
    def for_graph(cls, folder: str | Path, allow_outside: bool) -> PathPolicy:
        """The policy of a graph in ``folder``: its files stay inside unless ``allow_outside``."""
        return cls(None if allow_outside else str(folder))

    def resolve(self, name: str, folder: str | Path) -> Path:
        """The absolute file ``name`` leads to from ``folder``, links followed.

        A leading ``~`` is the home folder. The file need not exist.

        Raises
        ------
        PathRefused
            ``name`` can name no file (:func:`name_problem`), cannot be
            resolved (a loop of links), or leads outside ``root``.
        """
        problem = name_problem(name)
        if problem is not None:
            raise PathRefused(problem)
        raw = Path(os.path.expanduser(name))
        try:
            path = (raw if raw.is_absolute() else Path(folder) / raw).resolve()
        except (OSError, RuntimeError) as exc:   # RuntimeError: a loop of symbolic links
            raise PathRefused(f"cannot be followed to a file: {exc}") from None
        if self.root is not None and not path.is_relative_to(self.root):
            written = Path(os.path.normpath(raw if raw.is_absolute() else Path(folder) / raw))
            link = f" through a symbolic link (to {path})" if written.is_relative_to(self.root) else ""
            raise PathRefused(f"leaves {self.where} ({self.root}){link}; {self.remedy}")
        return path

    def existing_file(self, name: str, folder: str | Path) -> Path:
        """As :meth:`resolve`, and the file must exist and be a plain file (not a folder).

        Raises
        ------
        PathRefused
            As :meth:`resolve`, or the file is missing or is no plain file.
        """
        path = self.resolve(name, folder)
        problem = file_problem(path)
        if problem is not None:
            raise PathRefused(problem)
        return path


ANYWHERE = PathPolicy()
