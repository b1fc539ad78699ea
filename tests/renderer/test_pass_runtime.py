"""One pass at run time (renderer.pass_runtime): exact bytes from tiny targets for clears, blending,
masks and several outputs, 3D scenes with materials, and multisampled colour and depth resolves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from effect_builders import FLAT, make_effect, pass2d, plane_pass, tex

from codegen.errors import RenderError
from codegen.ir import (
    Blend,
    CameraSpec,
    Clear,
    InputSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    Size,
    TextureSpec,
)
from renderer.effect_renderer import EffectRenderer

pytestmark = pytest.mark.gl


def test_second_pass_blending_into_the_same_texture_is_not_cleared(run):
    out = tex("acc")
    first = pass2d("base", (OutputSpec(out, "acc = vec4(0.2);"),))
    second = pass2d("add", (OutputSpec(out, "acc = vec4(0.4);", blend=Blend("one", "one", "add")),),
                     state=dataclasses.replace(FLAT, clear=Clear(color=(1.0, 1.0, 1.0, 1.0))))
    r = run(make_effect([first, second], "acc"))
    r.frame(0.0)
    assert r.read().reshape(-1, 4).tolist() == [[153, 153, 153, 153]] * 16


def test_clear_colour_and_colour_mask(run):
    out = tex("masked")
    state = dataclasses.replace(FLAT, clear=Clear(color=(0.2, 0.2, 0.2, 0.2)))
    p = pass2d("mask", (OutputSpec(out, "masked = vec4(1.0);", color_mask=(True, False, False, True)),),
                state=state)
    r = run(make_effect([p], "masked"))
    r.frame(0.0)
    # the clear honours the mask too: masked channels keep the texture's previous (zero) content
    assert r.read().reshape(-1, 4).tolist() == [[255, 0, 0, 255]] * 16


def test_several_outputs_of_one_pass(run):
    a, b = tex("first"), tex("second", fmt="r32f")
    p = pass2d("mrt", (OutputSpec(a, "first = vec4(0.0, 1.0, 0.0, 1.0);"), OutputSpec(b, "second = 0.125;")))
    r = run(make_effect([p], "first"))
    r.frame(0.0)
    assert r.read("first").reshape(-1, 4).tolist() == [[0, 255, 0, 255]] * 16
    f = r.read_float("second")
    assert f.shape == (4, 4, 1) and np.all(f == 0.125)
    assert r.read("second")[0, 0].tolist() == [32, 32, 32, 255]     # one channel shown as grey


def test_an_unknown_render_state_name_is_reported_when_the_pass_is_built(ctx):
    p = pass2d("odd", (OutputSpec(tex("v"), "v = vec4(1.0);"),),
                state=RenderState(cull="none", depth_test=True, depth_func="sometimes"))
    r = EffectRenderer(ctx, make_effect([p], "v"))
    log = []
    with pytest.raises(RenderError, match="pass 'odd': depth function 'sometimes' is unknown"):
        r.build(log=log.append)
    assert log[-1] == "pass 'odd': initializing framebuffer ... FAILED"
    assert not r.built
    r.release()


def test_3d_pass_draws_the_scene_with_material_normals_and_private_depth(run):
    out = tex("lit")
    p = plane_pass("plane", out, "lit = vec4(get_diffuse(), normal.y);", materials=True)
    r = run(make_effect([p], "lit"))
    r.frame(0.0)
    # the default material's diffuse is 0.8 grey; the plane faces up
    assert r.read().reshape(-1, 4).tolist() == [[204, 204, 204, 255]] * 16
    report = r.memory_report()
    assert report["textures"] == 2          # the output and the pass's private depth buffer


def test_multisampled_target_is_resolved_and_smooths_edges(run):
    cam = CameraSpec("near", mode="static", position=(0, 0, 3), target=(0, 0, 0), fov_deg=30, near=1, far=10)
    scene = SceneSpec("ball", models=(ModelSpec("builtin:sphere"),))

    def effect(samples):
        out = tex("img", size=Size(32, 32), samples=samples)
        p = Pass("ball", kind="3d", state=RenderState(samples=samples), camera=cam, scene=scene,
                 outputs=(OutputSpec(out, "img = vec4(1.0);"),), origin="ball")
        return make_effect([p], "img", size=(32, 32))

    plain = run(effect(0))
    smooth = run(effect(4))
    plain.frame(0.0)
    smooth.frame(0.0)
    a, b = plain.read()[..., 0], smooth.read()[..., 0]
    assert set(np.unique(a)) == {0, 255}
    partial = (b > 0) & (b < 255)
    assert partial.sum() > 10                       # edge pixels hold a mix of samples
    assert np.all(b[a == 255][16:] >= 0)            # resolved copy is readable
    assert abs(int((a == 255).sum()) - int((b > 127).sum())) < 20


def test_obj_material_texture_reaches_get_diffuse(run, tmp_path):
    from test_model_files import _write_obj

    _write_obj(tmp_path)          # a 2x2 quad at y = 0, Kd (0.8, 0.4, 0.2), map_Kd of (200, 10, 10)
    cam = CameraSpec("above", mode="static", position=(0, 5, 0.001), target=(0, 0, 0),
                     projection="orthographic", ortho_size=0.5, near=1, far=10)
    scene = SceneSpec("quad", models=(ModelSpec(str(tmp_path / "quad.obj")),))
    out = tex("albedo")
    p = Pass("albedo_pass", kind="3d", state=RenderState(cull="back"), camera=cam, scene=scene, materials=True,
             attributes=("position", "normal", "texcoord"),
             outputs=(OutputSpec(out, "albedo = vec4(get_diffuse(), 1.0);"),), origin="albedo_pass")
    r = run(make_effect([p], "albedo"))
    r.frame(0.0)
    expected = [round(0.8 * 200), round(0.4 * 10), round(0.2 * 10), 255]
    got = r.read().reshape(-1, 4)
    assert np.abs(got.astype(int) - expected).max() <= 1, got[0]


# ---------------------------------------------------------------- multisampled depth resolve

@pytest.mark.parametrize("fmt", ["depth24", "depth32f"])
def test_multisampled_depth_target_is_resolved_for_later_passes(run, fmt):
    # An orthographic camera 5 units above the plane, near 1, far 10: window depth (5 - 1) / 9.
    depth = TextureSpec("scene_depth", kind="depth", format=fmt, size=Size(8, 8), samples=4)
    ms = tex("ms", size=Size(8, 8), samples=4)
    p = dataclasses.replace(plane_pass("plane", ms, "ms = vec4(1.0);", samples=4), depth=depth)
    out = tex("depth_copy", fmt="r32f", size=Size(8, 8))
    copy = pass2d("peek", (OutputSpec(out, "depth_copy = texture(scene_depth, texcoord).r;"),),
                   inputs=(InputSpec(depth),))
    r = run(make_effect([p, copy], "depth_copy", size=(8, 8)))
    r.frame(0.0)
    # (the camera leans by 0.001 units, so rows differ by a few millionths)
    np.testing.assert_allclose(r.read_float("depth_copy")[..., 0], np.full((8, 8), 4.0 / 9.0), atol=2e-5)
    np.testing.assert_allclose(r.read_float("scene_depth")[..., 0], r.read_float("depth_copy")[..., 0], atol=1e-6)
    assert [depth_flag for *_, depth_flag, _ in r._passes[0].resolves] == [False, True]


def test_multisampled_depth_resolve_keeps_the_clear_where_nothing_was_drawn(run):
    # A sphere in the middle of a wider view: background samples keep the cleared depth 1.0.
    cam = CameraSpec("near", mode="static", position=(0, 0, 3), target=(0, 0, 0), fov_deg=30, near=1, far=10)
    depth = TextureSpec("scene_depth", kind="depth", format="depth32f", size=Size(16, 16), samples=4)
    ms = tex("ms", size=Size(16, 16), samples=4)
    p = Pass("ball", kind="3d", state=RenderState(samples=4), camera=cam,
             scene=SceneSpec("ball", models=(ModelSpec("builtin:sphere"),)),
             outputs=(OutputSpec(ms, "ms = vec4(1.0);"),), depth=depth, origin="ball")
    r = run(make_effect([p], "ms", size=(16, 16)))
    r.frame(0.0)
    d = r.read_float("scene_depth")[..., 0]
    assert d[0, 0] == 1.0 and d[15, 15] == 1.0
    # the front of the sphere is 2.5 units away: perspective window depth (f/(f-n)) (1 - n/z)
    expected = (10.0 / 9.0) * (1.0 - 1.0 / 2.5)
    assert d[7:9, 7:9] == pytest.approx(np.full((2, 2), expected), abs=2e-3)
