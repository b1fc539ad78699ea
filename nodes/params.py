"""Parameter values: what each :class:`nodes.registry.ParamSpec` kind accepts, in the one wording every check reports.

:func:`param_problem` judges one value against its spec (JSON shape for the
kind, ``choices``, ``minimum``/``maximum``) and says what was expected:
``"expects a whole number from 1 to 32, got 40"``. The graph layer's checks
report it for every parameter a node sets (:func:`param_message`), and a
node type's own ``check`` reports it for the parameters whose limits it
relies on (``nodes.macros.spec_problems``), so a limit reads the same
wherever it is found. :func:`parse_size` reads the ``size`` kind, which
every node making a texture has; :func:`name_problems` checks a ``name``
parameter, the GLSL name of the node's symbol.

What only a node type knows (a value that fits a GLSL type, say) is left to
its ``check``. No document, no OpenGL and no GUI here.
"""

from __future__ import annotations

import difflib
import json

from codegen.functions import foreign_character
from codegen.ir import Size
from codegen.names import is_identifier
from nodes.errors import ParamValueError
from nodes.glsl_types import float32_problem
from nodes.numbers import is_number, number_problem, shown_number
from nodes.registry import ParamSpec

# kind -> how many numbers its list holds
_VECTOR_SIZES = {"vec2": 2, "vec3": 3, "vec4": 4, "color": 3}
# the largest side of a texture, in pixels
_MAX_SIDE = 16384
# the largest {"scale": s}
_MAX_SCALE = 8


def shown(value, limit: int = 60) -> str:
    """``value`` as a message shows it: its JSON text, cut to ``limit`` characters."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and not is_number(value):
        return shown_number(value)  # json.dumps would write NaN, or refuse an integer of 4300 digits
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def close_matches(word: str, choices) -> list[str]:
    """Up to three of ``choices`` that look like ``word``, best first (for "did you mean" hints)."""
    return difflib.get_close_matches(word, list(choices), n=3, cutoff=0.6)


def parse_size(value) -> Size:
    """The IR size of a ``size`` parameter.

    ``"viewport"`` -> ``Size()``, ``[w, h]`` -> ``Size(w, h)``,
    ``{"scale": s}`` -> ``Size(scale=s)``.

    Raises
    ------
    ParamValueError
        For any other shape, non-positive sizes or scales.
    """
    if value == "viewport":
        return Size()
    if isinstance(value, (list, tuple)):
        if (len(value) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
                and value[0] > 0 and value[1] > 0 and max(value) <= _MAX_SIDE):
            return Size(int(value[0]), int(value[1]))
        raise ParamValueError(f"size [w, h] needs two whole numbers from 1 to {_MAX_SIDE}, got {value!r}")
    if isinstance(value, dict):
        scale = value.get("scale")
        if (set(value) == {"scale"} and isinstance(scale, (int, float)) and not isinstance(scale, bool)
                and 0 < scale <= _MAX_SCALE):
            return Size(scale=float(scale))
        raise ParamValueError(f"size {{'scale': s}} needs one number s with 0 < s <= {_MAX_SCALE}, got {value!r}")
    raise ParamValueError(f"size must be [w, h], \"viewport\" or {{\"scale\": s}}, got {value!r}")


def param_problem(spec: ParamSpec, value) -> str | None:
    """Why ``value`` does not fit parameter ``spec``, or None when it does.

    Checks the JSON shape for the spec's ``kind``, ``choices`` and
    ``minimum``/``maximum``, that numbers are graph numbers
    (:func:`nodes.numbers.number_problem`: finite, no larger than a double),
    that float values fit a 32-bit float and that GLSL code holds only the
    characters GLSL allows. A kind this function does not know is left to
    the node type's ``check``, as is what only the type knows.

    Example
    -------
    >>> param_problem(ParamSpec("near", "float", 0.1, minimum=0.0), -1)
    'expects a number >= 0.0, got -1'
    """
    kind = spec.kind
    if value is None:
        return None if spec.default is None else f"expects {_expected(spec)}, got null"
    if kind in ("float", "int"):
        whole = kind == "int"
        why = number_problem(value)
        if why:
            return f"expects {_expected(spec)}, got {shown(value)}, which {why}"
        if not is_number(value) or (whole and not isinstance(value, int)):
            return f"expects {_expected(spec)}, got {shown(value)}"
        if spec.minimum is not None and value < spec.minimum or spec.maximum is not None and value > spec.maximum:
            return f"expects {_expected(spec)}, got {shown(value)}"
        return None if whole else float32_problem(value)
    if kind == "bool":
        return None if isinstance(value, bool) else f"expects true or false, got {shown(value)}"
    if kind in ("str", "glsl", "path"):
        if not isinstance(value, str):
            return f"expects {_expected(spec)}, got {shown(value)}"
        foreign = foreign_character(value) if kind == "glsl" else None
        return None if foreign is None else f"line {foreign[0]}: {foreign[1]}"
    if kind == "enum":
        if value in spec.choices:
            return None
        hint = close_matches(value, [str(c) for c in spec.choices]) if isinstance(value, str) else []
        guess = f"; did you mean {shown(hint[0])}?" if hint else ""
        return f"expects one of {', '.join(shown(c) for c in spec.choices)}, got {shown(value)}{guess}"
    if kind in _VECTOR_SIZES:
        n = _VECTOR_SIZES[kind]
        if isinstance(value, list) and len(value) == n and all(is_number(v) for v in value):
            return float32_problem(value)
        return f"expects {_expected(spec)}, got {shown(value)}{_number_reason(value)}"
    if kind == "size":
        try:
            parse_size(value)
        except ParamValueError as exc:
            return exc.message
        return None
    if kind == "list":
        return None if isinstance(value, list) else f"expects a list, got {shown(value)}"
    if kind == "dict":
        return None if isinstance(value, dict) else f"expects an object, got {shown(value)}"
    if kind == "value":
        if _plain_value(value):
            return None
        return f"expects a number, a boolean or a list of them, got {shown(value)}{_number_reason(value)}"
    return None


def param_message(spec: ParamSpec, value) -> str | None:
    """:func:`param_problem` as the sentence a diagnostic on the node carries, or None.

    Example
    -------
    >>> param_message(ParamSpec("radius", "int", 4, minimum=1, maximum=32), 40)
    "parameter 'radius' expects a whole number from 1 to 32, got 40"
    """
    why = param_problem(spec, value)
    return None if why is None else f"parameter '{spec.name}' {why}"


def name_problems(params: dict) -> list[str]:
    """A problem message when the ``name`` parameter is set but is not a GLSL identifier."""
    name = params.get("name")
    if name is not None and not is_identifier(name):
        return [f"name {name!r} is not a valid GLSL identifier"]
    return []


def _plain_value(value) -> bool:
    if isinstance(value, bool) or is_number(value):
        return True
    return isinstance(value, list) and all(_plain_value(v) for v in value)


def _number_reason(value) -> str:
    """", where N is NaN ..." for the first number of ``value`` (a number or list) that is no graph number."""
    pending = [value]
    while pending:
        item = pending.pop()
        if isinstance(item, list):
            pending.extend(reversed(item))
            continue
        why = number_problem(item)
        if why:
            return f", where {shown_number(item)} {why}"
    return ""


def _expected(spec: ParamSpec) -> str:
    kind = spec.kind
    if kind in ("float", "int"):
        what = "a whole number" if kind == "int" else "a number"
        if spec.minimum is not None and spec.maximum is not None:
            return f"{what} from {spec.minimum} to {spec.maximum}"
        if spec.minimum is not None:
            return f"{what} >= {spec.minimum}"
        if spec.maximum is not None:
            return f"{what} <= {spec.maximum}"
        return what
    return {
        "bool": "true or false", "str": "a string", "glsl": "a string of GLSL", "path": "a file path (a string)",
        "vec2": "[x, y]", "vec3": "[x, y, z]", "vec4": "[x, y, z, w]", "color": "[r, g, b]",
        "size": "[w, h], \"viewport\" or {\"scale\": s}", "list": "a list", "dict": "an object",
        "enum": f"one of {', '.join(shown(c) for c in spec.choices)}",
        "value": "a number, a boolean or a list of them",
    }.get(kind, kind)
