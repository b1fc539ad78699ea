"""The generator writes the documented layout, for every target, byte for byte the same each time.

glslangValidator checks every target; real OpenGL (headless EGL) compiles and
links the default target; compile errors map back to the node and the line of
its code, through glslang's log and through Mesa's.
"""

from __future__ import annotations

import re
from dataclasses import replace

import pytest
from ir_samples import (
    SHADING_CODE,
    VIEWER,
    SCENE,
    blur_pass,
    shadow_effect,
    shadow_pass,
    shading_function,
    surface_pass,
)

from codegen import glslang as glslang_tool
from codegen.errors import CodegenError
from codegen.glsl import generate_effect, generate_pass
from codegen.ir import (
    FunctionSpec,
    OutputSpec,
    Pass,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)
from codegen.linemap import LineOrigin, map_program_log
from codegen.targets import TARGETS, target_names


def rich_pass() -> Pass:
    """A G-buffer-like pass using every feature: view space, all attributes, MRT, flat varyings..."""
    albedo = TextureSpec(name="albedo", format="rgba8", origin="albedo")
    normals = TextureSpec(name="normals", format="rgb16f", origin="normals")
    depth = TextureSpec(name="gdepth", kind="depth", format="depth24", origin="gdepth")
    return Pass(
        name="gbuffer",
        kind="3d",
        camera=VIEWER,
        scene=SCENE,
        lights=2,
        materials=True,
        attributes=("position", "normal", "tangent", "texcoord", "color"),
        space="view",
        outputs=(
            OutputSpec(albedo, "vec3 base = get_diffuse() * color.rgb;\nalbedo = vec4(base, get_alpha());",
                       origin="albedo_out"),
            OutputSpec(normals, "vec3 n = get_normal();\nnormals = 0.5 * n + 0.5;", origin="normals_out"),
        ),
        depth=depth,
        uniforms=(
            UniformSpec("weights", "float", stage="both", array=4, origin="weights"),
            UniformSpec("tint", "vec3", value=(1.0, 1.0, 1.0), origin="tint"),
        ),
        varyings=(
            VaryingSpec("object_id", "int", "int tout_object_id() { return gl_VertexID / 3; }", flat=True,
                        origin="object_id"),
            VaryingSpec("gouraud", "vec3", "vec3 tout_gouraud()\n{\n    return vertex_light() * weights[0];\n}",
                        origin="gouraud"),
        ),
        functions=(
            FunctionSpec("luma", "float luma(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }", "float",
                         stage="both", origin="luma_fn"),
            FunctionSpec("vertex_light",
                         "vec3 vertex_light()\n{\n    vec3 L = normalize(lights[0].position);\n"
                         "    return lights[0].intensity * max(dot(L, normal), 0.0) * (1.0 + 0.0 * time);\n}",
                         "vec3", stage="vertex", origin="vlight_fn"),
            FunctionSpec("shine", "float shine() { return get_shininess() * luma(tint) + get_specular().r "
                                  "+ get_ambient().g + get_emissive().b + float(light_count); }",
                         "float", origin="shine_fn"),
        ),
        origin="gbuffer",
    )


def all_passes():
    return list(shadow_effect().passes) + [rich_pass()]


def section_titles(text: str) -> list[str]:
    return re.findall(r"^// ---- (.*) ----$", text, flags=re.MULTILINE)


# ---- layout --------------------------------------------------------------------------------------


def test_surface_fragment_sections_in_the_documented_order():
    src = generate_pass(surface_pass(), "330", "Shadow mapping").fragment.text
    assert src.startswith("#version 330 core\n// fragment shader of 3D pass 'surface_pass' of effect "
                          "'Shadow mapping'\n")
    assert section_titles(src) == [
        "interpolated inputs", "interpolated values, set at the top of main", "lights (1)", "material",
        "input textures", "outputs", "function prototypes", "material accessors", "functions",
        "varying transforms", "main",
    ]


def test_surface_vertex_sections_in_the_documented_order():
    src = generate_pass(surface_pass()).vertex.text
    assert section_titles(src) == [
        "vertex inputs", "interpolated outputs", "uniforms", "varying transforms", "main",
    ]
    assert "in vec3 position;\nin vec3 normal;\nin vec2 texcoord;\n" in src
    assert "out vec4 vs_lposition;  // varying 'lposition', node lposition\n" in src


def test_vertex_main_writes_position_then_attributes_then_varyings():
    src = generate_pass(surface_pass()).vertex.text
    main = src[src.index("void main()"):]
    assert main == (
        "void main()\n{\n"
        "    gl_Position = mvp_matrix * vec4(position, 1.0);\n"
        "    vs_position = (model_matrix * vec4(position, 1.0)).xyz;\n"
        "    vs_normal = normalize(normal_matrix * normal);\n"
        "    vs_texcoord = texcoord;\n"
        "    vs_lposition = tout_lposition();\n"
        "}\n"
    )


def test_fragment_main_sets_globals_then_runs_outputs():
    src = generate_pass(surface_pass()).fragment.text
    main = src[src.index("void main()"):]
    assert main == (
        "void main()\n{\n"
        "    position = vs_position;\n"
        "    normal = normalize(vs_normal);\n"
        "    texcoord = vs_texcoord;\n"
        "    lposition = tin_lposition(vs_lposition);\n"
        "\n"
        "    // output 'color_buffer' (node out_color)\n"
        "    color_buffer = vec4(shading(), 1.0);\n"
        "}\n"
    )


def test_builtin_uniforms_only_where_used():
    shadow = generate_pass(shadow_pass())
    assert re.findall(r"^uniform \w+ (\w+);", shadow.vertex.text, re.MULTILINE) == ["mvp_matrix"]
    assert "uniform" not in shadow.fragment.text
    surface = generate_pass(surface_pass())
    assert re.findall(r"^uniform \w+ (\w+);", surface.vertex.text, re.MULTILINE) == [
        "model_matrix", "mvp_matrix", "normal_matrix", "light_vp_matrix"]
    assert "model_matrix" not in surface.fragment.text
    assert "light_vp_matrix" not in surface.fragment.text


def test_user_uniform_comment_names_node_and_source():
    src = generate_pass(surface_pass()).vertex.text
    assert re.search(r"^uniform mat4 light_vp_matrix; +// node light_vp, set from light_cam.view_projection$",
                     src, re.MULTILINE)


def test_prototypes_before_bodies_and_functions_only_in_their_stage():
    out = generate_pass(rich_pass())
    frag, vert = out.fragment.text, out.vertex.text
    assert frag.index("float luma(vec3 c);") < frag.index("float shine();") < frag.index("vec3 get_diffuse()")
    assert frag.index("vec3 get_diffuse()") < frag.index("float luma(vec3 c) {")
    assert "vertex_light" not in frag
    assert "shine" not in vert
    assert "float luma(vec3 c);" in vert and "vec3 vertex_light();" in vert


def test_lights_block_only_with_lights_and_in_vertex_only_when_used():
    assert "LightBlock" not in generate_pass(shadow_pass()).fragment.text
    surface = generate_pass(surface_pass())
    assert "Light lights[1];" in surface.fragment.text and "LightBlock" not in surface.vertex.text
    rich = generate_pass(rich_pass())
    assert "Light lights[2];" in rich.vertex.text and "uniform int light_count;" in rich.fragment.text


def test_light_struct_matches_the_documented_layout():
    text = generate_pass(surface_pass()).fragment.text
    fields = re.findall(r"^    (\w+) (\w+);", text[text.index("struct Light {"):text.index("};")], re.MULTILINE)
    assert fields == [("vec3", "position"), ("int", "type"), ("vec3", "direction"), ("int", "enabled"),
                      ("vec3", "intensity"), ("float", "spot_cutoff"), ("float", "spot_exponent"),
                      ("float", "constant_attenuation"), ("float", "linear_attenuation"),
                      ("float", "quadratic_attenuation")]


def test_material_block_samplers_and_accessors_only_as_used():
    surface = generate_pass(surface_pass()).fragment.text
    assert "} material;" in surface
    assert re.findall(r"uniform sampler2D (material_\w+);", surface) == ["material_diffuse_map"]
    assert re.findall(r"^\w+ (get_\w+)\(\)$", surface, re.MULTILINE) == ["get_diffuse"]
    rich = generate_pass(rich_pass()).fragment.text
    assert re.findall(r"^\w+ (get_\w+)\(\)$", rich, re.MULTILINE) == [
        "get_diffuse", "get_ambient", "get_specular", "get_emissive", "get_shininess", "get_alpha", "get_normal"]
    assert "material_height_map" not in rich
    assert "MaterialBlock" not in generate_pass(blur_pass()).fragment.text


def test_accessors_without_texcoord_return_the_parameters():
    p = replace(surface_pass(), attributes=("position", "normal"))
    text = generate_pass(p).fragment.text
    assert "vec3 get_diffuse()\n{\n    return material.diffuse;\n}" in text
    assert "material_diffuse_map" not in text


def test_view_space_uses_mv_matrix():
    vert = generate_pass(rich_pass()).vertex.text
    assert "    vs_position = (mv_matrix * vec4(position, 1.0)).xyz;\n" in vert
    assert "    vs_tangent = vec4(normalize(normal_matrix * tangent.xyz), tangent.w);\n" in vert
    assert re.search(r"uniform mat3 normal_matrix; +// inverse transpose of mv_matrix", vert)


def test_flat_varying_on_both_sides():
    out = generate_pass(rich_pass())
    assert "flat out int vs_object_id;" in out.vertex.text
    assert "flat in int vs_object_id;" in out.fragment.text
    assert "    object_id = vs_object_id;\n" in out.fragment.text


def test_uniform_arrays_and_both_stage_uniforms():
    out = generate_pass(rich_pass())
    assert re.search(r"^uniform float weights\[4\]; +// node weights$", out.vertex.text, re.MULTILINE)
    assert re.search(r"^uniform float weights\[4\];", out.fragment.text, re.MULTILINE)
    assert "tint" not in out.vertex.text


def test_several_outputs_get_locations_and_their_own_blocks():
    frag = generate_pass(rich_pass()).fragment.text
    assert "layout(location = 0) out vec4 albedo;   // rgba8, node albedo_out" in frag
    assert "layout(location = 1) out vec3 normals;  // rgb16f, node normals_out" in frag
    assert ("    // output 'normals' (node normals_out)\n    {\n        vec3 n = get_normal();\n"
            "        normals = 0.5 * n + 0.5;\n    }\n") in frag


def test_2d_pass_draws_a_full_screen_triangle():
    out = generate_pass(blur_pass())
    assert "gl_VertexID" in out.vertex.text and "in vec3 position" not in out.vertex.text
    assert "    vs_texcoord = 0.5 * corner;\n" in out.vertex.text
    assert "in vec2 vs_texcoord;" in out.fragment.text and "    texcoord = vs_texcoord;\n" in out.fragment.text
    assert re.search(r"^uniform vec2 tex_offset_hor;", out.fragment.text, re.MULTILINE)
    assert "tex_offset_vert" not in out.fragment.text


def test_depth_only_pass_has_an_empty_main_with_a_note():
    frag = generate_pass(shadow_pass()).fragment.text
    assert frag.endswith("void main()\n{\n    // no colour outputs: the pass writes depth only\n}\n")


def test_300es_has_precision_lines():
    text = generate_pass(blur_pass(), "300es").fragment.text
    assert text.startswith("#version 300 es\nprecision highp float;\nprecision highp int;\n"
                           "precision highp sampler2D;\n")


@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.name)
def test_both_stages_start_with_the_targets_version_and_precision_lines(target):
    out = generate_pass(blur_pass(), target.name)
    header = len(target.header_lines)
    for shader in (out.vertex, out.fragment):
        assert tuple(shader.text.split("\n")[:header]) == target.header_lines
        assert shader.text.split("\n")[header].startswith(f"// {shader.stage} shader of 2D pass")


def test_every_user_snippet_has_a_comment_naming_its_node():
    frag = generate_pass(surface_pass()).fragment.text
    for comment in ("// function 'shadow' (node shadow_fn)", "// function 'shading' (node shading_fn)",
                    "// varying 'lposition', fragment transform (node lposition)",
                    "// output 'color_buffer' (node out_color)"):
        assert comment in frag
    assert "// varying 'lposition', vertex transform (node lposition)" in generate_pass(surface_pass()).vertex.text


def test_unknown_target_is_an_error():
    with pytest.raises(CodegenError) as info:
        generate_pass(blur_pass(), "460")
    assert info.value.message == "unknown GLSL target '460': expected one of 330, 410, 420, 450, 300es, vulkan"


def test_generate_effect_uses_the_effect_target_and_pass_order():
    sources = generate_effect(shadow_effect(glsl="410"))
    assert [s.name for s in sources] == ["shadow_pass", "surface_pass", "blur_pass"]
    assert all(s.fragment.text.startswith("#version 410 core") for s in sources)
    assert generate_effect(shadow_effect(glsl="410"), "450")[0].vertex.text.startswith("#version 450 core")


def test_generate_effect_takes_the_validation_already_done_instead_of_validating_again(monkeypatch):
    import codegen.glsl as glsl
    from codegen.validate import validate_effect

    effect = shadow_effect()
    found = validate_effect(effect)
    asked = []
    monkeypatch.setattr(glsl, "validate_effect", lambda e: asked.append(e) or validate_effect(e))
    given = generate_effect(effect, diagnostics=found)
    assert asked == []
    assert given == generate_effect(effect)  # the same shaders as when it validates itself
    assert asked == [effect]


def test_errors_among_the_diagnostics_given_still_stop_generation():
    from codegen.errors import Diagnostic

    problem = Diagnostic("function 'main' of node 'm' may not be named 'main'", node="m")
    with pytest.raises(CodegenError) as info:
        generate_effect(shadow_effect(), diagnostics=[problem])
    assert info.value.diagnostics == [problem]
    with pytest.raises(CodegenError) as info:
        generate_pass(blur_pass(), diagnostics=[problem])
    assert info.value.message == f"cannot generate GLSL for pass 'blur_pass': {problem.format()}"
    # warnings alone do not
    warning = Diagnostic("2D pass 'blur_pass' reads no input textures", node="blur_pass", severity="warning")
    assert generate_pass(blur_pass(), diagnostics=[warning]) == generate_pass(blur_pass())


# ---- determinism and line map --------------------------------------------------------------------


def test_identical_input_gives_identical_bytes():
    first = [(s.vertex.text, s.fragment.text, s.vertex.origins, s.fragment.origins)
             for s in generate_effect(shadow_effect())]
    again = [(s.vertex.text, s.fragment.text, s.vertex.origins, s.fragment.origins)
             for s in generate_effect(shadow_effect())]
    assert first == again
    assert generate_pass(rich_pass()) == generate_pass(rich_pass())


def test_every_line_has_an_origin_entry():
    for p in all_passes():
        out = generate_pass(p)
        for shader in (out.vertex, out.fragment):
            assert shader.text.endswith("\n")
            assert len(shader.origins) == len(shader.text.split("\n")) - 1


def test_user_code_lines_map_to_their_node_and_line():
    frag = generate_pass(surface_pass()).fragment
    code_lines = SHADING_CODE.split("\n")
    start = frag.text.split("\n").index("// function 'shading' (node shading_fn)") + 1
    mapped = [(n, frag.origin_of(n)) for n in frag.lines_of("shading_fn") if n > start]
    assert [o.line for _, o in mapped] == list(range(1, len(code_lines) + 1))
    for n, o in mapped:
        assert frag.line_text(n) == code_lines[o.line - 1]
    # the prototype points at the line of the signature
    proto = frag.text.split("\n").index("vec3 shading();") + 1
    assert frag.origin_of(proto) == LineOrigin("shading_fn", 1)


def test_declarations_and_generated_lines_in_the_line_map():
    out = generate_pass(surface_pass())
    vert_lines = out.vertex.text.split("\n")
    decl = next(i for i, t in enumerate(vert_lines, 1) if t.startswith("uniform mat4 light_vp_matrix;"))
    assert out.vertex.origin_of(decl) == LineOrigin("light_vp")
    assert out.vertex.origin_of(vert_lines.index("    vs_lposition = tout_lposition();") + 1) == LineOrigin(
        "lposition")
    assert out.vertex.origin_of(vert_lines.index("    gl_Position = mvp_matrix * vec4(position, 1.0);") + 1) is None
    frag_lines = out.fragment.text.split("\n")
    tin = frag_lines.index("    lp.xyz /= lp.w;") + 1
    assert out.fragment.origin_of(tin) == LineOrigin("lposition", 3, "fragment")
    assert out.fragment.origin_of(frag_lines.index("    lposition = tin_lposition(vs_lposition);") + 1) == \
        LineOrigin("lposition")


# ---- outside compilers -------------------------------------------------------------------------


@pytest.mark.parametrize("target", target_names())
def test_glslang_accepts_every_pass_for_every_target(glslang, target):
    for p in all_passes():
        out = generate_pass(p, target)
        assert [d.format() for d in glslang_tool.check_pass(out, target)] == [], f"{p.name} for {target}"


@pytest.mark.gl
def test_opengl_compiles_and_links_every_pass(ctx):
    for p in all_passes():
        out = generate_pass(p, "330")
        prog = ctx.program(vertex_shader=out.vertex.text, fragment_shader=out.fragment.text)
        try:
            members = set(prog._members)
            if p.kind == "3d":
                assert "mvp_matrix" in members
            if p.lights:
                assert "LightBlock" in members
        finally:
            prog.release()


def broken_surface_pass() -> Pass:
    """The surface pass with a typo on line 4 of shading()'s code."""
    code = SHADING_CODE.replace("float dp = max(0.0, dot(L, normal));", "float dp = max(0.0, dot(L, normel));")
    return replace(surface_pass(), functions=(surface_pass().functions[0], replace(shading_function(), code=code)))


def test_glslang_error_maps_to_the_function_node_and_line(glslang):
    out = generate_pass(broken_surface_pass(), "330")
    found = [d for d in glslang_tool.check(out.fragment, "330") if d.severity == "error"]
    assert found, "glslang should reject the typo"
    d = found[0]
    assert (d.node, d.line) == ("shading_fn", 4)
    assert "'normel' : undeclared identifier" in d.message
    assert "float dp = max(0.0, dot(L, normel));" in d.message


@pytest.mark.gl
def test_mesa_error_maps_to_the_function_node_and_line(ctx):
    import moderngl

    out = generate_pass(broken_surface_pass(), "330")
    with pytest.raises(moderngl.Error) as info:
        ctx.program(vertex_shader=out.vertex.text, fragment_shader=out.fragment.text)
    found = [d for d in map_program_log(str(info.value), out) if d.severity == "error"]
    assert found, str(info.value)
    d = found[0]
    assert (d.node, d.line) == ("shading_fn", 4)
    assert "`normel' undeclared" in d.message and "line 4 of its code" in d.message
    assert "in `float dp = max(0.0, dot(L, normel));`" in d.message
    assert d.format().startswith("node 'shading_fn' line 4: error: fragment shader line ")
    # Mesa's list of dot() and max() overloads is not repeated as errors of their own
    assert not any("float dot(float, float)" in e.message for e in found)


@pytest.mark.gl
def test_mesa_compiles_generated_passes_without_warnings(ctx):
    # globals set at the top of main start from zero, so no "used uninitialized" noise
    import moderngl

    out = generate_pass(replace(surface_pass(), functions=(surface_pass().functions[0], replace(
        shading_function(), code=SHADING_CODE.replace("normal));", "normel));")))), "330")
    with pytest.raises(moderngl.Error) as info:
        ctx.program(vertex_shader=out.vertex.text, fragment_shader=out.fragment.text)
    for name in ("position", "texcoord", "lposition"):
        assert f"`{name}' used uninitialized" not in str(info.value)


def test_glslang_check_refuses_a_mismatched_target(glslang):
    out = generate_pass(blur_pass(), "330")
    with pytest.raises(ValueError) as info:
        glslang_tool.check(out.vertex, "450")
    assert "not '#version 450 core'" in str(info.value)


def test_glslang_check_refuses_an_unknown_target_as_the_generator_does():
    out = generate_pass(blur_pass(), "330")
    with pytest.raises(CodegenError) as info:
        glslang_tool.check(out.vertex, "460")
    assert info.value.message == "unknown GLSL target '460': expected one of 330, 410, 420, 450, 300es, vulkan"


def test_glslang_check_accepts_a_good_shader_and_is_available(glslang):
    assert glslang_tool.available() is True
    assert glslang_tool.check(generate_pass(blur_pass(), "300es").fragment, "300es") == []


def test_vulkan_errors_map_to_the_node_without_the_link_steps_echo(glslang):
    # -V links the stage after compiling it; the "missing entry point" that follows a failed
    # compile repeats the error with no line, and is dropped
    found = glslang_tool.check(generate_pass(broken_surface_pass(), "vulkan").fragment, "vulkan")
    assert found and all(d.node == "shading_fn" and d.line == 4 for d in found)
    assert not any("entry point" in d.message for d in found)


def test_write_spirv_writes_a_module_only_for_a_spirv_target(glslang, tmp_path):
    out = generate_pass(surface_pass(), "vulkan")
    path = tmp_path / "surface.frag.spv"
    assert glslang_tool.write_spirv(out.fragment, "vulkan", path) == []
    assert path.read_bytes()[:4] == bytes.fromhex("03022307")   # SPIR-V's magic number, little-endian
    broken = tmp_path / "broken.frag.spv"
    assert glslang_tool.write_spirv(generate_pass(broken_surface_pass(), "vulkan").fragment, "vulkan", broken)
    assert not broken.exists()
    with pytest.raises(ValueError, match=r"target '450' is not compiled to SPIR-V; .* \(vulkan\)"):
        glslang_tool.write_spirv(generate_pass(surface_pass(), "450").fragment, "450", tmp_path / "x.spv")
