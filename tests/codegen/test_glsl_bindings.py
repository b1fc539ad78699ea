"""The binding table the generator returns with each pass, and the GLSL that writes it where the target does.

Units, block bindings and locations follow docs/generated-glsl.md ("Bindings
and locations"): the same table for every OpenGL target, whether written
into the GLSL or not; on Vulkan one numbering for blocks and samplers in set
0, with every loose uniform gathered into ``PassUniforms``.
"""

from __future__ import annotations

import json
import pickle
import re
from dataclasses import FrozenInstanceError, replace

import pytest
from ir_samples import blur_pass, shadow_pass, surface_pass
from test_glsl import all_passes, rich_pass

from codegen.bindings import PASS_UNIFORMS, Bindings
from codegen.glsl import generate_pass
from codegen.ir import InputSpec, TextureSpec, VaryingSpec
from codegen.linemap import PassSource
from codegen.targets import TARGETS, get_target

OPENGL = [t.name for t in TARGETS if t.descriptor_set is None]


def declared(text: str, pattern: str) -> dict[str, int]:
    """name -> number of every declaration matching ``pattern`` (groups: number, name)."""
    return {name: int(number) for number, name in re.findall(pattern, text, flags=re.MULTILINE)}


def test_the_surface_pass_gets_units_and_bindings_in_declaration_order():
    b = generate_pass(surface_pass(), "330").bindings
    assert b == Bindings(samplers={"shadow_map": 0, "material_diffuse_map": 1},
                         blocks={"LightBlock": 0, "MaterialBlock": 1},
                         attributes={"position": 0, "normal": 1, "texcoord": 3},
                         outputs={"color_buffer": 0})
    assert list(b.samplers) == ["shadow_map", "material_diffuse_map"]   # inputs first, then material maps


def test_every_opengl_target_has_the_same_table_written_or_not():
    for p in all_passes():
        tables = {t: generate_pass(p, t).bindings for t in OPENGL}
        assert len(set(tables.values())) == 1, p.name


def test_attribute_locations_are_fixed_per_attribute_and_2d_passes_have_none():
    assert generate_pass(rich_pass()).bindings.attributes == {
        "position": 0, "normal": 1, "tangent": 2, "texcoord": 3, "color": 4}
    assert generate_pass(shadow_pass()).bindings.attributes == {"position": 0}
    assert generate_pass(blur_pass()).bindings.attributes == {}


def test_an_input_read_in_both_stages_has_one_unit():
    tex = TextureSpec(name="height", format="r32f", origin="height")
    p = replace(blur_pass(), inputs=(InputSpec(tex, stage="vertex"), *blur_pass().inputs,
                                     InputSpec(tex, stage="fragment")))
    assert generate_pass(p).bindings.samplers == {"height": 0, "color_buffer": 1}


@pytest.mark.parametrize("target", ["420", "450"])
def test_explicit_opengl_targets_write_the_table_into_the_glsl(target):
    for p in all_passes():
        out = generate_pass(p, target)
        b = out.bindings
        both = out.vertex.text + out.fragment.text
        assert declared(both, r"^layout\(binding = (\d+)\) uniform sampler2D (\w+);") == b.samplers
        assert declared(both, r"^layout\(std140, binding = (\d+)\) uniform (\w+) \{") == b.blocks
        assert declared(out.vertex.text, r"^layout\(location = (\d+)\) in \w+ (\w+);") == b.attributes
        assert declared(out.fragment.text, r"^layout\(location = (\d+)\) out \w+ (\w+);") == b.outputs
        assert "set =" not in both


@pytest.mark.parametrize("target", ["330", "410", "300es"])
def test_other_opengl_targets_write_only_the_output_locations(target):
    for p in all_passes():
        out = generate_pass(p, target)
        both = out.vertex.text + out.fragment.text
        assert "binding =" not in both
        assert re.findall(r"^layout\(location = \d+\) (?:flat )?(\w+)", both, flags=re.MULTILINE) == \
            ["out"] * len(p.outputs)


def test_interpolated_values_have_the_same_locations_in_both_stages_matrices_taking_a_column_each():
    extra = (VaryingSpec("basis", "mat3", "mat3 tout_basis() { return mat3(1.0); }", origin="basis"),
             VaryingSpec("weight", "float", "float tout_weight() { return 1.0; }", origin="weight"))
    p = replace(surface_pass(), varyings=surface_pass().varyings + extra)
    for target in ("450", "vulkan"):
        out = generate_pass(p, target)
        outs = declared(out.vertex.text, r"^layout\(location = (\d+)\) (?:flat )?out \w+ (vs_\w+);")
        ins = declared(out.fragment.text, r"^layout\(location = (\d+)\) (?:flat )?in \w+ (vs_\w+);")
        assert outs == ins == {"vs_position": 0, "vs_normal": 1, "vs_texcoord": 2, "vs_lposition": 3,
                               "vs_basis": 4, "vs_weight": 7}


def test_vulkan_numbers_blocks_then_samplers_in_set_0_and_writes_them():
    for p in all_passes():
        out = generate_pass(p, "vulkan")
        b = out.bindings
        gl = generate_pass(p, "450").bindings
        assert b.descriptor_set == 0
        blocks = [name for name in (PASS_UNIFORMS, "LightBlock", "MaterialBlock") if name in b.blocks]
        assert list(b.blocks.items()) == [(name, k) for k, name in enumerate(blocks)]
        # the samplers of OpenGL, in the same order, after the blocks
        assert b.samplers == {name: len(b.blocks) + unit for name, unit in gl.samplers.items()}
        assert (b.attributes, b.outputs) == (gl.attributes, gl.outputs)
        both = out.vertex.text + out.fragment.text
        assert declared(both, r"^layout\(set = 0, binding = (\d+)\) uniform sampler2D (\w+);") == b.samplers
        assert declared(both, r"^layout\(std140, set = 0, binding = (\d+)\) uniform (\w+) \{") == b.blocks


def test_vulkan_gathers_every_uniform_into_one_block_alike_in_both_stages():
    out = generate_pass(surface_pass(), "vulkan")
    members = ("model_matrix", "mvp_matrix", "normal_matrix", "light_count", "light_vp_matrix")
    assert out.bindings.block_members == {PASS_UNIFORMS: members}
    for shader in (out.vertex, out.fragment):
        text = shader.text
        assert not re.search(r"^uniform (?!sampler)", text, flags=re.MULTILINE)   # nothing loose
        start = text.index("layout(std140, set = 0, binding = 0) uniform PassUniforms {\n")
        body = text[start:text.index("\n};\n", start)].split("\n")[1:]
        assert tuple(re.match(r"    \w+ (\w+)", line).group(1) for line in body) == members
    assert "    mat4 light_vp_matrix;  // node light_vp, set from light_cam.view_projection" in out.vertex.text
    # a pass that uses no uniform has no block
    copy = replace(blur_pass().outputs[0], code="blurred = texture(color_buffer, texcoord);")
    plain = generate_pass(replace(blur_pass(), uniforms=(), functions=(), outputs=(copy,)), "vulkan")
    assert plain.bindings.blocks == {} and "PassUniforms" not in plain.fragment.text


def test_vulkan_gives_the_vertex_stage_opengl_names_for_its_indices():
    out = generate_pass(blur_pass(), "vulkan")
    lines = out.vertex.text.split("\n")
    assert lines[3:5] == list(get_target("vulkan").vertex_defines)
    assert "#define" not in out.fragment.text
    assert "#define" not in generate_pass(blur_pass(), "450").vertex.text


def test_a_source_carries_its_table_and_the_table_is_frozen_hashable_and_plain_data():
    out = generate_pass(surface_pass(), "vulkan")
    b = out.bindings
    assert isinstance(out, PassSource) and hash(out) == hash(generate_pass(surface_pass(), "vulkan"))
    with pytest.raises(FrozenInstanceError):
        b.samplers = {}  # type: ignore[misc]
    data = json.loads(json.dumps(b.as_dict()))
    assert data["blocks"] == {"PassUniforms": 0, "LightBlock": 1, "MaterialBlock": 2}
    assert data["block_members"]["PassUniforms"][0] == "model_matrix" and data["descriptor_set"] == 0
    assert pickle.loads(pickle.dumps(b)) == b
    # a source made by hand has an empty table
    assert PassSource("p", out.vertex, out.fragment).bindings == Bindings()


def test_a_user_symbol_may_not_take_the_name_of_the_gathered_block():
    from codegen.ir import UniformSpec
    from codegen.validate import errors_of, validate_pass

    p = replace(blur_pass(), uniforms=(*blur_pass().uniforms, UniformSpec(PASS_UNIFORMS, "float", origin="u")))
    assert any(PASS_UNIFORMS in d.message for d in errors_of(validate_pass(p)))
