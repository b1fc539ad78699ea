"""The one table of GLSL value types: scalar kinds, sizes, integer types and output types by channels."""

from __future__ import annotations

import pytest

from codegen.glsl_types import CHANNEL_TYPES, VALUE_TYPES, ValueType, components, is_integer_type


def test_the_table_holds_scalars_vectors_and_matrices_in_order():
    names = list(VALUE_TYPES)
    assert names[:8] == ["float", "int", "uint", "bool", "vec2", "vec3", "vec4", "ivec2"]
    assert names.index("mat4") < names.index("mat2x2")
    assert len(names) == 4 + 4 * 3 + 3 + 9
    assert VALUE_TYPES["uvec3"] == ValueType("uint", 3) and VALUE_TYPES["bvec2"].scalar == "bool"
    assert not any(n.startswith(("d", "sampler")) for n in names)


@pytest.mark.parametrize("type_name, count", [("float", 1), ("vec3", 3), ("ivec4", 4), ("mat3", 9), ("mat2x3", 6),
                                              ("mat4x2", 8), ("mat4", 16)])
def test_components_counts_the_scalars_of_one_value(type_name, count):
    assert components(type_name) == count


def test_components_refuses_what_is_not_a_value_type():
    with pytest.raises(KeyError):
        components("float[8]")


def test_integer_types_are_the_int_uint_and_bool_ones():
    assert [t for t in VALUE_TYPES if is_integer_type(t)] == [
        "int", "uint", "bool", "ivec2", "ivec3", "ivec4", "uvec2", "uvec3", "uvec4", "bvec2", "bvec3", "bvec4"]
    assert not is_integer_type("image2D") and not is_integer_type("mat3")


def test_channel_types_are_float_and_the_float_vectors():
    assert CHANNEL_TYPES == {1: "float", 2: "vec2", 3: "vec3", 4: "vec4"}
