"""The node vocabulary (docs/format.md, "Node types"): pins, parameters, roles and type checks."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

import nodes
from nodes import pins
from nodes.registry import NodeType, get_type, register

FUNC = "vec3 tint(vec3 color, float amount) { return color * amount; }"


def pin_names(specs):
    return [p.name for p in specs]


def test_every_design_type_is_registered_with_its_role():
    roles = {name: t.role for name, t in nodes.all_types().items()}
    expected = {
        "pass3d": "pass", "pass2d": "pass", "texture": "texture", "image": "texture", "uniform": "value",
        "varying": "value", "function": "value", "constant": "value", "output": "output", "screen": "screen",
        "scene": "scene", "light": "light", "camera": "camera", "blur": "macro",
    }
    for name, role in expected.items():
        assert roles[name] == role


def test_pass3d_pins_match_the_design_table():
    t = get_type("pass3d")
    assert pin_names(t.inputs({})) == ["scene", "camera", "textures", "uniforms", "functions", "varyings", "after"]
    assert pin_names(t.outputs({})) == ["outputs", "depth", "done"]
    multi = {p.name for p in t.inputs({}) if p.multi}
    assert multi == {"textures", "uniforms", "functions", "varyings", "after"}
    assert {p.name: p.type for p in t.outputs({})} == {"outputs": "output", "depth": "target", "done": "pass"}
    assert {p.name for p in t.params} >= {"semantics", "cull", "depth_test", "depth_write", "stencil", "scissor",
                                          "samples", "lights", "materials", "attributes", "space", "clear",
                                          "mergeable"}


def test_pass2d_has_no_depth_cull_stencil_materials_or_attributes():
    t = get_type("pass2d")
    assert pin_names(t.inputs({})) == ["scene", "camera", "textures", "uniforms", "functions", "after"]
    assert pin_names(t.outputs({})) == ["outputs", "done"]
    names = {p.name for p in t.params}
    assert not names & {"cull", "depth_test", "depth_write", "stencil", "materials", "attributes"}
    assert "lights" in names
    assert t.defaults()["semantics"] == "post"


def test_function_pins_come_from_its_signature():
    t = get_type("function")
    params = {"code": FUNC}
    ins = t.inputs(params)
    assert [(p.name, p.type) for p in ins] == [("color", "vec3"), ("amount", "float")]
    assert [(p.name, p.type) for p in t.outputs(params)] == [("result", "vec3")]


def test_function_precision_words_are_not_part_of_pin_types():
    t = get_type("function")
    params = {"code": "highp vec2 f(highp vec2 uv) { return uv; }"}
    assert [p.type for p in t.inputs(params)] == ["vec2"]
    assert t.outputs(params)[0].type == "vec2"


def test_function_check_reports_unparseable_code_and_main():
    t = get_type("function")
    assert t.check(t.resolved_params({"code": "not a function"})) == [
        "function: expected a GLSL function 'TYPE NAME(PARAMS) { ... }', found 'not a function'"]
    problems = t.check(t.resolved_params({"code": "void main() { }"}))
    assert any("'main'" in p for p in problems)


def test_function_defaults_must_name_parameters_and_fit_types():
    t = get_type("function")
    problems = t.check(t.resolved_params({"code": FUNC, "defaults": {"amount": [1, 2], "nope": 1}}))
    assert any("default of 'amount' does not fit float" in p for p in problems)
    assert any("'nope', which is not a parameter of tint()" in p for p in problems)
    assert t.check(t.resolved_params({"code": FUNC, "defaults": {"amount": 0.5, "color": "vec3(1.0)"}})) == []


def test_uniform_pins_follow_its_type_and_value_must_fit():
    t = get_type("uniform")
    assert t.outputs({"type": "mat4"})[0].type == "mat4"
    assert t.inputs({"type": "vec3"})[0].type == "vec3"
    ok = t.resolved_params({"type": "float[3]", "value": [1, 2, 3]})
    assert t.check(ok) == []
    bad = t.check(t.resolved_params({"type": "vec3", "value": [1, 2]}))
    assert bad == ["value does not fit type vec3: a vec3 value must have 3 numbers, got 2 in [1, 2]"]
    assert "not a GLSL value type" in t.check(t.resolved_params({"type": "colour"}))[0]


def test_constant_checks_its_value():
    t = get_type("constant")
    assert t.check(t.resolved_params({"type": "int", "value": 2.5})) == [
        "value does not fit type int: a int component must be a whole number, got 2.5"]


def test_texture_format_must_fit_its_kind_and_size_must_parse():
    t = get_type("texture")
    problems = t.check(t.resolved_params({"kind": "depth", "format": "rgba8", "size": [0, 5]}))
    assert any("format 'rgba8' does not fit kind 'depth'" in p for p in problems)
    assert any("size [w, h] needs two whole numbers" in p for p in problems)
    assert t.check(t.resolved_params({"kind": "depth", "format": "depth32f", "size": {"scale": 0.5}})) == []


def test_varying_code_must_define_tout_and_tin_of_its_name_and_type():
    t = get_type("varying")
    good = {"name": "lp", "type": "vec4", "vertex": "vec4 tout_lp() { return vec4(1.0); }",
            "fragment": "vec4 tin_lp(vec4 v) { return v; }"}
    assert t.check(t.resolved_params(good)) == []
    bad = dict(good, vertex="vec3 tout_other() { return vec3(1.0); }")
    problems = t.check(t.resolved_params(bad))
    assert "vertex code must define tout_lp(), found tout_other()" in problems
    assert any("signature 'vec4 tout_lp()'" in p for p in problems)


def test_camera_in_light_mode_requires_its_light_pin():
    t = get_type("camera")
    assert t.inputs({"mode": "light"})[0].optional is False
    assert t.inputs({})[0].optional is True
    assert t.check(t.resolved_params({"near": 5, "far": 1})) == [
        "near and far must satisfy 0 < near < far, got near 5 and far 1"]


def test_light_direction_points_from_position_to_target_normalised():
    t = get_type("light")
    d = t.direction_of({"position": [0, 10, 0], "target": [0, 0, 0]})
    assert d == (0.0, -1.0, 0.0)
    assert t.direction_of({"direction": [2, 0, 0]}) == (1.0, 0.0, 0.0)


def test_light_direction_of_the_largest_graph_numbers_does_not_overflow():
    # found by fuzzing: squaring a position of 1e308 (an integer, or a float) raised OverflowError; the
    # loader refuses such numbers now, and the direction stays right for any the node may be given
    t = get_type("light")
    assert t.direction_of({"position": [10**308, 0, 0]}) == (-1.0, 0.0, 0.0)
    assert t.direction_of({"position": [-1.7e308, 0, 0], "target": [1.7e308, 0, 0]}) == (1.0, 0.0, 0.0)
    assert t.direction_of({"position": [0, 5, 0]}) == (0.0, -1.0, 0.0)


def test_output_checks_blend_and_mask():
    t = get_type("output")
    problems = t.check(t.resolved_params({"blend": {"src": "one", "dst": "bogus"}, "color_mask": [True]}))
    assert any(p.startswith("blend.dst must be one of") for p in problems)
    assert any(p.startswith("color_mask must be four booleans") for p in problems)


def test_pass3d_rejects_unknown_attributes_and_bad_stencil():
    t = get_type("pass3d")
    problems = t.check(t.resolved_params({"attributes": ["position", "uv"], "stencil": {"func": "sometimes"}}))
    assert "unknown attribute 'uv' (expected one of position, normal, tangent, texcoord, color)" in problems
    assert any(p.startswith("stencil.func must be one of") for p in problems)


def test_registry_refuses_a_duplicate_type_name():
    class Again(NodeType):
        type_name = "texture"
        category = "textures"

    with pytest.raises(TypeError, match="'texture' is already registered"):
        register(Again)


def node(node_id, type_name, **params):
    return SimpleNamespace(id=node_id, type=type_name, params=params)


def test_link_rules_for_structural_and_value_pins():
    tex = node("tex", "texture")
    fn = node("fn", "function", code="vec4 f(sampler2D src, vec2 uv) { return texture(src, uv); }")
    u3 = node("u3", "uniform", **{"type": "vec3"})
    uf = node("uf", "uniform", **{"type": "float"})
    p = node("p", "pass2d")
    out = node("out", "output")
    assert pins.link_problem(tex, "read", fn, "src") is None
    assert pins.link_problem(uf, "value", fn, "uv") is None            # float -> vec2 splat
    assert pins.link_problem(u3, "value", fn, "uv") == (
        "pin 'uv' of node 'fn' expects vec2, got vec3 from 'u3.value'")
    assert pins.link_problem(u3, "value", p, "uniforms") is None
    assert pins.link_problem(fn, "result", p, "uniforms") == (
        "pin 'uniforms' of node 'p' expects a uniform node, got a vec4 pin of a function node from 'fn.result'")
    assert pins.link_problem(fn, "result", out, "value") is None
    assert pins.link_problem(tex, "read", out, "value") == (
        "pin 'value' of node 'out' expects a GLSL value, got texture from 'tex.read'")
    assert pins.link_problem(p, "outputs", out, "pass") is None
    assert "has no output pin 'depth'" in pins.link_problem(p, "depth", tex, "write")


def test_params_view_overlays_the_node_s_values_on_the_defaults_without_copying():
    t = get_type("pass3d")
    own = {"lights": 2, "attributes": ["position", "normal"]}
    view = t.params_view(own)
    assert view == t.resolved_params(own)
    assert view["attributes"] is own["attributes"]                        # the node's own value, not a copy
    assert t.params_view({})["attributes"] is t.param("attributes").default  # the default itself, not a copy
    assert t.resolved_params(own)["attributes"] is not own["attributes"]
    assert t.params_view({}) is not t.params_view({})               # a fresh mapping each time
