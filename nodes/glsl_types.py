"""GLSL type names, value shapes, literals and the implicit conversions of value links.

The node layer uses this to check a parameter value against its declared
GLSL type, to write constants as GLSL literals and to decide whether a value
link between two typed pins is allowed (exact match, ``float -> vecN`` splat,
``vec3 -> vec4`` with alpha 1.0, nothing else).

Pure string and number handling: no OpenGL, no GUI, no document here.
"""

from __future__ import annotations

import re
from functools import lru_cache

from nodes.numbers import is_number, shown_number

# GLSL value type -> (scalar kind, number of scalar components)
VALUE_TYPES: dict[str, tuple[str, int]] = {
    "float": ("float", 1), "int": ("int", 1), "uint": ("uint", 1), "bool": ("bool", 1),
    "vec2": ("float", 2), "vec3": ("float", 3), "vec4": ("float", 4),
    "ivec2": ("int", 2), "ivec3": ("int", 3), "ivec4": ("int", 4),
    "uvec2": ("uint", 2), "uvec3": ("uint", 3), "uvec4": ("uint", 4),
    "bvec2": ("bool", 2), "bvec3": ("bool", 3), "bvec4": ("bool", 4),
    "mat2": ("float", 4), "mat3": ("float", 9), "mat4": ("float", 16),
}
OPAQUE_TYPES = ("sampler2D",)
_ARRAY = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\s*\[\s*(\d+)\s*\]\Z")

# Output channel count -> GLSL type of the output variable (docs/generated-glsl.md)
CHANNEL_TYPES = {1: "float", 2: "vec2", 3: "vec3", 4: "vec4"}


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
    ValueError
        When ``text`` is not a GLSL value type, optionally with an array size of at least 1.
    """
    if not isinstance(text, str):
        raise ValueError(f"GLSL type must be a string, got {text!r}")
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
            raise ValueError(f"array size of '{text}' must be at least 1")
    if base not in VALUE_TYPES:
        known = ", ".join(VALUE_TYPES)
        raise ValueError(f"'{text}' is not a GLSL value type (expected one of {known}, optionally with [N])")
    return base, size


def is_value_type(text: str) -> bool:
    """True for a GLSL value type (scalar, vector or matrix), with or without array size."""
    if isinstance(text, str) and text in VALUE_TYPES:
        return True
    try:
        parse_type(text)
    except ValueError:
        return False
    return True


def components(type_name: str) -> int:
    """Number of scalars in one value of ``type_name`` times its array size."""
    base, size = parse_type(type_name)
    return VALUE_TYPES[base][1] * max(size, 1)


def value_problem(type_name: str, value) -> str | None:
    """Why ``value`` (a JSON number, bool or list) does not fit ``type_name``, or None.

    A scalar takes a number; a vector or matrix a flat list of as many
    numbers as it has components (a matrix also a list of columns); an
    array a list of such values. ``float`` types accept ints.
    """
    try:
        flat = flatten(type_name, value)
    except ValueError as exc:
        return str(exc)
    del flat
    return None


def flatten(type_name: str, value) -> tuple:
    """``value`` as a flat tuple of Python numbers in GLSL's (column-major) order.

    Raises
    ------
    ValueError
        When the value's shape or scalar kinds do not fit the type.
    """
    base, size = parse_type(type_name)
    kind, count = VALUE_TYPES[base]
    if size:
        if not isinstance(value, (list, tuple)) or len(value) != size:
            raise ValueError(f"a {type_name} value must be a list of {size} {base} values, got {value!r}")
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
                raise ValueError(f"a {base} value must be one number, got {value!r}")
            items = list(value)
    else:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"a {base} value must be a list of {count} numbers, got {value!r}")
        items = []
        for v in value:
            # matrices may be given as a list of columns
            if isinstance(v, (list, tuple)) and base.startswith("mat"):
                items.extend(v)
            else:
                items.append(v)
        if len(items) != count:
            raise ValueError(f"a {base} value must have {count} numbers, got {len(items)} in {value!r}")
    out = []
    for v in items:
        out.append(_scalar(base, kind, v))
    return out


def _scalar(base: str, kind: str, v):
    if kind == "bool":
        if isinstance(v, bool) or v in (0, 1):
            return bool(v)
        raise ValueError(f"a {base} component must be true or false, got {v!r}")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"a {base} component must be a number, got {v!r}")
    if kind in ("int", "uint"):
        if isinstance(v, float) and not v.is_integer():
            raise ValueError(f"a {base} component must be a whole number, got {v!r}")
        v = int(v)
        if kind == "uint" and v < 0:
            raise ValueError(f"a {base} component must not be negative, got {v!r}")
        return v
    if not is_number(v):
        raise ValueError(f"a {base} component must be finite, got {shown_number(v)}")
    return float(v)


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
