"""Combined effects render what they should (examples/combine_*.json, thesis 5.4).

Spot lighting (its shadow() returns 1.0 at priority 0) combined with shadow
mapping (its shadow() has priority 5) renders the image of shadow mapping
alone, in either order, with one surface pass instead of two. Lamp glow on
top brightens the frame around the lamp and nowhere else. Lighting and
shadow run one after another without merging give the same image with one
pass more.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from codegen.combine import combine_effects, format_log
from nodegraph.compiler import compile_file

pytestmark = pytest.mark.gl

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SIZE = (160, 120)


@pytest.fixture(scope="module")
def fx():
    return {name: compile_file(EXAMPLES / f"combine_{name}.json").effect for name in ("lighting", "shadow", "glow")}


def render(ctx, effect) -> np.ndarray:
    from renderer.effect_renderer import EffectRenderer

    r = EffectRenderer(ctx, effect, size=SIZE, base_dir=EXAMPLES)
    try:
        r.build()
        r.frame(0.0)
        return r.read()[..., :3].astype(np.int16)
    finally:
        r.release()


def unmerged(effects):
    """The effects one after another: every pass marked not mergeable, so none merges."""
    fixed = [replace(e, passes=tuple(replace(p, mergeable=False) for p in e.passes)) for e in effects]
    return combine_effects(fixed, cull=False)[0]


def assert_close(a: np.ndarray, b: np.ndarray) -> None:
    diff = np.abs(a - b)
    assert diff.mean() < 0.25 and diff.max() <= 8, f"mean {diff.mean():.3f}, max {diff.max()}"


def test_lighting_and_shadow_combined_render_shadow_mapping_alone(ctx, fx):
    combined, log = combine_effects([fx["lighting"], fx["shadow"]])
    assert format_log(log) == "merged 'lit' (Spot lighting) + 'surface' (Spot shadow mapping)"
    assert [p.name for p in combined.passes] == ["shadow_pass", "lit+surface"]
    shadow = render(ctx, fx["shadow"])
    assert_close(render(ctx, combined), shadow)
    # the lighting alone has no shadows: the shadow-mapping shadow() made the difference
    lighting = render(ctx, fx["lighting"])
    darker = (lighting - shadow).sum(-1)
    assert darker.min() >= -3 and 0.01 < (darker > 40).mean() < 0.2


def test_the_higher_priority_wins_whichever_effect_comes_first(ctx, fx):
    combined, log = combine_effects([fx["shadow"], fx["lighting"]])
    assert [(e.first, e.second, e.merged) for e in log] == [("surface", "lit", True)]
    (shadow_fn,) = [f for f in combined.passes[1].functions if f.name == "shadow"]
    assert shadow_fn.priority == 5 and "texture(shadow_map" in shadow_fn.code
    assert_close(render(ctx, combined), render(ctx, fx["shadow"]))


def test_glow_on_top_brightens_only_around_the_lamp(ctx, fx):
    three, log = combine_effects([fx["lighting"], fx["shadow"], fx["glow"]])
    assert [e.result for e in log] == ["lit+surface", "lit+surface+glow_mask"]
    assert len(three.passes) == 6 and three.screen == "color_buffer"
    merged = three.passes[1]
    assert [o.texture.name for o in merged.outputs] == ["color_buffer", "glow_buffer"]
    # the glow's stand-in colour (priority -1) gave way to the lighting's (priority 1)
    assert merged.outputs[0].priority == 1 and "shading()" in merged.outputs[0].code
    image, two = render(ctx, three), render(ctx, combine_effects([fx["lighting"], fx["shadow"]])[0])
    brighter = (image - two).sum(-1)
    assert brighter.min() >= -3
    glowing = brighter > 30
    assert 0.01 < glowing.mean() < 0.2
    # the glow sits on the lamp: the brightest change is inside the lamp's neighbourhood
    ys, xs = np.nonzero(glowing)
    lamp_y, lamp_x = np.unravel_index(np.argmax(brighter), brighter.shape)
    assert np.hypot(ys - lamp_y, xs - lamp_x).max() < 0.25 * SIZE[0]


def test_the_effects_run_one_after_another_render_the_same_with_one_pass_more(ctx, fx):
    effects = [fx["lighting"], fx["shadow"]]
    merged, apart = combine_effects(effects)[0], unmerged(effects)
    assert [p.name for p in apart.passes] == ["shadow_pass", "lit", "surface"]
    assert len(merged.passes) == 2
    assert_close(render(ctx, merged), render(ctx, apart))


def test_unmerged_glow_is_three_passes_more_than_merged(fx):
    # (without merging, the glow's own surface pass would draw its stand-in colour
    # over the lighting: priorities only decide inside a merged pass)
    effects = [fx["lighting"], fx["shadow"], fx["glow"]]
    assert len(unmerged(effects).passes) == 8 and len(combine_effects(effects)[0].passes) == 6
