"""Automatic layout of a graph on the canvas: columns by link depth, rows by neighbours.

A layered drawing in the manner of Sugiyama: links run left to right, each
node sits one column after the deepest node that feeds it (a node that only
feeds others moves up to just before its first consumer, so a uniform sits
beside the pass that uses it), and the order within a column follows the
average row of its neighbours, a few sweeps each way. Cycles (which the
compiler reports) are laid out as one column group.

Pure computation on ids, links and node sizes: no GUI here (the editor
measures the sizes and turns the result into one undoable move).
"""

from __future__ import annotations

import networkx as nx

from nodegraph.document import Link


def layered_layout(node_ids, links: list[Link], sizes: dict[str, tuple[float, float]],
                   current: dict[str, tuple[float, float]] | None = None, gap=(70.0, 28.0),
                   origin=(40.0, 40.0), sweeps: int = 4) -> dict[str, tuple[float, float]]:
    """Positions (top-left corners, grid space) for every node.

    Parameters
    ----------
    node_ids : iterable of str
    links : list of Link
        Only links between listed nodes count.
    sizes : dict
        Node id -> (width, height) as drawn; missing ones count as 160 x 100.
    current : dict, optional
        Present positions: the starting order within a column is by their y.
    gap : (float, float)
        Space between columns and between nodes in a column.
    origin : (float, float)
        Top-left corner of the drawing.

    Returns
    -------
    dict
        Node id -> (x, y), whole pixels.

    Example
    -------
    >>> pos = layered_layout(["a", "b"], [Link("a", "out", "b", "in")], {"a": (100, 50), "b": (100, 50)})
    >>> pos["a"], pos["b"]
    ((40, 40), (210, 40))
    """
    ids = list(dict.fromkeys(node_ids))
    if not ids:
        return {}
    current = current or {}
    g = nx.DiGraph()
    g.add_nodes_from(ids)
    for k in links:
        if k.src in g and k.dst in g and k.src != k.dst:
            g.add_edge(k.src, k.dst)
    cond = nx.condensation(g)
    member = cond.graph["mapping"]
    order = list(nx.topological_sort(cond))
    depth: dict[int, int] = {}
    for c in order:
        depth[c] = max((depth[p] + 1 for p in cond.predecessors(c)), default=0)
    # a group that only feeds others goes just before its first consumer
    for c in reversed(order):
        succ = list(cond.successors(c))
        if succ and cond.in_degree(c) == 0:
            depth[c] = max(0, min(depth[s] for s in succ) - 1)
    layer = {n: depth[member[n]] for n in ids}
    n_layers = max(layer.values()) + 1
    columns: list[list[str]] = [[] for _ in range(n_layers)]
    rank = {n: i for i, n in enumerate(ids)}
    for n in sorted(ids, key=lambda n: (current.get(n, (0.0, 0.0))[1], rank[n])):
        columns[layer[n]].append(n)

    def reorder(col: list[str], neighbours) -> list[str]:
        index = {}
        for c in columns:
            for i, n in enumerate(c):
                index[n] = i
        keyed = []
        for i, n in enumerate(col):
            near = [index[m] for m in neighbours(n) if m in index and layer[m] != layer[n]]
            keyed.append((sum(near) / len(near) if near else float(i), i, n))
        return [n for _, _, n in sorted(keyed)]

    for _ in range(sweeps):
        for li in range(1, n_layers):
            columns[li] = reorder(columns[li], g.predecessors)
        for li in range(n_layers - 2, -1, -1):
            columns[li] = reorder(columns[li], g.successors)

    def size(n):
        return sizes.get(n, (160.0, 100.0))

    out: dict[str, tuple[float, float]] = {}
    x = float(origin[0])
    for col in columns:
        y = float(origin[1])
        width = 0.0
        for n in col:
            w, h = size(n)
            out[n] = (round(x), round(y))
            y += h + gap[1]
            width = max(width, w)
        x += width + gap[0]
    return out
