"""Value-link composition: turn the value links into an output's ``value`` pin into GLSL.

Each node's type says what GLSL its value pins stand for, through its
``value_expression`` hook (``nodes.hooks``); this module follows the links,
converts between types and keeps the record. With the built-in types: a
``function`` whose ``result`` is linked into an output's ``value`` is called
there; its linked parameters become nested calls (other functions), uniform
names, literals (constants), varying names, texture names (for
``sampler2D`` parameters) or implicit uniforms (a camera's or light's value
pins, updated by the renderer each frame); unlinked parameters take the
function node's ``defaults``. A function reached more than once is computed
once into a temporary. Only ``float -> vecN`` and ``vec3 -> vec4`` convert
implicitly; any other mismatch is a :class:`PinTypeError` naming both pins.

The names this module makes up (implicit uniforms, temporaries) come from
:class:`GeneratedNames`, which never hands out a GLSL word, a name of the
generated shader (docs/generated-glsl.md), a symbol of the graph or a name
it has already given: the user never chose them, so they must never be the
cause of a collision.

Composition runs in three stages (as code generators for node graphs do):
infer types and count uses, then emit temporaries in dependency order, then
the final write. The graph is duck-typed (``nodes`` dict and ``links`` list,
as ``nodegraph.document.Document`` has), so this module never imports the
document layer. No OpenGL and no GUI here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from codegen import names as reserved
from codegen.samplers import SAMPLER_TYPES
from nodes import glsl_types
from nodes.errors import GraphCycleError, GraphFormatError, PinTypeError
from nodes.registry import get_type


@dataclass(frozen=True)
class ImplicitUniform:
    """A uniform made for a camera or light value pin linked straight into a function."""

    name: str
    type: str
    node: str
    pin: str


@dataclass
class Composition:
    """The code of one output and everything it pulled into the pass.

    ``code`` holds the temporaries and ends in ``TARGET = EXPR;``.
    The lists hold node ids in first-use order (``functions``: callees
    before callers), without duplicates.
    """

    code: str
    value_type: str
    functions: list[str] = field(default_factory=list)
    uniforms: list[str] = field(default_factory=list)
    varyings: list[str] = field(default_factory=list)
    textures: list[str] = field(default_factory=list)
    implicit_uniforms: list[ImplicitUniform] = field(default_factory=list)


def implicit_uniform_name(node_id: str, pin: str) -> str:
    """First choice of GLSL name for the implicit uniform of ``node_id.pin`` (``light_cam_view_projection``).

    :meth:`GeneratedNames.implicit_uniform` takes another when this one is not free.
    """
    return f"{node_id}_{pin}"


_UNDERSCORES = re.compile(r"__+")
# the parameter types a texture's read pin feeds
_SAMPLER_TYPES = SAMPLER_TYPES


class GeneratedNames:
    """The names composition makes up, each free of every other name of the program.

    A first choice (``cam_position`` for an implicit uniform, ``out_noise``
    for a temporary) is kept when it is free; otherwise runs of ``_`` are
    folded (GLSL reserves names containing ``__``), a leading ``gl_`` gets a
    prefix, and ``_2``, ``_3`` ... are tried in turn. A name is free when it
    is no GLSL keyword, reserved word or built-in function, no name the
    generator declares (built-in uniforms such as ``camera_position``,
    attributes, the lights and material blocks), none of ``taken`` (the
    graph's own symbols: see :func:`graph_symbols`) and none already given.

    The same request always gets the same name, so an implicit uniform keeps
    its name in every pass that uses it.

    Parameters
    ----------
    taken : iterable of str
        Names the graph's own nodes declare.

    Examples
    --------
    >>> names = GeneratedNames({"cam_position"})
    >>> names.implicit_uniform("cam", "position"), names.implicit_uniform("camera", "position")
    ('cam_position_2', 'camera_position_2')
    """

    def __init__(self, taken=()) -> None:
        self.taken: set[str] = set(taken)
        self.given: dict[tuple[str, str, str], str] = {}
        # base -> the suffix to try next: every earlier candidate was not free, and a
        # name once not free stays so, so many requests of one base do not retry them all
        self._next: dict[str, int] = {}

    def avoid(self, name: str) -> None:
        """Keep ``name`` out of every name given from now on."""
        self.taken.add(name)

    def implicit_uniform(self, node_id: str, pin: str) -> str:
        """The uniform holding the camera's or light's ``pin`` value (``cam_view_projection``)."""
        return self._name(("uniform", node_id, pin), implicit_uniform_name(node_id, pin), "u")

    def temporary(self, output_id: str, function_id: str) -> str:
        """The local variable holding a function's value in an output's code (``out_noise``)."""
        return self._name(("temporary", output_id, function_id), f"{output_id}_{function_id}", "t")

    def _free(self, name: str) -> bool:
        return (name not in self.taken and reserved.glsl_owner(name) is None
                and reserved.project_owner(name) is None)

    def _name(self, key: tuple[str, str, str], first: str, prefix: str) -> str:
        name = self.given.get(key)
        if name is not None:
            return name
        base = _UNDERSCORES.sub("_", first)
        if base.startswith("gl_"):
            base = f"{prefix}_{base}"
        k = self._next.get(base)
        name, k = (base, 2) if k is None else (f"{base}_{k}", k + 1)
        while not self._free(name):
            name, k = f"{base}_{k}", k + 1
        self._next[base] = k
        self.taken.add(name)
        self.given[key] = name
        return name


def graph_symbols(graph) -> set[str]:
    """Every GLSL name the nodes of ``graph`` may declare or refer to in some pass.

    What each node's type says through its ``glsl_symbols`` hook: the names
    of uniform, varying (with its ``vs_``, ``tout_`` and ``tin_`` forms),
    texture and image nodes, the names of function nodes' functions, and the
    identifiers in function nodes' default expressions (they are pasted into
    calls). Nodes of unknown types are left to the checks.
    :class:`GeneratedNames` keeps its names clear of them.
    """
    found: set[str] = set()
    for node in graph.nodes.values():
        ntype = _type_or_none(node)
        if ntype is not None:
            found.update(ntype.glsl_symbols(node))
    return found


def _type_or_none(node):
    try:
        return get_type(node.type, node=node.id)
    except GraphFormatError:
        return None


def links_into(graph) -> dict[tuple[str, str], list]:
    """Index of a graph's links by ``(destination node, destination pin)``, for :func:`compose_output`."""
    into: dict[tuple[str, str], list] = {}
    for link in graph.links:
        into.setdefault((link.dst, link.dst_pin), []).append(link)
    return into


class _Composer:
    """The composition of one output; the :class:`nodes.hooks.ValueContext` of the value hooks."""

    def __init__(self, graph, output_id: str, into=None, names: GeneratedNames | None = None):
        self.graph = graph
        self.output_id = output_id
        self.into = into if into is not None else links_into(graph)
        self.names = names if names is not None else GeneratedNames(graph_symbols(graph))
        self.counts: dict[str, int] = {}     # node id -> how often the expression reaches it
        self.result = Composition(code="", value_type="")
        self.temps: dict[str, str] = {}      # node id -> temporary name
        self.lines: list[str] = []
        # what each list of the result holds, to keep it free of repeats without scanning it
        self._listed: dict[str, set] = {"functions": set(), "uniforms": set(), "varyings": set(),
                                        "textures": set(), "implicit_uniforms": set()}
        self._path: set[str] = set()         # the nodes of the stack ``count`` is in

    # ---- what the hooks may ask (nodes.hooks.ValueContext) -------------------------
    def node(self, node_id: str):
        try:
            return self.graph.nodes[node_id]
        except KeyError:
            raise GraphFormatError(f"link names missing node '{node_id}'", node=node_id) from None

    def input(self, node_id: str, pin: str, want: str | None) -> str | None:
        link = self.link_into(node_id, pin)
        return None if link is None else self.expr(link, want)[0]

    def uses(self, node_id: str) -> int:
        return self.counts.get(node_id, 0)

    def temporary_of(self, node_id: str) -> str | None:
        return self.temps.get(node_id)

    def temporary(self, node_id: str, decl_type: str, code: str) -> str:
        temp = self.names.temporary(self.output_id, node_id)
        self.lines.append(f"{decl_type} {temp} = {code};")
        self.temps[node_id] = temp
        return temp

    def use_function(self, node_id: str) -> None:
        self._add("functions", node_id)

    def use_uniform(self, node_id: str) -> None:
        self._add("uniforms", node_id)

    def use_varying(self, node_id: str) -> None:
        self._add("varyings", node_id)

    def use_texture(self, node_id: str) -> None:
        self._add("textures", node_id)

    def implicit_uniform(self, node_id: str, pin: str, glsl_type: str) -> str:
        u = ImplicitUniform(self.names.implicit_uniform(node_id, pin), glsl_type, node_id, pin)
        self._add("implicit_uniforms", u)
        return u.name

    # ---- helpers ---------------------------------------------------------
    def link_into(self, node_id: str, pin: str):
        links = self.into.get((node_id, pin), [])
        if len(links) > 1:
            srcs = ", ".join(f"'{k.src}.{k.src_pin}'" for k in links)
            raise GraphFormatError(f"pin '{pin}' of node '{node_id}' takes one link, got {len(links)} (from {srcs})",
                                   node=node_id, pin=pin)
        return links[0] if links else None

    def _add(self, kind: str, item) -> None:
        """Append ``item`` to the result's list ``kind`` unless it is there."""
        listed = self._listed[kind]
        if item not in listed:
            listed.add(item)
            getattr(self.result, kind).append(item)

    # ---- stage 1: use counts and cycles ---------------------------------------
    def count(self, link, stack: list[str]) -> None:
        src = self.node(link.src)
        ntype = _type_or_none(src)
        if ntype is None:
            return  # stage 2 names the unknown type
        if link.src in self._path:
            cycle = stack[stack.index(link.src):] + [link.src]
            raise GraphCycleError("value links form a cycle: " + " -> ".join(cycle), cycle)
        self.counts[link.src] = self.counts.get(link.src, 0) + 1
        pins = ntype.value_inputs(src, link.src_pin, self)
        if not pins:
            return
        stack.append(link.src)  # the path from the output down to here, for the cycle message
        self._path.add(link.src)
        for pin in pins:
            inner = self.link_into(link.src, pin)
            if inner is not None:
                self.count(inner, stack)
        stack.pop()
        self._path.discard(link.src)

    # ---- stage 2: expressions ----------------------------------------------
    def expr(self, link, want: str | None) -> tuple[str, str]:
        """Expression and type for the value arriving over ``link``, converted to ``want``."""
        src = self.node(link.src)
        code, have = self.source(src, link.src_pin, link)
        if want is None or want == "any":
            return code, have
        if want in _SAMPLER_TYPES and have == "texture":
            # a cube node is declared samplerCube, a depth texture with a compare function
            # sampler2DShadow, any other sampler2D
            shadow = src.params.get("compare", "none") not in ("none", None)
            have_as = "samplerCube" if src.type == "cube" else "sampler2DShadow" if shadow else "sampler2D"
            if have_as != want:
                read_as = {"samplerCube": "samplerCube (it is a cube texture)",
                           "sampler2DShadow": "sampler2DShadow (it has a compare function)",
                           "sampler2D": "sampler2D (compare is none)"}[have_as]
                raise PinTypeError(f"pin '{link.dst_pin}' of node '{link.dst}' expects {want}, got texture "
                                   f"'{link.src}', which is read as {read_as}", node=link.dst, pin=link.dst_pin)
            return code, want
        # a texture fits only a sampler, and a sampler takes nothing but a texture
        fits = (want not in _SAMPLER_TYPES and have != "texture" and glsl_types.is_value_type(have)
                and glsl_types.conversion(have, want) is not None)
        if not fits:
            raise PinTypeError(f"pin '{link.dst_pin}' of node '{link.dst}' expects {want}, "
                               f"got {have} from '{link.src}.{link.src_pin}'", node=link.dst, pin=link.dst_pin)
        return glsl_types.convert(code, have, want), want

    def source(self, src, pin: str, link) -> tuple[str, str]:
        found = get_type(src.type, node=src.id).value_expression(src, pin, self)
        if found is None:
            raise PinTypeError(f"pin '{link.dst_pin}' of node '{link.dst}' expects a GLSL value, "
                               f"got '{src.id}.{pin}' of a {src.type} node", node=link.dst, pin=link.dst_pin)
        return found


def compose_output(graph, output_id: str, target_name: str, target_type: str, into=None,
                   names: GeneratedNames | None = None) -> Composition:
    """Compose the code of output node ``output_id`` from the value linked into its ``value`` pin.

    Parameters
    ----------
    graph
        Anything with ``nodes`` (id -> node with ``id``, ``type``, ``params``)
        and ``links`` (with ``src``, ``src_pin``, ``dst``, ``dst_pin``).
    output_id : str
        The output node.
    target_name : str
        The GLSL name of the texture written (the output variable).
    target_type : str
        The output variable's GLSL type (by the texture's channel count).
    into : dict, optional
        :func:`links_into` of ``graph``, when the caller composes many outputs of one graph.
    names : GeneratedNames, optional
        Where implicit uniforms and temporaries get their names; one table
        for all the outputs of a graph keeps those names apart. None makes
        one from :func:`graph_symbols` of ``graph``.

    Returns
    -------
    Composition
        ``code`` such as ``"color_buffer = vec4(shading(), 1.0);"``.

    Raises
    ------
    PinTypeError
        A value does not fit its pin; the message names both pins.
    GraphFormatError
        The output's ``value`` is not linked, or a parameter is unlinked and has no default.
    GraphCycleError
        Function results feed each other in a circle.
    """
    comp = _Composer(graph, output_id, into, names)
    comp.names.avoid(target_name)  # a temporary of that name would hide the output variable
    link = comp.link_into(output_id, "value")
    if link is None:
        raise GraphFormatError(f"pin 'value' of node '{output_id}' is not linked", node=output_id, pin="value")
    comp.count(link, [])
    expr, vtype = comp.expr(link, target_type)
    comp.lines.append(f"{target_name} = {expr};")
    comp.result.code = "\n".join(comp.lines)
    comp.result.value_type = vtype
    return comp.result
