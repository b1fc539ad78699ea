"""The thesis tutorial, shadow mapping: the shadow is really there, and the example matches its golden image."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import golden_images
import numpy as np
import pytest
from renderer_helpers import render_once

from renderer.camera import Camera

pytestmark = pytest.mark.gl

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent / "golden"
SIZE = (320, 240)

# Ground points (y = 0): one inside the shadow the sphere of builtin:default (radius 0.6 at
# (-1.3, 0.6, 0.2)) throws away from the light at (10, 10, 10) -- 0.31 from the shadow's axis and not
# hidden from the viewer by the sphere itself -- and one in the open, nearer the viewer.
IN_SHADOW = (-2.25, 0.0, -0.35)
IN_LIGHT = (-2.0, 0.0, 2.0)


def _pixel(effect, point, size=SIZE):
    viewer = next(c for c in effect.cameras.values() if c.mode == "viewer")
    clip = Camera.from_spec(viewer).view_projection(size[0] / size[1]) @ [*point, 1.0]
    ndc = clip[:3] / clip[3]
    return int((1.0 - ndc[1]) / 2.0 * size[1]), int((ndc[0] + 1.0) / 2.0 * size[0])


def _luminance(img, rc, radius=2):
    r, c = rc
    patch = img[r - radius:r + radius + 1, c - radius:c + radius + 1, :3].astype(float)
    return float(patch.mean())


def _tutorial_effect():
    """The tutorial's two passes as IR (tests/codegen/ir_samples.py), without the blur after them.

    The shadow test is the example graph's exact comparison, with no depth
    bias: front-face culling in the depth pass keeps lit faces from
    shadowing themselves.
    """
    from ir_samples import shadow_effect

    effect = shadow_effect()
    return dataclasses.replace(effect, passes=effect.passes[:2], screen="color_buffer",
                               lifetimes={"shadow_map": (0, 1), "color_buffer": (1, 1)})


def _render(ctx, effect, size=SIZE, **kw):
    return render_once(ctx, effect, size=size, **kw)


def test_ground_in_the_sphere_shadow_is_darker_than_lit_ground(ctx):
    effect = _tutorial_effect()
    img = _render(ctx, effect)
    dark = _luminance(img, _pixel(effect, IN_SHADOW))
    lit = _luminance(img, _pixel(effect, IN_LIGHT))
    assert lit > 60.0, lit
    assert dark < 0.5 * lit, (dark, lit)
    # ambient only in the shadow: 0.1 of the ground's diffuse 0.75 is about 19 of 255
    assert dark == pytest.approx(0.1 * 0.75 * 255, abs=6)


def test_without_the_shadow_map_lookup_the_same_ground_is_lit(ctx):
    effect = _tutorial_effect()
    surface = effect.passes[1]
    functions = tuple(dataclasses.replace(f, code=f.code.replace("? 0.0 : 1.0", "? 1.0 : 1.0"))
                      for f in surface.functions)
    unshadowed = dataclasses.replace(effect, passes=(effect.passes[0], dataclasses.replace(surface,
                                                                                           functions=functions)))
    img = _render(ctx, unshadowed)
    assert _luminance(img, _pixel(effect, IN_SHADOW)) > 60.0


def _example_effect():
    from nodegraph.compiler import compile_file

    return compile_file(ROOT / "examples" / "shadow_mapping.json").effect


def test_shadow_mapping_example_matches_its_golden_image(ctx, regen_golden, tmp_path):
    golden_images.skip_unless_llvmpipe(ctx)
    img = _render(ctx, _example_effect(), base_dir=ROOT / "examples")
    golden_images.compare(img, GOLDEN / "shadow_mapping.png", tmp_path, regen=regen_golden,
                          mean_limit=0.5, pixel_limit=8, share_limit=0.002)


def test_shadow_mapping_example_shows_the_sphere_shadow(ctx):
    effect = _example_effect()
    img = _render(ctx, effect, base_dir=ROOT / "examples")
    dark = _luminance(img, _pixel(effect, IN_SHADOW))
    lit = _luminance(img, _pixel(effect, IN_LIGHT))
    assert dark < 0.5 * lit, (dark, lit)


def test_light_direction_of_the_tutorial_points_at_the_origin():
    effect = _tutorial_effect()
    light = effect.lights["light"]
    assert np.allclose(np.asarray(light.direction) * math.sqrt(3), -1.0)


def test_ir_sample_shadow_test_is_the_example_graphs_exact_comparison():
    from ir_samples import SHADOW_CODE

    example = next(f for p in _example_effect().passes for f in p.functions if f.name == "shadow")
    assert SHADOW_CODE == example.code
    assert "lposition.z)" in SHADOW_CODE and "bias" not in SHADOW_CODE.replace("need no bias", "")
