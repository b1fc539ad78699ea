"""What every fuzz test asserts about a diagnostic: the documented one-line form.

``FILE: node 'ID' (TYPE): error: MESSAGE`` (README, "Command line"): the
node part only when there is a node, its type and a code line when known;
one line, a message that is not empty, text any terminal can print.
"""

from __future__ import annotations

import re

FILE = "graph.json"
_IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
ONE_LINE = re.compile(
    rf"{re.escape(FILE)}: (?:node '{_IDENT}'(?: \({_IDENT}\))?(?: line [0-9]+)?: )?(?:error|warning): (?P<message>.+)")


def assert_well_formed(diagnostics) -> None:
    """Fail unless every diagnostic formats as the documented one-line form."""
    for diag in diagnostics:
        line = diag.format(FILE)
        assert "\n" not in line and "\r" not in line, f"a diagnostic on more than one line: {line!r}"
        match = ONE_LINE.fullmatch(line)
        assert match is not None, f"a diagnostic not in the form FILE: node 'ID' (TYPE): error: MESSAGE: {line!r}"
        assert match["message"].strip(), f"a diagnostic without a message: {line!r}"
        line.encode("utf-8")  # printable: no lone surrogate
