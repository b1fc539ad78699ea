"""The horizon-based ambient occlusion example (``examples/hbao.json``).

HBAO is built from plain nodes: the SSAO example's G-buffer and surface
pass, with a 2D pass whose function node marches screen-space directions
and tracks the horizon above the tangent plane, then a Gaussian blur. The
render is compared with its golden image (llvmpipe only; ``--regen-golden``
rewrites it); a check measured on the occlusion texture shows that the
ground darkens where it meets the objects' walls and stays open elsewhere.
glslangValidator checks every pass for every target with the other examples
(``tests/nodegraph/test_examples.py``).
"""

from __future__ import annotations

from pathlib import Path

from catalogue import assert_matches_golden, luminance, occlusion_regions, render
import numpy as np
import pytest

from nodegraph.compiler import compile_document
from nodegraph.fileformat import dumps, load

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "hbao.json"


def test_example_is_canonical_and_describes_its_technique():
    doc = load(EXAMPLE)
    assert dumps(doc) == EXAMPLE.read_text()
    assert doc.name == "Horizon-based ambient occlusion"
    sentences = [s for s in doc.description.split(". ") if s.strip()]
    assert 2 <= len(sentences) <= 4, doc.description


def test_occlusion_pass_is_a_plain_2d_pass_with_a_function_node():
    doc = load(EXAMPLE)
    assert doc.nodes["hbao_pass"].type == "pass2d"
    assert doc.nodes["hbao_fn"].type == "function"
    assert doc.nodes["ao"].type == "blur"
    names = [src.name for src in compile_document(doc).sources]
    # G-buffer, the horizon pass, the two halves of the blur, then the surface
    assert names.index("gbuffer") < names.index("hbao_pass") < names.index("scene_pass")


@pytest.mark.gl
def test_hbao_matches_its_golden_image(ctx, regen_golden, tmp_path):
    assert_matches_golden(ctx, "hbao", tmp_path, regen_golden)


@pytest.mark.gl
def test_hbao_darkens_the_foot_of_the_walls_but_not_open_ground(ctx):
    _, tex = render(ctx, load(EXAMPLE), textures=("ao", "view_position", "view_normal"))
    o = occlusion_regions(tex)
    assert o.wall_foot_pixels > 30
    assert len(o.corner) > 20 and len(o.open_ground) > 1000
    assert o.open_ground.mean() > 0.97               # a flat face lies on its own tangent plane: no horizon
    assert o.corner.mean() < o.open_ground.mean() - 0.12
    assert o.corner.mean() < o.near.mean() < o.open_ground.mean()   # fading out of the corner
    assert o.wall_foot.mean() < o.open_ground.mean() - 0.12


@pytest.mark.gl
def test_hbao_darkening_reaches_the_final_image(ctx):
    image, tex = render(ctx, load(EXAMPLE), textures=("ao",))
    doc = load(EXAMPLE)
    doc.nodes["hbao_fn"].params["defaults"]["strength"] = 0.0   # AO = 1 everywhere
    flat, _ = render(ctx, doc)
    occluded = tex["ao"][..., 0] < 0.85
    assert occluded.sum() > 50
    assert (luminance(flat)[occluded] - luminance(image)[occluded]).mean() > 5
    untouched = tex["ao"][..., 0] > 0.99
    assert np.abs(luminance(flat)[untouched] - luminance(image)[untouched]).max() <= 2

