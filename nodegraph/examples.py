"""Where the bundled example graphs are, in a checkout and in an installed package.

The graphs and their assets have one home, the repository's top-level
``examples/`` (``examples/NAME.json``, ``examples/assets/``). A wheel carries
that folder as ``nodegraph/bundled_examples/``: pyproject.toml maps the data
package ``nodegraph.bundled_examples`` onto ``examples/``, so the files are
neither copied nor linked in the repository. :func:`examples_dir` looks for the
installed folder first (it exists only in an installed package) and then for
the checkout's ``examples/`` beside the package (a checkout, or an editable
install, which runs the checkout's files).

Used by the command line (``passgraph render`` with no graph, ``passgraph
demo``) and the editor's examples menu. It only finds files; it never loads,
writes or runs them.
"""

from __future__ import annotations

from pathlib import Path

from codegen.errors import PassgraphError

_HERE = Path(__file__).resolve().parent

#: Where a wheel puts the examples (pyproject.toml's package-dir mapping).
INSTALLED_DIR = _HERE / "bundled_examples"
#: The examples of a checkout: the repository's top level, beside this package.
CHECKOUT_DIR = _HERE.parent / "examples"


def examples_dir() -> Path:
    """The folder holding the example graphs.

    ``nodegraph/bundled_examples/`` in an installed package, else the
    checkout's top-level ``examples/``. The installed folder is tried first
    because beside an installed package is ``site-packages``, where a folder
    called ``examples`` would belong to some other distribution.

    Returns
    -------
    Path
        The first of the two that is a folder; the checkout's when neither is,
        so that a message naming it points where examples are expected.
    """
    for folder in (INSTALLED_DIR, CHECKOUT_DIR):
        if folder.is_dir():
            return folder
    return CHECKOUT_DIR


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
