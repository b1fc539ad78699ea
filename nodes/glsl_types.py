"""GLSL-typed values in graphs: type names with array sizes, value shapes, literals, link conversions.

The node layer uses this to check a parameter value against its declared
GLSL type, to write constants as GLSL literals and to decide whether a value
link between two typed pins is allowed (exact match, ``float -> vecN`` splat,
``vec3 -> vec4`` with alpha 1.0, nothing else). The types themselves are
``codegen.glsl_types``'s table; none is listed here.

A value or type that does not fit raises :class:`codegen.errors.ParamValueError`.
Pure string and number handling: no OpenGL, no GUI, no document here.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

from codegen.errors import ParamValueError
from codegen.glsl_types import VALUE_TYPES
from codegen.names import IDENTIFIER_PATTERN

_ARRAY = re.compile(rf"({IDENTIFIER_PATTERN})\s*\[\s*(\d+)\s*\]\Z")

# What the GPU holds: every float a graph gives (a parameter, a uniform, a
# literal) becomes a 32-bit float, every int a 32-bit integer. A JSON number
# beyond these cannot be uploaded or written as a literal that means it.
FLOAT32_MAX = 3.4028234663852886e38     # the largest finite 32-bit float, (2 - 2**-23) * 2**127
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
UINT32_MAX = 2**32 - 1


PRECISIONS = ("lowp", "mediump", "highp", "precise")


def strip_precision(text: str) -> str:
    """A type without precision words: ``"highp vec2"`` -> ``"vec2"``."""
    if text.isalnum() and text not in PRECISIONS:
        return text  # the usual case, a bare type, asked for at every argument of every call
    return " ".join(w for w in text.split() if w not in PRECISIONS)


def parse_type(text: str) -> tuple[str, int]:
    """Split a type such as ``"float[8]"`` into ``("float", 8)``; scalars give array 0.

    Raises
    ------
    ParamValueError
        When ``text`` is not a GLSL value type, optionally with an array size of at least 1.
    """
    if not isinstance(text, str):
        raise ParamValueError(f"GLSL type must be a string, got {text!r}")
    return _parse_type(text)


@lru_cache(maxsize=1024)
def _parse_type(text: str) -> tuple[str, int]:
    # Cached: a graph names few types, and every check, pin and link asks again.
    text = text.strip()
    base, size = text, 0
    m = _ARRAY.match(text)
    if m:
        base, size = m.group(1), int(m.group(2))
        if size < 1:
            raise ParamValueError(f"array size of '{text}' must be at least 1")
    if base not in VALUE_TYPES:
        known = ", ".join(VALUE_TYPES)
        raise ParamValueError(f"'{text}' is not a GLSL value type (expected one of {known}, optionally with [N])")
    return base, size


def is_value_type(text: str) -> bool:
    """True for a GLSL value type (scalar, vector or matrix), with or without array size."""
    if isinstance(text, str) and "[" not in text:
        return text.strip() in VALUE_TYPES  # what parse_type decides, without raising for every pin kind
    try:
        parse_type(text)
    except ParamValueError:
        return False
    return True


def value_problem(type_name: str, value) -> str | None:
    """Why ``value`` (a JSON number, bool or list) does not fit ``type_name``, or None.

    A scalar takes a number; a vector or matrix a flat list of as many
    numbers as it has components (a matrix also a list of columns); an
    array a list of such values. ``float`` types accept ints.
    """
    try:
        flat = flatten(type_name, value)
    except ParamValueError as exc:
        return exc.message
    del flat
    return None


def flatten(type_name: str, value) -> tuple:
    """``value`` as a flat tuple of Python numbers in GLSL's (column-major) order.

    Raises
    ------
    ParamValueError
        When the type is unknown or the value's shape or scalar kinds do not fit it.
    """
    base, size = parse_type(type_name)
    kind, count = VALUE_TYPES[base]
    if size:
        if not isinstance(value, (list, tuple)) or len(value) != size:
            raise ParamValueError(f"a {type_name} value must be a list of {size} {base} values, got {value!r}")
        out: list = []
        for item in value:
            out.extend(_flatten_one(base, kind, count, item))
        return tuple(out)
    return tuple(_flatten_one(base, kind, count, value))


def _flatten_one(base: str, kind: str, count: int, value) -> list:
    if count == 1:
        items = [value]
        if isinstance(value, (list, tuple)):
            if len(value) != 1:
                raise ParamValueError(f"a {base} value must be one number, got {value!r}")
            items = list(value)
    else:
        if not isinstance(value, (list, tuple)):
            raise ParamValueError(f"a {base} value must be a list of {count} numbers, got {value!r}")
        items = []
        for v in value:
            # matrices may be given as a list of columns
            if isinstance(v, (list, tuple)) and base.startswith("mat"):
                items.extend(v)
            else:
                items.append(v)
        if len(items) != count:
            raise ParamValueError(f"a {base} value must have {count} numbers, got {len(items)} in {value!r}")
    out = []
    for v in items:
        out.append(_scalar(base, kind, v))
    return out


def _scalar(base: str, kind: str, v):
    if kind == "bool":
        if isinstance(v, bool) or v in (0, 1):
            return bool(v)
        raise ParamValueError(f"a {base} component must be true or false, got {v!r}")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParamValueError(f"a {base} component must be a number, got {v!r}")
    if kind in ("int", "uint"):
        if isinstance(v, float) and not v.is_integer():
            raise ParamValueError(f"a {base} component must be a whole number, got {v!r}")
        v = int(v)
        if kind == "uint" and v < 0:
            raise ParamValueError(f"a {base} component must not be negative, got {v!r}")
        low, high = (0, UINT32_MAX) if kind == "uint" else (INT32_MIN, INT32_MAX)
        if not low <= v <= high:
            bits = "unsigned" if kind == "uint" else "signed"
            raise ParamValueError(f"a {base} component {shown_number(v)} does not fit a 32-bit {bits} integer "
                             f"({low} to {high})")
        return v
    if isinstance(v, float) and not math.isfinite(v):
        raise ParamValueError(f"a {base} component must be finite, got {v!r}")
    if abs(v) > FLOAT32_MAX:   # compared as is: an int too large for a float has no float to check
        raise ParamValueError(f"a {base} component {shown_number(v)} does not fit a 32-bit float (max 3.4e38)")
    return float(v)


def shown_number(v) -> str:
    """A number as a message shows it: ``1e+39``, ``-7``; an int too large for a float by its magnitude."""
    if isinstance(v, int) and not isinstance(v, bool):
        if abs(v) < 10**16:
            return str(v)
        # math.log10 takes any int; float(v) fails beyond the float range
        return f"about {'-' if v < 0 else ''}1e+{int(math.log10(abs(v)))}"
    return f"{v:g}"


def float32_problem(value) -> str | None:
    """Why a number, or a list of numbers, does not fit 32-bit floats, or None.

    Only magnitudes above :data:`FLOAT32_MAX` are refused: a tiny value
    rounds to zero on the GPU, which is its nearest 32-bit float. Other
    values (booleans, strings, NaN) are left to the checks of their shape.

    Examples
    --------
    >>> float32_problem([0.0, 1e39, 2.0])
    'component 1e+39 does not fit a 32-bit float (max 3.4e38)'
    >>> float32_problem(-1e39)
    'value -1e+39 does not fit a 32-bit float (max 3.4e38)'
    >>> float32_problem([1.0, 1e-50]) is None
    True
    """
    items, what = (value, "component") if isinstance(value, (list, tuple)) else ((value,), "value")
    for v in items:
        if isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) > FLOAT32_MAX:
            return f"{what} {shown_number(v)} does not fit a 32-bit float (max 3.4e38)"
    return None


def float_literal(x: float) -> str:
    """A GLSL float literal that always has a decimal point (``1.0``, ``0.25``, ``1e-05``)."""
    text = repr(float(x))
    if "e" in text or "E" in text:
        mant, exp = text.lower().split("e")
        if "." not in mant:
            mant += ".0"
        return f"{mant}e{int(exp)}"
    if "." not in text:
        text += ".0"
    return text


def literal(type_name: str, value) -> str:
    """``value`` written as a GLSL expression of type ``type_name``.

    Example
    -------
    >>> literal("vec3", [1, 0.5, 0])
    'vec3(1.0, 0.5, 0.0)'
    >>> literal("float[2]", [1, 2])
    'float[2](1.0, 2.0)'
    """
    base, size = parse_type(type_name)
    flat = flatten(type_name, value)
    kind, count = VALUE_TYPES[base]
    parts = [_scalar_literal(kind, v) for v in flat]
    if size:
        items = []
        for i in range(size):
            chunk = parts[i * count:(i + 1) * count]
            items.append(chunk[0] if count == 1 else f"{base}({', '.join(chunk)})")
        return f"{base}[{size}]({', '.join(items)})"
    if count == 1:
        return parts[0]
    return f"{base}({', '.join(parts)})"


def _scalar_literal(kind: str, v) -> str:
    if kind == "bool":
        return "true" if v else "false"
    if kind == "int":
        return str(int(v))
    if kind == "uint":
        return f"{int(v)}u"
    return float_literal(v)


def conversion(src: str, dst: str) -> str | None:
    """How a value of type ``src`` feeds a pin of type ``dst``.

    Returns ``"same"`` for equal types, ``"splat"`` for ``float -> vecN``,
    ``"alpha"`` for ``vec3 -> vec4``, and None when the link is not allowed.
    """
    if src == dst:
        return "same"
    if src == "float" and dst in ("vec2", "vec3", "vec4"):
        return "splat"
    if src == "vec3" and dst == "vec4":
        return "alpha"
    return None


def convert(expr: str, src: str, dst: str) -> str:
    """Wrap ``expr`` (of type ``src``) so it has type ``dst``.

    Raises
    ------
    ValueError
        When :func:`conversion` refuses the pair.
    """
    how = conversion(src, dst)
    if how == "same":
        return expr
    if how == "splat":
        return f"{dst}({expr})"
    if how == "alpha":
        return f"vec4({expr}, 1.0)"
    raise ValueError(f"no implicit conversion from {src} to {dst}")
