"""Sampler-state parameters of the texture nodes: what they accept, what they refuse and what they make.

The node's parameters become ``TextureSpec`` fields, the generated GLSL
declares a compared depth texture as ``sampler2DShadow`` on every target,
``plan.json`` records the whole sampler state, and a function parameter of
the wrong sampler type is refused naming both ends.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from codegen.samplers import sampler_state
from codegen.targets import TARGETS
from nodegraph.compiler import compile_document, compile_file
from nodegraph.fileformat import load, loads
from nodegraph.plan import build_plan
from nodes.errors import PinTypeError
from nodes.registry import get_type

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HW_PCF = EXAMPLES / "shadow_hw_pcf.json"


def _problems(type_name: str, params: dict) -> list[str]:
    t = get_type(type_name)
    return t.check(t.resolved_params(params))


def test_compare_needs_a_depth_texture():
    assert _problems("texture", {"compare": "lequal"}) == [
        "compare 'lequal' needs a depth texture (kind depth), got format 'rgba8'"]
    assert _problems("texture", {"kind": "depth", "format": "depth24", "compare": "lequal"}) == []


def test_compare_needs_a_single_sampled_texture():
    assert _problems("texture", {"kind": "depth", "format": "depth24", "compare": "less", "samples": 4}) == [
        "compare 'less' needs a single-sampled texture (samples 0), got samples 4"]


@pytest.mark.parametrize("type_name", ["texture", "image"])
def test_a_mipmapped_min_filter_needs_mipmaps(type_name):
    params = {"min_filter": "nearest_mipmap_linear", "path": "x.png"}
    assert _problems(type_name, params)[-1] == (
        "min_filter 'nearest_mipmap_linear' reads mip levels: set mipmaps to true, or choose nearest or linear")
    assert _problems(type_name, {**params, "mipmaps": True}) == []


def test_the_shadow_map_of_the_hardware_pcf_example_is_a_bordered_compared_texture():
    result = compile_file(HW_PCF)
    spec = result.effect.textures["shadow_map"] if isinstance(result.effect.textures, dict) else next(
        t for t in result.effect.textures if t.name == "shadow_map")
    assert (spec.wrap, spec.border_color, spec.compare) == ("border", (1.0, 1.0, 1.0, 1.0), "lequal")
    state = sampler_state(spec)
    assert (state.wrap_s, state.compare_mode, state.compare_func) == ("clamp_to_border", "compare_ref_to_texture",
                                                                      "lequal")


@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.name)
def test_a_compared_depth_texture_is_declared_sampler2dshadow_on_every_target(target):
    scene_pass = next(s for s in compile_file(HW_PCF, target.name).sources if s.name == "scene_pass")
    decl = [line for line in scene_pass.fragment.text.splitlines() if " shadow_map;" in line and "uniform" in line]
    assert len(decl) == 1
    assert "sampler2DShadow shadow_map;" in decl[0]
    # GLSL ES has no default precision for sampler2DShadow
    assert ("uniform highp sampler2DShadow" in decl[0]) == target.es


def test_plan_json_records_border_colour_compare_and_anisotropy(tmp_path):
    result = compile_file(HW_PCF)
    plan = build_plan(result.effect, result.sources, result.schedule.culled, None, result.effect.glsl,
                      directory=tmp_path).data
    entry = plan["textures"]["shadow_map"] if isinstance(plan["textures"], dict) else next(
        t for t in plan["textures"] if t["name"] == "shadow_map")
    assert entry["wrap"] == "border"
    assert entry["sampling"] == {"min_filter": "linear", "mag_filter": "linear", "wrap_s": "clamp_to_border",
                                 "wrap_t": "clamp_to_border", "mipmaps": False, "border_color": [1.0, 1.0, 1.0, 1.0],
                                 "max_anisotropy": 1.0, "compare_mode": "compare_ref_to_texture",
                                 "compare_func": "lequal"}


def _with_function(code: str, compare: str):
    data = json.loads(HW_PCF.read_text())
    data["nodes"]["shadow_map"]["params"]["compare"] = compare
    data["nodes"]["probe"] = {"type": "function", "params": {"code": code}}
    data["links"].append({"from": "shadow_map.read", "to": "probe.map"})
    data["links"] = [lk for lk in data["links"] if lk["to"] != "scene_pass_out.value"]
    data["links"].append({"from": "probe.result", "to": "scene_pass_out.value"})
    doc = loads(json.dumps(data))
    doc.path = HW_PCF
    return doc


def test_a_sampler2dshadow_parameter_takes_a_compared_texture():
    doc = _with_function("vec3 probe(sampler2DShadow map)\n{\n    return vec3(texture(map, vec3(0.5, 0.5, 0.5)));\n}",
                         "lequal")
    result = compile_document(doc)
    assert [d.message for d in result.diagnostics if d.severity == "error"] == []
    frag = next(s for s in result.sources if s.name == "scene_pass").fragment.text
    assert "probe(shadow_map)" in frag


def test_a_sampler2d_parameter_refuses_a_compared_texture_naming_both():
    doc = _with_function("vec3 probe(sampler2D map)\n{\n    return texture(map, vec2(0.5)).rgb;\n}", "lequal")
    with pytest.raises(PinTypeError) as caught:
        compile_document(doc)
    assert str(caught.value) == ("pin 'map' of node 'probe' expects sampler2D, got texture 'shadow_map', which is "
                                 "read as sampler2DShadow (it has a compare function)")


def test_the_example_loads_in_canonical_form():
    from nodegraph.fileformat import dumps

    assert dumps(load(HW_PCF)) == HW_PCF.read_text()
