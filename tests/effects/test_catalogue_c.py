"""The effect catalogue, part C: the examples of sampler state, data textures and repeated passes.

Each is rendered headless at 160x120 and compared with its golden image
(``tests/golden_images.py``: llvmpipe only; ``--regen-golden`` rewrites
them). Each also gets a check measured on the image: hardware PCF's shadow
matches the shader-side PCF example's within a few levels; the ping-pong
bloom is one repeat node whose ten runs share two GPU textures and spread
the lamps' light around them; SSAO with its kernel and noise from data
textures darkens the feet of walls and leaves open ground alone, as the
ssao node does.
"""

from __future__ import annotations

from catalogue import (EXAMPLES, assert_matches_golden, assert_saved_canonically,
                       luminance, occlusion_regions, render)
import numpy as np
import pytest

from nodegraph.fileformat import load

CATALOGUE = ("shadow_hw_pcf", "bloom_repeat", "ssao_data")


@pytest.mark.gl
@pytest.mark.parametrize("name", CATALOGUE)
def test_new_example_matches_its_golden_image(ctx, name, regen_golden, tmp_path):
    assert_matches_golden(ctx, name, tmp_path, regen_golden)


@pytest.mark.parametrize("name", CATALOGUE)
def test_new_example_file_is_in_the_canonical_saved_form(name):
    assert_saved_canonically(name)


@pytest.mark.gl
def test_hardware_pcf_shadows_where_shader_pcf_does(ctx):
    hw, _ = render(ctx, load(EXAMPLES / "shadow_hw_pcf.json"))
    sw, _ = render(ctx, load(EXAMPLES / "shadow_pcf.json"))
    difference = np.abs(luminance(hw) - luminance(sw))
    # the same light, scene and bias: only the filter differs (3x3 bilinear taps against 4x4)
    assert difference.mean() < 2.0
    assert (difference > 40).mean() < 0.01


@pytest.mark.gl
def test_ping_pong_bloom_is_one_repeat_node_whose_ten_runs_share_two_textures(ctx):
    from nodegraph.compiler import compile_document
    from renderer.effect_renderer import EffectRenderer

    doc = load(EXAMPLES / "bloom_repeat.json")
    repeats = [n for n in doc.nodes.values() if n.type == "repeat"]
    assert len(repeats) == 1 and repeats[0].params["iterations"] == 10
    effect = compile_document(doc).effect
    runs = [p.name for p in effect.passes if p.name.startswith("ping_pong_run")]
    assert runs == [f"ping_pong_run{i}" for i in range(10)]
    r = EffectRenderer(ctx, effect, size=(160, 120), base_dir=EXAMPLES)
    try:
        r.build()
        r.frame(0.0)
        names = [f"ping_pong_{i}" for i in range(9)] + ["ping_pong"]
        assert len({id(r.targets.by_name[n]) for n in names}) == 2
    finally:
        r.release()


@pytest.mark.gl
def test_ping_pong_bloom_spreads_light_around_the_lamps(ctx):
    doc = load(EXAMPLES / "bloom_repeat.json")
    bloomed, _ = render(ctx, doc)
    doc.nodes["bloom_strength"].params["value"] = 0.0
    plain, _ = render(ctx, doc)
    added = luminance(bloomed) - luminance(plain)
    assert added.min() >= -1.0                 # bloom only adds light
    assert added.max() > 40                   # and a lot of it near the lamps
    assert (added > 5).mean() < 0.25          # but not over the whole frame


@pytest.mark.gl
def test_ssao_from_data_textures_darkens_the_corner_at_a_wall_foot_but_not_open_ground(ctx):
    doc = load(EXAMPLES / "ssao_data.json")
    assert not any(n.type == "ssao" for n in doc.nodes.values())
    assert {n.params.get("data") for n in doc.nodes.values() if n.type == "data_texture"} == {"noise", "ssao_kernel"}
    _, tex = render(ctx, doc, textures=("ao", "view_position", "view_normal"))
    o = occlusion_regions(tex)
    assert o.wall_foot_pixels > 30
    assert len(o.corner) > 20 and len(o.open_ground) > 1000
    assert o.open_ground.mean() > 0.95
    assert o.corner.mean() < o.open_ground.mean() - 0.12
    assert o.wall_foot.mean() < o.open_ground.mean() - 0.12
