"""The effect catalogue, part B: antialiasing (FXAA, MLAA, MSAA, SSAA), depth of field, deferred and forward
shading, z-prepass, toon, reflectance models.

Every example renders and matches its golden image (``tests/golden_images.py``:
llvmpipe only; ``--regen-golden`` rewrites them; a failure writes the render,
the golden image and their amplified difference into the test's temporary
folder); glslangValidator checks its GLSL for every target in
``tests/nodegraph/test_examples.py``. Then, for each effect, a check
measured on the image that it does its job: antialiasing brings edges closer
to a supersampled reference, depth of field blurs the far region and keeps
the focal one, deferred and forward shading of the same lights agree, a
z-prepass changes nothing in the image, toon shading has few shade levels
and inked silhouettes, Oren–Nayar differs from Lambert where the theory says
and Cook–Torrance's highlight widens with roughness.

Renders are 160x120; the antialiasing and depth-of-field checks use 320x240
(edges and circles need a few pixels) and the supersampled reference 4x that,
made once per module: two cores, llvmpipe.
"""

from __future__ import annotations

import re
from pathlib import Path

import golden_images
import numpy as np
import pytest

from nodegraph.compiler import compile_document, compile_file
from nodegraph.document import Document, Link
from nodegraph.fileformat import load

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
GOLDEN = Path(__file__).resolve().parent / "golden"
PART_B = ("fxaa", "msaa", "ssaa", "dof", "deferred", "zprepass", "toon", "oren_nayar", "cook_torrance", "mlaa")
SIZE = (160, 120)
LUMA = np.array([0.299, 0.587, 0.114], np.float32)


# ---------------------------------------------------------------- helpers

def example(name: str) -> Document:
    return load(EXAMPLES / f"{name}.json")


def render(ctx, doc: Document, size=SIZE, textures=(None,)) -> dict:
    """Render one frame of ``doc``; return float RGBA(ish) arrays, top row first, by texture name.

    ``None`` stands for the screen. Aliasing is off so intermediate textures
    still hold what their pass wrote.
    """
    from renderer.effect_renderer import EffectRenderer

    effect = compile_document(doc).effect
    r = EffectRenderer(ctx, effect, size=size, base_dir=EXAMPLES, aliasing=False)
    try:
        r.build()
        r.frame(0.0)
        return {name: r.read_float(name) for name in textures}
    finally:
        r.release()


def render_screen(ctx, doc: Document, size=SIZE) -> np.ndarray:
    return render(ctx, doc, size)[None]


def luma(img: np.ndarray) -> np.ndarray:
    return img[..., :3] @ LUMA


def box_down(img: np.ndarray, k: int) -> np.ndarray:
    h, w = img.shape[0] // k, img.shape[1] // k
    return img[:h * k, :w * k].reshape(h, k, w, k, -1).mean(axis=(1, 3))


def gradient_energy(lum: np.ndarray) -> np.ndarray:
    """Squared gradient per pixel (forward differences, last row and column dropped)."""
    gx = lum[:-1, 1:] - lum[:-1, :-1]
    gy = lum[1:, :-1] - lum[:-1, :-1]
    return gx * gx + gy * gy


def dilate(mask: np.ndarray, steps: int = 1) -> np.ndarray:
    out = mask.copy()
    for _ in range(steps):
        grown = out.copy()
        grown[1:] |= out[:-1]
        grown[:-1] |= out[1:]
        grown[:, 1:] |= out[:, :-1]
        grown[:, :-1] |= out[:, 1:]
        out = grown
    return out


def relink(doc: Document, src_ref: str, dst_ref: str) -> None:
    """Replace whatever feeds ``dst_ref`` by a link from ``src_ref``."""
    dst, pin = dst_ref.split(".")
    for link in list(doc.links_into(dst, pin)):
        doc.remove_link(link)
    doc.add_link(Link.parse(src_ref, dst_ref))


def without_antialiasing(doc: Document) -> Document:
    """The FXAA example showing its aliased input: the same scene, no antialiasing."""
    doc.remove_node("fxaa")
    relink(doc, "scene_color.read", "screen.image")
    return doc


def single_sphere(doc: Document, light_position=(0.0, 0.0, 3.0)) -> Document:
    """A default-material sphere seen from (0, 0, 2.2), lit by one directional light from ``light_position``."""
    doc.set_param("scene", "models", [{"source": "builtin:sphere"}])
    doc.set_param("camera", "position", [0.0, 0.0, 2.2])
    doc.set_param("camera", "target", [0.0, 0.0, 0.0])
    doc.set_param("sun", "position", list(light_position))
    doc.set_param("sun", "target", [0.0, 0.0, 0.0])
    doc.set_param("sun", "intensity", [1.0, 1.0, 1.0])
    doc.remove_node("fill")
    if "ambient" in doc.nodes:
        doc.set_param("ambient", "value", [0.0, 0.0, 0.0])
    return doc


AA_SIZE = (320, 240)  # big enough for edges longer than a few pixels
AA_EXAMPLES = ("fxaa", "mlaa", "msaa", "ssaa")


@pytest.fixture(scope="module")
def aa_images(gl_ctx):
    """The default scene at AA_SIZE: supersampled 4x4 (``"reference"``), aliased, and through each antialiasing."""
    images = {}
    big = render_screen(gl_ctx, without_antialiasing(example("fxaa")), (AA_SIZE[0] * 4, AA_SIZE[1] * 4))
    images["reference"] = box_down(big[..., :3], 4)
    images["aliased"] = render_screen(gl_ctx, without_antialiasing(example("fxaa")), AA_SIZE)
    for name in AA_EXAMPLES:
        images[name] = render_screen(gl_ctx, example(name), AA_SIZE)
    return images


# ---------------------------------------------------------------- every example

@pytest.mark.parametrize("name", PART_B)
def test_example_has_a_description_of_its_technique(name):
    doc = example(name)
    # sentence ends: a full stop after anything but a capital (initials) or another stop
    sentences = re.findall(r"[^A-Z.]\.(?:\s|$)", doc.description)
    assert 2 <= len(sentences) <= 4, doc.description
    assert doc.name and doc.name != "untitled"


@pytest.mark.gl
@pytest.mark.parametrize("name", PART_B)
def test_example_matches_its_golden_image(name, ctx, regen_golden, tmp_path):
    from renderer.effect_renderer import EffectRenderer

    golden_images.skip_unless_llvmpipe(ctx)
    effect = compile_file(EXAMPLES / f"{name}.json").effect
    r = EffectRenderer(ctx, effect, size=SIZE, base_dir=EXAMPLES)
    try:
        r.build()
        r.frame(0.0)
        actual = r.read()
    finally:
        r.release()
    golden_images.compare(actual, GOLDEN / f"{name}.png", tmp_path, regen=regen_golden,
                          mean_limit=0.5, pixel_limit=16, share_limit=0.002)


# ---------------------------------------------------------------- antialiasing

def _edge_error(img: np.ndarray, ref: np.ndarray) -> float:
    """Mean abs difference to the reference over the pixels where aliasing lives (near edges)."""
    edges = dilate(gradient_energy(luma(ref)) > 1e-2, 1)
    d = np.abs(img[..., :3] - ref)[:-1, :-1].mean(axis=2)
    return float(d[edges].mean())


@pytest.mark.gl
@pytest.mark.parametrize("name, at_most", [("fxaa", 0.85), ("mlaa", 0.75), ("msaa", 0.4), ("ssaa", 0.5)])
def test_antialiasing_brings_edges_closer_to_a_supersampled_reference(name, at_most, ctx, aa_images):
    reference = aa_images["reference"]
    before = _edge_error(aa_images["aliased"], reference)
    after = _edge_error(aa_images[name], reference)
    assert before > 0.02, "the aliased image should differ from the reference along its edges"
    assert after < at_most * before, f"{name}: edge error {after:.4f} vs {before:.4f} without antialiasing"


@pytest.mark.gl
@pytest.mark.parametrize("name", AA_EXAMPLES)
def test_antialiasing_adds_intermediate_shades_on_a_high_contrast_edge(name, ctx, aa_images):
    # the far edge of the ground against the black sky, left of the sphere: a long, shallow
    # line between luminance 0 and 0.75 with nothing else in the window
    window = (slice(90, 125), slice(0, 56))

    def intermediate(img):
        lum = luma(img)[window]
        return int(((lum > 0.05) & (lum < 0.65)).sum())

    assert intermediate(aa_images["aliased"]) == 0
    assert intermediate(aa_images[name]) >= 30


# ---------------------------------------------------------------- depth of field

@pytest.mark.gl
def test_dof_blurs_the_far_region_and_keeps_the_focal_region_sharp(ctx):
    doc = example("dof")
    # at AA_SIZE the largest circle spans six pixels: enough to measure, cheap to render
    out = render(ctx, doc, size=AA_SIZE, textures=(None, "scene_color", "scene_depth", "dof_coc"))
    params = doc.node("dof").params
    near, far = params["near"], params["far"]
    ndc = out["scene_depth"][..., 0] * 2.0 - 1.0
    z = 2.0 * near * far / (far + near - ndc * (far - near))
    coc = out["dof_coc"][..., 0]
    focus, band = params["focus_distance"], params["focus_range"]
    sharp_e = gradient_energy(luma(out["scene_color"]))
    dof_e = gradient_energy(luma(out[None]))
    crop = (slice(0, -1), slice(0, -1))
    focal = (np.abs(z - focus) < band)[crop]
    far_region = (z > 2.0 * focus)[crop]
    assert focal.sum() > 200 and far_region.sum() > 200
    # the circle of confusion is zero in focus and large far away
    assert coc[crop][focal].max() == 0.0
    assert coc[crop][far_region].mean() > 0.3
    kept = dof_e[focal].mean() / sharp_e[focal].mean()
    blurred = dof_e[far_region].mean() / sharp_e[far_region].mean()
    assert kept > 0.85, f"the focal region lost {1 - kept:.0%} of its gradient energy"
    assert blurred < 0.45, f"the far region kept {blurred:.0%} of its gradient energy"
    assert dof_e[focal].mean() > 4.0 * dof_e[far_region].mean()


# ---------------------------------------------------------------- deferred, forward, z-prepass

@pytest.mark.gl
def test_deferred_and_forward_shading_of_the_same_lights_agree(ctx):
    deferred = example("deferred")
    forward = example("zprepass")
    assert {k: v.params for k, v in deferred.nodes.items() if v.type == "light"} == \
        {k: v.params for k, v in forward.nodes.items() if v.type == "light"}
    a = render_screen(ctx, deferred)[..., :3]
    b = render_screen(ctx, forward)[..., :3]
    diff = np.abs(a - b)
    assert diff.mean() < 1.0 / 255.0
    assert np.percentile(diff, 99.5) <= 4.0 / 255.0
    # and they are lit by many lights: switching off all but one changes the image a lot
    for i in range(1, 16):
        deferred.set_param(f"lamp{i:02d}", "enabled", False)
    one = render_screen(ctx, deferred)[..., :3]
    assert np.abs(one - a).mean() > 0.05


@pytest.mark.gl
def test_zprepass_gives_the_same_image_as_forward_shading_alone(ctx):
    with_prepass = render_screen(ctx, example("zprepass"))
    doc = example("zprepass")
    doc.remove_node("depth_prepass")
    doc.remove_node("scene_depth")
    doc.set_param("forward_pass", "depth_write", True)
    doc.set_param("forward_pass", "depth_func", "less")
    doc.set_param("forward_pass", "clear", None)
    alone = render_screen(ctx, doc)
    same = np.all(with_prepass == alone, axis=2)
    assert same.mean() > 0.999, f"{1 - same.mean():.2%} of pixels differ"
    assert np.abs(with_prepass - alone).max() <= 2.0 / 255.0
    # the surface pass does not write depth: without the pre-pass's depth it draws hidden
    # surfaces over visible ones (the torus's far side, the cylinder over the cube)
    doc = example("zprepass")
    doc.remove_node("depth_prepass")
    doc.set_param("forward_pass", "clear", {"color": [0.0, 0.0, 0.0, 1.0], "depth": 1.0})
    unsorted = render_screen(ctx, doc)
    assert (np.abs(unsorted - alone).max(axis=2) > 0.05).mean() > 0.005


# ---------------------------------------------------------------- toon

INK = np.array([0.08, 0.06, 0.1])
PAPER = np.array([0.93, 0.91, 0.84])


def _is(img: np.ndarray, color: np.ndarray) -> np.ndarray:
    return np.all(np.abs(img[..., :3] - color) < 1.5 / 255.0, axis=2)


@pytest.mark.gl
def test_toon_has_few_shade_levels_and_dark_silhouettes(ctx):
    toon = render_screen(ctx, single_sphere(example("toon"), (2.0, 2.0, 3.0)))
    ink, paper = _is(toon, INK), _is(toon, PAPER)
    sphere = ~paper
    assert 1500 < sphere.sum() < 5000
    shades = {tuple(p) for p in np.round(toon[sphere & ~ink][..., :3] * 255).astype(int)}
    assert 3 <= len(shades) <= 5, shades
    # the silhouette: sphere pixels next to paper; nearly all of them are ink
    silhouette = sphere & dilate(paper, 1)
    assert ink[silhouette].mean() > 0.9
    # and no stray ink inside the smooth sphere
    interior = sphere & ~dilate(paper, 4)
    assert ink[interior].mean() < 0.02
    # the same sphere shaded smoothly has a continuum of shades
    smooth = render_screen(ctx, single_sphere(without_antialiasing(example("fxaa")), (2.0, 2.0, 3.0)))
    smooth_shades = {tuple(p) for p in np.round(smooth[sphere][..., :3] * 255).astype(int)}
    assert len(smooth_shades) > 50


# ---------------------------------------------------------------- reflectance models

LAMBERT = """vec3 brdf(vec3 N, vec3 L, vec3 V, vec3 albedo)
{
    return albedo * max(dot(N, L), 0.0);
}"""


def _row_profile(img: np.ndarray) -> np.ndarray:
    return luma(img)[img.shape[0] // 2]


@pytest.mark.gl
def test_oren_nayar_is_flatter_than_lambert_when_lit_from_the_viewer(ctx):
    doc = single_sphere(example("oren_nayar"))
    rough = _row_profile(render_screen(ctx, doc))
    doc.set_param("brdf", "code", LAMBERT)
    lambert = _row_profile(render_screen(ctx, doc))
    cx = SIZE[0] // 2
    lit = np.nonzero(lambert > 0.01)[0]
    radius = (lit[-1] - lit[0] + 1) / 2.0
    limb = int(round(cx + 0.85 * radius))
    # Lambert falls off as cos(theta); Oren-Nayar keeps the limb bright and dims the centre
    assert rough[cx] < lambert[cx] * 0.85
    lambert_ratio = lambert[limb] / lambert[cx]
    rough_ratio = rough[limb] / rough[cx]
    assert lambert_ratio < 0.75
    assert rough_ratio > lambert_ratio + 0.15, (rough_ratio, lambert_ratio)


@pytest.mark.gl
def test_oren_nayar_with_zero_roughness_is_lambert(ctx):
    doc = single_sphere(example("oren_nayar"), (2.0, 1.0, 3.0))
    doc.set_param("roughness", "value", 0.0)
    smooth = render_screen(ctx, doc)
    doc.set_param("brdf", "code", LAMBERT)
    lambert = render_screen(ctx, doc)
    assert np.abs(smooth - lambert).max() <= 1.0 / 255.0


@pytest.mark.gl
def test_cook_torrance_highlight_widens_and_dims_with_roughness(ctx):
    doc = single_sphere(example("cook_torrance"), (2.0, 2.0, 3.0))
    doc.set_param("metallic", "value", 1.0)  # a metal: no diffuse part, the specular lobe alone
    doc.set_param("scene_color", "format", "rgba16f")  # so that the peak is not clipped at 1
    highlights = {}
    for roughness in (0.15, 0.5):
        doc.set_param("roughness", "value", roughness)
        highlights[roughness] = luma(render_screen(ctx, doc))
    sharp, broad = highlights[0.15], highlights[0.5]
    assert sharp.max() > 2.0 * broad.max()
    # the area brighter than half its own peak
    assert (broad > 0.5 * broad.max()).sum() > 3 * (sharp > 0.5 * sharp.max()).sum()
    # both peak at the same spot, where the half vector meets the normal
    ys, xs = np.unravel_index(np.argmax(sharp), sharp.shape)
    yb, xb = np.unravel_index(np.argmax(broad), broad.shape)
    assert abs(ys - yb) <= 3 and abs(xs - xb) <= 3
