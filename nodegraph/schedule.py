"""Scheduling: which passes run, in which order, and how long each texture lives.

From a document (its macros expanded first, on a copy) this builds a
networkx dependency graph of passes and textures, culls the passes nothing
shown depends on, orders the rest with a deterministic topological sort and
computes each rendered texture's lifetime for the renderer's aliasing.

Roles of the node types (``NodeType.role``) drive it; pin names are those of
the format-1 vocabulary:

* a pass *writes* a texture through ``pass.outputs -> output.pass`` and
  ``output.target -> texture.write``, or ``pass.depth -> texture.write``;
* a pass *reads* a texture linked into its ``textures`` pin, or into any value
  node (a ``sampler2D`` function parameter, say) reached backwards through
  value links from its outputs' ``value`` pins and from its ``uniforms``,
  ``functions`` and ``varyings`` pins;
* ``a.done -> b.after`` makes ``b`` follow ``a``;
* a pass that blends onto a texture runs after the passes that replace it,
  and after the readers of the texture that lead to it (so a glow can read
  the frame and add itself back onto it); other readers come after it.

No OpenGL, no GUI, no code generation here, and the document is never changed.
"""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass, field

import networkx as nx

import nodes  # noqa: F401  (registers the built-in node types)
from codegen.errors import Diagnostic, GraphCycleError, GraphFormatError
from codegen.ir import SEMANTICS
from codegen.lifetimes import lifetimes
from nodegraph.checks import node_type_of
from nodegraph.document import Document, with_node_types

#: tie-break of the topological sort, before the node id
SEMANTICS_ORDER = {name: rank for rank, name in enumerate(SEMANTICS)}

_NO_BLEND = (None, False, "", "none", "off", "replace")


@dataclass
class Schedule:
    """The result of :func:`schedule`.

    Attributes
    ----------
    passes : list of str
        Ids of the live passes, in the order they run.
    culled : list of str
        Ids of the passes dropped because nothing shown or kept depends on
        them, sorted.
    lifetimes : dict of str to (int, int)
        Rendered texture id -> (index in ``passes`` of its first writer,
        index of its last reader). Textures shown on screen or kept last to
        the end of the frame. Only textures a live pass writes appear.
    reads, writes : dict of str to list of str
        Pass id -> ids of the textures it samples / renders into, in link
        order, for every pass (culled ones too).
    graph : networkx.DiGraph
        Passes, textures and the screen node; edges ``pass -> texture``
        (``kind="write"``, or ``"blend"`` when the pass blends onto it),
        ``texture -> pass`` (``"read"``), ``pass -> pass`` (``"after"``) and
        ``texture -> screen`` (``"show"``). It may loop through a ``"blend"``
        edge: a pass that reads a texture and leads to a pass blending onto
        it runs before that pass.
    screen : str or None
        Id of the texture shown by the ``screen`` node.
    kept : list of str
        Ids of the textures with ``keep`` set, sorted.
    outputs : dict of str to list of str
        Pass id -> ids of its ``output`` nodes, in link order.
    """

    passes: list[str]
    culled: list[str]
    lifetimes: dict[str, tuple[int, int]]
    reads: dict[str, list[str]]
    writes: dict[str, list[str]]
    graph: nx.DiGraph
    screen: str | None = None
    kept: list[str] = field(default_factory=list)
    outputs: dict[str, list[str]] = field(default_factory=dict)


def _types_and_roles(doc: Document) -> tuple[dict, dict[str, str | None]]:
    types = {nid: node_type_of(n) for nid, n in doc.nodes.items()}
    return types, {nid: getattr(cls, "role", None) for nid, cls in types.items()}


@dataclass
class _Indexed:
    """A document as every step of :func:`schedule` reads it: nodes by role, parameters, links by end."""

    doc: Document
    roles: dict[str, str | None]
    params: dict[str, dict]        # pass, output and texture nodes only
    pass_ids: list[str]
    texture_ids: list[str]
    screen_ids: list[str]
    into: dict[str, list]
    out_of: dict[str, list]

    def diag(self, message: str, node: str, pin: str | None = None) -> Diagnostic:
        return with_node_types([Diagnostic(message, node=node, pin=pin)], self.doc)[0]


@dataclass
class _Access:
    """What each pass writes and reads, and how."""

    writes: dict[str, list[str]]
    reads: dict[str, list[str]]
    outputs: dict[str, list[str]]
    # (pass, texture) -> True when every write of that pass into it blends
    blends: dict[tuple[str, str], bool]


def schedule(doc: Document) -> Schedule:
    """Order the passes of a document and cull the ones that show nothing.

    Parameters
    ----------
    doc : Document
        The graph, ideally already passed through
        :func:`nodegraph.checks.check_document`; nodes of unknown types are
        ignored here. Macro nodes are expanded first, on a copy, so the ids
        in the result are those of the expanded graph.

    Returns
    -------
    Schedule

    Raises
    ------
    GraphCycleError
        A pass reads a texture it writes (the message names both), or the
        dependencies form a cycle (the message prints it node by node:
        ``cycle: blur_h -> tmp -> blur_v -> tmp2 -> blur_h``).
    GraphFormatError
        No ``screen`` node and no kept texture, more than one ``screen``, a
        screen with no texture, or two passes writing one texture with no
        order between them and no blending.

    Example
    -------
    >>> s = schedule(doc)                                      # doctest: +SKIP
    >>> s.passes, s.culled, s.lifetimes["shadow_map"]          # doctest: +SKIP
    (['shadow_pass', 'surface'], [], (0, 1))
    """
    g = _indexed(doc)
    access = _reads_and_writes(g)
    after = _after_edges(g)
    graph, shown = _dependency_graph(g, access, after)
    _refuse_self_reads(g, access)
    unblended = _without_blend_edges(graph)
    _refuse_cycles(g, unblended)
    kept = _shown_or_kept(g, shown)
    sinks = [*shown, *kept]
    live = _live_passes(g, graph, sinks)
    culled = sorted(p for p in g.pass_ids if p not in live)
    writers, readers = _writers_and_readers(g, access)
    order_graph = _order_graph(g, access, writers, readers, unblended, after)
    passes = _run_order(g, order_graph, live)
    spans = lifetimes([(access.writes[p], access.reads[p]) for p in passes], to_end=sinks)
    # listed in the document's order of textures, as the effect's lifetimes are
    spans = {t: spans[t] for t in g.texture_ids if t in spans}
    return Schedule(passes=passes, culled=culled, lifetimes=spans,
                    reads=access.reads, writes=access.writes, graph=graph, screen=shown[0] if shown else None,
                    kept=kept, outputs=access.outputs)


def _indexed(doc: Document) -> _Indexed:
    """The document (macros expanded, on a copy, when it has any) indexed for the steps of :func:`schedule`."""
    types, roles = _types_and_roles(doc)
    if "macro" in roles.values():
        from nodegraph.expand import expand_macros  # only graphs with macros need it

        doc = expand_macros(doc)
        types, roles = _types_and_roles(doc)
    # Only these roles have parameters the schedule reads (semantics, blend, keep);
    # they are only read, so views rather than copies.
    params = {nid: types[nid].params_view(n.params) for nid, n in doc.nodes.items()
              if roles[nid] in ("pass", "output", "texture")}
    # only linked nodes get a list: 100 000 loose nodes made 200 000 empty ones for the collector to walk
    into: dict[str, list] = {}
    out_of: dict[str, list] = {}
    for link in doc.links:
        if link.src in doc.nodes and link.dst in doc.nodes:
            out_of.setdefault(link.src, []).append(link)
            into.setdefault(link.dst, []).append(link)
    return _Indexed(doc=doc, roles=roles, params=params,
                    pass_ids=[nid for nid, r in roles.items() if r == "pass"],
                    texture_ids=[nid for nid, r in roles.items() if r == "texture"],
                    screen_ids=[nid for nid, r in roles.items() if r == "screen"], into=into, out_of=out_of)


def _reads_and_writes(g: _Indexed) -> _Access:
    """What each pass writes (through its outputs or its depth pin) and reads."""
    roles, params = g.roles, g.params
    access = _Access(writes={}, reads={}, outputs={}, blends={})  # filled for every pass, in order
    blends = access.blends
    for p in g.pass_ids:
        # dicts as ordered sets: a pass may write or read thousands of textures
        writes: dict[str, None] = {}
        outputs: dict[str, None] = {}
        for link in g.out_of.get(p, ()):
            if link.src_pin == "outputs" and roles[link.dst] == "output":
                outputs[link.dst] = None
                blending = params[link.dst].get("blend") not in _NO_BLEND
                for target in g.out_of.get(link.dst, ()):
                    if target.src_pin == "target" and roles[target.dst] == "texture":
                        writes[target.dst] = None
                        key = (p, target.dst)
                        blends[key] = blends.get(key, True) and blending
            elif link.src_pin == "depth" and roles[link.dst] == "texture":
                writes[link.dst] = None
                blends[(p, link.dst)] = False
        access.writes[p] = list(writes)
        access.outputs[p] = list(outputs)
        access.reads[p] = _find_reads(g, p, access.outputs[p])
    return access


def _find_reads(g: _Indexed, p: str, outputs: list[str]) -> list[str]:
    """Everything upstream of the pass's own inputs and of its outputs' inputs, through value nodes,
    belongs to the pass: the textures found there, in the order found."""
    reads: dict[str, None] = {}
    seen: set[str] = set()
    frontier = deque(k for k in g.into.get(p, ()) if k.dst_pin != "after")
    for o in outputs:
        frontier.extend(k for k in g.into.get(o, ()) if k.dst_pin != "pass")
    while frontier:
        link = frontier.popleft()
        role = g.roles[link.src]
        if role == "texture":
            reads[link.src] = None
        elif role == "value" and link.src not in seen:
            seen.add(link.src)
            frontier.extend(g.into.get(link.src, ()))
    return list(reads)


def _after_edges(g: _Indexed) -> list[tuple[str, str]]:
    """The ``a.done -> b.after`` links between passes, as ``(a, b)``."""
    roles = g.roles
    return [(k.src, k.dst) for k in g.doc.links
            if k.src_pin == "done" and k.dst_pin == "after"
            and roles.get(k.src) == "pass" and roles.get(k.dst) == "pass"]


def _dependency_graph(g: _Indexed, access: _Access, after) -> tuple[nx.DiGraph, list[str]]:
    """The graph of passes, textures and the screen (see :class:`Schedule`), and the textures shown."""
    graph = nx.DiGraph()
    for nid in (*g.pass_ids, *g.texture_ids, *g.screen_ids):
        graph.add_node(nid, role=g.roles[nid], type=g.doc.nodes[nid].type)
    for p in g.pass_ids:
        for t in access.writes[p]:
            graph.add_edge(p, t, kind="blend" if access.blends[(p, t)] else "write")
        for t in access.reads[p]:
            graph.add_edge(t, p, kind="read")
    for a, b in after:
        graph.add_edge(a, b, kind="after")
    shown: dict[str, None] = {}
    for s in g.screen_ids:
        for link in g.into.get(s, ()):
            if link.dst_pin == "image" and g.roles[link.src] == "texture":
                graph.add_edge(link.src, s, kind="show")
                shown[link.src] = None
    return graph, list(shown)


def _refuse_self_reads(g: _Indexed, access: _Access) -> None:
    self_rw = []
    for p in g.pass_ids:
        reads = set(access.reads[p])
        self_rw += [(p, t) for t in access.writes[p] if t in reads]
    if self_rw:
        found = [g.diag(f"pass '{p}' reads and writes texture '{t}': a pass cannot sample its own target; "
                        f"render into another texture and read that one", p) for p, t in self_rw]
        p, t = self_rw[0]
        raise GraphCycleError(found[0].message if len(found) == 1 else f"{len(found)} passes read their own targets",
                              [p, t], found)


def _without_blend_edges(graph: nx.DiGraph) -> nx.DiGraph:
    """The dependency graph without its blending writes: the graph that has to be acyclic.

    A pass blending onto a texture makes a new version of it: passes that
    read the texture and lead to that pass read the version before it (a
    glow reads the frame, is blurred, and is added back onto the frame). So
    a loop through a blending write is no cycle.
    """
    blend_edges = [(u, v) for u, v, kind in graph.edges(data="kind") if kind == "blend"]
    if not blend_edges:
        return graph  # only read from here on
    unblended = nx.DiGraph(graph)
    unblended.remove_edges_from(blend_edges)
    return unblended


def _refuse_cycles(g: _Indexed, unblended: nx.DiGraph) -> None:
    # Asking whether the graph is acyclic is much cheaper than searching it for a
    # cycle, so the search runs only to print the cycle there is.
    edges = None if nx.is_directed_acyclic_graph(unblended) else nx.find_cycle(unblended)
    if edges:
        cycle = [u for u, _ in edges]
        # Start at the first pass by id so the same cycle always prints the same way.
        start = min(range(len(cycle)), key=lambda i: (g.roles[cycle[i]] != "pass", cycle[i]))
        cycle = cycle[start:] + cycle[:start]
        text = "cycle: " + " -> ".join([*cycle, cycle[0]])
        raise GraphCycleError(text, cycle, [g.diag(text, cycle[0])])


def _shown_or_kept(g: _Indexed, shown: list[str]) -> list[str]:
    """The kept textures, sorted, once one screen shows something or something is kept."""
    screen_ids = g.screen_ids
    if len(screen_ids) > 1:
        names = ", ".join(f"'{s}'" for s in sorted(screen_ids))
        raise GraphFormatError(f"the graph has {len(screen_ids)} 'screen' nodes ({names}): only one image can be shown",
                               [g.diag(f"one of {len(screen_ids)} 'screen' nodes; only one image can be shown", s)
                                for s in sorted(screen_ids)])
    kept = sorted(t for t in g.texture_ids if g.params[t].get("keep") is True)
    if not screen_ids and not kept:
        raise GraphFormatError("the graph has no 'screen' node: nothing is shown")
    if screen_ids and not shown and not kept:
        s = screen_ids[0]
        message = "the screen shows nothing: link a texture's 'read' pin to its 'image' pin"
        raise GraphFormatError(message, [g.diag(message, s, "image")])
    return kept


def _live_passes(g: _Indexed, graph: nx.DiGraph, sinks: list[str]) -> set[str]:
    """The passes something shown or kept depends on."""
    # one walk against the edges from all the sinks together, rather than one per sink
    pred = graph.pred
    seen = set(sinks)
    frontier = list(seen)
    while frontier:
        node = frontier.pop()
        for u in pred[node]:
            if u not in seen:
                seen.add(u)
                frontier.append(u)
    return {n for n in seen if g.roles[n] == "pass"}


def _writers_and_readers(g: _Indexed, access: _Access) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    """Texture id -> the passes writing it, and -> the passes reading it, in pass order."""
    writers: dict[str, list[str]] = {}
    readers: dict[str, list[str]] = {}
    for p in g.pass_ids:
        for t in access.writes[p]:
            writers.setdefault(t, []).append(p)
        for t in access.reads[p]:
            readers.setdefault(t, []).append(p)
    return writers, readers


def _order_graph(g: _Indexed, access: _Access, writers, readers, unblended: nx.DiGraph, after) -> nx.DiGraph:
    """Passes ordered among themselves: writers before readers, ``after`` links, then blending writers."""
    order_graph = nx.DiGraph()
    order_graph.add_nodes_from(g.pass_ids)
    for t, ws in writers.items():
        rs = readers.get(t, ())
        feeds = _feeding(unblended, rs, [w for w in ws if access.blends[(w, t)]])
        for w in ws:
            if access.blends[(w, t)]:
                order_graph.add_edges_from((r, w) if feeds(r, w) else (w, r) for r in rs)
            else:
                order_graph.add_edges_from((w, r) for r in rs)
    order_graph.add_edges_from(after)
    order_graph.add_edges_from(_writer_order(g, access, writers, order_graph))
    return order_graph


def _feeding(unblended: nx.DiGraph, readers, blenders: list[str]):
    """``feeds(r, w)``: whether reader ``r`` of a texture leads to ``w``, a pass blending onto it.

    Each walk of the graph costs the whole graph, so it walks from whichever
    side has fewer passes: from the readers, or back from the blending writers
    (one light blending onto a frame read by one pass, or many lights onto it).
    """
    if not readers or not blenders:
        return lambda r, w: False  # never asked: no reader, or no blending writer
    if len(set(readers)) < len(blenders):
        below = {r: nx.descendants(unblended, r) for r in readers}
        return lambda r, w: w in below[r]
    above = {w: nx.ancestors(unblended, w) for w in blenders}
    return lambda r, w: r in above[w]


def _writer_order(g: _Indexed, access: _Access, writers, order_graph: nx.DiGraph) -> list[tuple[str, str]]:
    """The order between two passes writing one texture that nothing else orders: the one that replaces
    it first, the one that blends onto it after. Refused when neither blends."""
    problems = []
    implicit = []
    related: dict[str, set[str]] = {}  # a replacing writer -> the passes ordered before or after it

    def ordered(replacing: str, other: str) -> bool:
        if replacing not in related:
            related[replacing] = nx.descendants(order_graph, replacing) | nx.ancestors(order_graph, replacing)
        return other in related[replacing]

    for t, ps in writers.items():
        # Two writers that both blend need no order, so only pairs with a writer that
        # replaces the texture are visited (in the same order as all pairs would be):
        # a thousand lights blending onto one frame are not a million pairs.
        replacing = [j for j, p in enumerate(ps) if not access.blends[(p, t)]]
        for i, a in enumerate(ps):
            blend_a = access.blends[(a, t)]
            later = range(i + 1, len(ps)) if not blend_a else replacing[bisect.bisect_right(replacing, i):]
            for j in later:
                b = ps[j]
                blend_b = access.blends[(b, t)]
                replacer, other = (b, a) if blend_a else (a, b)
                if ordered(replacer, other):
                    continue
                if not blend_a and not blend_b:
                    problems.append(g.diag(
                        f"texture '{t}' is written by passes '{a}' and '{b}' with no order between them: "
                        f"link '{a}.done' to '{b}.after' (or the reverse), or let one of them blend into it", t))
                elif blend_a != blend_b:
                    # The pass that replaces the texture goes first, the one that blends onto it after.
                    implicit.append((b, a) if blend_a else (a, b))
    if problems:
        raise GraphFormatError(problems[0].message if len(problems) == 1
                               else f"{len(problems)} textures have unordered writers", problems)
    return implicit


def _run_order(g: _Indexed, order_graph: nx.DiGraph, live: set[str]) -> list[str]:
    """The live passes in the order they run: by dependencies, then semantics, then id."""
    pass_ids = g.pass_ids
    # a view filters every step of the sort; with nothing culled the graph itself does
    live_graph = order_graph if len(live) == len(pass_ids) else order_graph.subgraph(p for p in pass_ids if p in live)
    semantics = {p: SEMANTICS_ORDER.get(g.params[p].get("semantics"), SEMANTICS_ORDER["surface"]) for p in pass_ids}
    try:
        return list(nx.lexicographical_topological_sort(live_graph, key=lambda p: (semantics[p], p)))
    except nx.NetworkXUnfeasible:  # only the implicit blend order can add a cycle here
        cycle = [u for u, _ in nx.find_cycle(live_graph)]
        text = "cycle: " + " -> ".join([*cycle, cycle[0]]) + " (through the order of blending writers)"
        raise GraphCycleError(text, cycle, [g.diag(text, cycle[0])]) from None
