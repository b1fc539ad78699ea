"""EffectRenderer (renderer.effect_renderer): images, resize, aliasing, incremental update, the build
log, profiling, threads, framebuffer binding after release and given sources."""

from __future__ import annotations

import dataclasses

import moderngl
import numpy as np
import pytest
from effect_builders import chain, make_effect, pass2d, plane_pass, tex
from PIL import Image

from codegen.errors import CodegenError, RenderError, ShaderCompileError
from codegen.ir import (
    CameraSpec,
    InputSpec,
    OutputSpec,
    Pass,
    Size,
    TextureSpec,
)
from renderer.effect_renderer import EffectRenderer

pytestmark = pytest.mark.gl


def test_image_texture_is_loaded_not_rendered(run, tmp_path):
    img = Image.new("RGBA", (4, 4), (0, 0, 0, 255))
    img.putpixel((0, 0), (255, 0, 0, 255))         # top-left red
    img.save(tmp_path / "pic.png")
    pic = TextureSpec("pic", image=str(tmp_path / "pic.png"), filter="nearest", origin="pic_node")
    out = tex("copy")
    p = pass2d("copy", (OutputSpec(out, "copy = texture(pic, texcoord);"),), inputs=(InputSpec(pic),))
    r = run(make_effect([p], "copy"))
    r.frame(0.0)
    got = r.read()
    assert got[0, 0].tolist() == [255, 0, 0, 255]
    assert got[3, 3].tolist() == [0, 0, 0, 255]
    assert r.memory_report()["bytes_images"] == 64


def test_missing_image_names_the_node_and_file(ctx, tmp_path):
    pic = TextureSpec("pic", image=str(tmp_path / "gone.png"), origin="pic_node")
    p = pass2d("copy", (OutputSpec(tex("copy"), "copy = texture(pic, texcoord);"),), inputs=(InputSpec(pic),))
    r = EffectRenderer(ctx, make_effect([p], "copy"))
    with pytest.raises(RenderError, match="image node 'pic_node'.*gone.png' does not exist") as info:
        r.build()
    assert info.value.diagnostics[0].node == "pic_node"
    r.release()


def test_3d_pass_without_scene_is_an_error_naming_the_pass(ctx):
    p = Pass("lost", kind="3d", camera=CameraSpec("c"), outputs=(OutputSpec(tex("o"), "o = vec4(1.0);"),),
             origin="lost_node")
    r = EffectRenderer(ctx, make_effect([p], "o"))
    with pytest.raises(CodegenError, match="3D pass 'lost' has no scene") as info:
        r.build()
    assert info.value.diagnostics[0].node == "lost_node"
    r.release()


def test_relative_texture_follows_resize(run):
    out = TextureSpec("full", format="rgba8", size=Size(scale=0.5))
    r = run(make_effect([pass2d("half", (OutputSpec(out, "full = vec4(1.0);"),))], "full", size=(8, 6)))
    r.frame(0.0)
    assert r.read().shape == (3, 4, 4)
    r.resize((20, 10))
    r.frame(0.0)
    assert r.read().shape == (5, 10, 4)
    assert r.read().reshape(-1, 4).tolist() == [[255, 255, 255, 255]] * 50


def test_aliasing_gives_the_same_image_with_fewer_bytes(run):
    shared = run(chain(), aliasing=True)
    apart = run(chain(), aliasing=False)
    for _ in range(2):                  # a second frame sees the aliased texture's old content
        shared.frame(0.0)
        apart.frame(0.0)
    np.testing.assert_array_equal(shared.read(), apart.read())
    a, b = shared.memory_report(), apart.memory_report()
    assert a["bytes_unaliased"] == b["bytes_unaliased"] == 4 * 8 * 8 * 4
    assert a["bytes_aliased"] == 3 * 8 * 8 * 4 < b["bytes_aliased"]


def test_update_recompiles_only_the_changed_pass(run):
    effect = chain()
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
    effect = chain()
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
    r = EffectRenderer(ctx, chain())
    lines = []
    r.build(lines.append)
    r.release()
    pa = [line.split(": ", 1)[1] for line in lines if line.startswith("pass 'pa'")]
    assert pa == ["processing definitions ... OK", "compiling vertex shader ... OK",
                  "compiling fragment shader ... OK", "linking program ... OK", "processing uniforms ... OK",
                  "initializing framebuffer ... OK"]
    assert any(line.startswith("allocating textures ... OK (4 textures in 3") for line in lines)


def test_profile_times_every_pass(run):
    r = run(chain(), profile=True)
    r.frame(0.0)
    assert [t.name for t in r.timings] == ["pa", "pb", "pc", "pd"]
    assert all(t.cpu_us > 0 for t in r.timings)
    assert all(t.gpu_ms is None or t.gpu_ms >= 0 for t in r.timings)
    quiet = run(chain())
    quiet.frame(0.0)
    assert quiet.timings == []


def test_frame_from_another_thread_is_refused(run):
    import threading

    r = run(chain())
    errors = []
    thread = threading.Thread(target=lambda: errors.append(pytest.raises(RenderError, r.frame)))
    thread.start()
    thread.join()
    assert "belongs to thread" in str(errors[0].value)


# ---------------------------------------------------------------- framebuffer binding after release

def _framebuffer_binding() -> int:
    import ctypes

    from renderer import gl as G

    value = ctypes.c_int(-1)
    G.GL.get().glGetIntegerv(0x8CA6, ctypes.byref(value))   # GL_FRAMEBUFFER_BINDING
    return value.value


def _msaa_effect(size=8):
    """A multisampled 3D pass (colour and depth resolved) and a 2D pass reading the colour."""
    ms = tex("ms", size=Size(size, size), samples=4)
    depth = TextureSpec("ms_depth", kind="depth", format="depth24", size=Size(size, size), samples=4)
    p = dataclasses.replace(plane_pass("plane", ms, "ms = vec4(1.0, 0.5, 0.0, 1.0);", samples=4), depth=depth)
    out = tex("copy", size=Size(size, size))
    copy = pass2d("copy", (OutputSpec(out, "copy = texture(ms, texcoord);"),), inputs=(InputSpec(ms),))
    return make_effect([p, copy], "copy", size=(size, size))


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
    first = EffectRenderer(ctx, chain())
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
    r = EffectRenderer(ctx, chain())
    r.build()
    r.frame(0.0)
    own.release()
    r.release()
    assert _framebuffer_binding() == 0
    assert not isinstance(ctx.fbo.mglo, moderngl.InvalidObject)


# ---------------------------------------------------------------- given sources

def test_build_with_given_sources_generates_nothing(ctx, monkeypatch):
    import renderer.effect_renderer as effect_renderer_module
    from codegen.glsl import generate_pass

    effect = chain()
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

    monkeypatch.setattr(effect_renderer_module, "generate_pass", refuse)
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
        monkeypatch.setattr(effect_renderer_module, "generate_pass", generate_pass)
        new_sources = sources[:2] + [generate_pass(changed, effect.glsl, effect.name)] + sources[3:]
        monkeypatch.setattr(effect_renderer_module, "generate_pass", refuse)
        assert r.update(edited, sources=new_sources) == ["pc"]
        r.frame(0.0)
        assert r.read()[0, 0, 3] == 192
    finally:
        r.release()


def test_sources_that_do_not_match_the_passes_are_refused_naming_the_pass(ctx):
    from codegen.glsl import generate_pass

    effect = chain()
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
    out = tex("busy", size=Size(scale=1.0))
    code = ("float v = 0.0;\n"
            "for (int i = 0; i < 400; ++i) { v += sin(texcoord.x * float(i)) * cos(texcoord.y * float(i)); }\n"
            "busy = vec4(fract(v), 0.0, 0.0, 1.0);")
    r = EffectRenderer(ctx, make_effect([pass2d("busy", (OutputSpec(out, code),))], "busy", size=(256, 256)),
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
    r = run(chain())
    calls = []
    monkeypatch.setattr(r.timer, "ctx", type("Spy", (), {"finish": lambda self: calls.append(1)})())
    r.frame(0.0)
    assert calls == [] and r.timings == []
