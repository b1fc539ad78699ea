"""The render-state cache on 4x4 framebuffers: exact bytes for culling, depth, blending, masks, stencil, scissor."""

from __future__ import annotations

import numpy as np
import pytest
from renderer_helpers import FRAGMENT_MRT, program, quad, rgba

from codegen.errors import RenderError
from codegen.ir import Blend, Clear, RenderState, Size, Stencil, TextureSpec
from renderer import gl as G
from renderer.state import StateCache
from renderer.targets import GpuTarget, create_texture, make_framebuffer, release_framebuffer

pytestmark = pytest.mark.gl

RED = (1.0, 0.0, 0.0, 1.0)
GREEN = (0.0, 1.0, 0.0, 1.0)


def _target(ctx, fmt="rgba8", size=(4, 4), samples=0):
    spec = TextureSpec("t", kind="depth" if "depth" in fmt else "color", format=fmt, size=Size(*size),
                       samples=samples, filter="nearest")
    tex, res = create_texture(ctx, spec, size)
    return GpuTarget((fmt,), size, tex, res, spec.has_stencil, 0, ["t"])


@pytest.fixture()
def setup(ctx):

    def make(fmt_depth=None, colors=1, masks=None, scissor=None, depth_mask=True):
        targets = [_target(ctx) for _ in range(colors)]
        depth = _target(ctx, fmt_depth) if fmt_depth else None
        fbo = make_framebuffer(ctx, targets, depth, "test", color_masks=masks, depth_mask=depth_mask,
                               scissor=scissor)
        fbos.append(fbo)
        objects.extend([*targets, *([depth] if depth else [])])
        return fbo, targets, depth

    fbos, objects = [], []
    yield make
    for fbo in fbos:
        release_framebuffer(ctx, fbo)
    for obj in objects:
        obj.release()


def _clear(fbo, color=(0, 0, 0, 0), depth=1.0):
    gl = G.GL.get()
    fbo.use()
    for i in range(len(fbo.color_attachments)):
        gl.clear_color(i, color)
    if fbo.depth_attachment is not None:
        gl.glDepthMask(1)
        gl.clear_depth(depth)


def test_cull_back_drops_clockwise_faces_and_front_drops_counter_clockwise(ctx, setup):
    fbo, (t,), _ = setup()
    prog = program(ctx)
    prog["color"].value = RED
    ccw, b1 = quad(ctx, prog)
    cw, b2 = quad(ctx, prog, clockwise=True)
    cache = StateCache()
    expected = {"back": (255, 0), "front": (0, 255), "none": (255, 255)}
    for cull, (ccw_value, cw_value) in expected.items():
        cache.apply(RenderState(cull=cull, depth_test=False, depth_write=False))
        _clear(fbo)
        ccw.render()
        assert rgba(t.texture)[:, :, 0].tolist() == [[ccw_value] * 4] * 4, cull
        _clear(fbo)
        cw.render()
        assert rgba(t.texture)[:, :, 0].tolist() == [[cw_value] * 4] * 4, cull
    for obj in (ccw, cw, b1, b2, prog):
        obj.release()


def test_depth_test_function_and_write_mask(ctx, setup):
    fbo, (t,), _ = setup("depth24")
    prog = program(ctx)
    near, b1 = quad(ctx, prog, z=-0.5)
    far, b2 = quad(ctx, prog, z=0.5)
    cache = StateCache()
    cache.apply(RenderState(cull="none", depth_func="less"))
    _clear(fbo)
    prog["color"].value = GREEN
    near.render()
    prog["color"].value = RED
    far.render()                      # behind: rejected
    assert rgba(t.texture)[0, 0].tolist() == [0, 255, 0, 255]
    cache.apply(RenderState(cull="none", depth_func="greater"))
    far.render()                      # now the farther one passes
    assert rgba(t.texture)[0, 0].tolist() == [255, 0, 0, 255]
    # with depth writes off, a near draw leaves the depth buffer as it was
    fbo_ro, (t2,), d2 = setup("depth24", depth_mask=False)
    cache.apply(RenderState(cull="none", depth_func="less", depth_write=False))
    _clear(fbo_ro)
    fbo_ro.use()
    prog["color"].value = GREEN
    near.render()
    prog["color"].value = RED
    far.render()
    assert rgba(t2.texture)[0, 0].tolist() == [255, 0, 0, 255]
    depth = np.frombuffer(d2.texture.read(), dtype=np.float32)
    assert np.all(depth == 1.0)
    for obj in (near, far, b1, b2, prog):
        obj.release()


def test_depth_write_without_test_still_writes(ctx, setup):
    fbo, (t,), d = setup("depth32f")
    prog = program(ctx)
    vao, buf = quad(ctx, prog, z=0.0)
    StateCache().apply(RenderState(cull="none", depth_test=False, depth_write=True))
    _clear(fbo)
    prog["color"].value = RED
    vao.render()
    depth = np.frombuffer(d.texture.read(), dtype=np.float32)
    np.testing.assert_allclose(depth, 0.5)
    for obj in (vao, buf, prog):
        obj.release()


@pytest.mark.parametrize("blend, dst, src, expected", [
    (Blend("one", "one", "add"), (0.2, 0.2, 0.2, 0.2), (0.4, 0.4, 0.4, 0.4), [153, 153, 153, 153]),
    (Blend("src_alpha", "one_minus_src_alpha", "add"), (0.0, 0.0, 0.0, 1.0), (1.0, 1.0, 1.0, 0.4),
     [102, 102, 102, 194]),       # alpha: 0.4 * 0.4 + 1.0 * 0.6
    (Blend("one", "one", "reverse_subtract"), (0.6, 0.6, 0.6, 0.6), (0.2, 0.2, 0.2, 0.2), [102, 102, 102, 102]),
    (Blend("one", "one", "max"), (0.6, 0.2, 0.6, 0.2), (0.2, 0.4, 0.2, 0.4), [153, 102, 153, 102]),
])
def test_blending_exact_bytes(ctx, setup, blend, dst, src, expected):
    fbo, (t,), _ = setup()
    prog = program(ctx)
    vao, buf = quad(ctx, prog)
    StateCache().apply(RenderState(cull="none", depth_test=False, depth_write=False), (blend,))
    _clear(fbo, dst)
    prog["color"].value = src
    vao.render()
    assert rgba(t.texture).reshape(-1, 4).tolist() == [expected] * 16
    for obj in (vao, buf, prog):
        obj.release()


def test_several_targets_with_their_own_colour_masks_and_blends(ctx, setup):
    fbo, (a, b), _ = setup(colors=2, masks=[(True, False, True, False), (True, True, True, True)])
    prog = program(ctx, FRAGMENT_MRT)
    vao, buf = quad(ctx, prog)
    prog["color0"].value = (1.0, 1.0, 1.0, 1.0)
    prog["color1"].value = (0.4, 0.4, 0.4, 0.4)
    # only the second attachment blends (additively onto its clear colour)
    StateCache().apply(RenderState(cull="none", depth_test=False, depth_write=False),
                       (None, Blend("one", "one", "add")))
    fbo.use()
    gl = G.GL.get()
    gl.glColorMaski(0, 1, 1, 1, 1)
    gl.clear_color(0, (0, 0, 0, 0))
    gl.clear_color(1, (0.2, 0.2, 0.2, 0.2))
    fbo.use()                 # the framebuffer puts its own masks back
    vao.render()
    assert rgba(a.texture).reshape(-1, 4).tolist() == [[255, 0, 255, 0]] * 16
    assert rgba(b.texture).reshape(-1, 4).tolist() == [[153, 153, 153, 153]] * 16
    for obj in (vao, buf, prog):
        obj.release()


def test_stencil_marks_then_masks_a_region(ctx, setup):
    fbo, (t,), d = setup("depth24_stencil8", masks=[(True, True, True, True)])
    prog = program(ctx)
    left, b1 = quad(ctx, prog, rect=(-1.0, -1.0, 0.0, 1.0))
    full, b2 = quad(ctx, prog)
    cache = StateCache()
    gl = G.GL.get()
    _clear(fbo)
    cache.stencil_write_mask(0xFF)
    gl.clear_stencil(0)
    # pass 1: write 1 into the stencil where the left half is drawn
    cache.apply(RenderState(cull="none", depth_test=False, depth_write=False,
                            stencil=Stencil(func="always", ref=1, depth_pass="replace")))
    prog["color"].value = (0.0, 0.0, 1.0, 1.0)
    left.render()
    # pass 2: draw red only where the stencil holds 1
    cache.apply(RenderState(cull="none", depth_test=False, depth_write=False,
                            stencil=Stencil(func="equal", ref=1, write_mask=0)))
    _clear(fbo)
    prog["color"].value = RED
    full.render()
    rows = rgba(t.texture)
    assert rows[:, :2].reshape(-1, 4).tolist() == [[255, 0, 0, 255]] * 8
    assert rows[:, 2:].reshape(-1, 4).tolist() == [[0, 0, 0, 0]] * 8
    for obj in (left, full, b1, b2, prog):
        obj.release()


def test_scissor_limits_drawing_and_clearing(ctx, setup):
    fbo, (t,), _ = setup(scissor=(1, 1, 2, 2))
    prog = program(ctx)
    vao, buf = quad(ctx, prog)
    StateCache().apply(RenderState(cull="none", depth_test=False, depth_write=False))
    fbo.use()
    G.GL.get().clear_color(0, (0.0, 0.0, 1.0, 1.0))   # only the scissor box is cleared
    prog["color"].value = RED
    vao.render()
    rows = rgba(t.texture)[:, :, :3].tolist()
    inside, outside = [255, 0, 0], [0, 0, 0]
    for y in range(4):
        for x in range(4):
            assert rows[y][x] == (inside if 1 <= x <= 2 and 1 <= y <= 2 else outside), (x, y)
    for obj in (vao, buf, prog):
        obj.release()


def test_cache_issues_only_the_calls_that_differ(ctx):
    cache = StateCache()
    a = RenderState(cull="back", depth_test=True, depth_func="less")
    cache.apply(a, (None,))
    first = cache.calls
    assert first >= 5            # cull enable + face, depth enable + func, stencil, multisample, blend
    cache.apply(a, (None,))
    assert cache.calls == first  # nothing changed: no GL call at all
    cache.apply(RenderState(cull="front", depth_test=True, depth_func="less"), (None,))
    assert cache.calls == first + 1   # only glCullFace
    gl = G.GL.get()
    assert gl.get_int(G.CULL_FACE_MODE) == G.FRONT
    cache.apply(RenderState(cull="none", depth_test=False, depth_write=False), (Blend("one", "one"),))
    assert not gl.is_enabled(G.CULL_FACE)
    assert not gl.is_enabled(G.DEPTH_TEST)
    assert gl.is_enabled(G.BLEND, 0)
    assert gl.get_int(G.BLEND_SRC_RGB) == 1 and gl.get_int(G.BLEND_DST_RGB) == 1
    cache.invalidate()
    before = cache.calls
    cache.apply(a, (None,))
    assert cache.calls - before >= 5


def test_unknown_state_names_are_errors_naming_the_pass(ctx):
    cache = StateCache()
    with pytest.raises(RenderError, match="pass 'p': cull 'sideways'"):
        cache.apply(RenderState(cull="sideways"), (), "p")
    with pytest.raises(RenderError, match="depth function 'sometimes'"):
        cache.apply(RenderState(cull="none", depth_func="sometimes"), (), "p")
    with pytest.raises(RenderError, match="blend setting 'two'"):
        cache.apply(RenderState(cull="none"), (Blend("two", "one"),), "p")
    cache.reset_defaults()


def test_clear_default_rule_is_plain_data():
    # documents the IR defaults a pass's clear rules start from (renderer.pass_runtime)
    assert Clear().color == (0.0, 0.0, 0.0, 1.0) and Clear().depth == 1.0 and Clear().stencil == 0
