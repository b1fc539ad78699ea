"""A small Python API for building graphs: make a graph, add nodes, link, save, compile.

Each call is checked at once against the node vocabulary, so a mistake
raises where it is made (an unknown type or parameter, a missing pin, pins
whose types do not fit) rather than at compile time. The graph is an
ordinary :class:`nodegraph.document.Document` (``Graph.document``) that the
editor, the file format and the compiler use as they are. No OpenGL and no
GUI here.

Example
-------
>>> g = Graph("Grey")
>>> scene = g.node("scene", "scene", models=[{"source": "builtin:default"}])
>>> cam = g.node("cam", "camera")
>>> surface = g.node("surface", "pass3d", attributes=["normal"])
>>> out = g.node("out", "output", code="color = vec4(vec3(0.5 + 0.5 * normal.y), 1.0);")
>>> color = g.node("color", "texture")
>>> screen = g.node("screen", "screen")
>>> g.link(scene["scene"], surface["scene"])
>>> g.link("cam.camera", "surface.camera")
>>> g.link("surface.outputs", "out.pass")
>>> g.link("out.target", "color.write")
>>> g.link("color.read", "screen.image")
>>> g.schedule().passes
['surface']
>>> g.save("grey.json")                                    # doctest: +SKIP
>>> result = g.compile()                                   # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path

import networkx as nx

from codegen.targets import target_names
from nodegraph import checks, fileformat
from nodegraph.document import Document, Link, Node
from nodegraph.json_text import jsonable
from nodes.errors import GraphFormatError

# Layout of nodes placed without a position: one column per link depth.
_COLUMN = 260.0
_ROW = 150.0
_ORIGIN = (40.0, 40.0)


class NodeRef:
    """A handle on a node of a :class:`Graph`; ``ref["pin"]`` is the ``"id.pin"`` reference."""

    def __init__(self, graph: Graph, node_id: str):
        self.graph = graph
        self.id = node_id

    @property
    def node(self) -> Node:
        return self.graph.document.node(self.id)

    @property
    def type(self) -> str:
        return self.node.type

    def __getitem__(self, pin: str) -> str:
        return f"{self.id}.{pin}"

    def pin(self, name: str) -> str:
        """The ``"id.pin"`` reference of pin ``name``."""
        return self[name]

    def set(self, /, **params) -> NodeRef:
        """Set parameters of this node (checked); return the handle."""
        self.graph.set(self.id, **params)
        return self

    def __str__(self) -> str:
        return self.id

    def __repr__(self) -> str:
        return f"NodeRef({self.id!r}, type={self.type!r})"


def _ref(value) -> str:
    return str(value)


class Graph:
    """A graph under construction.

    Parameters
    ----------
    name : str
        The graph's name (shown in generated shaders and the editor).
    description : str
        One line on what the effect does.
    size : (int, int), optional
        Viewport size in pixels (default 800x600).
    glsl : str, optional
        Default GLSL target: the name of one of :data:`codegen.targets.TARGETS`
        (``"330"``, ``"300es"`` ...).

    Attributes
    ----------
    document : Document
        The graph itself.
    """

    def __init__(self, name: str = "untitled", description: str = "", size=None, glsl: str | None = None):
        self.document = Document(name, description)
        if size is not None:
            self.document.settings["size"] = [int(size[0]), int(size[1])]
        if glsl is not None:
            if glsl not in target_names():
                raise GraphFormatError(f"GLSL target must be one of {', '.join(target_names())}, got {glsl!r}")
            self.document.settings["glsl"] = glsl
        self._placed: set[str] = set()

    @classmethod
    def load(cls, path) -> Graph:
        """A builder over a graph file; nodes keep their positions."""
        doc = fileformat.load(path)
        g = cls.__new__(cls)
        g.document = doc
        g._placed = set(doc.nodes)
        return g

    def node(self, node_id: str, node_type: str, /, *, pos=None, params: dict | None = None, **kwargs) -> NodeRef:
        """Add a node of type ``node_type`` with the given parameters.

        Parameters
        ----------
        node_id : str
            Its id, an identifier (:func:`codegen.names.is_identifier`), unique in the graph.
        node_type : str
            A registered node type (``pass3d``, ``texture``, ``function`` ...).
        pos : (float, float), optional
            Editor position; nodes without one are laid out on save.
        params : dict, optional
            Parameter values, for names that are not Python identifiers or
            that clash with ``pos``/``params``.
        **kwargs
            More parameter values (``type="vec3"`` is the constant's
            ``type`` parameter). Tuples become lists. Only these are stored:
            the node type supplies the defaults.

        Returns
        -------
        NodeRef

        Raises
        ------
        GraphFormatError
            A bad or duplicate id, an unknown type or parameter, or a value
            of the wrong kind; nothing is added then.
        """
        params = {**(params or {}), **kwargs}
        node = Node(node_id, node_type, {k: jsonable(v, node_id, k) for k, v in params.items()},
                    (0.0, 0.0) if pos is None else (float(pos[0]), float(pos[1])))
        problems = checks.check_params(node)
        if problems:
            raise GraphFormatError(problems[0].format(), problems)
        self.document.add_node(node)
        if pos is not None:
            self._placed.add(node_id)
        return NodeRef(self, node_id)

    def set(self, node_id, /, **params) -> None:
        """Change parameters of a node (a value of None returns one to its default); checked first."""
        node_id = _ref(node_id)
        current = self.document.node(node_id)
        trial = current.copy()
        for key, value in params.items():
            if value is None:
                trial.params.pop(key, None)
            else:
                trial.params[key] = jsonable(value, node_id, key)
        problems = checks.check_params(trial)
        if problems:
            raise GraphFormatError(problems[0].format(), problems)
        for key in params:
            self.document.set_param(node_id, key, trial.params.get(key))   # set_param copies the value

    def link(self, src, dst) -> None:
        """Link output pin ``src`` to input pin ``dst`` (``"node.pin"`` strings or ``ref["pin"]``).

        Raises
        ------
        PinTypeError
            The pins' types do not fit (the message names both pins and types).
        GraphFormatError
            A missing node or pin, a link from an input or into an output, a
            second link into a pin that takes one.
        """
        link = Link.parse(_ref(src), _ref(dst))
        error = checks.link_error(self.document, link)
        if error is not None:
            raise error
        self.document.add_link(link)

    def remove(self, node_id) -> None:
        """Remove a node and its links."""
        self.document.remove_node(_ref(node_id))
        self._placed.discard(_ref(node_id))

    def check(self):
        """Every problem of the graph (:func:`nodegraph.checks.check_document`), as diagnostics."""
        return checks.check_document(self.document)

    def schedule(self):
        """The pass order (:func:`nodegraph.schedule.schedule`)."""
        from nodegraph.schedule import schedule

        return schedule(self.document)

    def layout(self) -> None:
        """Place the nodes added without a position: one column per depth along the links."""
        todo = {nid for nid in self.document.nodes if nid not in self._placed}
        if not todo:
            return
        g = nx.DiGraph()
        g.add_nodes_from(self.document.nodes)
        g.add_edges_from((k.src, k.dst) for k in self.document.links)
        depth: dict[str, int] = {}
        try:
            for nid in nx.topological_sort(g):
                depth[nid] = max((depth[p] + 1 for p in g.predecessors(nid)), default=0)
        except nx.NetworkXUnfeasible:  # a cycle (the scheduler will say so): plain order instead
            depth = {nid: i % 6 for i, nid in enumerate(self.document.nodes)}
        rows: dict[int, int] = {}
        for nid in self.document.nodes:
            column = depth[nid]
            row = rows.get(column, 0)
            rows[column] = row + 1
            if nid in todo:
                self.document.move_node(nid, (_ORIGIN[0] + column * _COLUMN, _ORIGIN[1] + row * _ROW))
        self._placed.update(todo)

    def dumps(self) -> str:
        """The graph file's text (nodes without a position are laid out first)."""
        self.layout()
        return fileformat.dumps(self.document)

    def save(self, path) -> Path:
        """Write the graph file atomically (laying out unplaced nodes); return its path."""
        self.layout()
        return fileformat.save(self.document, path)

    def compile(self, target: str | None = None):
        """Compile to GLSL: :func:`nodegraph.compiler.compile_document` on this graph.

        Parameters
        ----------
        target : str, optional
            GLSL target; default the graph's ``settings.glsl``.

        Returns
        -------
        CompileResult
            ``effect``, ``sources`` (one per pass, ``.vertex.text`` and
            ``.fragment.text``), ``schedule``, ``diagnostics``, ``document``.
        """
        from nodegraph.compiler import compile_document

        return compile_document(self.document, target=target)
