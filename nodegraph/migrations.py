"""Migrations of graph files from older format versions to the current one.

One function per version step, registered in :data:`MIGRATIONS` under the
version it starts from; :func:`migrate` chains them. Each step takes the
parsed JSON data of version ``n`` and returns new data of version ``n + 1``;
it never touches the input, the node vocabulary, files or code.

Format 0 is the draft format that came before format 1. It differed in one
place: links were called ``"edges"`` and each edge named its ends
``"source"`` and ``"target"``::

    {"passgraph": 0, "nodes": {...}, "edges": [{"source": "a.out", "target": "b.in"}]}

Format 1 calls them ``"links"`` with ``"from"`` and ``"to"``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

from nodes.errors import GraphFormatError


def format0_to_1(data: dict) -> dict:
    """Format 0 -> 1: ``edges`` of ``{source, target}`` become ``links`` of ``{from, to}``.

    Parameters
    ----------
    data : dict
        Parsed JSON of a format-0 graph.

    Returns
    -------
    dict
        A new dict in format 1; other keys are carried over unchanged (the
        format-1 loader checks them).

    Raises
    ------
    GraphFormatError
        An edge that is not an object with exactly ``source`` and ``target``,
        or a file holding both ``edges`` and ``links``.
    """
    out = copy.deepcopy(data)
    if "links" in out:
        raise GraphFormatError("a format 0 graph has 'edges', not 'links'; this file has 'links' (set \"passgraph\": 1?)")
    edges = out.pop("edges", [])
    if not isinstance(edges, list):
        raise GraphFormatError("format 0: 'edges' must be a list of {\"source\": \"node.pin\", \"target\": \"node.pin\"}")
    links = []
    for index, edge in enumerate(edges):
        if not isinstance(edge, dict) or set(edge) != {"source", "target"}:
            raise GraphFormatError(f"format 0: edge {index} must be an object with exactly 'source' and 'target'")
        links.append({"from": edge["source"], "to": edge["target"]})
    out["links"] = links
    out["passgraph"] = 1
    return out


#: version -> the function that turns data of that version into the next one
MIGRATIONS: dict[int, Callable[[dict], dict]] = {
    0: format0_to_1,
}

#: The format this passgraph writes: the version the last migration leads to.
FORMAT_VERSION = max(MIGRATIONS) + 1


def migrate(data: dict, version: int, target: int | None = None) -> dict:
    """Bring parsed graph data from ``version`` up to ``target`` (default: current).

    Raises
    ------
    GraphFormatError
        No migration exists from some version on the way (too old a file).
    """
    target = FORMAT_VERSION if target is None else target
    while version < target:
        step = MIGRATIONS.get(version)
        if step is None:
            raise GraphFormatError(f"graph format {version} is too old: this passgraph reads formats "
                                   f"{min(MIGRATIONS, default=target)} to {target}")
        data = step(data)
        version += 1
    return data
