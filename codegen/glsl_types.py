"""The GLSL value types: each type's scalar kind and size, and the type of an output by its channels.

The one table of the scalar, vector and matrix types a uniform, varying,
constant, pin or function parameter may have. The validator checks the IR's
types against it, the generator writes zeros and output variables from it,
the node layer checks parameter values and writes literals with it, and the
renderer sets uniforms by it. Opaque types (``sampler2D``) are not value
types: a texture is an input of a pass, never a uniform of the graph.

Data only: no OpenGL, no GUI, no imports from other layers.
"""

from __future__ import annotations

from typing import NamedTuple


class ValueType(NamedTuple):
    """What one value of a GLSL type is made of.

    Attributes
    ----------
    scalar : str
        ``"float"``, ``"int"``, ``"uint"`` or ``"bool"``.
    components : int
        Scalars in one value: 1 for a scalar, N for a vector, columns × rows
        for a matrix (``mat2x3`` holds 6).
    """

    scalar: str
    components: int


def _table() -> dict[str, ValueType]:
    table = {s: ValueType(s, 1) for s in ("float", "int", "uint", "bool")}
    for prefix, scalar in (("", "float"), ("i", "int"), ("u", "uint"), ("b", "bool")):
        for n in (2, 3, 4):
            table[f"{prefix}vec{n}"] = ValueType(scalar, n)
    for n in (2, 3, 4):
        table[f"mat{n}"] = ValueType("float", n * n)
    for columns in (2, 3, 4):
        for rows in (2, 3, 4):
            table[f"mat{columns}x{rows}"] = ValueType("float", columns * rows)
    return table


#: Every value type by name, in the order messages list them: scalars, vectors, square then other matrices.
VALUE_TYPES: dict[str, ValueType] = _table()

#: The type of an output variable (and of a function writing it) by the channels of its texture.
CHANNEL_TYPES: dict[int, str] = {1: "float", 2: "vec2", 3: "vec3", 4: "vec4"}


def components(type_name: str) -> int:
    """Return how many scalars a value type holds (``vec3`` -> 3, ``mat4`` -> 16).

    Raises
    ------
    KeyError
        When ``type_name`` is not one of :data:`VALUE_TYPES` (an array such
        as ``float[8]`` is not: multiply by its size).
    """
    return VALUE_TYPES[type_name].components


def is_integer_type(type_name: str) -> bool:
    """True for the value types built of ``int``, ``uint`` or ``bool`` (they cannot be interpolated smoothly)."""
    found = VALUE_TYPES.get(type_name)
    return found is not None and found.scalar != "float"
