"""Value node types: ``uniform``, ``constant``, ``varying`` and ``function``.

Their output pins carry GLSL-typed values; value links between them compose
code (``nodes.compose``). A ``function`` node has one input pin per GLSL
parameter, read from its code by ``codegen.functions.parse_function`` (the
one GLSL function parser of the project; none is written here). No OpenGL
and no GUI here.
"""

from __future__ import annotations

import re
from functools import lru_cache

from codegen.errors import PassgraphError
from codegen.functions import parse_function
from codegen.ir import STAGES, FunctionSpec
from nodes import glsl_types
from nodes.numbers import is_number
from nodes.registry import NodeType, ParamSpec, PinSpec, register

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def parse_code(code: str, origin: str = "") -> FunctionSpec:
    """The signature and code of a whole GLSL function, as a :class:`codegen.ir.FunctionSpec`.

    Raises
    ------
    PassgraphError
        (from the parser) when ``code`` is not one GLSL function.
    """
    return parse_function(code, origin)


def try_parse(code, origin: str = "") -> tuple[FunctionSpec | None, str | None]:
    """``(spec, None)`` for parseable code, else ``(None, reason)``."""
    if not isinstance(code, str) or not code.strip():
        return None, "code is empty: it must hold one whole GLSL function"
    try:
        return parse_code(code, origin), None
    except PassgraphError as exc:
        return None, exc.message


@lru_cache(maxsize=256)
def _pins(name: str, type_name: str, multi: bool, doc: str = "") -> tuple[PinSpec, ...]:
    # One pin of a value type; pins are asked for at every check and link, and are frozen, so shared.
    return (PinSpec(name, type_name, multi=multi, doc=doc),)


def _check_name(params: dict) -> list[str]:
    name = params.get("name")
    if name is not None and (not isinstance(name, str) or not IDENT.match(name)):
        return [f"name {name!r} is not a valid GLSL identifier"]
    return []


def _check_type(params: dict, what: str, arrays: bool = True) -> list[str]:
    t = params.get("type")
    try:
        _, size = glsl_types.parse_type(t)
    except ValueError as exc:
        return [f"{what} type: {exc}"]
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
        problems = _check_name(params) + _check_type(params, "uniform")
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
    def check_code(cls, params: dict, name: str | None) -> list[str]:
        """Problems with the transform functions; ``name`` is the varying's GLSL name
        (None: only the ``tout_``/``tin_`` prefixes are checked)."""
        problems = _check_name(params) + _check_type(params, "varying", arrays=False)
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


@lru_cache(maxsize=4096)
def _function_pins(code) -> tuple[tuple[PinSpec, ...], tuple[PinSpec, ...]]:
    # Pins are asked for on every check and link; the code of a node rarely changes.
    spec, _ = try_parse(code)
    result_doc = "the function's value, or the function itself for a pass"
    if spec is None:
        return (), (PinSpec("result", "void", multi=True, doc=result_doc),)
    ins = tuple(PinSpec(p.name, glsl_types.strip_precision(p.type), doc=f"parameter {p.name} of {spec.name}()")
                for p in spec.params)
    return ins, (PinSpec("result", glsl_types.strip_precision(spec.return_type), multi=True, doc=result_doc),)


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
                if not val.strip():
                    problems.append(f"default of '{key}' is an empty expression")
            elif p.type == "sampler2D":
                problems.append(f"default of sampler parameter '{key}' must be a texture name, got {val!r}")
            else:
                why = glsl_types.value_problem(p.type, val)
                if why:
                    problems.append(f"default of '{key}' does not fit {p.type}: {why}")
        return problems
