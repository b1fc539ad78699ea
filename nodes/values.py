"""Value node types: ``uniform``, ``constant``, ``varying`` and ``function``.

Their output pins carry GLSL-typed values; value links between them compose
code (``nodes.compose``), each type saying through its hooks what GLSL its
pins stand for and what it becomes in the pass IR (``nodes.hooks``). A
``function`` node has one input pin per GLSL parameter, read from its code
by ``codegen.functions.parse_function`` (the one GLSL function parser of the
project; none is written here). No OpenGL and no GUI here.
"""

from __future__ import annotations

from functools import lru_cache

from codegen.code_cache import code_cache
from codegen.diagnostics import CodegenError, PassgraphError
from codegen.functions import foreign_character, identifiers, parse_function
from codegen.ir import STAGES, FunctionSpec, UniformSource, UniformSpec, VaryingSpec
from nodes import glsl_types
from nodes.errors import GraphFormatError, ParamValueError, PinTypeError
from nodes.hooks import glsl_name
from nodes.numbers import is_number
from nodes.params import name_problems
from nodes.registry import NodeType, ParamSpec, PinSpec, get_type, register


def try_parse(code, origin: str = "") -> tuple[FunctionSpec | None, str | None]:
    """``(spec, None)`` for parseable code, else ``(None, reason)``."""
    if not isinstance(code, str):
        return None, _EMPTY_CODE
    return _try_parse(code, origin)


_EMPTY_CODE = "code is empty: it must hold one whole GLSL function"


@code_cache
def _try_parse(code: str, origin: str) -> tuple[FunctionSpec | None, str | None]:
    # Remembered by code and node: the checks, the pins and the composition ask two or three times
    # for every function node, and the way through parse_function cost more than the answer (the code
    # itself is read once either way); code that does not parse is not read again to say why.
    try:
        return parse_function(code, origin), None
    except PassgraphError as exc:
        return None, exc.message if code.strip() else _EMPTY_CODE


@lru_cache(maxsize=256)
def _pins(name: str, type_name: str, multi: bool, doc: str = "") -> tuple[PinSpec, ...]:
    # One pin of a value type; pins are asked for at every check and link, and are frozen, so shared.
    return (PinSpec(name, type_name, multi=multi, doc=doc),)


def _check_type(params: dict, what: str, arrays: bool = True) -> list[str]:
    t = params.get("type")
    try:
        _, size = glsl_types.parse_type(t)
    except ParamValueError as exc:
        return [f"{what} type: {exc.message}"]
    if size and not arrays:
        return [f"{what} type '{t}' cannot be an array"]
    return []


@register
class Uniform(NodeType):
    """A uniform variable: a static value, or one taken each frame from a camera or light pin."""

    type_name = "uniform"
    category = "values"
    role = "value"
    doc = "A uniform of a GLSL type; link a camera or light value pin into 'value' to feed it each frame."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("type", "str", "float", doc="GLSL type, arrays as float[8]"),
        ParamSpec("stage", "enum", "fragment", choices=STAGES),
        ParamSpec("value", "value", None, doc="static value matching the type (null: zeros)"),
        ParamSpec("ui_range", "list", None, doc="[min, max] for the editor's slider"),
    )

    @classmethod
    def _type(cls, params: dict) -> str:
        t = cls.param_value(params, "type")
        return t if glsl_types.is_value_type(t) else "float"

    @classmethod
    def inputs(cls, params: dict) -> tuple[PinSpec, ...]:
        return _pins("value", cls._type(params), False, "from a camera or light value pin")

    @classmethod
    def outputs(cls, params: dict) -> tuple[PinSpec, ...]:
        return _pins("value", cls._type(params), True)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = name_problems(params) + _check_type(params, "uniform")
        if not problems and params.get("value") is not None:
            why = glsl_types.value_problem(params["type"], params["value"])
            if why:
                problems.append(f"value does not fit type {params['type']}: {why}")
        rng = params.get("ui_range")
        if rng is not None and (not isinstance(rng, list) or len(rng) != 2
                                or not all(is_number(v) for v in rng)
                                or rng[0] >= rng[1]):
            problems.append(f"ui_range must be [min, max] with min < max, got {rng!r}")
        return problems

    @classmethod
    def value_expression(cls, node, pin, ctx):
        if pin != "value":
            return None
        ctx.use_uniform(node.id)
        return glsl_name(node), cls.param_value(node.params, "type")

    @classmethod
    def glsl_symbols(cls, node):
        return (glsl_name(node),)

    @classmethod
    def lower(cls, node, ctx) -> UniformSpec:
        p = ctx.params(node.id)
        base, size = glsl_types.parse_type(p["type"])
        value = None
        if p["value"] is not None:
            try:
                value = glsl_types.flatten(p["type"], p["value"])
            except ParamValueError as exc:
                raise ctx.fail(GraphFormatError, f"uniform '{node.id}': {exc}", node.id) from None
        rng = p["ui_range"]
        return UniformSpec(name=glsl_name(node), type=base, stage=p["stage"], array=size, value=value,
                           source=cls._source(node, p["type"], ctx),
                           ui_range=tuple(float(v) for v in rng) if rng else None, origin=node.id)

    @classmethod
    def _source(cls, node, glsl_type: str, ctx) -> UniformSource | None:
        """The camera or light pin feeding the uniform each frame, or None for a static value."""
        link = ctx.one_linked(node.id, "value")
        if link is None:
            return None
        src_type = ctx.node(link.src).type
        pins = get_type(src_type, node=link.src).frame_value_pins
        if link.src_pin not in pins:
            raise ctx.fail(PinTypeError, f"pin 'value' of node '{node.id}' takes a camera or light value pin, "
                                         f"got '{link.src_ref}' of a {src_type} node", node.id, "value")
        if pins[link.src_pin] != glsl_type:
            raise ctx.fail(PinTypeError, f"pin 'value' of node '{node.id}' expects {glsl_type}, "
                                         f"got {pins[link.src_pin]} from '{link.src_ref}'", node.id, "value")
        ctx.lowered(link.src)  # the camera or light goes into the effect's tables
        return UniformSource(link.src, link.src_pin)


@register
class Constant(NodeType):
    """A constant: its value is written into the code as a GLSL literal."""

    type_name = "constant"
    category = "values"
    role = "value"
    doc = "A literal value of a GLSL type."
    params = (
        ParamSpec("type", "str", "float", doc="GLSL type"),
        ParamSpec("value", "value", 0.0, doc="value matching the type"),
    )

    @classmethod
    def outputs(cls, params: dict) -> tuple[PinSpec, ...]:
        t = cls.param_value(params, "type")
        return _pins("value", t if glsl_types.is_value_type(t) else "float", True)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = _check_type(params, "constant")
        if not problems:
            why = glsl_types.value_problem(params["type"], params.get("value"))
            if why:
                problems.append(f"value does not fit type {params['type']}: {why}")
        return problems

    @classmethod
    def value_expression(cls, node, pin, ctx):
        if pin != "value":
            return None
        vtype = cls.param_value(node.params, "type")
        try:
            return glsl_types.literal(vtype, cls.param_value(node.params, "value")), vtype
        except ParamValueError as exc:
            raise GraphFormatError(f"constant node '{node.id}': {exc}", node=node.id) from None


@register
class Varying(NodeType):
    """A value computed per vertex by ``tout_NAME()`` and interpolated to the fragment stage."""

    type_name = "varying"
    category = "values"
    role = "value"
    doc = "An interpolated value: vertex code 'T tout_NAME()', optional fragment code 'T tin_NAME(T v)'."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("type", "str", "vec4", doc="GLSL type"),
        ParamSpec("vertex", "glsl", "", doc="T tout_NAME() { ... }"),
        ParamSpec("fragment", "glsl", "", doc="optional T tin_NAME(T v) { ... }"),
        ParamSpec("flat", "bool", False),
    )

    @classmethod
    def outputs(cls, params: dict) -> tuple[PinSpec, ...]:
        t = cls.param_value(params, "type")
        return _pins("varying", t if glsl_types.is_value_type(t) else "vec4", True)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        return cls.check_code(params, params.get("name"))

    @classmethod
    def value_expression(cls, node, pin, ctx):
        if pin != "varying":
            return None
        ctx.use_varying(node.id)
        return glsl_name(node), cls.param_value(node.params, "type")

    @classmethod
    def glsl_symbols(cls, node):
        name = glsl_name(node)
        return (name, f"vs_{name}", f"tout_{name}", f"tin_{name}")

    @classmethod
    def lower(cls, node, ctx) -> VaryingSpec:
        p = ctx.params(node.id)
        name = glsl_name(node)
        problems = cls.check_code(p, name)
        if problems:
            raise ctx.fail(CodegenError, f"varying '{node.id}': {problems[0]}", node.id)
        return VaryingSpec(name=name, type=p["type"], vertex_code=p["vertex"], fragment_code=p["fragment"] or "",
                           flat=bool(p["flat"]), origin=node.id)

    @classmethod
    def check_code(cls, params: dict, name: str | None) -> list[str]:
        """Problems with the transform functions; ``name`` is the varying's GLSL name
        (None: only the ``tout_``/``tin_`` prefixes are checked)."""
        problems = name_problems(params) + _check_type(params, "varying", arrays=False)
        if problems:
            return problems
        t = params["type"]
        shown = name or "NAME"
        spec, why = try_parse(params.get("vertex"))
        if spec is None:
            problems.append(f"vertex code: {why}")
        else:
            if not spec.name.startswith("tout_") or (name and spec.name != f"tout_{name}"):
                problems.append(f"vertex code must define tout_{shown}(), found {spec.name}()")
            if spec.return_type != t or spec.params:
                problems.append(f"vertex code must have the signature '{t} tout_{shown}()', found {spec.prototype[:-1]!r}")
        frag = params.get("fragment")
        if isinstance(frag, str) and frag.strip():
            fspec, why = try_parse(frag)
            if fspec is None:
                problems.append(f"fragment code: {why}")
            else:
                stem = spec.name[len("tout_"):] if spec is not None and spec.name.startswith("tout_") else None
                want = name or stem
                if not fspec.name.startswith("tin_") or (want and fspec.name != f"tin_{want}"):
                    problems.append(f"fragment code must define tin_{want or 'NAME'}(), found {fspec.name}()")
                if fspec.return_type != t or len(fspec.params) != 1 or fspec.params[0].type != t:
                    problems.append(f"fragment code must have the signature '{t} tin_{want or 'NAME'}({t} v)', "
                                    f"found {fspec.prototype[:-1]!r}")
        elif frag not in ("", None):
            problems.append(f"fragment code must be a string, got {frag!r}")
        return problems


@code_cache
def _function_pins(code) -> tuple[tuple[PinSpec, ...], tuple[PinSpec, ...]]:
    # Pins are asked for on every check and link; the code of a node rarely changes.
    spec, _ = try_parse(code)
    result_doc = "the function's value, or the function itself for a pass"
    if spec is None:
        return (), _pins("result", "void", True, result_doc)
    ins = tuple([PinSpec(p.name, glsl_types.strip_precision(p.type)) for p in spec.params])
    # the result pin depends on the return type only: one shared tuple per type, not one per function
    return ins, _pins("result", glsl_types.strip_precision(spec.return_type), True, result_doc)


@register
class Function(NodeType):
    """A whole GLSL function; its parameters become input pins and its value the ``result`` pin."""

    type_name = "function"
    category = "values"
    role = "value"
    doc = ("A GLSL function. Link its result into an output's value to call it there, "
           "or into a pass's functions pin to make it a library function.")
    params = (
        ParamSpec("code", "glsl", "", doc="one whole GLSL function; name and signature are read from it"),
        ParamSpec("stage", "enum", "fragment", choices=STAGES),
        ParamSpec("priority", "int", 0, doc="the higher one wins when effects combine"),
        ParamSpec("defaults", "dict", {},
                  doc="values for unlinked parameters: a number or list (a literal) or a GLSL expression string"),
    )

    @classmethod
    def signature(cls, params: dict, node_id: str = "") -> FunctionSpec | None:
        """The parsed function, or None when the code does not parse."""
        spec, _ = try_parse(cls.param_value(params, "code"), node_id)
        return spec

    @classmethod
    def _code(cls, params: dict) -> str:
        code = cls.param_value(params, "code")
        return code if isinstance(code, str) else ""  # not a string: the checks report it; no pins meanwhile

    @classmethod
    def inputs(cls, params: dict) -> tuple[PinSpec, ...]:
        return _function_pins(cls._code(params))[0]

    @classmethod
    def outputs(cls, params: dict) -> tuple[PinSpec, ...]:
        return _function_pins(cls._code(params))[1]

    @classmethod
    def check(cls, params: dict) -> list[str]:
        spec, why = try_parse(params.get("code"))
        if spec is None:
            return [why]
        problems = []
        if spec.name == "main":
            problems.append("a function may not be called 'main' (reserved for the generated entry point)")
        defaults = params.get("defaults")
        if not isinstance(defaults, dict):
            return problems + [f"defaults must be an object from parameter name to value, got {defaults!r}"]
        names = {p.name: p for p in spec.params}
        for key, val in defaults.items():
            p = names.get(key)
            if p is None:
                problems.append(f"defaults names '{key}', which is not a parameter of {spec.name}() "
                                f"(parameters: {', '.join(names) or 'none'})")
            elif isinstance(val, str):
                foreign = foreign_character(val)
                if not val.strip():
                    problems.append(f"default of '{key}' is an empty expression")
                elif foreign is not None:
                    problems.append(f"default of '{key}': {foreign[1]}")
            elif p.type in ("sampler2D", "sampler2DShadow", "samplerCube"):
                problems.append(f"default of sampler parameter '{key}' must be a texture name, got {val!r}")
            else:
                why = glsl_types.value_problem(p.type, val)
                if why:
                    problems.append(f"default of '{key}' does not fit {p.type}: {why}")
        return problems

    # ---- hooks ------------------------------------------------------------------
    @classmethod
    def value_inputs(cls, node, pin, ctx):
        if ctx.uses(node.id) > 1:
            return ()  # its arguments were counted on the first visit: it is computed once
        return tuple(p.name for p in cls._called(node, ctx).params)

    @classmethod
    def value_expression(cls, node, pin, ctx):
        """A call of the function with its linked or default arguments; a temporary when reached twice.

        ``vec3 mixc(vec3 a, vec3 b, float t)`` with ``a`` linked from a
        ``noise`` function, ``b`` from uniform ``tint_color`` and ``t``
        defaulting to 0.5 is ``mixc(noise(uv), tint_color, 0.5)``.
        """
        if pin != "result":
            raise GraphFormatError(f"node '{node.id}' (function) has no output pin '{pin}' (output pins: result)",
                                   node=node.id, pin=pin)
        spec = cls._called(node, ctx)
        rtype = glsl_types.strip_precision(spec.return_type)
        temp = ctx.temporary_of(node.id)
        if temp is not None:
            return temp, rtype
        if rtype == "void":
            raise PinTypeError(f"function '{spec.name}' of node '{node.id}' returns void: its result is not a value",
                               node=node.id, pin="result")
        defaults = cls.param_value(node.params, "defaults") or {}
        args = []
        for p in spec.params:
            if p.qualifier in ("out", "inout"):
                raise CodegenError(f"parameter '{p.name}' of function '{spec.name}' (node '{node.id}') is "
                                   f"'{p.qualifier}': a function called through value links takes only input "
                                   f"parameters", node=node.id, pin=p.name)
            code = ctx.input(node.id, p.name, glsl_types.strip_precision(p.type))
            if code is None:
                if p.name not in defaults:
                    raise GraphFormatError(f"pin '{p.name}' of node '{node.id}' ({p.type} parameter of {spec.name}()) "
                                           f"is not linked and has no default", node=node.id, pin=p.name)
                code = _default_argument(node.id, p, defaults[p.name])
            args.append(code)
        ctx.use_function(node.id)
        call = f"{spec.name}({', '.join(args)})"
        if ctx.uses(node.id) > 1:
            return ctx.temporary(node.id, spec.return_type, call), rtype
        return call, rtype

    @classmethod
    def _called(cls, node, ctx) -> FunctionSpec:
        """The function's signature, refused when it cannot be called in the output being composed."""
        spec = cls.signature(node.params, node.id)
        if spec is None:
            raise CodegenError(f"function node '{node.id}' has code that is not one GLSL function", node=node.id)
        if cls.param_value(node.params, "stage") == "vertex":
            raise CodegenError(f"function '{spec.name}' of node '{node.id}' is called in output '{ctx.output_id}', "
                               f"a fragment-stage value, but its stage is 'vertex' (expected fragment or both)",
                               node=node.id)
        return spec

    @classmethod
    def glsl_symbols(cls, node):
        found = []
        spec = cls.signature(node.params)  # only the name: the parse the checks made serves
        if spec is not None:
            found.append(spec.name)
        defaults = cls.param_value(node.params, "defaults")
        if isinstance(defaults, dict):
            for value in defaults.values():
                if isinstance(value, str):
                    found.extend(identifiers(value))  # pasted into calls
        return tuple(found)

    @classmethod
    def lower(cls, node, ctx) -> FunctionSpec:
        p = ctx.params(node.id)
        try:
            return parse_function(p["code"], node.id, p["stage"], int(p["priority"]))
        except PassgraphError as exc:
            raise ctx.fail(type(exc), exc.message, node.id) from None


def _default_argument(fn_id: str, p, value) -> str:
    """The argument of an unlinked parameter: a GLSL expression as written, or a literal of a number or list."""
    if isinstance(value, str):
        return value  # a GLSL expression, e.g. "texcoord"
    try:
        return glsl_types.literal(p.type, value)
    except ParamValueError as exc:
        raise GraphFormatError(f"default of pin '{p.name}' of node '{fn_id}': {exc}", node=fn_id, pin=p.name) from None
