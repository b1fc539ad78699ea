"""Each problem validation must catch yields a diagnostic with the expected message and node(s)."""

from __future__ import annotations

from dataclasses import replace

import pytest
from ir_samples import (
    COLOR_BUFFER,
    SHADOW_MAP,
    blur_pass,
    lposition_varying,
    shadow_effect,
    shadow_pass,
    surface_pass,
)

from codegen.diagnostics import CodegenError
from codegen.glsl import generate_pass
from codegen.ir import FunctionSpec, InputSpec, OutputSpec, Size, TextureSpec, UniformSpec, VaryingSpec
from codegen.validate import validate_effect, validate_pass


def errors(p):
    return [d for d in validate_pass(p) if d.severity == "error"]


def only_error(p):
    found = errors(p)
    assert len(found) == 1, [d.message for d in found]
    return found[0]


def with_uniform(p, *uniforms):
    return replace(p, uniforms=p.uniforms + tuple(uniforms))


def with_function(p, *functions):
    return replace(p, functions=p.functions + tuple(functions))


def fn(name, origin, stage="fragment", ret="float", body="return 1.0;"):
    return FunctionSpec(name=name, code=f"{ret} {name}() {{ {body} }}", return_type=ret, stage=stage, origin=origin)


def test_tutorial_passes_are_valid():
    assert validate_pass(shadow_pass()) == []
    assert validate_pass(surface_pass()) == []
    assert validate_pass(blur_pass()) == []
    assert validate_effect(shadow_effect()) == []


def test_uniform_colliding_with_another_uniform_names_both_nodes():
    p = with_uniform(blur_pass(), UniformSpec(name="radius", type="vec2", origin="radius2"))
    d = only_error(p)
    assert d.node == "radius2"
    assert d.message == ("uniform 'radius' of node 'radius2' collides with uniform 'radius' of node 'radius'; "
                         "rename one of them")


def test_the_same_uniform_listed_twice_is_not_a_collision():
    p = with_uniform(blur_pass(), blur_pass().uniforms[0])
    assert errors(p) == []


def test_function_colliding_with_uniform_across_stages():
    p = with_function(blur_pass(), fn("radius", "radius_fn", stage="vertex"))
    d = only_error(p)
    assert "function 'radius' of node 'radius_fn' collides with uniform 'radius' of node 'radius'" in d.message


def test_functions_of_one_name_in_one_stage_collide():
    p = with_function(surface_pass(), fn("shadow", "other_shadow"))
    d = only_error(p)
    assert d.node == "other_shadow"
    assert d.message == ("function 'shadow' of node 'other_shadow' collides with function 'shadow' of node "
                         "'shadow_fn' in the fragment stage; rename one of them")


def test_functions_of_one_name_in_different_stages_are_fine():
    p = with_function(surface_pass(), fn("shadow", "vertex_shadow", stage="vertex"))
    assert errors(p) == []


def test_function_in_both_stages_collides_with_a_vertex_function():
    p = with_function(blur_pass(), fn("helper", "h1", stage="both"), fn("helper", "h2", stage="vertex"))
    d = only_error(p)
    assert "collides with function 'helper' of node 'h1' in the vertex stage" in d.message


def test_attribute_names_are_free_where_the_pass_does_not_declare_them():
    # 'color' is a standard attribute, but the blur pass has no attributes, so an output may take the name
    p = replace(blur_pass(), outputs=(replace(blur_pass().outputs[0], texture=replace(COLOR_BUFFER, name="color"),
                                              code="color = vec4(1.0);"),), inputs=())
    assert errors(p) == []
    d = only_error(with_uniform(surface_pass(), UniformSpec(name="normal", type="vec3", origin="u1")))
    assert "collides with the standard attribute 'normal'" in d.message
    d = only_error(with_uniform(blur_pass(), UniformSpec(name="texcoord", type="vec2", origin="u1")))
    assert "collides with the standard attribute 'texcoord'" in d.message


@pytest.mark.parametrize("name, owner", [
    ("model_matrix", "built-in uniform"),
    ("time", "built-in uniform"),
    ("tex_offset_hor", "built-in uniform"),
    ("lights", "lights array"),
    ("material", "material block"),
    ("texcoord", "standard attribute"),
    ("vs_normal", "interpolated standard attribute"),
    ("material_diffuse_map", "material texture"),
])
def test_uniform_colliding_with_a_builtin_name(name, owner):
    d = only_error(with_uniform(blur_pass(), UniformSpec(name=name, type="float", origin="u1")))
    assert d.node == "u1"
    assert d.message == (f"uniform '{name}' of node 'u1' collides with the {owner} '{name}' of the generated "
                         f"shader (docs/generated-glsl.md); choose another name")


def test_function_named_like_a_material_accessor_is_an_error():
    d = only_error(with_function(blur_pass(), fn("get_diffuse", "gd", ret="vec3", body="return vec3(1.0);")))
    assert "collides with the material accessor 'get_diffuse'" in d.message


@pytest.mark.parametrize("name", ["active", "filter", "input", "output", "half", "common", "partition",
                                  "resource", "interface"])
def test_reserved_words_are_refused(name):
    d = only_error(with_uniform(blur_pass(), UniformSpec(name=name, type="float", origin="u1")))
    assert d.message == (f"uniform '{name}' of node 'u1': '{name}' is a word GLSL reserves for future use; "
                         f"choose another name")


@pytest.mark.parametrize("name, owner", [("sample", "a GLSL keyword"), ("vec3", "a GLSL keyword"),
                                         ("texture", "a GLSL built-in function"), ("mix", "a GLSL built-in function"),
                                         ("gl_thing", "reserved by GLSL (names starting with 'gl_')"),
                                         ("my__name", "reserved by GLSL (names containing '__')")])
def test_keywords_builtin_functions_and_reserved_prefixes_are_refused(name, owner):
    d = only_error(with_function(blur_pass(), fn(name, "f1")))
    assert d.message == f"function '{name}' of node 'f1': '{name}' is {owner}; choose another name"


def test_input_texture_named_like_a_keyword():
    tex = TextureSpec(name="input", origin="tex_in")
    d = only_error(replace(blur_pass(), inputs=blur_pass().inputs + (InputSpec(tex, origin="tex_in"),)))
    assert d.message.startswith("input texture 'input' of node 'tex_in': 'input' is a word GLSL reserves")


def test_function_named_main_is_an_error():
    d = only_error(with_function(blur_pass(), FunctionSpec("main", "void main() { }", "void", origin="m")))
    assert d.node == "m"
    assert d.message == ("function 'main' of node 'm' may not be named 'main': the generator writes the shader's "
                         "main() itself; rename it")


def test_function_whose_code_does_not_parse():
    bad = FunctionSpec("broken", "float broken() { return 1.0;", "float", origin="broken_fn")
    d = only_error(with_function(blur_pass(), bad))
    assert d.node == "broken_fn"
    assert "function 'broken' of node 'broken_fn': the body has no closing '}' (unbalanced braces)" in d.message


def test_function_whose_code_defines_another_name():
    bad = FunctionSpec("wanted", "float other() { return 1.0; }", "float", origin="f9")
    d = only_error(with_function(blur_pass(), bad))
    assert d.message == ("the code of function 'wanted' (node 'f9') defines 'other' instead; the code's name and "
                         "the function's name must agree")


def test_outputs_with_different_sample_counts():
    ms = TextureSpec(name="extra", samples=4, origin="extra")
    p = replace(blur_pass(), outputs=blur_pass().outputs + (OutputSpec(ms, "extra = vec4(1.0);", origin="x_out"),))
    d = only_error(p)
    assert d.node == "blur_pass"
    assert d.message == ("the targets of pass 'blur_pass' have different sample counts ('blurred' 0, 'extra' 4): "
                         "all outputs and the depth buffer must have the same")


def test_output_and_depth_with_different_sizes():
    p = replace(surface_pass(), depth=replace(SHADOW_MAP, name="depth_buf", size=Size(512, 512), origin="db"))
    d = only_error(p)
    assert d.message == ("the targets of pass 'surface_pass' have different sizes ('color_buffer' viewport, "
                         "'depth_buf' 512x512): all outputs and the depth buffer must have the same size")


def test_2d_pass_without_outputs_is_an_error_and_without_inputs_a_warning():
    found = validate_pass(replace(blur_pass(), outputs=(), inputs=()))
    by_severity = {(d.severity, d.message) for d in found}
    assert ("error", "2D pass 'blur_pass' has no outputs: link at least one output to a texture") in by_severity
    assert ("warning", "2D pass 'blur_pass' reads no input textures") in by_severity


def test_2d_pass_without_inputs_is_only_a_warning():
    p = replace(blur_pass(), inputs=(), outputs=(OutputSpec(replace(COLOR_BUFFER, name="gradient"),
                                                            "gradient = vec4(texcoord, 0.0, 1.0);", origin="o"),),
                functions=(), uniforms=())
    (d,) = validate_pass(p)
    assert (d.severity, d.node) == ("warning", "blur_pass")


def test_3d_pass_needs_camera_and_scene():
    found = errors(replace(shadow_pass(), camera=None, scene=None))
    assert [d.message for d in found] == [
        "3D pass 'shadow_pass' has no camera: link a camera node to its camera pin",
        "3D pass 'shadow_pass' has no scene: link a scene node to its scene pin",
    ]
    assert {d.node for d in found} == {"shadow_pass"}


def test_pass_reading_a_texture_it_writes():
    p = replace(blur_pass(), inputs=blur_pass().inputs + (InputSpec(replace(COLOR_BUFFER, name="blurred")),))
    messages = [d.message for d in errors(p)]
    assert ("pass 'blur_pass' reads the texture 'blurred' that it writes; a pass cannot sample its own target "
            "(use another texture and a second pass)") in messages


def test_shadow_pass_reading_its_own_depth_map():
    p = replace(shadow_pass(), inputs=(InputSpec(SHADOW_MAP),))
    assert "reads the texture 'shadow_map' that it writes" in only_error(p).message


def test_varying_without_tout_function():
    v = replace(lposition_varying(), vertex_code="vec4 make_lpos() { return vec4(0.0); }")
    d = only_error(replace(surface_pass(), varyings=(v,)))
    assert d.node == "lposition"
    assert d.message == ("varying 'lposition' (node 'lposition'): its vertex code defines 'make_lpos' but must "
                         "define 'vec4 tout_lposition()'")


def test_varying_tout_with_wrong_signature():
    v = replace(lposition_varying(), vertex_code="vec3 tout_lposition() { return vec3(0.0); }")
    d = only_error(replace(surface_pass(), varyings=(v,)))
    assert "'vec3 tout_lposition()' must be 'vec4 tout_lposition()'" in d.message


def test_varying_vertex_code_that_does_not_parse():
    v = replace(lposition_varying(), vertex_code="return vec4(0.0);")
    d = only_error(replace(surface_pass(), varyings=(v,)))
    assert d.message.startswith("varying 'lposition' (node 'lposition'): its vertex code must define "
                                "'vec4 tout_lposition()'; ")


def test_varying_fragment_code_without_tin_function():
    v = replace(lposition_varying(), fragment_code="vec4 fix(vec4 lp) { return lp; }")
    d = only_error(replace(surface_pass(), varyings=(v,)))
    assert d.message == ("varying 'lposition' (node 'lposition'): its fragment code defines 'fix' but must "
                         "define 'vec4 tin_lposition(vec4 v)'")


def test_varying_tin_with_wrong_parameter():
    v = replace(lposition_varying(), fragment_code="vec4 tin_lposition(vec3 lp) { return vec4(lp, 1.0); }")
    d = only_error(replace(surface_pass(), varyings=(v,)))
    assert "'vec4 tin_lposition(vec3 lp)' must be 'vec4 tin_lposition(vec4 v)'" in d.message


def test_integer_varying_must_be_flat():
    v = VaryingSpec("ident", "int", "int tout_ident() { return gl_VertexID; }", origin="idv")
    d = only_error(replace(surface_pass(), varyings=surface_pass().varyings + (v,)))
    assert d.message == ("varying 'ident' (node 'idv') has the integer type 'int' and must be flat (integers are "
                         "not interpolated)")
    assert errors(replace(surface_pass(), varyings=surface_pass().varyings + (replace(v, flat=True),))) == []


def test_function_colliding_with_a_varying_transform():
    d = only_error(with_function(surface_pass(), fn("tout_lposition", "t1", stage="vertex", ret="vec4",
                                                    body="return vec4(0.0);")))
    assert d.message == ("function 'tout_lposition' of node 't1' collides with vertex transform 'tout_lposition' "
                         "of varying 'lposition' of node 'lposition'; rename one of them")


def test_material_accessors_without_materials():
    d = only_error(replace(surface_pass(), materials=False))
    assert d.node == "shading_fn"
    assert d.message == ("the function 'shading' (node 'shading_fn') uses the material (get_diffuse) but pass "
                         "'surface_pass' has materials off: turn materials on")


def test_material_accessor_in_the_vertex_stage():
    f = FunctionSpec("vcol", "vec3 vcol() { return get_diffuse(); }", "vec3", stage="vertex", origin="vc")
    d = only_error(with_function(surface_pass(), f))
    assert "calls a material accessor in the vertex stage" in d.message


def test_lights_used_without_lights():
    d = only_error(replace(surface_pass(), lights=0))
    assert d.node == "shading_fn"
    assert d.message == ("the function 'shading' (node 'shading_fn') uses lights[...] but pass 'surface_pass' has "
                         "no lights: set its light count to 1 or more")


def test_attribute_used_without_being_interpolated():
    d = only_error(replace(surface_pass(), attributes=("position", "texcoord")))
    assert d.node == "shading_fn"
    assert d.message == ("the function 'shading' (node 'shading_fn') uses the attribute 'normal' but pass "
                         "'surface_pass' does not interpolate it: add 'normal' to its attributes")


def test_local_variable_named_like_an_attribute_is_not_a_use():
    # shading() declares its own 'color'; the pass has no colour attribute, and that is fine
    assert "color" not in surface_pass().attributes
    assert errors(surface_pass()) == []


def test_2d_pass_using_model_matrix():
    f = FunctionSpec("m", "mat4 m() { return model_matrix; }", "mat4", origin="mm")
    d = only_error(with_function(blur_pass(), f))
    assert d.message.startswith("the function 'm' (node 'mm') uses 'model_matrix' but a 2D pass draws no model")


def test_2d_pass_using_camera_values_without_camera():
    f = FunctionSpec("eye", "vec3 eye() { return camera_position; }", "vec3", origin="eye_fn")
    d = only_error(with_function(blur_pass(), f))
    assert d.message == ("the function 'eye' (node 'eye_fn') uses 'camera_position' but 2D pass 'blur_pass' has "
                         "no camera: link one to its camera pin")


def test_uniform_value_of_the_wrong_length():
    d = only_error(with_uniform(blur_pass(), UniformSpec("tint", "vec3", value=(1.0, 0.5), origin="tint")))
    assert d.message == "uniform 'tint' (node 'tint'): its value has 2 numbers but a vec3 holds 3"


def test_uniform_of_an_unknown_type():
    d = only_error(with_uniform(blur_pass(), UniformSpec("img", "sampler2D", origin="img")))
    assert "has type 'sampler2D': expected a GLSL value type" in d.message


def test_output_with_a_depth_format():
    p = replace(blur_pass(), outputs=(OutputSpec(replace(SHADOW_MAP, name="blurred", size=Size()),
                                                 "blurred = vec4(1.0);", origin="o1"),))
    assert "has the depth format 'depth32f'" in only_error(p).message


def test_output_code_that_never_writes_the_output():
    p = replace(blur_pass(), outputs=(replace(blur_pass().outputs[0], code="vec4 x = vec4(1.0);"),))
    d = only_error(p)
    assert d.node == "blur_out"
    assert d.message == ("the code of output 'blurred' of pass 'blur_pass' never writes 'blurred': its last "
                         "statement must assign it")


def test_effect_with_two_passes_of_one_name():
    effect = shadow_effect()
    effect = replace(effect, passes=effect.passes + (replace(blur_pass(), origin="blur2"),))
    found = validate_effect(effect)
    assert found[0].message == ("two passes are named 'blur_pass' (nodes 'blur_pass' and 'blur2'); pass names "
                                "must be unique")


def test_generate_pass_raises_codegen_error_with_every_diagnostic():
    p = with_function(with_uniform(blur_pass(), UniformSpec("filter", "float", origin="u1")),
                      FunctionSpec("main", "void main() { }", "void", origin="m"))
    with pytest.raises(CodegenError) as info:
        generate_pass(p)
    assert [d.node for d in info.value.diagnostics] == ["u1", "m"]
    assert info.value.message.startswith("cannot generate GLSL for pass 'blur_pass': node 'u1': error: uniform "
                                         "'filter'")
    assert info.value.message.endswith("(and 1 more)")

