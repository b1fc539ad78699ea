"""The effect catalogue: the examples of per-object parameters, light_boxes and emissive_only.

Each is rendered headless at 160x120 and compared with its golden image
(``tests/golden_images.py``: llvmpipe only; ``--regen-golden`` rewrites
them). Each also gets a check measured on the image: every light box shows
its own light's colour and no other object does; the emissive-only glow
adds light around the two bulbs and nowhere else, and the pass drawing the
glow draws the bulbs alone.
"""

from __future__ import annotations

from catalogue import EXAMPLES, assert_matches_golden, assert_saved_canonically, luminance, render
import numpy as np
import pytest

from nodegraph.compiler import compile_document
from nodegraph.fileformat import load

CATALOGUE = ("light_boxes", "emissive_only")


@pytest.mark.gl
@pytest.mark.parametrize("name", CATALOGUE)
def test_per_object_example_matches_its_golden_image(ctx, name, regen_golden, tmp_path):
    assert_matches_golden(ctx, name, tmp_path, regen_golden)


@pytest.mark.parametrize("name", CATALOGUE)
def test_per_object_example_file_is_in_the_canonical_saved_form(name):
    assert_saved_canonically(name)


def _flat_colour_pixels(image: np.ndarray, colour) -> np.ndarray:
    """Pixels whose colour is ``colour`` times some brightness from 0.7 to 1 (a box's faces), within 2%."""
    rgb = image[..., :3].astype(np.float64) / 255.0
    c = np.asarray(colour, np.float64)
    scale = (rgb @ c) / (c @ c)
    close = np.abs(rgb - scale[..., None] * c).max(axis=-1) < 0.02
    return close & (scale > 0.7) & (scale < 1.01)


@pytest.mark.gl
def test_each_light_box_shows_its_lights_colour_and_nothing_else_does(ctx):
    doc = load(EXAMPLES / "light_boxes.json")
    image, _ = render(ctx, doc)
    boxes = [m for m in doc.nodes["scene"].params["models"] if "light_box" in m.get("tags", [])]
    lights = {tuple(n.params["position"]): n.params["intensity"] for n in doc.nodes.values() if n.type == "light"}
    assert len(boxes) == 3
    masks = []
    for box in boxes:
        colour = box["uniforms"]["object_color"]
        assert colour == lights[tuple(box["translate"])]       # the box stands at its light, in its colour
        mask = _flat_colour_pixels(image, colour)
        assert mask.sum() >= 6, box["name"]
        masks.append(mask)
    # the box pixels of different lights lie apart: each colour is one small patch
    for mask in masks:
        rows, cols = np.nonzero(mask)
        assert rows.max() - rows.min() < 20 and cols.max() - cols.min() < 20
    # without the per-model values, no box is drawn flat in a light's colour
    for box in boxes:
        del box["uniforms"]
    plain, _ = render(ctx, doc)
    assert all(_flat_colour_pixels(plain, colour).sum() < 3 for colour in lights.values())


@pytest.mark.gl
def test_the_emissive_only_glow_draws_the_tagged_bulbs_and_lights_only_around_them(ctx):
    doc = load(EXAMPLES / "emissive_only.json")
    effect = compile_document(doc).effect
    glow_pass = next(p for p in effect.passes if p.name == "emissive_pass")
    tagged = [i for i, m in enumerate(glow_pass.scene.models) if "emissive" in m.tags]
    assert glow_pass.models == tuple(tagged) and len(tagged) == 2
    glowing, tex = render(ctx, doc, textures=("glow",))
    glow = tex["glow"][..., :3].max(axis=-1)
    assert 0.002 < (glow > 0.1).mean() < 0.03            # the two bulbs only, not the scene
    doc.nodes["glow_strength"].params["value"] = 0.0
    plain, _ = render(ctx, doc)
    added = luminance(glowing) - luminance(plain)
    assert added.min() >= -1.0
    assert added.max() > 30
    lit = np.argwhere(added > 4)
    bulbs = np.argwhere(glow > 0.1)
    # every pixel the glow brightens is near a bulb
    distance = np.sqrt(((lit[:, None, :] - bulbs[None, ::4, :]) ** 2).sum(axis=-1)).min(axis=1)
    assert distance.max() < 25
