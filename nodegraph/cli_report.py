"""How the ``passgraph`` commands print what stops them, and the load-and-compile each starts with.

Every command's bad input ends here as text on stderr, never a traceback:
diagnostics one a line as ``FILE: node 'ID' (TYPE): error: MESSAGE``, an
``OSError`` as one line naming its file. This module must never import
OpenGL or the GUI, nor any command module (they all import it).
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from codegen.diagnostics import PassgraphError
from nodegraph import fileformat
from nodegraph.document import Document, with_node_types


def report(file: str, diagnostics, doc: Document | None = None) -> int:
    """Print diagnostics on stderr; return 1 when one of them is an error."""
    status = 0
    for d in with_node_types(diagnostics, doc):
        print(d.format(file), file=sys.stderr)
        if d.severity == "error":
            status = 1
    return status


def os_error(exc: OSError, file=None) -> int:
    """One line naming the file the OSError is about (else ``file``); status 1."""
    name = exc.filename or file or "passgraph"
    reason = exc.strerror or str(exc)
    print(f"{name}: error: {reason}", file=sys.stderr)
    return 1


def load_and_compile(path: str, target: str | None, adjust: Callable[[Document], None] | None = None,
                     draw: bool = False):
    """Load, ``adjust`` (on this copy) and compile one graph, printing what stops it.

    ``draw`` compiles for the target an OpenGL renderer draws in place of
    ``target`` (else of the graph's ``settings.glsl``): GLSL 450 for
    ``vulkan`` (:func:`codegen.targets.drawn_target`), so that rendering
    generates the passes once. The effect keeps its own target.

    Returns
    -------
    (Document or None, CompileResult or None, int)
        The document (None when it could not be read), the result (None when
        loading or compiling failed: its problems are printed) and the exit
        status for that failure. The result's own diagnostics are not
        printed: callers add theirs to them.
    """
    from nodegraph.compiler import compile_document  # checks, schedule, lowering, GLSL

    doc = None
    try:
        doc = fileformat.load(path)
        if adjust is not None:
            adjust(doc)
        if draw:
            target = _drawn(target if target is not None else doc.settings.get("glsl"))
        return doc, compile_document(doc, target=target), 0
    except PassgraphError as exc:
        return doc, None, report(path, exc.diagnostics, doc)
    except OSError as exc:
        return doc, None, os_error(exc, path)


def _drawn(name) -> str | None:
    """The target drawn for ``name``; ``name`` itself when it names no target (the compile reports that)."""
    from codegen.targets import TARGETS, drawn_target

    if not any(name == t.name for t in TARGETS):
        return name
    return drawn_target(name)
