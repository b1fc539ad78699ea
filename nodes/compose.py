"""Value-link composition: turn the value links into an output's ``value`` pin into GLSL.

A ``function`` whose ``result`` is linked into an output's ``value`` is
called there. Its linked parameters become nested calls (other functions),
uniform names, literals (constants), varying names, texture names (for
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
from codegen.errors import CodegenError, GraphCycleError, GraphFormatError, PinTypeError
from codegen.functions import identifiers
from nodes import glsl_types
from nodes.registry import get_type
from nodes.scene import CAMERA_VALUE_PINS, LIGHT_VALUE_PINS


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
        name, k = base, 2
        while not self._free(name):
            name, k = f"{base}_{k}", k + 1
        self.taken.add(name)
        self.given[key] = name
        return name


def graph_symbols(graph) -> set[str]:
    """Every GLSL name the nodes of ``graph`` may declare or refer to in some pass.

    The names of uniform, varying (with its ``vs_``, ``tout_`` and ``tin_``
    forms), texture and image nodes, the names of function nodes' functions,
    and the identifiers in function nodes' default expressions (they are
    pasted into calls). :class:`GeneratedNames` keeps its names clear of them.
    """
    found: set[str] = set()
    for node in graph.nodes.values():
        t = node.type
        if t in ("uniform", "texture", "image"):
            found.add(glsl_name(node))
        elif t == "varying":
            name = glsl_name(node)
            found.update((name, f"vs_{name}", f"tout_{name}", f"tin_{name}"))
        elif t == "function":
            ftype = get_type(t, node=node.id)
            spec = ftype.signature(node.params)  # only the name: the parse the checks made serves
            if spec is not None:
                found.add(spec.name)
            defaults = ftype.param_value(node.params, "defaults")
            if isinstance(defaults, dict):
                for value in defaults.values():
                    if isinstance(value, str):
                        found.update(identifiers(value))
    return found


def glsl_name(node) -> str:
    """A node's GLSL identifier: its ``name`` param, or its id."""
    name = node.params.get("name") if isinstance(node.params, dict) else None
    return name or node.id


def links_into(graph) -> dict[tuple[str, str], list]:
    """Index of a graph's links by ``(destination node, destination pin)``, for :func:`compose_output`."""
    into: dict[tuple[str, str], list] = {}
    for link in graph.links:
        into.setdefault((link.dst, link.dst_pin), []).append(link)
    return into


class _Composer:
    def __init__(self, graph, output_id: str, into=None, names: GeneratedNames | None = None):
        self.graph = graph
        self.output_id = output_id
        self.into = into if into is not None else links_into(graph)
        self.names = names if names is not None else GeneratedNames(graph_symbols(graph))
        self.uses: dict[str, int] = {}
        self.result = Composition(code="", value_type="")
        self.temps: dict[str, str] = {}      # function node id -> temporary name
        self.specs: dict = {}                # function node id -> parsed FunctionSpec
        self.lines: list[str] = []

    # ---- helpers ---------------------------------------------------------
    def node(self, node_id: str):
        try:
            return self.graph.nodes[node_id]
        except KeyError:
            raise GraphFormatError(f"link names missing node '{node_id}'", node=node_id) from None

    def link_into(self, node_id: str, pin: str):
        links = self.into.get((node_id, pin), [])
        if len(links) > 1:
            srcs = ", ".join(f"'{k.src}.{k.src_pin}'" for k in links)
            raise GraphFormatError(f"pin '{pin}' of node '{node_id}' takes one link, got {len(links)} (from {srcs})",
                                   node=node_id, pin=pin)
        return links[0] if links else None

    def signature(self, node_id: str):
        spec = self.specs.get(node_id)
        if spec is None:
            spec = self.specs[node_id] = self._signature(node_id)
        return spec

    def _signature(self, node_id: str):
        node = self.node(node_id)
        ftype = get_type(node.type, node=node_id)
        spec = ftype.signature(node.params, node_id)
        if spec is None:
            raise CodegenError(f"function node '{node_id}' has code that is not one GLSL function", node=node_id)
        stage = ftype.param_value(node.params, "stage")
        if stage == "vertex":
            raise CodegenError(f"function '{spec.name}' of node '{node_id}' is called in output '{self.output_id}', "
                               f"a fragment-stage value, but its stage is 'vertex' (expected fragment or both)",
                               node=node_id)
        return spec

    @staticmethod
    def _add(lst: list, item) -> None:
        if item not in lst:
            lst.append(item)

    # ---- stage 1: types and use counts -------------------------------------
    def count(self, link, stack: list[str]) -> None:
        src = self.node(link.src)
        if src.type != "function":
            return
        if link.src in stack:
            cycle = stack[stack.index(link.src):] + [link.src]
            raise GraphCycleError("value links form a cycle: " + " -> ".join(cycle), cycle)
        self.uses[link.src] = self.uses.get(link.src, 0) + 1
        if self.uses[link.src] > 1:
            return  # its arguments were counted on the first visit
        spec = self.signature(link.src)
        stack.append(link.src)  # the path from the output down to here, for the cycle message
        for p in spec.params:
            inner = self.link_into(link.src, p.name)
            if inner is not None:
                self.count(inner, stack)
        stack.pop()

    # ---- stage 2: expressions ----------------------------------------------
    def expr(self, link, want: str | None) -> tuple[str, str]:
        """Expression and type for the value arriving over ``link``, converted to ``want``."""
        src = self.node(link.src)
        code, have = self.source(src, link.src_pin, link)
        if want is None or want == "any":
            return code, have
        if want == "sampler2D" and have == "texture":
            return code, want
        # a texture fits only a sampler2D, and a sampler2D takes nothing but a texture
        fits = (want != "sampler2D" and have != "texture" and glsl_types.is_value_type(have)
                and glsl_types.conversion(have, want) is not None)
        if not fits:
            raise PinTypeError(f"pin '{link.dst_pin}' of node '{link.dst}' expects {want}, "
                               f"got {have} from '{link.src}.{link.src_pin}'", node=link.dst, pin=link.dst_pin)
        return glsl_types.convert(code, have, want), want

    def source(self, src, pin: str, link) -> tuple[str, str]:
        t = src.type
        if t == "function":
            if pin != "result":
                raise GraphFormatError(f"node '{src.id}' (function) has no output pin '{pin}' (output pins: result)",
                                       node=src.id, pin=pin)
            return self.call(src.id)
        ntype = get_type(t, node=src.id)
        params = {k: ntype.param_value(src.params, k) for k in ("type", "value")}
        if t == "uniform" and pin == "value":
            self._add(self.result.uniforms, src.id)
            return glsl_name(src), params["type"]
        if t == "constant" and pin == "value":
            try:
                return glsl_types.literal(params["type"], params["value"]), params["type"]
            except ValueError as exc:
                raise GraphFormatError(f"constant node '{src.id}': {exc}", node=src.id) from None
        if t == "varying" and pin == "varying":
            self._add(self.result.varyings, src.id)
            return glsl_name(src), params["type"]
        if (t == "camera" and pin in CAMERA_VALUE_PINS) or (t == "light" and pin in LIGHT_VALUE_PINS):
            vtype = (CAMERA_VALUE_PINS if t == "camera" else LIGHT_VALUE_PINS)[pin]
            u = ImplicitUniform(self.names.implicit_uniform(src.id, pin), vtype, src.id, pin)
            self._add(self.result.implicit_uniforms, u)
            return u.name, vtype
        if t in ("texture", "image") and pin == "read":
            self._add(self.result.textures, src.id)
            return glsl_name(src), "texture"
        raise PinTypeError(f"pin '{link.dst_pin}' of node '{link.dst}' expects a GLSL value, "
                           f"got '{src.id}.{pin}' of a {t} node", node=link.dst, pin=link.dst_pin)

    def call(self, fn_id: str) -> tuple[str, str]:
        spec = self.signature(fn_id)
        rtype = glsl_types.strip_precision(spec.return_type)
        if fn_id in self.temps:
            return self.temps[fn_id], rtype
        if rtype == "void":
            raise PinTypeError(f"function '{spec.name}' of node '{fn_id}' returns void: its result is not a value",
                               node=fn_id, pin="result")
        node = self.node(fn_id)
        defaults = get_type("function").param_value(node.params, "defaults") or {}
        args = []
        for p in spec.params:
            if p.qualifier in ("out", "inout"):
                raise CodegenError(f"parameter '{p.name}' of function '{spec.name}' (node '{fn_id}') is '{p.qualifier}': "
                                   f"a function called through value links takes only input parameters",
                                   node=fn_id, pin=p.name)
            link = self.link_into(fn_id, p.name)
            if link is not None:
                code, _ = self.expr(link, glsl_types.strip_precision(p.type))
            elif p.name in defaults:
                code = self.default(fn_id, p, defaults[p.name])
            else:
                raise GraphFormatError(f"pin '{p.name}' of node '{fn_id}' ({p.type} parameter of {spec.name}()) "
                                       f"is not linked and has no default", node=fn_id, pin=p.name)
            args.append(code)
        self._add(self.result.functions, fn_id)
        call = f"{spec.name}({', '.join(args)})"
        if self.uses.get(fn_id, 0) > 1:
            temp = self.names.temporary(self.output_id, fn_id)
            self.lines.append(f"{spec.return_type} {temp} = {call};")
            self.temps[fn_id] = temp
            return temp, rtype
        return call, rtype

    @staticmethod
    def default(fn_id: str, p, value) -> str:
        if isinstance(value, str):
            return value  # a GLSL expression, e.g. "texcoord"
        try:
            return glsl_types.literal(p.type, value)
        except ValueError as exc:
            raise GraphFormatError(f"default of pin '{p.name}' of node '{fn_id}': {exc}", node=fn_id, pin=p.name) from None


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
