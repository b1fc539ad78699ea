"""The effect catalogue, part A: lighting, shadow mapping variants, SSAO, glow and bloom.

Each example graph is rendered headless at 160x120 and compared with its
golden image (``tests/golden_images.py``: llvmpipe only; ``--regen-golden``
rewrites them; a failure writes the render, the golden image and their
amplified difference into the test's temporary folder). Each effect also
gets a check, measured on the image, that it does its job: the spot light's cone has a sharp rim and the point light fades
with distance; PCF and VSM shadow edges are wider ramps than plain shadow
mapping's; SSAO darkens the ground where objects meet it and leaves open
ground alone; glow and bloom spread light around the lamps and nowhere
else; a blurred or bloomed single bright pixel spreads symmetrically.
"""

from __future__ import annotations

from catalogue import (EXAMPLES, assert_matches_golden, assert_saved_canonically,
                       luminance, nearest_distance, occlusion_regions, render)
import numpy as np
import pytest

from nodegraph.document import Document, Link, Node
from nodegraph.fileformat import load

CATALOGUE = ("phong", "shadow_pcf", "shadow_vsm", "ssao", "glow", "bloom")


# ---------------------------------------------------------------- rendering

def example(name: str) -> Document:
    return load(EXAMPLES / f"{name}.json")


@pytest.mark.gl
@pytest.mark.parametrize("name", CATALOGUE)
def test_example_matches_its_golden_image(ctx, name, regen_golden, tmp_path):
    assert_matches_golden(ctx, name, tmp_path, regen_golden)


@pytest.mark.parametrize("name", CATALOGUE)
def test_example_file_is_in_the_canonical_saved_form(name):
    assert_saved_canonically(name)


@pytest.mark.parametrize("name", CATALOGUE)
def test_example_describes_its_technique(name):
    doc = example(name)
    sentences = [s for s in doc.description.split(". ") if s.strip()]
    assert 2 <= len(sentences) <= 4, doc.description


# ---------------------------------------------------------------- Phong / Blinn-Phong

def _only_light(name: str, keep: str) -> Document:
    doc = example(name)
    for nid, node in doc.nodes.items():
        if node.type == "light" and nid != keep:
            node.params["enabled"] = False
    return doc


@pytest.mark.gl
def test_spot_light_cone_has_a_sharp_rim_and_dims_towards_it(ctx):
    image, _ = render(ctx, _only_light("phong", "spot"))
    lum = luminance(image)
    band = lum[68:86]                       # ground rows the cone crosses, in front of the objects
    row = band[np.argmax((band > 60).sum(axis=1))]
    inside = np.flatnonzero(row > 60)
    assert len(inside) > 40, "the cone should light a wide stretch of ground"
    outside = np.concatenate([row[:inside[0] - 2], row[inside[-1] + 3:]])
    assert outside.max() < 30                                   # beyond the cone only ambient light
    # the rim: one pixel goes from ambient to most of the cone's light
    assert row[inside[0]] - row[inside[0] - 1] > 0.6 * (row.max() - outside.mean())
    # the exponent: the axis is brighter than the far rim
    assert row[inside[-1] - 1] < 0.85 * row.max()


@pytest.mark.gl
def test_point_light_fades_with_distance_across_the_ground(ctx):
    image, _ = render(ctx, _only_light("phong", "lamp"))
    lum = luminance(image)
    band = lum[98:118]                      # ground rows in front of the objects
    r, c = np.unravel_index(np.argmax(band), band.shape)
    profile = band[r, c - 60:c + 1][::-1]  # from the brightest ground pixel leftwards
    assert c >= 60
    ambient = lum[115, :10].mean()
    assert np.all(np.diff(profile) <= 1.0), "light must not grow with distance from the lamp"
    assert profile[-1] - ambient < 0.25 * (profile[0] - ambient)
    assert profile[20] - ambient > 0.25 * (profile[0] - ambient)   # a gradual fall, not a cut-off


@pytest.mark.gl
def test_blinn_phong_and_phong_differ_only_in_the_highlights(ctx):
    images = {}
    for model in (0, 1):
        doc = example("phong")
        doc.nodes["lighting_model"].params["value"] = model
        images[model], _ = render(ctx, doc)
    diff = np.abs(images[0][..., :3].astype(int) - images[1][..., :3].astype(int)).max(axis=-1)
    assert diff.max() > 10                          # a highlight changed shape
    assert (diff > 4).mean() < 0.02                 # ... and only highlights did


# ---------------------------------------------------------------- soft shadows

PLAIN_SHADOW = """float shadow()
{
    return (texture(shadow_map, lposition.xy).r < lposition.z - shadow_bias) ? 0.0 : 1.0;
}"""
CONSTANT_SHADOW = "float shadow()\n{{\n    return {};\n}}"


def _with_shadow(name: str, code: str | None) -> Document:
    doc = example(name)
    if code is not None:
        doc.nodes["shadow_fn"].params["code"] = code
    return doc


def _edge_width(ctx, image: np.ndarray, lit: np.ndarray, dark: np.ndarray) -> tuple[float, int]:
    """Mean width in pixels of the ramp from shadow to light, and the number of shadowed pixels.

    The shadow factor per pixel is recovered exactly as (image - dark) /
    (lit - dark), where lit and dark are the same graph with shadow()
    returning 1 and 0: lighting and materials cancel out.
    """
    span = (lit[..., :3].astype(float) - dark[..., :3]).sum(axis=-1)
    s = (image[..., :3].astype(float) - dark[..., :3]).sum(axis=-1) / np.maximum(span, 1.0)
    s = np.where(span > 60, np.clip(s, 0.0, 1.0), np.nan)
    ramp = np.nansum((s > 0.1) & (s < 0.9))
    crossings = (np.nansum((s[:, 1:] - 0.5) * (s[:, :-1] - 0.5) < 0)
                 + np.nansum((s[1:] - 0.5) * (s[:-1] - 0.5) < 0))
    return ramp / max(crossings, 1), int(np.nansum(s < 0.5))


@pytest.mark.gl
def test_pcf_and_vsm_shadow_edges_are_softer_than_plain_shadow_mapping(ctx):
    size = (320, 240)
    lit, _ = render(ctx, _with_shadow("shadow_pcf", CONSTANT_SHADOW.format("1.0")), size)
    dark, _ = render(ctx, _with_shadow("shadow_pcf", CONSTANT_SHADOW.format("0.0")), size)
    plain, _ = render(ctx, _with_shadow("shadow_pcf", PLAIN_SHADOW), size)
    pcf, _ = render(ctx, example("shadow_pcf"), size)
    vsm, _ = render(ctx, example("shadow_vsm"), size)
    w_plain, n_plain = _edge_width(ctx, plain, lit, dark)
    w_pcf, n_pcf = _edge_width(ctx, pcf, lit, dark)
    w_vsm, n_vsm = _edge_width(ctx, vsm, lit, dark)
    assert n_plain > 500, "the plain shadow map should cast visible shadows"
    assert w_plain < 0.3                       # a hard edge: lit or not, no ramp
    assert w_pcf > w_plain + 1.0 and w_vsm > w_plain + 1.0
    # still the same shadows, only softer: similar shadowed areas
    assert 0.7 < n_pcf / n_plain < 1.4 and 0.7 < n_vsm / n_plain < 1.4


# ---------------------------------------------------------------- SSAO

@pytest.mark.gl
def test_ssao_darkens_the_concave_corner_at_the_foot_of_a_wall_but_not_open_ground(ctx):
    _, tex = render(ctx, example("ssao"), textures=("ao", "view_position", "view_normal"))
    o = occlusion_regions(tex)
    assert o.wall_foot_pixels > 30
    assert len(o.corner) > 20 and len(o.open_ground) > 1000
    assert o.open_ground.mean() > 0.95               # a flat open face does not occlude itself
    assert o.corner.mean() < o.open_ground.mean() - 0.12
    assert o.corner.mean() < o.near.mean() < o.open_ground.mean()   # fading out of the corner
    assert o.wall_foot.mean() < o.open_ground.mean() - 0.12


@pytest.mark.gl
def test_ssao_darkening_reaches_the_final_image(ctx):
    image, tex = render(ctx, example("ssao"), textures=("ao",))
    doc = example("ssao")
    doc.nodes["ao"].params["power"] = 0.0          # occlusion ** 0 = 1: no ambient occlusion at all
    flat, _ = render(ctx, doc)
    occluded = tex["ao"][..., 0] < 0.7
    assert occluded.sum() > 50
    darker = luminance(flat)[occluded] - luminance(image)[occluded]
    assert darker.mean() > 10
    assert np.abs(luminance(flat)[~occluded & (tex["ao"][..., 0] > 0.99)]
                  - luminance(image)[~occluded & (tex["ao"][..., 0] > 0.99)]).max() <= 2


# ---------------------------------------------------------------- glow and bloom on the scene

def _distance_to(mask: np.ndarray) -> np.ndarray:
    """Pixel distance of every pixel to the nearest pixel of ``mask``."""
    ys, xs = np.nonzero(mask)
    gy, gx = np.mgrid[0:mask.shape[0], 0:mask.shape[1]]
    pts = np.stack([gy.ravel(), gx.ravel()], axis=1).astype(float)
    return nearest_distance(pts, np.stack([ys, xs], axis=1).astype(float)).reshape(mask.shape)


@pytest.mark.gl
def test_glow_lights_a_halo_around_the_masked_lamps_and_nothing_else(ctx):
    image, tex = render(ctx, example("glow"), textures=("glow_buffer",))
    doc = example("glow")
    doc.nodes["glow_strength"].params["value"] = 0.0
    plain, _ = render(ctx, doc)
    mask = tex["glow_buffer"][..., 3] > 0.5
    assert mask.sum() > 20, "the lamps should be in the glow mask"
    dist = _distance_to(mask)
    added = luminance(image) - luminance(plain)
    assert added.min() >= -1                                    # additive: never darker
    assert mask.mean() < 0.02, "only the lamps are masked, not the background"
    halo = added[(dist > 1.5) & (dist < 12)]
    assert halo.mean() > 4 and halo.max() > 10
    assert added[(dist > 20) & (dist < 30)].mean() < 0.5 * halo.mean()   # fading with distance
    assert added[dist > 40].max() <= 1                          # and nothing far from the lamps


@pytest.mark.gl
def test_bloom_spreads_light_around_the_brightest_pixels(ctx):
    image, tex = render(ctx, example("bloom"), textures=("hdr_buffer",))
    doc = example("bloom")
    doc.nodes["bloom"].params["strength"] = 0.0
    plain, _ = render(ctx, doc)
    hdr = tex["hdr_buffer"][..., :3].max(axis=-1)
    bright = hdr > 4.0
    assert bright.sum() > 10, "the lamps should be far brighter than 1 in the HDR target"
    dist = _distance_to(bright)
    added = luminance(image) - luminance(plain)
    assert added.min() >= -1
    near = added[(dist > 1.5) & (dist < 6)].mean()
    mid = added[(dist > 12) & (dist < 20)].mean()
    assert near > 20 and 0 < mid < near


# ---------------------------------------------------------------- a bright point through blur and bloom

def _point_doc(macro: str, params: dict, block: int, value: float, size: int) -> Document:
    """A 2D pass drawing one bright square of ``block`` pixels at the centre, then ``macro``, shown."""
    lo = size // 2 - block // 2
    doc = Document("point")
    doc.settings["size"] = [size, size]
    doc.add_node(Node("src_pass", "pass2d"))
    doc.add_node(Node("src_out", "output", {"code": (
        f"vec2 p = gl_FragCoord.xy - vec2({float(lo)!r});\n"
        f"bool lit = all(greaterThanEqual(p, vec2(0.0))) && all(lessThan(p, vec2({float(block)!r})));\n"
        f"src = lit ? vec4(vec3({value!r}), 1.0) : vec4(0.0, 0.0, 0.0, 1.0);")}))
    doc.add_node(Node("src", "texture", {"format": "rgba16f"}))
    doc.add_node(Node("fx", macro, params))
    doc.add_node(Node("screen", "screen"))
    for a, b in (("src_pass.outputs", "src_out.pass"), ("src_out.target", "src.write"),
                 ("src.read", "fx.image"), ("fx.read", "screen.image")):
        doc.add_link(Link.parse(a, b))
    return doc


@pytest.mark.gl
def test_blur_spreads_a_point_symmetrically_and_keeps_its_energy(ctx):
    size = 33
    doc = _point_doc("blur", {"radius": 5, "sigma": 2.0, "format": "rgba16f"}, 1, 1.0, size)
    _, tex = render(ctx, doc, size=(size, size), textures=("fx",))
    out = tex["fx"][..., 0][::-1]                  # rows bottom-up, as gl_FragCoord counts them
    c = size // 2
    assert out.sum() == pytest.approx(1.0, abs=2e-3)              # the weights sum to 1
    np.testing.assert_allclose(out, out[::-1, :], atol=1e-4)      # symmetric up/down
    np.testing.assert_allclose(out, out[:, ::-1], atol=1e-4)      # ... left/right
    np.testing.assert_allclose(out, out.T, atol=1e-4)             # ... and the same along both axes
    assert out[c, c] == out.max() and out[c, c + 5] > 0 and out[c, c + 6] == 0   # radius 5, no further
    row = out[c, c:c + 6]
    assert np.all(np.diff(row) < 0)                                # falling off from the centre
    # separable: the 2D result is the outer product of the 1D profile
    np.testing.assert_allclose(out, np.outer(out[:, c], out[c, :]) / out[c, c], atol=1e-4)


@pytest.mark.gl
def test_bloom_spreads_a_bright_block_symmetrically_and_adds_strength_times_its_excess(ctx):
    size, block, value, strength = 128, 8, 50.0, 0.5
    doc = _point_doc("bloom", {"threshold": 1.0, "knee": 0.5, "strength": strength, "levels": 3, "radius": 4},
                     block, value, size)
    _, tex = render(ctx, doc, size=(size, size), textures=("fx", "src"))
    added = (tex["fx"][..., 0] - tex["src"][..., 0])[::-1]
    assert added.min() > -1e-3
    c = size // 2                                  # the block covers pixels c-4 .. c+3: its centre is c - 0.5
    np.testing.assert_allclose(added, added[::-1, :], atol=2e-3 * added.max())
    np.testing.assert_allclose(added, added[:, ::-1], atol=2e-3 * added.max())
    profile = added[c, c:]
    assert profile[8] > 0 and profile[24] > 0      # reaches well beyond the block (4 pixels from its centre)
    assert np.all(np.diff(profile[4:40]) <= 1e-3)  # and fades with distance
    # each level's blur and reduction keep the light, so the bloom adds strength x (value - threshold) per pixel
    expected = strength * (value - 1.0) * block * block
    assert added.sum() == pytest.approx(expected, rel=0.03)
