"""Where the bundled example graphs are: the top-level ``examples/`` folder.

Used by the command line (``passgraph render`` with no graph, ``passgraph
demo``) and the editor's examples menu. It only finds files; it never loads,
writes or runs them.
"""

from __future__ import annotations

from pathlib import Path

from codegen.errors import PassgraphError

_HERE = Path(__file__).resolve().parent


def examples_dir() -> Path:
    """The folder holding the example graphs.

    The repository's top-level ``examples/`` (an editable install or a
    checkout), else ``nodegraph/examples/`` where an installed package keeps
    them.
    """
    for folder in (_HERE.parent / "examples", _HERE / "examples"):
        if folder.is_dir():
            return folder
    return _HERE.parent / "examples"


def list_examples() -> list[str]:
    """Names of the example graphs (file names without ``.json``), sorted."""
    folder = examples_dir()
    if not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.glob("*.json") if p.is_file())


def example_path(name: str) -> Path:
    """The file of the example called ``name`` (with or without ``.json``).

    Raises
    ------
    PassgraphError
        No such example; the message lists the ones there are.
    """
    stem = name[:-5] if name.endswith(".json") else name
    path = examples_dir() / f"{stem}.json"
    if stem and "/" not in stem and "\\" not in stem and path.is_file():
        return path
    known = ", ".join(list_examples()) or "none"
    raise PassgraphError(f"no example called '{stem}' (examples: {known})")
