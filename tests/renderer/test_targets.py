"""Render targets: depth formats, several targets, multisample resolve, aliasing, viewport-relative sizes, mipmaps."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from renderer_helpers import FRAGMENT_MRT, program, quad, rgba

from codegen.errors import RenderError
from codegen.ir import Blend, Clear, Effect, OutputSpec, Pass, RenderState, Size, TextureSpec
from codegen.memory import texture_bytes
from renderer import gl as G
from renderer.state import StateCache
from renderer.targets import (
    GpuTarget,
    Targets,
    create_texture,
    make_framebuffer,
    max_texture_size,
    plan_aliases,
    release_framebuffer,
    resolve,
)

gl_mark = pytest.mark.gl


def _internal_format(tex) -> int:
    gl = G.GL.get()
    target = G.TEXTURE_2D_MULTISAMPLE if tex.samples else G.TEXTURE_2D
    tex.use(0)
    value = ctypes.c_int()
    gl.glGetTexLevelParameteriv(target, 0, G.TEXTURE_INTERNAL_FORMAT, ctypes.byref(value))
    gl.glBindTexture(target, 0)
    return value.value


@gl_mark
@pytest.mark.parametrize("fmt, internal", [("depth16", G.DEPTH_COMPONENT16), ("depth24", G.DEPTH_COMPONENT24),
                                           ("depth32f", G.DEPTH_COMPONENT32F),
                                           ("depth24_stencil8", G.DEPTH24_STENCIL8)])
def test_depth_formats_have_their_internal_format_and_no_compare_mode(ctx, fmt, internal):
    spec = TextureSpec("d", kind="depth", format=fmt, size=Size(4, 4))
    tex, resolved = create_texture(ctx, spec, (4, 4))
    try:
        assert resolved is tex
        assert _internal_format(tex) == internal
        tex.use(0)
        mode = ctypes.c_int(-1)
        G.GL.get().glGetTexParameteriv(G.TEXTURE_2D, G.TEXTURE_COMPARE_MODE, ctypes.byref(mode))
        assert mode.value == 0    # GL_NONE: shaders read depth through a plain sampler2D
    finally:
        tex.release()


def test_plan_aliases_shares_only_disjoint_equal_keys():
    plan = plan_aliases([("a", "k", 0, 1), ("b", "k", 2, 3), ("c", "k", 1, 2), ("d", "other", 2, 2),
                         ("e", "k", 4, 4)])
    assert plan["a"] == plan["b"]              # 0..1 then 2..3
    assert plan["c"] != plan["a"]              # 1..2 touches both
    assert plan["d"] not in (plan["a"], plan["c"])
    assert plan["e"] in (plan["a"], plan["c"])


@gl_mark
def test_two_colour_targets_written_by_one_draw(ctx):
    specs = [TextureSpec(n, format="rgba8", size=Size(4, 4)) for n in ("a", "b")]
    targets = []
    for spec in specs:
        tex, res = create_texture(ctx, spec, (4, 4))
        targets.append(GpuTarget(("rgba8",), (4, 4), tex, res, False, 64, [spec.name]))
    fbo = make_framebuffer(ctx, targets, None, "mrt")
    prog = program(ctx, FRAGMENT_MRT)
    vao, buf = quad(ctx, prog)
    try:
        prog["color0"].value = (1.0, 0.0, 0.0, 1.0)
        prog["color1"].value = (0.0, 0.2, 0.0, 0.6)
        StateCache().apply(RenderState(cull="none", depth_test=False, depth_write=False), (None, None))
        fbo.use()
        vao.render()
        assert rgba(targets[0].texture).reshape(-1, 4).tolist() == [[255, 0, 0, 255]] * 16
        assert rgba(targets[1].texture).reshape(-1, 4).tolist() == [[0, 51, 0, 153]] * 16
    finally:
        for obj in (vao, buf, prog):
            obj.release()
        release_framebuffer(ctx, fbo)
        for t in targets:
            t.release()


@gl_mark
def test_multisampled_target_resolves_exactly_and_antialiases_edges(ctx):
    spec = TextureSpec("ms", format="rgba8", size=Size(4, 4), samples=4)
    tex, resolved = create_texture(ctx, spec, (4, 4))
    assert tex.samples == 4 and resolved.samples == 0
    target = GpuTarget(("rgba8",), (4, 4), tex, resolved, False, texture_bytes(spec, (4, 4)), ["ms"])
    fbo = make_framebuffer(ctx, [target], None, "ms")
    src, dst = ctx.framebuffer([tex]), ctx.framebuffer([resolved])
    prog = program(ctx)
    full, b1 = quad(ctx, prog)
    # one triangle: the diagonal from (-1,-1) to (1,1) cuts pixels in half
    tri = ctx.buffer(np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0)], dtype=np.float32).tobytes())
    half = ctx.vertex_array(prog, [(tri, "3f", "position")])
    gl = G.GL.get()
    try:
        StateCache().apply(RenderState(cull="none", depth_test=False, depth_write=False, samples=4), (None,))
        fbo.use()
        gl.clear_color(0, (0, 0, 0, 0))
        prog["color"].value = (1.0, 1.0, 1.0, 1.0)
        full.render()
        resolve(src, dst, (4, 4), depth=False, stencil=False)
        assert rgba(resolved).reshape(-1, 4).tolist() == [[255, 255, 255, 255]] * 16
        fbo.use()
        gl.clear_color(0, (0, 0, 0, 0))
        half.render()
        resolve(src, dst, (4, 4), depth=False, stencil=False)
        red = rgba(resolved)[:, :, 0]
        diagonal = [int(red[i, i]) for i in range(4)]
        assert all(0 < v < 255 for v in diagonal), diagonal      # partly covered: blended samples
        assert int(red[0, 3]) == 255 and int(red[3, 0]) == 0     # fully inside / outside
    finally:
        for obj in (half, tri, full, b1, prog):
            obj.release()
        for f in (src, dst, fbo):
            release_framebuffer(ctx, f)
        target.release()


def test_samples_over_the_driver_limit_are_refused():
    class FakeCtx:
        max_samples = 4

    with pytest.raises(RenderError, match="texture 'big' asks for 16 samples.*at most 4"):
        create_texture(FakeCtx(), TextureSpec("big", samples=16), (4, 4))


def _effect(aliasing_friendly=True):
    """Four 2D passes: a -> b -> c -> screen, each reading the one before; a and c can share memory."""
    def tex(name, **kw):
        return TextureSpec(name, format="rgba8", size=Size(scale=0.5), **kw)
    a, b, c, out = tex("a"), tex("b"), tex("c"), TextureSpec("out", format="rgba8")
    from codegen.ir import InputSpec
    clear = Clear() if aliasing_friendly else Clear(color=None)
    passes = (
        Pass("pa", kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False, clear=clear),
             outputs=(OutputSpec(a, "a = vec4(1.0);"),)),
        Pass("pb", kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False),
             inputs=(InputSpec(a),), outputs=(OutputSpec(b, "b = texture(a, texcoord);"),)),
        Pass("pc", kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False),
             inputs=(InputSpec(b),), outputs=(OutputSpec(c, "c = texture(b, texcoord);"),)),
        Pass("pd", kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False),
             inputs=(InputSpec(c),), outputs=(OutputSpec(out, "out = texture(c, texcoord);"),)),
    )
    return Effect("chain", passes=passes, textures={t.name: t for t in (a, b, c, out)}, screen="out")


@gl_mark
def test_aliasing_shares_disjoint_textures_and_reports_bytes(ctx):
    targets = Targets(ctx, _effect(), (8, 8), aliasing=True)
    plain = Targets(ctx, _effect(), (8, 8), aliasing=False)
    try:
        assert targets.target("a") is targets.target("c")
        assert targets.target("b") is not targets.target("a")
        assert targets.target("out") not in (targets.target("a"), targets.target("b"))
        report, unaliased = targets.memory_report(), plain.memory_report()
        per_texture = 4 * 4 * 4
        assert report["bytes_unaliased"] == 3 * per_texture + 8 * 8 * 4
        assert report["bytes_aliased"] == 2 * per_texture + 8 * 8 * 4
        assert unaliased["bytes_aliased"] == unaliased["bytes_unaliased"] == report["bytes_unaliased"]
        assert report["gpu_textures"] == 3 and report["textures"] == 4
    finally:
        targets.release()
        plain.release()


@gl_mark
def test_texture_whose_first_writer_does_not_clear_is_never_shared(ctx):
    targets = Targets(ctx, _effect(aliasing_friendly=False), (8, 8), aliasing=True)
    try:
        assert targets.target("a") is not targets.target("c")
    finally:
        targets.release()


@gl_mark
def test_relative_sizes_follow_a_new_viewport_and_fixed_textures_are_kept(ctx):
    effect = _effect()
    targets = Targets(ctx, effect, (8, 8))
    try:
        assert targets.target("b").size == (4, 4) and targets.target("out").size == (8, 8)
        before = targets.target("out").texture
        targets.allocate(effect, (8, 8))
        assert targets.target("out").texture is before          # same shape: same GPU texture
        targets.allocate(effect, (20, 10))
        assert targets.target("b").size == (10, 5)
        assert targets.sampled("out").size == (20, 10)
    finally:
        targets.release()


@gl_mark
def test_texture_read_but_never_written_is_an_error(ctx):
    from codegen.ir import InputSpec
    ghost = TextureSpec("ghost", origin="ghost_node")
    p = Pass("p", kind="2d", inputs=(InputSpec(ghost),),
             outputs=(OutputSpec(TextureSpec("o"), "o = texture(ghost, texcoord);"),))
    with pytest.raises(RenderError, match="texture 'ghost' is read but no pass writes it"):
        Targets(ctx, Effect("e", passes=(p,)), (4, 4))


def test_blend_output_prevents_clearing_rule_documented():
    # An output that blends keeps its target's colour: the aliasing rule treats it as not clearing.
    o = OutputSpec(TextureSpec("t"), "t = vec4(1.0);", blend=Blend())
    assert o.blend is not None


@gl_mark
def test_mipmapped_target_has_its_levels_built_after_the_pass_writes_it(ctx):
    from renderer.effect_renderer import EffectRenderer

    # Red is a per-block value plus or minus 20 in a checker, so each 2x2 block averages to its
    # block value exactly: level 1 holds the four block values, level 2 their mean.
    code = ("ivec2 p = ivec2(texcoord * 4.0);\n"
            "float block = float(40 + 40 * (p.x / 2 + 2 * (p.y / 2)));\n"
            "float checker = (p.x + p.y) % 2 == 0 ? 20.0 : -20.0;\n"
            "m = vec4((block + checker) / 255.0, 0.0, 0.0, 1.0);")
    spec = TextureSpec("m", format="rgba8", size=Size(4, 4), filter="nearest", mipmaps=True)
    p = Pass("fill", kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False),
             outputs=(OutputSpec(spec, code),))
    r = EffectRenderer(ctx, Effect("mips", passes=(p,), screen="m", size=(4, 4)))
    try:
        r.build()
        r.frame(0.0)
        tex = r.texture("m")
        level0 = np.frombuffer(tex.read(level=0), dtype=np.uint8).reshape(4, 4, 4)
        assert level0[0, :, 0].tolist() == [60, 20, 100, 60]          # the pass wrote the pattern
        level1 = np.frombuffer(tex.read(level=1), dtype=np.uint8).reshape(2, 2, 4)
        level2 = np.frombuffer(tex.read(level=2), dtype=np.uint8).reshape(1, 1, 4)
        # rows from the bottom, as OpenGL stores them: blocks (0,0), (1,0), then (0,1), (1,1)
        np.testing.assert_allclose(level1[..., 0].ravel(), [40, 80, 120, 160], atol=1)
        np.testing.assert_allclose(level2[0, 0, 0], 100, atol=1)
    finally:
        r.release()


@gl_mark
def test_the_largest_texture_side_is_the_smallest_of_the_gl_limits(ctx):
    info = ctx.info
    expected = min(info["GL_MAX_TEXTURE_SIZE"], info["GL_MAX_RENDERBUFFER_SIZE"], *info["GL_MAX_VIEWPORT_DIMS"])
    assert max_texture_size(ctx) == expected >= 1024   # OpenGL 3.3 promises at least 1024


@gl_mark
def test_a_texture_over_the_gl_limit_is_refused_before_anything_is_allocated(ctx, monkeypatch):
    limit = max_texture_size(ctx)
    small = TextureSpec("small", size=Size(4, 4))
    huge = TextureSpec("huge", size=Size(limit + 1, 4), origin="huge_node")
    passes = (Pass("p1", kind="2d", outputs=(OutputSpec(small, "small = vec4(1.0);"),)),
              Pass("p2", kind="2d", outputs=(OutputSpec(huge, "huge = vec4(1.0);"),)))
    made = []
    monkeypatch.setattr("renderer.targets.create_texture", lambda *args, **kw: made.append(args) or None)
    with pytest.raises(RenderError) as info:
        Targets(ctx, Effect("e", passes=passes, textures={"small": small, "huge": huge}), (4, 4))
    assert info.value.message == (f"texture 'huge' is {limit + 1}x4 pixels; this OpenGL allows at most {limit} "
                                  f"pixels a side (GL_MAX_TEXTURE_SIZE, GL_MAX_RENDERBUFFER_SIZE, GL_MAX_VIEWPORT_DIMS)")
    assert info.value.diagnostics[0].node == "huge_node"
    assert made == []       # not even the small texture: nothing is half allocated


@gl_mark
def test_create_texture_refuses_a_size_over_the_gl_limit(ctx):
    limit = max_texture_size(ctx)
    with pytest.raises(RenderError, match=f"texture 'wide' is 4x{limit * 2} pixels; this OpenGL allows at most"):
        create_texture(ctx, TextureSpec("wide"), (4, limit * 2))


@gl_mark
def test_a_mipmapped_target_follows_every_frame_and_keeps_its_nearest_filter(ctx):
    import moderngl

    from renderer.effect_renderer import EffectRenderer

    spec = TextureSpec("m", format="rgba8", size=Size(4, 4), filter="nearest", mipmaps=True)
    p = Pass("fill", kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False),
             outputs=(OutputSpec(spec, "m = vec4(time * 0.25, 0.0, 0.0, 1.0);"),))
    r = EffectRenderer(ctx, Effect("mips", passes=(p,), screen="m", size=(4, 4)))
    try:
        r.build()
        seen = []
        for t in (0.0, 1.0, 2.0):
            r.frame(t)
            tex = r.texture("m")
            base = np.frombuffer(tex.read(level=0), dtype=np.uint8).reshape(4, 4, 4)
            top = np.frombuffer(tex.read(level=2), dtype=np.uint8).reshape(1, 1, 4)
            seen.append((int(base[0, 0, 0]), int(top[0, 0, 0])))
        assert seen == [(0, 0), (64, 64), (128, 128)]           # each frame reaches level 0 and the mip chain
        assert tex.filter == (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
    finally:
        r.release()
