"""GLSL type names, literals and the implicit conversions of value links."""

from __future__ import annotations

import pytest

from codegen.errors import ParamValueError
from nodes import glsl_types as g


def test_parse_type_splits_arrays_and_refuses_unknown_types():
    assert g.parse_type("float[8]") == ("float", 8)
    assert g.parse_type("mat4") == ("mat4", 0)
    with pytest.raises(ParamValueError, match="'colour' is not a GLSL value type"):
        g.parse_type("colour")
    with pytest.raises(ParamValueError, match="at least 1"):
        g.parse_type("vec2[0]")


def test_is_value_type_takes_every_type_of_the_codegen_table_with_or_without_an_array():
    assert g.is_value_type("mat2x3") and g.is_value_type(" vec3 ") and g.is_value_type("ivec2[4]")
    for text in ("texture", "sampler2D", "vec5", "float[0]", None, 3):
        assert not g.is_value_type(text), text


@pytest.mark.parametrize("type_name, value, text", [
    ("float", 1, "1.0"),
    ("float", 0.25, "0.25"),
    ("float", 1e-7, "1.0e-7"),
    ("int", 3, "3"),
    ("uint", 3, "3u"),
    ("bool", True, "true"),
    ("vec3", [1, 0.5, 0], "vec3(1.0, 0.5, 0.0)"),
    ("bvec2", [True, False], "bvec2(true, false)"),
    ("mat2", [[1, 0], [0, 1]], "mat2(1.0, 0.0, 0.0, 1.0)"),
    ("vec2[2]", [[1, 2], [3, 4]], "vec2[2](vec2(1.0, 2.0), vec2(3.0, 4.0))"),
])
def test_literal_writes_glsl_of_the_type(type_name, value, text):
    assert g.literal(type_name, value) == text


def test_value_problem_names_the_expected_shape():
    assert g.value_problem("vec4", [1, 2, 3]) == "a vec4 value must have 4 numbers, got 3 in [1, 2, 3]"
    assert g.value_problem("uint", -1) == "a uint component must not be negative, got -1"
    assert g.value_problem("float", "x") == "a float component must be a number, got 'x'"
    assert g.value_problem("mat3", list(range(9))) is None


def test_only_splat_and_alpha_convert_implicitly():
    assert g.conversion("vec3", "vec3") == "same"
    assert g.conversion("float", "vec4") == "splat"
    assert g.conversion("vec3", "vec4") == "alpha"
    for src, dst in [("vec4", "vec3"), ("int", "float"), ("vec2", "vec3"), ("float", "mat4"), ("vec3", "float")]:
        assert g.conversion(src, dst) is None
    assert g.convert("x", "float", "vec3") == "vec3(x)"
    assert g.convert("c", "vec3", "vec4") == "vec4(c, 1.0)"
    with pytest.raises(ValueError, match="no implicit conversion from vec4 to vec3"):
        g.convert("c", "vec4", "vec3")


def test_float32_problem_refuses_magnitudes_beyond_the_largest_32_bit_float():
    assert g.float32_problem([0.0, 1e39, 2.0]) == "component 1e+39 does not fit a 32-bit float (max 3.4e38)"
    assert g.float32_problem(-1e39) == "value -1e+39 does not fit a 32-bit float (max 3.4e38)"
    assert g.float32_problem(10**400) == "value about 1e+400 does not fit a 32-bit float (max 3.4e38)"
    assert g.float32_problem([g.FLOAT32_MAX, -g.FLOAT32_MAX, 1e-60, True, "x"]) is None
    assert g.FLOAT32_MAX == float.fromhex("0x1.fffffep+127")


def test_values_of_a_glsl_type_must_fit_its_32_bit_scalars():
    assert g.value_problem("vec3", [0, 1e39, 0]) == "a vec3 component 1e+39 does not fit a 32-bit float (max 3.4e38)"
    assert g.value_problem("float", 10**400) == "a float component about 1e+400 does not fit a 32-bit float (max 3.4e38)"
    assert g.value_problem("int", 2**31) == ("a int component 2147483648 does not fit a 32-bit signed integer "
                                             "(-2147483648 to 2147483647)")
    assert g.value_problem("uvec2", [0, 2**32]) == ("a uvec2 component 4294967296 does not fit a 32-bit unsigned "
                                                   "integer (0 to 4294967295)")
    assert g.value_problem("ivec2", [-(2**31), 2**31 - 1]) is None
    assert g.value_problem("uint", 2**32 - 1) is None
