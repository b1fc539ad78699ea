"""The ``downsample``, ``tonemap``, ``bloom`` and ``ssao`` effect nodes.

Expansion and parameter checks run headless. The GL tests compile a macro's
GLSL functions into a bare full-screen program (no renderer involved) and
feed them synthetic float textures whose right answer is known.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from codegen.errors import GraphFormatError
from nodegraph.compiler import compile_document
from nodegraph.document import Document, Link, Node
from nodes.effects.bloom import Bloom, bright_function, combine_function
from nodes.effects.dof import Dof
from nodes.effects.downsample import Downsample, downsample_function
from nodes.effects.fxaa import Fxaa
from nodes.effects.ssao import BAYER4, MIN_ELEVATION, SSAO, box4_function, hemisphere_kernel
from nodes.effects.tonemap import CURVES, Tonemap, tonemap_function
from nodes.macros import Blur
from nodes.registry import all_types

from fullscreen import run_fullscreen

MACROS = {"downsample": Downsample, "tonemap": Tonemap, "bloom": Bloom, "ssao": SSAO}


# ---------------------------------------------------------------- registration and expansion

@pytest.mark.parametrize("name", sorted(MACROS))
def test_effect_nodes_are_registered_macros_in_the_effects_palette(name):
    cls = all_types()[name]
    assert cls is MACROS[name]
    assert cls.role == "macro" and cls.category == "effects"
    assert [p.name for p in cls.outputs({})] == ["read"]


def test_downsample_expands_into_one_pass_writing_a_texture_named_after_the_node():
    nodes, links, input_map, output_map = Downsample.expand("half", {"size": {"scale": 0.25}, "format": "rgba16f"})
    assert {n: s["type"] for n, s in nodes.items()} == {
        "half_pass": "pass2d", "half_pass_fn": "function", "half_pass_out": "output", "half": "texture"}
    assert nodes["half"]["params"] == {"format": "rgba16f", "size": {"scale": 0.25}}
    assert ("half_pass_fn.result", "half_pass_out.value") in links
    assert ("half_pass_out.target", "half.write") in links
    assert input_map == {"image": ["half_pass_fn.src"]}
    assert output_map == {"read": "half.read"}


def test_downsample_function_returns_the_target_channel_count():
    assert downsample_function("d", 1).startswith("float d(sampler2D src, vec2 uv)")
    assert "return sum.rg;" in downsample_function("d", 2)
    assert downsample_function("d", 4, "bilinear").count("texture(") == 1
    assert "tap.rgb * tap.a" in downsample_function("d", 4, mask="alpha")


def test_tonemap_expands_into_a_pass_with_exposure_and_gamma_uniforms():
    nodes, links, input_map, output_map = Tonemap.expand("tm", {"operator": "hable", "exposure": 2.0})
    assert nodes["tm_exposure"] == {"type": "uniform", "params": {"type": "float", "value": 2.0, "ui_range": [0.0, 8.0]}}
    assert nodes["tm_gamma"]["params"]["value"] == 2.2
    assert ("tm_exposure.value", "tm_pass.uniforms") in links and ("tm_gamma.value", "tm_pass.uniforms") in links
    code = nodes["tm_pass_fn"]["params"]["code"]
    assert "hdr.rgb * tm_exposure" in code and "1.0 / tm_gamma" in code and "W = 11.2" in code
    assert input_map == {"image": ["tm_pass_fn.src"]} and output_map == {"read": "tm.read"}


@pytest.mark.parametrize("levels", [1, 3, 5])
def test_bloom_chain_has_3_levels_plus_1_passes_each_level_half_the_last(levels):
    nodes, links, input_map, output_map = Bloom.expand("bl", {"levels": levels})
    passes = sorted(n for n, s in nodes.items() if s["type"] == "pass2d")
    assert len(passes) == 3 * levels + 1
    expected = {"bl_bright", "bl_combine"} | {f"bl_b{k}_{d}" for k in range(levels) for d in "hv"}
    expected |= {f"bl_d{k}" for k in range(1, levels)}
    assert set(passes) == expected
    for k in range(levels):
        assert nodes[f"bl_b{k}"]["params"]["size"] == {"scale": 0.5 ** (k + 1)}
        assert nodes[f"bl_l{k}"]["params"]["size"] == {"scale": 0.5 ** (k + 1)}
        assert (f"bl_b{k}.read", f"bl_combine_fn.level{k}") in links
    for k in range(1, levels):
        assert (f"bl_b{k - 1}.read", f"bl_d{k}_fn.src") in links
    assert nodes["bl"]["params"] == {"format": "rgba16f", "size": "viewport"}
    assert input_map == {"image": ["bl_bright_fn.src", "bl_combine_fn.src"]}
    assert output_map == {"read": "bl.read"}


def test_ssao_expands_into_occlusion_and_blur_with_the_kernel_as_a_uniform_array():
    nodes, links, input_map, output_map = SSAO.expand("ao", {"samples": 8, "seed": 5})
    assert nodes["ao_kernel"]["params"] == {"type": "vec3[8]", "value": hemisphere_kernel(8, 5)}
    assert {n for n, s in nodes.items() if s["type"] == "pass2d"} == {"ao_pass", "ao_blur"}
    assert ("ao_raw.read", "ao_blur_fn.src") in links
    assert ("ao_kernel.value", "ao_pass.uniforms") in links
    assert input_map == {"position": ["ao_pass_fn.positions"], "normal": ["ao_pass_fn.normals"],
                         "camera": ["ao_pass.camera"]}
    assert output_map == {"read": "ao.read"}
    unblurred, _, _, _ = SSAO.expand("ao", {"blur": False})
    assert "ao_blur" not in unblurred and unblurred["ao"]["type"] == "texture"


# ---------------------------------------------------------------- parameter checks

@pytest.mark.parametrize("cls, params, fragment", [
    (Downsample, {"format": "depth32f"}, "format must be a colour format"),
    (Downsample, {"mask": "luma"}, "parameter 'mask' expects one of \"none\", \"alpha\""),
    (Downsample, {"size": {"scale": 0}}, "size"),
    (Tonemap, {"operator": "filmic"}, "parameter 'operator' expects one of \"reinhard\", \"aces\", \"hable\", \"clamp\""),
    (Tonemap, {"gamma": 0.0}, "parameter 'gamma' expects a number >= 0.1"),
    (Bloom, {"levels": 7}, "parameter 'levels' expects a whole number from 1 to 6"),
    (Bloom, {"format": "r16f"}, "four-channel colour format"),
    (Bloom, {"threshold": -1.0}, "parameter 'threshold' expects a number >= 0.0"),
    (SSAO, {"samples": 2}, "parameter 'samples' expects a whole number from 4 to 64"),
    (SSAO, {"radius": 0.0}, "radius must be greater than 0"),
    (SSAO, {"blur": "yes"}, "parameter 'blur' expects true or false"),
])
def test_check_names_the_bad_parameter_and_what_was_expected(cls, params, fragment):
    problems = cls.check(cls.resolved_params(params))
    assert any(fragment in p for p in problems), problems


@pytest.mark.parametrize("cls", [Blur, Tonemap, Bloom, SSAO, Fxaa, Dof], ids=lambda c: c.type_name)
def test_every_numeric_limit_in_a_macros_parameter_list_is_enforced_by_its_check(cls):
    limited = [(spec, bound, step) for spec in cls.params if spec.kind in ("int", "float")
               for bound, step in ((spec.minimum, -1), (spec.maximum, 1)) if bound is not None]
    assert limited
    for spec, bound, step in limited:
        value = int(bound) + step if spec.kind == "int" else bound + step
        problems = cls.check(cls.resolved_params({spec.name: value}))
        assert [p for p in problems if p.startswith(f"parameter '{spec.name}' expects")], (spec.name, value, problems)


def test_defaults_pass_their_own_checks():
    for cls in MACROS.values():
        assert cls.check(cls.resolved_params({})) == [], cls.type_name


def _chain_doc(macro: str, params: dict) -> Document:
    doc = Document("chain")
    doc.add_node(Node("src_pass", "pass2d"))
    doc.add_node(Node("src_out", "output", {"code": "src = vec4(texcoord, 0.0, 1.0);"}))
    doc.add_node(Node("src", "texture", {"format": "rgba16f"}))
    doc.add_node(Node("fx", macro, params))
    doc.add_node(Node("screen", "screen"))
    for a, b in (("src_pass.outputs", "src_out.pass"), ("src_out.target", "src.write"),
                 ("src.read", "fx.image"), ("fx.read", "screen.image")):
        doc.add_link(Link.parse(a, b))
    return doc


def test_a_bad_parameter_stops_compilation_with_a_diagnostic_on_the_macro_node():
    with pytest.raises(GraphFormatError) as info:
        compile_document(_chain_doc("bloom", {"levels": 0}))
    assert any(d.node == "fx" and "levels" in d.message for d in info.value.diagnostics)


@pytest.mark.parametrize("macro, passes", [
    ("downsample", ["fx_pass"]),
    ("tonemap", ["fx_pass"]),
    ("bloom", ["fx_bright", "fx_b0_h", "fx_b0_v", "fx_d1", "fx_b1_h", "fx_b1_v", "fx_d2", "fx_b2_h", "fx_b2_v",
               "fx_combine"]),
])
def test_each_macro_compiles_in_a_graph_and_runs_after_its_source(macro, passes):
    result = compile_document(_chain_doc(macro, {}))
    assert [s.name for s in result.sources] == ["src_pass", *passes]


# ---------------------------------------------------------------- the SSAO kernel

def test_kernel_points_lie_in_the_unit_hemisphere_above_the_minimum_elevation():
    kernel = hemisphere_kernel(64, seed=2)
    assert len(kernel) == 64
    for p in kernel:
        length = math.dist(p, (0, 0, 0))
        assert 0.099 <= length <= 1.0
        assert p[2] >= MIN_ELEVATION * length - 1e-6


def test_kernel_is_denser_near_the_centre_and_deterministic_per_seed():
    kernel = hemisphere_kernel(32, seed=9)
    lengths = [math.dist(p, (0, 0, 0)) for p in kernel]
    assert sum(lengths) / len(lengths) < 0.5          # quadratic growth: most points near the centre
    assert lengths[0] < lengths[-1]
    assert hemisphere_kernel(32, seed=9) == kernel
    assert hemisphere_kernel(32, seed=10) != kernel


def test_kernel_directions_are_cosine_weighted():
    # For a cosine-weighted hemisphere the mean of z over unit directions is 2/3.
    kernel = hemisphere_kernel(4000, seed=1)
    mean_z = sum(p[2] / math.dist(p, (0, 0, 0)) for p in kernel) / len(kernel)
    assert mean_z == pytest.approx(2.0 / 3.0, abs=0.02)


def test_bayer_tile_uses_each_of_the_16_rotations_once():
    assert sorted(BAYER4) == list(range(16))


# ---------------------------------------------------------------- the GLSL on tiny images

def _texture(ctx, pixels: np.ndarray):
    """A float RGBA texture from ``(h, w, 4)`` pixels (row 0 at the bottom), bilinear, clamped."""
    h, w = pixels.shape[:2]
    tex = ctx.texture((w, h), 4, np.ascontiguousarray(pixels, np.float32).tobytes(), dtype="f4")
    tex.repeat_x = tex.repeat_y = False
    return tex


def _blocks(pixels: np.ndarray, f: int) -> np.ndarray:
    h, w = pixels.shape[:2]
    return pixels.reshape(h // f, f, w // f, f, -1).mean(axis=(1, 3))


@pytest.mark.gl
@pytest.mark.parametrize("factor", [1, 2, 4, 8])
def test_box_downsample_is_the_exact_mean_of_each_block_of_texels(ctx, factor):
    rng = np.random.default_rng(factor)
    src = rng.random((32, 32, 4)).astype(np.float32)
    tex = _texture(ctx, src)
    try:
        out = run_fullscreen(ctx, downsample_function("reduce", 4), "reduce(src, texcoord)", {"src": tex},
                   (32 // factor, 32 // factor))
    finally:
        tex.release()
    np.testing.assert_allclose(out, _blocks(src, factor), atol=2e-3)


@pytest.mark.gl
def test_alpha_masked_downsample_averages_colour_times_mask(ctx):
    src = np.zeros((4, 4, 4), np.float32)
    src[..., :3] = 1.0
    src[0, 0, 3] = src[0, 1, 3] = 1.0            # two of the four texels of block (0, 0) glow
    tex = _texture(ctx, src)
    try:
        out = run_fullscreen(ctx, downsample_function("reduce", 4, mask="alpha"), "reduce(src, texcoord)", {"src": tex}, (2, 2))
    finally:
        tex.release()
    np.testing.assert_allclose(out[0, 0], [0.5, 0.5, 0.5, 1.0], atol=2e-3)
    np.testing.assert_allclose(out[1, 1], [0.0, 0.0, 0.0, 1.0], atol=2e-3)


def _tonemap_reference(op: str, c: np.ndarray) -> np.ndarray:
    if op == "reinhard":
        return c / (1 + c)
    if op == "aces":
        return np.clip((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0, 1)
    if op == "hable":
        a, b, cc, d, e, f, w = 0.15, 0.5, 0.1, 0.2, 0.02, 0.3, 11.2
        curve = lambda x: (x * (a * x + cc * b) + d * e) / (x * (a * x + b) + d * f) - e / f  # noqa: E731
        return np.clip(curve(2 * c) / curve(w), 0, 1)
    return np.clip(c, 0, 1)


@pytest.mark.gl
@pytest.mark.parametrize("op", sorted(CURVES))
def test_tone_curves_match_their_formulas_and_stay_in_range(ctx, op):
    hdr = np.array([0.0, 0.05, 0.25, 0.5, 1.0, 2.0, 4.0, 16.0, 100.0], np.float32)
    src = np.zeros((1, len(hdr), 4), np.float32)
    src[0, :, 0] = src[0, :, 1] = src[0, :, 2] = hdr
    src[0, :, 3] = 0.5
    tex = _texture(ctx, src)
    tex.filter = (ctx.NEAREST, ctx.NEAREST)
    try:
        out = run_fullscreen(ctx, tonemap_function("tm", op, "exposure", "gamma"), "tm(src, texcoord)", {"src": tex},
                   (len(hdr), 1), uniforms="uniform float exposure;\nuniform float gamma;",
                   values={"exposure": 2.0, "gamma": 2.2})
    finally:
        tex.release()
    expected = _tonemap_reference(op, 2.0 * hdr) ** (1 / 2.2)
    np.testing.assert_allclose(out[0, :, 0], expected, atol=2e-3)
    assert np.all(np.diff(out[0, :, 0]) >= -1e-6)            # monotonic: brighter stays brighter
    assert out[0, :, 0].max() <= 1.0 + 1e-6 and out[0, 0, 0] < 1e-3
    np.testing.assert_allclose(out[0, :, 3], 0.5)               # alpha passes through


@pytest.mark.gl
def test_bloom_threshold_drops_dim_light_and_keeps_the_excess_of_bright_light(ctx):
    levels = np.array([0.2, 0.45, 0.8, 1.0, 1.5, 3.0, 10.0], np.float32)
    src = np.zeros((1, len(levels), 4), np.float32)
    src[0, :, 0] = levels
    src[0, :, 3] = 1.0
    tex = _texture(ctx, src)
    tex.filter = (ctx.NEAREST, ctx.NEAREST)
    try:
        out = run_fullscreen(ctx, bright_function("bright", "1.0", "0.5"), "bright(src, texcoord)", {"src": tex},
                   (len(levels), 1))[0, :, 0]
    finally:
        tex.release()
    assert out[0] == 0.0 and out[1] == 0.0                     # below threshold - knee
    assert 0.0 < out[2] < out[3] < out[4]                       # the soft ramp rises smoothly
    np.testing.assert_allclose(out[5:], levels[5:] - 1.0, rtol=1e-3)   # above threshold + knee: minus the threshold
    assert out[4] == pytest.approx(0.5, rel=1e-3)               # the ramp meets the line at threshold + knee


@pytest.mark.gl
def test_bloom_combine_adds_the_mean_of_the_levels_times_strength(ctx):
    base = _texture(ctx, np.full((2, 2, 4), 0.25, np.float32))
    lv = [_texture(ctx, np.full((1, 1, 4), v, np.float32)) for v in (1.0, 2.0, 3.0)]
    try:
        out = run_fullscreen(ctx, combine_function("add", 3, "0.5"), "add(src, l0, l1, l2, texcoord)",
                   {"src": base, "l0": lv[0], "l1": lv[1], "l2": lv[2]}, (2, 2))
    finally:
        for t in (base, *lv):
            t.release()
    np.testing.assert_allclose(out[..., :3], 0.25 + 0.5 * 2.0, atol=1e-4)
    np.testing.assert_allclose(out[..., 3], 0.25, atol=1e-4)


@pytest.mark.gl
def test_ssao_box_blur_cancels_the_4x4_rotation_tile_exactly(ctx):
    # a texture holding the 4x4 tile repeated: any 4x4 window holds every value once
    tile = np.array(BAYER4, np.float32).reshape(4, 4) / 15.0
    noise = np.tile(tile, (4, 4))
    src = np.zeros((16, 16, 4), np.float32)
    src[..., 0] = noise
    tex = _texture(ctx, src)
    try:
        out = run_fullscreen(ctx, box4_function("box4"), "box4(src, texcoord)", {"src": tex}, (16, 16))[..., 0]
    finally:
        tex.release()
    inner = out[2:-2, 2:-2]                                     # clamped borders repeat edge texels
    np.testing.assert_allclose(inner, tile.mean(), atol=2e-3)
    assert noise.std() > 0.3 and inner.std() < 1e-3
