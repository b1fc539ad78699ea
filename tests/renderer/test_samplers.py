"""Sampler state on real OpenGL: clamp-to-border gives the border colour, a compared depth texture
read as ``sampler2DShadow`` gives the comparison's result, min/mag filters and anisotropy reach GL.

Tiny textures with known texels, sampled by a bare full-screen program over
a float target, so every expected value is exact.
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.ir import Size, TextureSpec
from codegen.samplers import sampler_state, sampler_type
from renderer.samplers import apply_sampler, border_color_of
from renderer.targets import create_texture

pytestmark = pytest.mark.gl

VERTEX = """#version 330 core
void main()
{
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}"""


def _sample(ctx, sampler: str, tex, lookups: list[str]) -> np.ndarray:
    """Draw one pixel per GLSL expression in ``lookups`` (pixel i: ``lookups[i]``), return their RGBA."""
    cases = "\n".join(f"    if (i == {k}) result = vec4({expr});" for k, expr in enumerate(lookups))
    fragment = (f"#version 330 core\nuniform {sampler} src;\nout vec4 result;\nvoid main()\n{{\n"
                f"    int i = int(gl_FragCoord.x);\n    result = vec4(-1.0);\n{cases}\n}}\n")
    prog = ctx.program(vertex_shader=VERTEX, fragment_shader=fragment)
    size = (len(lookups), 1)
    target = ctx.texture(size, 4, dtype="f4")
    fbo = ctx.framebuffer([target])
    vao = ctx.vertex_array(prog, [])
    try:
        fbo.use()
        ctx.viewport = (0, 0, *size)
        tex.use(0)
        prog["src"].value = 0
        vao.render(vertices=3)
        return np.frombuffer(target.read(), np.float32).reshape(len(lookups), 4).copy()
    finally:
        ctx.detect_framebuffer(0).use()
        for obj in (vao, fbo, target, prog):
            obj.release()


def test_clamp_to_border_reads_the_border_colour_outside_and_the_texels_inside(ctx):
    spec = TextureSpec("t", format="rgba8", size=Size(2, 2), filter="nearest", wrap="border",
                       border_color=(0.25, 0.5, 0.75, 1.0))
    tex, _ = create_texture(ctx, spec, (2, 2))
    try:
        texels = np.array([[10, 20, 30, 255], [40, 50, 60, 255], [70, 80, 90, 255], [100, 110, 120, 255]], np.uint8)
        tex.write(texels.tobytes())
        assert border_color_of(tex) == (0.25, 0.5, 0.75, 1.0)
        got = _sample(ctx, "sampler2D", tex, ["texture(src, vec2(-0.5, 0.25))", "texture(src, vec2(0.25, 1.7))",
                                              "texture(src, vec2(0.75, 0.25))", "texture(src, vec2(0.25, 0.75))"])
    finally:
        tex.release()
    assert got[0].tolist() == got[1].tolist() == [0.25, 0.5, 0.75, 1.0]
    assert np.allclose(got[2], texels[1] / 255.0) and np.allclose(got[3], texels[2] / 255.0)


def test_clamp_to_edge_repeats_the_edge_texel_where_border_would_not(ctx):
    spec = TextureSpec("t", format="rgba8", size=Size(2, 1), filter="nearest", wrap="clamp")
    tex, _ = create_texture(ctx, spec, (2, 1))
    try:
        tex.write(np.array([[0, 0, 0, 255], [255, 255, 255, 255]], np.uint8).tobytes())
        got = _sample(ctx, "sampler2D", tex, ["texture(src, vec2(1.5, 0.5))", "texture(src, vec2(-3.0, 0.5))"])
    finally:
        tex.release()
    assert got[:, 0].tolist() == [1.0, 0.0]


def test_a_compared_depth_texture_gives_one_where_the_reference_is_nearer_and_blends_between(ctx):
    spec = TextureSpec("m", kind="depth", format="depth32f", size=Size(2, 1), filter="linear", compare="lequal",
                       wrap="border", border_color=(1.0, 1.0, 1.0, 1.0))
    assert sampler_type(spec) == "sampler2DShadow"
    tex, _ = create_texture(ctx, spec, (2, 1))
    try:
        tex.write(np.array([0.25, 0.75], np.float32).tobytes())
        got = _sample(ctx, "sampler2DShadow", tex, [
            "texture(src, vec3(0.25, 0.5, 0.5))",      # left texel, depth 0.25: 0.5 <= 0.25 fails
            "texture(src, vec3(0.75, 0.5, 0.5))",      # right texel, depth 0.75: passes
            "texture(src, vec3(0.5, 0.5, 0.5))",       # half way: the two results blended (hardware PCF)
            "texture(src, vec3(0.75, 0.5, 0.8))",      # right texel, farther than it: fails
            "texture(src, vec3(-2.0, 0.5, 0.99))",     # outside: the border's depth 1.0 passes
        ])
    finally:
        tex.release()
    assert got[:, 0].tolist() == [0.0, 1.0, 0.5, 0.0, 1.0]


def test_the_compare_function_is_the_one_the_texture_names(ctx):
    spec = TextureSpec("m", kind="depth", format="depth32f", size=Size(2, 1), filter="nearest", compare="greater")
    tex, _ = create_texture(ctx, spec, (2, 1))
    try:
        tex.write(np.array([0.25, 0.75], np.float32).tobytes())
        assert tex.compare_func == ">"
        got = _sample(ctx, "sampler2DShadow", tex, ["texture(src, vec3(0.25, 0.5, 0.5))",
                                                    "texture(src, vec3(0.75, 0.5, 0.5))"])
    finally:
        tex.release()
    assert got[:, 0].tolist() == [1.0, 0.0]


def test_a_depth_texture_without_compare_is_read_as_its_depth(ctx):
    spec = TextureSpec("m", kind="depth", format="depth32f", size=Size(2, 1), filter="nearest")
    assert sampler_type(spec) == "sampler2D"
    tex, _ = create_texture(ctx, spec, (2, 1))
    try:
        tex.write(np.array([0.25, 0.75], np.float32).tobytes())
        got = _sample(ctx, "sampler2D", tex, ["texture(src, vec2(0.25, 0.5))", "texture(src, vec2(0.75, 0.5))"])
    finally:
        tex.release()
    assert got[:, 0].tolist() == [0.25, 0.75]


def test_min_and_mag_filters_and_anisotropy_reach_the_gl_texture(ctx):
    import moderngl

    spec = TextureSpec("t", format="rgba8", size=Size(8, 8), filter="nearest", min_filter="linear_mipmap_nearest",
                       mipmaps=True, anisotropy=4.0)
    tex, _ = create_texture(ctx, spec, (8, 8))
    try:
        assert tex.filter == (moderngl.LINEAR_MIPMAP_NEAREST, moderngl.NEAREST)
        if "GL_EXT_texture_filter_anisotropic" in ctx.extensions:
            assert tex.anisotropy == 4.0
        state = apply_sampler(tex, spec)
        assert state == sampler_state(spec)
        assert (state.min_filter, state.mag_filter, state.max_anisotropy) == ("linear_mipmap_nearest", "nearest", 4.0)
    finally:
        tex.release()
