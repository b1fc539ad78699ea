"""EffectRenderer on effects built as IR: exact bytes from tiny targets, clears, blending, uniforms,
images, resize, aliasing, multisampling, incremental update, timing and render_png."""

from __future__ import annotations

import dataclasses

import moderngl
import numpy as np
import pytest
from PIL import Image

from codegen.errors import CodegenError, RenderError, ShaderCompileError
from codegen.ir import (
    Blend,
    CameraSpec,
    Clear,
    Effect,
    InputSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    Size,
    TextureSpec,
    UniformSource,
    UniformSpec,
)
from renderer.runner import EffectRenderer, render_png, static_uniform_bytes

pytestmark = pytest.mark.gl

FLAT = RenderState(cull="none", depth_test=False, depth_write=False)


def _tex(name, fmt="rgba8", size=Size(4, 4), **kw):
    return TextureSpec(name, format=fmt, size=size, filter="nearest", **kw)


def _pass2d(name, outputs, inputs=(), uniforms=(), state=FLAT, functions=()):
    return Pass(name, kind="2d", semantics="post", state=state, outputs=outputs, inputs=inputs,
                uniforms=uniforms, functions=functions, origin=name)


def _effect(passes, screen, size=(4, 4), **kw):
    return Effect("test", passes=tuple(passes), screen=screen, size=size, **kw)


@pytest.fixture()
def run(ctx):
    made = []

    def make(effect, **kw):
        r = EffectRenderer(ctx, effect, **kw)
        made.append(r)
        r.build()
        return r

    yield make
    for r in made:
        r.release()


def test_2d_pass_writes_static_uniform_and_builtins_exactly(run):
    out = _tex("result")
    code = "result = vec4(tint.rgb, resolution.x / 255.0 + tex_offset_hor.x * 0.0 + tex_offset_vert.y * 0.0);"
    p = _pass2d("fill", (OutputSpec(out, code),),
                uniforms=(UniformSpec("tint", "vec4", value=(0.2, 0.4, 0.6, 1.0)),))
    r = run(_effect([p], "result"))
    r.frame(0.0)
    img = r.read()
    assert img.shape == (4, 4, 4) and img.dtype == np.uint8
    assert img.reshape(-1, 4).tolist() == [[51, 102, 153, 4]] * 16


def test_texcoord_and_texel_offsets_address_every_pixel(run):
    out = _tex("uv", size=Size(4, 2))
    code = "uv = vec4(texcoord / (tex_offset_hor.x * 4.0 * vec2(1.0, tex_offset_vert.y * 2.0)), 0.0, 1.0);"
    r = run(_effect([_pass2d("uvs", (OutputSpec(out, code),))], "uv", size=(4, 2)))
    r.frame(0.0)
    f = r.read_float()
    assert f.shape == (2, 4, 4)
    # pixel centres: u = (x + 0.5) / 4, v = (y + 0.5) / 2 with y counted from the bottom; row 0 is the top
    np.testing.assert_allclose(f[0, :, 0], [0.125, 0.375, 0.625, 0.875], atol=1 / 255)
    np.testing.assert_allclose(f[:, 0, 1], [0.75, 0.25], atol=1 / 255)


def test_second_pass_blending_into_the_same_texture_is_not_cleared(run):
    out = _tex("acc")
    first = _pass2d("base", (OutputSpec(out, "acc = vec4(0.2);"),))
    second = _pass2d("add", (OutputSpec(out, "acc = vec4(0.4);", blend=Blend("one", "one", "add")),),
                     state=dataclasses.replace(FLAT, clear=Clear(color=(1.0, 1.0, 1.0, 1.0))))
    r = run(_effect([first, second], "acc"))
    r.frame(0.0)
    assert r.read().reshape(-1, 4).tolist() == [[153, 153, 153, 153]] * 16


def test_clear_colour_and_colour_mask(run):
    out = _tex("masked")
    state = dataclasses.replace(FLAT, clear=Clear(color=(0.2, 0.2, 0.2, 0.2)))
    p = _pass2d("mask", (OutputSpec(out, "masked = vec4(1.0);", color_mask=(True, False, False, True)),),
                state=state)
    r = run(_effect([p], "masked"))
    r.frame(0.0)
    # the clear honours the mask too: masked channels keep the texture's previous (zero) content
    assert r.read().reshape(-1, 4).tolist() == [[255, 0, 0, 255]] * 16


def test_several_outputs_of_one_pass(run):
    a, b = _tex("first"), _tex("second", fmt="r32f")
    p = _pass2d("mrt", (OutputSpec(a, "first = vec4(0.0, 1.0, 0.0, 1.0);"), OutputSpec(b, "second = 0.125;")))
    r = run(_effect([p], "first"))
    r.frame(0.0)
    assert r.read("first").reshape(-1, 4).tolist() == [[0, 255, 0, 255]] * 16
    f = r.read_float("second")
    assert f.shape == (4, 4, 1) and np.all(f == 0.125)
    assert r.read("second")[0, 0].tolist() == [32, 32, 32, 255]     # one channel shown as grey


def test_image_texture_is_loaded_not_rendered(run, tmp_path):
    img = Image.new("RGBA", (4, 4), (0, 0, 0, 255))
    img.putpixel((0, 0), (255, 0, 0, 255))         # top-left red
    img.save(tmp_path / "pic.png")
    pic = TextureSpec("pic", image=str(tmp_path / "pic.png"), filter="nearest", origin="pic_node")
    out = _tex("copy")
    p = _pass2d("copy", (OutputSpec(out, "copy = texture(pic, texcoord);"),), inputs=(InputSpec(pic),))
    r = run(_effect([p], "copy"))
    r.frame(0.0)
    got = r.read()
    assert got[0, 0].tolist() == [255, 0, 0, 255]
    assert got[3, 3].tolist() == [0, 0, 0, 255]
    assert r.memory_report()["bytes_images"] == 64


def test_missing_image_names_the_node_and_file(ctx, tmp_path):
    pic = TextureSpec("pic", image=str(tmp_path / "gone.png"), origin="pic_node")
    p = _pass2d("copy", (OutputSpec(_tex("copy"), "copy = texture(pic, texcoord);"),), inputs=(InputSpec(pic),))
    r = EffectRenderer(ctx, _effect([p], "copy"))
    with pytest.raises(RenderError, match="image node 'pic_node'.*gone.png' does not exist") as info:
        r.build()
    assert info.value.diagnostics[0].node == "pic_node"
    r.release()


def test_uniform_value_from_a_camera_node(run):
    cam = CameraSpec("top", mode="static", position=(0, 0, 5), target=(0, 0, 0))
    u = UniformSpec("cam_view", "mat4", source=UniformSource("top", "view"))
    pos = UniformSpec("cam_pos", "vec3", source=UniformSource("top", "position"))
    out = _tex("v", fmt="rgba32f")
    p = _pass2d("peek", (OutputSpec(out, "v = vec4(cam_view[3].z, cam_pos.z, 0.0, 1.0);"),), uniforms=(u, pos))
    r = run(_effect([p], "v", cameras={"top": cam}))
    r.frame(0.0)
    f = r.read_float()
    np.testing.assert_allclose(f[0, 0, :2], [-5.0, 5.0], atol=1e-5)


def test_uniform_values_from_a_light_node_with_the_direction_normalised(run):
    from codegen.ir import LightSpec

    lamp = LightSpec("lamp", kind="spot", position=(1.0, 2.0, 3.0), direction=(0.0, 0.0, -4.0))
    pos = UniformSpec("lamp_pos", "vec3", source=UniformSource("lamp", "position"))
    dirn = UniformSpec("lamp_dir", "vec3", source=UniformSource("lamp", "direction"))
    out = _tex("v", fmt="rgba32f")
    p = _pass2d("peek", (OutputSpec(out, "v = vec4(lamp_pos.xy, lamp_pos.z + lamp_dir.z * 10.0, lamp_dir.x);"),),
                uniforms=(pos, dirn))
    r = run(_effect([p], "v", lights={"lamp": lamp}))
    for _ in range(2):     # the values are written once, and stay on the next frame
        r.frame(0.0)
        np.testing.assert_allclose(r.read_float()[0, 0], [1.0, 2.0, -7.0, 0.0], atol=1e-6)


def test_an_unknown_render_state_name_is_reported_when_the_pass_is_built(ctx):
    p = _pass2d("odd", (OutputSpec(_tex("v"), "v = vec4(1.0);"),),
                state=RenderState(cull="none", depth_test=True, depth_func="sometimes"))
    r = EffectRenderer(ctx, _effect([p], "v"))
    log = []
    with pytest.raises(RenderError, match="pass 'odd': depth function 'sometimes' is unknown"):
        r.build(log=log.append)
    assert log[-1] == "pass 'odd': initializing framebuffer ... FAILED"
    assert not r.built
    r.release()


def test_uniform_source_that_is_not_a_camera_or_light_is_an_error(ctx):
    u = UniformSpec("m", "mat4", source=UniformSource("nobody", "view"), origin="m_node")
    p = _pass2d("peek", (OutputSpec(_tex("v"), "v = m[0];"),), uniforms=(u,))
    r = EffectRenderer(ctx, _effect([p], "v"))
    with pytest.raises(RenderError, match="'nobody' is not a camera or light") as info:
        r.build()
    assert info.value.diagnostics[0].node == "m_node"
    r.release()


def test_static_uniform_bytes_for_scalars_vectors_matrices_and_arrays():
    assert static_uniform_bytes(UniformSpec("f", "float", value=(2.5,))) == np.float32(2.5).tobytes()
    assert static_uniform_bytes(UniformSpec("v", "vec3", value=(1.0,))) == np.ones(3, np.float32).tobytes()
    assert static_uniform_bytes(UniformSpec("m", "mat2", value=(3.0,))) == \
        np.array([3, 0, 0, 3], np.float32).tobytes()
    assert static_uniform_bytes(UniformSpec("a", "int", array=3, value=(1, 2, 3))) == \
        np.array([1, 2, 3], np.int32).tobytes()
    assert static_uniform_bytes(UniformSpec("z", "vec2")) == bytes(8)
    with pytest.raises(RenderError, match="uniform 'w' \\(vec3\\) needs 3 numbers, its value has 2"):
        static_uniform_bytes(UniformSpec("w", "vec3", value=(1.0, 2.0)))


def _plane_pass(name, out, code, samples=0, camera=None, **kw):
    cam = camera or CameraSpec("above", mode="static", position=(0, 5, 0.001), target=(0, 0, 0),
                               projection="orthographic", ortho_size=0.25, near=1, far=10)
    scene = SceneSpec("ground", models=(ModelSpec("builtin:plane"),))
    return Pass(name, kind="3d", state=RenderState(cull="back", samples=samples), camera=cam, scene=scene,
                attributes=("position", "normal"), outputs=(OutputSpec(out, code),), origin=name, **kw)


def test_3d_pass_draws_the_scene_with_material_normals_and_private_depth(run):
    out = _tex("lit")
    p = _plane_pass("plane", out, "lit = vec4(get_diffuse(), normal.y);", materials=True)
    r = run(_effect([p], "lit"))
    r.frame(0.0)
    # the default material's diffuse is 0.8 grey; the plane faces up
    assert r.read().reshape(-1, 4).tolist() == [[204, 204, 204, 255]] * 16
    report = r.memory_report()
    assert report["textures"] == 2          # the output and the pass's private depth buffer


def test_multisampled_target_is_resolved_and_smooths_edges(run):
    cam = CameraSpec("near", mode="static", position=(0, 0, 3), target=(0, 0, 0), fov_deg=30, near=1, far=10)
    scene = SceneSpec("ball", models=(ModelSpec("builtin:sphere"),))

    def effect(samples):
        out = _tex("img", size=Size(32, 32), samples=samples)
        p = Pass("ball", kind="3d", state=RenderState(samples=samples), camera=cam, scene=scene,
                 outputs=(OutputSpec(out, "img = vec4(1.0);"),), origin="ball")
        return _effect([p], "img", size=(32, 32))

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


def test_relative_texture_follows_resize(run):
    out = TextureSpec("full", format="rgba8", size=Size(scale=0.5))
    r = run(_effect([_pass2d("half", (OutputSpec(out, "full = vec4(1.0);"),))], "full", size=(8, 6)))
    r.frame(0.0)
    assert r.read().shape == (3, 4, 4)
    r.resize((20, 10))
    r.frame(0.0)
    assert r.read().shape == (5, 10, 4)
    assert r.read().reshape(-1, 4).tolist() == [[255, 255, 255, 255]] * 50


def _chain():
    a, b, c = (TextureSpec(n, format="rgba8", size=Size(8, 8), filter="nearest") for n in "abc")
    final = TextureSpec("final", format="rgba8", size=Size(8, 8), filter="nearest")
    passes = [
        _pass2d("pa", (OutputSpec(a, "a = vec4(texcoord, 0.25, 1.0);"),)),
        _pass2d("pb", (OutputSpec(b, "b = texture(a, texcoord).gbra;"),), inputs=(InputSpec(a),)),
        _pass2d("pc", (OutputSpec(c, "c = texture(b, texcoord) * 0.5;"),), inputs=(InputSpec(b),)),
        _pass2d("pd", (OutputSpec(final, "final = texture(c, texcoord) + vec4(0.0, 0.0, 0.0, 0.5);"),),
                inputs=(InputSpec(c),)),
    ]
    return _effect(passes, "final", size=(8, 8))


def test_aliasing_gives_the_same_image_with_fewer_bytes(run):
    shared = run(_chain(), aliasing=True)
    apart = run(_chain(), aliasing=False)
    for _ in range(2):                  # a second frame sees the aliased texture's old content
        shared.frame(0.0)
        apart.frame(0.0)
    np.testing.assert_array_equal(shared.read(), apart.read())
    a, b = shared.memory_report(), apart.memory_report()
    assert a["bytes_unaliased"] == b["bytes_unaliased"] == 4 * 8 * 8 * 4
    assert a["bytes_aliased"] == 3 * 8 * 8 * 4 < b["bytes_aliased"]


def test_update_recompiles_only_the_changed_pass(run):
    effect = _chain()
    r = run(effect)
    r.frame(0.0)
    before = {rt.spec.name: rt.program for rt in r._passes}
    pc = effect.passes[2]
    changed = dataclasses.replace(pc, outputs=(dataclasses.replace(pc.outputs[0],
                                                                   code="c = texture(b, texcoord) * 0.25;"),))
    edited = dataclasses.replace(effect, passes=(effect.passes[0], effect.passes[1], changed, effect.passes[3]))
    log = []
    assert r.update(edited, log.append) == ["pc"]
    after = {rt.spec.name: rt.program for rt in r._passes}
    assert after["pa"] is before["pa"] and after["pb"] is before["pb"] and after["pd"] is before["pd"]
    assert after["pc"] is not before["pc"]
    assert "pass 'pa': compiling vertex shader ... cached" in log
    assert "pass 'pc': compiling fragment shader ... OK" in log
    r.frame(0.0)
    # alpha: 0.25 stored in rgba8 c (64/255), plus 0.5 = 191.5/255 -> 192 (it was 255 before the edit)
    assert r.read()[0, 0, 3] == 192


def test_failed_update_keeps_the_running_effect(run):
    effect = _chain()
    r = run(effect)
    r.frame(0.0)
    good = r.read().copy()
    pb = effect.passes[1]
    broken = dataclasses.replace(pb, outputs=(dataclasses.replace(pb.outputs[0], code="b = oops;"),))
    with pytest.raises(ShaderCompileError):
        r.update(dataclasses.replace(effect, passes=(effect.passes[0], broken, *effect.passes[2:])))
    r.frame(0.0)
    np.testing.assert_array_equal(r.read(), good)


def test_build_log_reports_every_phase_in_order(ctx):
    r = EffectRenderer(ctx, _chain())
    lines = []
    r.build(lines.append)
    r.release()
    pa = [line.split(": ", 1)[1] for line in lines if line.startswith("pass 'pa'")]
    assert pa == ["processing definitions ... OK", "compiling vertex shader ... OK",
                  "compiling fragment shader ... OK", "linking program ... OK", "processing uniforms ... OK",
                  "initializing framebuffer ... OK"]
    assert any(line.startswith("allocating textures ... OK (4 textures in 3") for line in lines)


def test_profile_times_every_pass(run):
    r = run(_chain(), profile=True)
    r.frame(0.0)
    assert [t.name for t in r.timings] == ["pa", "pb", "pc", "pd"]
    assert all(t.cpu_us > 0 for t in r.timings)
    assert all(t.gpu_ms is None or t.gpu_ms >= 0 for t in r.timings)
    quiet = run(_chain())
    quiet.frame(0.0)
    assert quiet.timings == []


def test_frame_from_another_thread_is_refused(run):
    import threading

    r = run(_chain())
    errors = []
    thread = threading.Thread(target=lambda: errors.append(pytest.raises(RenderError, r.frame)))
    thread.start()
    thread.join()
    assert "belongs to thread" in str(errors[0].value)


def test_render_png_writes_the_screen_and_returns_timings(tmp_path):
    path = tmp_path / "chain.png"
    table = render_png(_chain(), path, size=(8, 8), frames=2, profile=True)
    assert path.is_file()
    with Image.open(path) as img:
        assert img.size == (8, 8)
    assert [row["pass"] for row in table["passes"]] == ["pa", "pb", "pc", "pd"]
    assert table["total_cpu_us"] > 0 and table["frames"] == 2
    assert table["memory"]["bytes_aliased"] < table["memory"]["bytes_unaliased"]


def test_3d_pass_without_scene_is_an_error_naming_the_pass(ctx):
    p = Pass("lost", kind="3d", camera=CameraSpec("c"), outputs=(OutputSpec(_tex("o"), "o = vec4(1.0);"),),
             origin="lost_node")
    r = EffectRenderer(ctx, _effect([p], "o"))
    with pytest.raises(CodegenError, match="3D pass 'lost' has no scene") as info:
        r.build()
    assert info.value.diagnostics[0].node == "lost_node"
    r.release()


def test_resize_rewrites_resolution(run):
    out = TextureSpec("res", format="rgba32f", size=Size(scale=1.0))
    r = run(_effect([_pass2d("res", (OutputSpec(out, "res = vec4(resolution, tex_offset_hor.x, 1.0);"),))],
                    "res", size=(4, 2)))
    r.frame(0.0)
    assert r.read_float()[0, 0, :3].tolist() == [4.0, 2.0, 0.25]
    r.resize((8, 5))
    r.frame(0.0)
    assert r.read_float()[0, 0, :3].tolist() == [8.0, 5.0, 0.125]


def test_view_space_pass_gets_lights_and_camera_in_view_space(run):
    from codegen.ir import LightSpec

    light = LightSpec("lamp", kind="point", position=(0.0, 5.0, 0.0))
    cam = CameraSpec("front", mode="static", position=(0, 0, 5), target=(0, 0, 0), near=0.1, far=50)
    scene = SceneSpec("s", models=(ModelSpec("builtin:cube", scale=(20, 20, 20)),), lights=("lamp",))
    out = _tex("v", fmt="rgba32f")
    p = Pass("view_pass", kind="3d", state=RenderState(cull="front"), camera=cam, scene=scene, lights=1,
             space="view", attributes=("position",),
             outputs=(OutputSpec(out, "v = vec4(lights[0].position + camera_position, float(light_count));"),),
             origin="view_pass")
    r = run(_effect([p], "v", lights={"lamp": light}, scenes={"s": scene}))
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0], [0.0, 5.0, -5.0, 1.0], atol=1e-5)


def test_view_space_lights_follow_the_viewer_camera_when_it_moves(run):
    from codegen.ir import LightSpec

    light = LightSpec("lamp", kind="point", position=(0.0, 5.0, 0.0))
    viewer = CameraSpec("viewer", mode="viewer", position=(0, 0, 5), target=(0, 0, 0), near=0.1, far=50)
    scene = SceneSpec("s", models=(ModelSpec("builtin:cube", scale=(20, 20, 20)),), lights=("lamp",))
    p = Pass("view_pass", kind="3d", state=RenderState(cull="front"), camera=viewer, scene=scene, lights=1,
             space="view", attributes=("position",),
             outputs=(OutputSpec(_tex("v", fmt="rgba32f"), "v = vec4(lights[0].position, 1.0);"),),
             origin="view_pass")
    r = run(_effect([p], "v", lights={"lamp": light}, scenes={"s": scene}, cameras={"viewer": viewer}))
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [0.0, 5.0, -5.0], atol=1e-5)
    r.camera_controller.zoom(-1)       # one step away: the lamp is further down the view axis
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [0.0, 5.0, -5.0 / 0.9], atol=1e-4)


def test_orbit_controller_moves_the_viewer_camera(run):
    viewer = CameraSpec("viewer", mode="viewer", position=(0, 0, 5), target=(0, 0, 0))
    u = UniformSpec("eye", "vec3", source=UniformSource("viewer", "position"))
    out = _tex("e", fmt="rgba32f")
    r = run(_effect([_pass2d("peek", (OutputSpec(out, "e = vec4(eye, 1.0);"),), uniforms=(u,))], "e",
                    cameras={"viewer": viewer}))
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [0.0, 0.0, 5.0], atol=1e-5)
    r.camera_controller.degrees_per_pixel = 1.0
    r.camera_controller.rotate(-90, 0)
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [5.0, 0.0, 0.0], atol=1e-5)
    r.camera_controller.zoom(-1)       # one step away
    r.frame(0.0)
    assert r.read_float()[0, 0, 0] == pytest.approx(5.0 / 0.9, rel=1e-5)


def test_obj_material_texture_reaches_get_diffuse(run, tmp_path):
    from test_scene import _write_obj

    _write_obj(tmp_path)          # a 2x2 quad at y = 0, Kd (0.8, 0.4, 0.2), map_Kd of (200, 10, 10)
    cam = CameraSpec("above", mode="static", position=(0, 5, 0.001), target=(0, 0, 0),
                     projection="orthographic", ortho_size=0.5, near=1, far=10)
    scene = SceneSpec("quad", models=(ModelSpec(str(tmp_path / "quad.obj")),))
    out = _tex("albedo")
    p = Pass("albedo_pass", kind="3d", state=RenderState(cull="back"), camera=cam, scene=scene, materials=True,
             attributes=("position", "normal", "texcoord"),
             outputs=(OutputSpec(out, "albedo = vec4(get_diffuse(), 1.0);"),), origin="albedo_pass")
    r = run(_effect([p], "albedo"))
    r.frame(0.0)
    expected = [round(0.8 * 200), round(0.4 * 10), round(0.2 * 10), 255]
    got = r.read().reshape(-1, 4)
    assert np.abs(got.astype(int) - expected).max() <= 1, got[0]


# ---------------------------------------------------------------- framebuffer binding after release

def _framebuffer_binding() -> int:
    import ctypes

    from renderer import gl as G

    value = ctypes.c_int(-1)
    G.GL.get().glGetIntegerv(0x8CA6, ctypes.byref(value))   # GL_FRAMEBUFFER_BINDING
    return value.value


def _msaa_effect(size=8):
    """A multisampled 3D pass (colour and depth resolved) and a 2D pass reading the colour."""
    ms = _tex("ms", size=Size(size, size), samples=4)
    depth = TextureSpec("ms_depth", kind="depth", format="depth24", size=Size(size, size), samples=4)
    p = dataclasses.replace(_plane_pass("plane", ms, "ms = vec4(1.0, 0.5, 0.0, 1.0);", samples=4), depth=depth)
    out = _tex("copy", size=Size(size, size))
    copy = _pass2d("copy", (OutputSpec(out, "copy = texture(ms, texcoord);"),), inputs=(InputSpec(ms),))
    return _effect([p, copy], "copy", size=(size, size))


def test_release_binds_again_the_framebuffer_bound_before_the_renderer_drew(ctx):
    own_tex = ctx.texture((2, 2), 4)
    own = ctx.framebuffer([own_tex])
    try:
        own.use()
        r = EffectRenderer(ctx, _msaa_effect())
        r.build()
        r.frame(0.0)
        assert ctx.fbo is not own                      # the renderer drew into its own framebuffers
        r.release()
        assert ctx.fbo is own
        assert _framebuffer_binding() == own.glo
        # moderngl re-binds its current framebuffer after making one: no deleted name is touched
        extra = ctx.framebuffer([ctx.texture((2, 2), 4)])
        assert ctx.error == "GL_NO_ERROR"
        extra.release()
    finally:
        from renderer.targets import park_framebuffer

        park_framebuffer(ctx)
        own.release()
        own_tex.release()


def test_after_release_a_multisampled_build_follows_without_gl_errors(ctx):
    first = EffectRenderer(ctx, _chain())
    first.build()
    first.frame(0.0)
    first.release()
    assert _framebuffer_binding() == 0                 # the default framebuffer, as before the renderer
    assert not isinstance(ctx.fbo.mglo, moderngl.InvalidObject)
    second = EffectRenderer(ctx, _msaa_effect())
    try:
        second.build()
        second.frame(0.0)
        assert ctx.error == "GL_NO_ERROR"
        assert second.read()[0, 0].tolist() == [255, 128, 0, 255]
    finally:
        second.release()
    assert _framebuffer_binding() == 0


def test_release_after_the_outer_framebuffer_was_released_binds_the_default(ctx):
    own = ctx.framebuffer([ctx.texture((2, 2), 4)])
    own.use()
    r = EffectRenderer(ctx, _chain())
    r.build()
    r.frame(0.0)
    own.release()
    r.release()
    assert _framebuffer_binding() == 0
    assert not isinstance(ctx.fbo.mglo, moderngl.InvalidObject)


# ---------------------------------------------------------------- multisampled depth resolve

@pytest.mark.parametrize("fmt", ["depth24", "depth32f"])
def test_multisampled_depth_target_is_resolved_for_later_passes(run, fmt):
    # An orthographic camera 5 units above the plane, near 1, far 10: window depth (5 - 1) / 9.
    depth = TextureSpec("scene_depth", kind="depth", format=fmt, size=Size(8, 8), samples=4)
    ms = _tex("ms", size=Size(8, 8), samples=4)
    p = dataclasses.replace(_plane_pass("plane", ms, "ms = vec4(1.0);", samples=4), depth=depth)
    out = _tex("depth_copy", fmt="r32f", size=Size(8, 8))
    copy = _pass2d("peek", (OutputSpec(out, "depth_copy = texture(scene_depth, texcoord).r;"),),
                   inputs=(InputSpec(depth),))
    r = run(_effect([p, copy], "depth_copy", size=(8, 8)))
    r.frame(0.0)
    # (the camera leans by 0.001 units, so rows differ by a few millionths)
    np.testing.assert_allclose(r.read_float("depth_copy")[..., 0], np.full((8, 8), 4.0 / 9.0), atol=2e-5)
    np.testing.assert_allclose(r.read_float("scene_depth")[..., 0], r.read_float("depth_copy")[..., 0], atol=1e-6)
    assert [depth_flag for *_, depth_flag, _ in r._passes[0].resolves] == [False, True]


def test_multisampled_depth_resolve_keeps_the_clear_where_nothing_was_drawn(run):
    # A sphere in the middle of a wider view: background samples keep the cleared depth 1.0.
    cam = CameraSpec("near", mode="static", position=(0, 0, 3), target=(0, 0, 0), fov_deg=30, near=1, far=10)
    depth = TextureSpec("scene_depth", kind="depth", format="depth32f", size=Size(16, 16), samples=4)
    ms = _tex("ms", size=Size(16, 16), samples=4)
    p = Pass("ball", kind="3d", state=RenderState(samples=4), camera=cam,
             scene=SceneSpec("ball", models=(ModelSpec("builtin:sphere"),)),
             outputs=(OutputSpec(ms, "ms = vec4(1.0);"),), depth=depth, origin="ball")
    r = run(_effect([p], "ms", size=(16, 16)))
    r.frame(0.0)
    d = r.read_float("scene_depth")[..., 0]
    assert d[0, 0] == 1.0 and d[15, 15] == 1.0
    # the front of the sphere is 2.5 units away: perspective window depth (f/(f-n)) (1 - n/z)
    expected = (10.0 / 9.0) * (1.0 - 1.0 / 2.5)
    assert d[7:9, 7:9] == pytest.approx(np.full((2, 2), expected), abs=2e-3)


# ---------------------------------------------------------------- given sources

def test_build_with_given_sources_generates_nothing(ctx, monkeypatch):
    import renderer.runner as runner_module
    from codegen.glsl import generate_pass

    effect = _chain()
    sources = [generate_pass(p, effect.glsl, effect.name) for p in effect.passes]
    reference = EffectRenderer(ctx, effect)
    try:
        reference.build()
        reference.frame(0.0)
        expected = reference.read()
    finally:
        reference.release()

    def refuse(*args, **kwargs):
        raise AssertionError("generate_pass called although the sources were given")

    monkeypatch.setattr(runner_module, "generate_pass", refuse)
    r = EffectRenderer(ctx, effect)
    lines = []
    try:
        r.build(lines.append, sources=sources)
        r.frame(0.0)
        assert "pass 'pa': processing definitions ... given" in lines
        np.testing.assert_array_equal(r.read(), expected)
        # update() takes them too: an edit of pc, its new source generated by the caller
        pc = effect.passes[2]
        changed = dataclasses.replace(pc, outputs=(dataclasses.replace(pc.outputs[0],
                                                                       code="c = texture(b, texcoord) * 0.25;"),))
        edited = dataclasses.replace(effect, passes=(*effect.passes[:2], changed, effect.passes[3]))
        monkeypatch.setattr(runner_module, "generate_pass", generate_pass)
        new_sources = sources[:2] + [generate_pass(changed, effect.glsl, effect.name)] + sources[3:]
        monkeypatch.setattr(runner_module, "generate_pass", refuse)
        assert r.update(edited, sources=new_sources) == ["pc"]
        r.frame(0.0)
        assert r.read()[0, 0, 3] == 192
    finally:
        r.release()


def test_sources_that_do_not_match_the_passes_are_refused_naming_the_pass(ctx):
    from codegen.glsl import generate_pass

    effect = _chain()
    sources = [generate_pass(p, effect.glsl, effect.name) for p in effect.passes]
    r = EffectRenderer(ctx, effect)
    try:
        with pytest.raises(RenderError, match="effect 'test' has 4 passes but 3 generated sources were given"):
            r.build(sources=sources[:3])
        swapped = [sources[1], sources[0], *sources[2:]]
        with pytest.raises(RenderError, match="pass 'pa' was given the source of pass 'pb'") as info:
            r.build(sources=swapped)
        assert info.value.diagnostics[0].node == "pa"
        assert not r.built
    finally:
        r.release()


# ---------------------------------------------------------------- profiling

def test_profiled_single_pass_gpu_time_covers_the_work_the_frame_waited_for(ctx):
    import time as clock

    from renderer.timing import is_software_renderer

    if not is_software_renderer(ctx):
        pytest.skip("on a GPU the timer query is the GPU time, and the wall time is mostly the CPU's")
    # One full-screen pass with a long loop per pixel: its cost is rasterising, not issuing.
    out = _tex("busy", size=Size(scale=1.0))
    code = ("float v = 0.0;\n"
            "for (int i = 0; i < 400; ++i) { v += sin(texcoord.x * float(i)) * cos(texcoord.y * float(i)); }\n"
            "busy = vec4(fract(v), 0.0, 0.0, 1.0);")
    r = EffectRenderer(ctx, _effect([_pass2d("busy", (OutputSpec(out, code),))], "busy", size=(256, 256)),
                       profile=True)
    try:
        r.build()
        r.frame(0.0)                   # warm-up: llvmpipe translates the shader on its first draw
        ctx.finish()
        t0 = clock.perf_counter()
        r.frame(0.0)
        ctx.finish()
        wall_ms = (clock.perf_counter() - t0) * 1e3
        (t,) = r.timings
        assert t.gpu_ms is not None and t.finished_ms is not None
        assert t.gpu_ms == t.finished_ms
        assert 0.6 * wall_ms <= t.gpu_ms <= wall_ms
        assert t.cpu_us / 1e3 < t.gpu_ms             # issuing is a small part of it
    finally:
        r.release()


def test_frames_without_profile_never_wait_for_the_gl(run, monkeypatch):
    r = run(_chain())
    calls = []
    monkeypatch.setattr(r.timer, "ctx", type("Spy", (), {"finish": lambda self: calls.append(1)})())
    r.frame(0.0)
    assert calls == [] and r.timings == []


def test_render_png_profile_rows_are_believable_after_the_warm_up(tmp_path):
    table = render_png(_chain(), tmp_path / "p.png", size=(8, 8), frames=1, profile=True)
    rows = table["passes"]
    assert [row["pass"] for row in rows] == ["pa", "pb", "pc", "pd"]
    for row in rows:
        assert row["gpu_ms"] is not None and 0.0 <= row["gpu_ms"] < 1000.0, row
        assert row["finished_ms"] >= row["cpu_us"] / 1e3
        assert row["query_ms"] is None or row["query_ms"] < 1000.0
    assert table["gpu_source"] in ("query", "finished")
