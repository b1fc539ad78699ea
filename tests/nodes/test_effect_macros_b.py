"""The ``fxaa`` and ``dof`` effect nodes: expansion, parameter checks, and their GLSL run on tiny images.

The GL tests compile the macros' functions into a bare full-screen program
(no renderer involved) and feed them synthetic textures, so the algorithms
are checked on inputs whose right answer is known.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from codegen.errors import GraphFormatError
from nodegraph.compiler import compile_document
from nodegraph.document import Document, Link, Node
from nodegraph.expand import expand_macros
from nodes.effects.dof import Dof, coc_function, gather_function
from nodes.effects.fxaa import Fxaa, fxaa_function
from nodes.registry import all_types, get_type

from fullscreen import run_fullscreen


# ---------------------------------------------------------------- expansion

def test_fxaa_and_dof_are_effect_nodes_in_the_palette():
    types = all_types()
    assert types["fxaa"].category == "effects" and types["fxaa"].role == "macro"
    assert types["dof"].category == "effects" and types["dof"].role == "macro"
    assert [p.name for p in Dof.outputs({})] == ["read", "coc"]
    assert [p.name for p in Dof.inputs({})] == ["image", "depth"]


def test_fxaa_expands_into_one_2d_pass_writing_a_texture_named_after_the_node():
    nodes, links, input_map, output_map = Fxaa.expand("aa", Fxaa.resolved_params({"format": "rgba16f"}))
    assert {n: spec["type"] for n, spec in nodes.items()} == {
        "aa_pass": "pass2d", "aa_pass_fn": "function", "aa_pass_out": "output", "aa": "texture"}
    assert nodes["aa"]["params"] == {"format": "rgba16f", "size": "viewport"}
    assert ("aa_pass_fn.result", "aa_pass_out.value") in links
    assert ("aa_pass_out.target", "aa.write") in links
    assert input_map == {"image": ["aa_pass_fn.image"]}
    assert output_map == {"read": "aa.read"}
    assert nodes["aa_pass_fn"]["params"]["defaults"] == {"uv": "texcoord"}


def test_fxaa_parameters_become_literals_in_its_glsl():
    code = fxaa_function("aa", edge_threshold=0.25, edge_threshold_min=0.05, subpix=0.5, search=6)
    assert code.startswith("vec4 aa(sampler2D image, vec2 uv)")
    assert "max(0.05, luma_max * 0.25)" in code
    assert "subpix_b * subpix_b * 0.5" in code
    # six search steps: the first one, then five unrolled with the schedule's strides
    assert code.count("uv_neg -= along * ") == 5
    assert code.count("uv_neg -= along * 1.0;") == 4 and "uv_neg -= along * 1.5;" in code
    assert "along * 2.0" not in code


def test_fxaa_check_names_each_bad_parameter():
    problems = Fxaa.check(Fxaa.resolved_params({"subpix": 1.5, "search": 0, "format": "depth24"}))
    assert "parameter 'subpix' expects a number from 0.0 to 1.0, got 1.5" in problems
    assert "parameter 'search' expects a whole number from 1 to 12, got 0" in problems
    assert any(p.startswith("format must be a colour format") for p in problems)


def test_dof_expands_into_a_coc_pass_and_a_gather_pass():
    nodes, links, input_map, output_map = Dof.expand("lens", Dof.resolved_params({}))
    passes = sorted(n for n, spec in nodes.items() if spec["type"] == "pass2d")
    assert passes == ["lens_blur_pass", "lens_coc_pass"]
    assert nodes["lens_coc"]["params"]["format"] == "r16f"
    assert ("lens_coc.read", "lens_blur_pass_fn.coc") in links
    assert input_map == {"image": ["lens_blur_pass_fn.image"], "depth": ["lens_coc_pass_fn.depth"]}
    assert output_map == {"read": "lens.read", "coc": "lens_coc.read"}


def test_dof_check_refuses_near_beyond_far_and_a_huge_radius():
    problems = Dof.check(Dof.resolved_params({"near": 10.0, "far": 5.0, "max_radius": 0.5}))
    assert "near and far must satisfy 0 < near < far (the camera's planes), got near 10.0 and far 5.0" in problems
    assert "parameter 'max_radius' expects a number from 0.0005 to 0.1, got 0.5" in problems
    # a linear distance texture needs no clip planes
    assert Dof.check(Dof.resolved_params({"depth_kind": "linear", "near": 10.0, "far": 5.0})) == []


def _dof_doc(with_depth: bool = True) -> Document:
    doc = Document("dof test")
    for n in (Node("color", "texture"), Node("depth", "texture", {"kind": "depth", "format": "depth32f"}),
              Node("lens", "dof", {"samples": 8}), Node("screen", "screen")):
        doc.add_node(n)
    doc.add_link(Link.parse("color.read", "lens.image"))
    if with_depth:
        doc.add_link(Link.parse("depth.read", "lens.depth"))
    doc.add_link(Link.parse("lens.read", "screen.image"))
    return doc


def test_dof_rewires_both_inputs_and_reads_its_own_coc():
    out = expand_macros(_dof_doc())
    refs = {str(k) for k in out.links}
    assert "color.read -> lens_blur_pass_fn.image" in refs
    assert "depth.read -> lens_coc_pass_fn.depth" in refs
    assert "lens.read -> screen.image" in refs
    assert all(get_type(n.type).role != "macro" for n in out.nodes.values())


def test_dof_without_depth_is_refused_naming_the_node_and_pin():
    with pytest.raises(GraphFormatError) as info:
        compile_document(_dof_doc(with_depth=False))
    messages = [d.message for d in info.value.diagnostics]
    assert any("'depth'" in m for m in messages), messages
    assert any(d.node == "lens" for d in info.value.diagnostics)


# ---------------------------------------------------------------- the GLSL on tiny images

def _shape_mask(w: int, h: int, ss: int) -> np.ndarray:
    """A tilted square on black, sampled ``ss`` x ``ss`` times per pixel (ss=1: hard aliased edges)."""
    ys, xs = np.mgrid[0:h * ss, 0:w * ss]
    px, py = (xs + 0.5) / ss - w * 0.5, (ys + 0.5) / ss - h * 0.5
    a = math.radians(20.0)
    u, v = px * math.cos(a) + py * math.sin(a), -px * math.sin(a) + py * math.cos(a)
    inside = ((np.abs(u) < h * 0.3) & (np.abs(v) < h * 0.3)).astype(np.float32)
    return inside.reshape(h, ss, w, ss).mean(axis=(1, 3))


@pytest.mark.gl
def test_fxaa_brings_a_hard_edge_closer_to_the_supersampled_truth(ctx):
    w, h = 96, 64
    aliased = _shape_mask(w, h, 1)
    truth = _shape_mask(w, h, 8)
    rgba = np.repeat(aliased[..., None], 4, axis=2).astype("f4")
    src = ctx.texture((w, h), 4, rgba.tobytes(), dtype="f4")
    try:
        out = run_fullscreen(ctx, fxaa_function("aa"), "aa(image, texcoord)", {"image": src}, (w, h))[..., 0]
    finally:
        src.release()
    err_before = np.abs(aliased - truth).mean()
    err_after = np.abs(out - truth).mean()
    assert err_after < 0.6 * err_before, (err_before, err_after)
    # pixels strictly between black and white appear only along the edge
    edge = (truth > 0.02) & (truth < 0.98)
    grey = (out > 0.02) & (out < 0.98)
    assert grey.sum() > 0.5 * edge.sum()
    assert not (grey & ~_dilate(edge)).any()
    # flat areas well inside the square are untouched
    core = (truth == 1.0) & ~_dilate(_dilate(truth < 1.0))
    assert core.sum() > 100 and np.all(out[core] == 1.0)


def _dilate(mask: np.ndarray) -> np.ndarray:
    out = mask.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out |= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


@pytest.mark.gl
def test_coc_is_zero_in_the_focus_band_and_grows_with_defocus(ctx):
    near, far = 0.1, 50.0
    distances = np.array([1.0, 4.6, 5.0, 5.4, 8.0, 20.0, 49.0], np.float32)
    # the depth buffer values a perspective projection gives for these distances
    ndc = (far + near - 2.0 * far * near / distances) / (far - near)
    depth = ((ndc + 1.0) * 0.5).astype("f4")
    tex = ctx.texture((len(depth), 1), 1, depth.tobytes(), dtype="f4")
    tex.filter = (ctx.NEAREST, ctx.NEAREST)
    code = coc_function("coc", focus_distance=5.0, focus_range=0.5, aperture=0.08, max_radius=0.12,
                        near=near, far=far)
    try:
        out = run_fullscreen(ctx, code, "coc(depth, texcoord)", {"depth": tex}, (len(depth), 1))[0, :, 0]
    finally:
        tex.release()
    expected = np.minimum(0.08 * np.maximum(np.abs(distances - 5.0) - 0.5, 0.0) / distances / 0.12, 1.0)
    assert np.allclose(out, expected, atol=2e-3), (out, expected)
    assert out[1] == out[2] == out[3] == 0.0
    assert out[0] == 1.0  # the near object is clamped to max_radius


def _gather(ctx, image: np.ndarray, coc: np.ndarray) -> np.ndarray:
    h, w = coc.shape
    img_tex = ctx.texture((w, h), 4, image.astype("f4").tobytes(), dtype="f4")
    coc_tex = ctx.texture((w, h), 1, coc.astype("f4").tobytes(), dtype="f4")
    coc_tex.filter = (ctx.NEAREST, ctx.NEAREST)  # the image keeps linear filtering, as in a graph
    try:
        # max_radius: 12 pixels of this image's height
        return run_fullscreen(ctx, gather_function("g", 12.0 / h, 64), "g(image, coc, texcoord)",
                    {"image": img_tex, "coc": coc_tex}, (w, h))[..., 0]
    finally:
        img_tex.release()
        coc_tex.release()


@pytest.mark.gl
def test_gather_spreads_a_bright_point_over_its_circle(ctx):
    w = h = 41
    image = np.zeros((h, w, 4), np.float32)
    image[19:22, 19:22] = 1.0            # a small bright spot
    out = _gather(ctx, image, np.full((h, w), 0.5))  # radius 6 px everywhere (max_radius 12)
    # the point is spread: dimmer at its centre, lit 4 px away in every direction, dark beyond 7 px
    assert out[20, 20] < 0.5
    assert min(out[20, 25], out[25, 20], out[20, 15], out[15, 20]) > 0.0
    assert out[20, 29] == out[29, 20] == out[20, 11] == out[11, 20] == 0.0
    # the spread is balanced left/right and up/down (the spiral is not exactly symmetric)
    left, right = out[:, 14:20].sum(), out[:, 21:27].sum()
    down, up = out[14:20, :].sum(), out[21:27, :].sum()
    assert abs(left - right) < 0.3 * (left + right)
    assert abs(down - up) < 0.3 * (down + up)


@pytest.mark.gl
def test_gather_keeps_a_sharp_object_out_of_the_blur_around_it(ctx):
    w = h = 41
    image = np.zeros((h, w, 4), np.float32)
    image[18:23, 3] = 1.0                 # a bright sharp line
    blurred = np.full((h, w), 0.5)
    sharp = blurred.copy()
    sharp[:, :5] = 0.0                    # ... in a strip that is in focus
    leak_blurred = _gather(ctx, image, blurred)[20, 6]
    out = _gather(ctx, image, sharp)
    assert leak_blurred > 0.02            # a defocused line does spread 3 px
    assert out[20, 6] == 0.0              # a focused one does not
    assert out[20, 3] == pytest.approx(1.0, abs=1e-5)  # and stays as it was
