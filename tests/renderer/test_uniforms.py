"""Uniform binding (renderer.uniforms): static values as bytes, built-ins, values from camera and
light nodes, and the errors of a uniform fed by something that is not a camera or light."""

from __future__ import annotations

import numpy as np
import pytest
from effect_builders import make_effect, pass2d, tex

from codegen.errors import RenderError
from codegen.ir import (
    CameraSpec,
    OutputSpec,
    Size,
    TextureSpec,
    UniformSource,
    UniformSpec,
)
from renderer.effect_renderer import EffectRenderer
from renderer.uniforms import static_uniform_bytes

pytestmark = pytest.mark.gl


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


def test_2d_pass_writes_static_uniform_and_builtins_exactly(run):
    out = tex("result")
    code = "result = vec4(tint.rgb, resolution.x / 255.0 + tex_offset_hor.x * 0.0 + tex_offset_vert.y * 0.0);"
    p = pass2d("fill", (OutputSpec(out, code),),
                uniforms=(UniformSpec("tint", "vec4", value=(0.2, 0.4, 0.6, 1.0)),))
    r = run(make_effect([p], "result"))
    r.frame(0.0)
    img = r.read()
    assert img.shape == (4, 4, 4) and img.dtype == np.uint8
    assert img.reshape(-1, 4).tolist() == [[51, 102, 153, 4]] * 16


def test_texcoord_and_texel_offsets_address_every_pixel(run):
    out = tex("uv", size=Size(4, 2))
    code = "uv = vec4(texcoord / (tex_offset_hor.x * 4.0 * vec2(1.0, tex_offset_vert.y * 2.0)), 0.0, 1.0);"
    r = run(make_effect([pass2d("uvs", (OutputSpec(out, code),))], "uv", size=(4, 2)))
    r.frame(0.0)
    f = r.read_float()
    assert f.shape == (2, 4, 4)
    # pixel centres: u = (x + 0.5) / 4, v = (y + 0.5) / 2 with y counted from the bottom; row 0 is the top
    np.testing.assert_allclose(f[0, :, 0], [0.125, 0.375, 0.625, 0.875], atol=1 / 255)
    np.testing.assert_allclose(f[:, 0, 1], [0.75, 0.25], atol=1 / 255)


def test_resize_rewrites_resolution(run):
    out = TextureSpec("res", format="rgba32f", size=Size(scale=1.0))
    r = run(make_effect([pass2d("res", (OutputSpec(out, "res = vec4(resolution, tex_offset_hor.x, 1.0);"),))],
                    "res", size=(4, 2)))
    r.frame(0.0)
    assert r.read_float()[0, 0, :3].tolist() == [4.0, 2.0, 0.25]
    r.resize((8, 5))
    r.frame(0.0)
    assert r.read_float()[0, 0, :3].tolist() == [8.0, 5.0, 0.125]


def test_uniform_value_from_a_camera_node(run):
    cam = CameraSpec("top", mode="static", position=(0, 0, 5), target=(0, 0, 0))
    u = UniformSpec("cam_view", "mat4", source=UniformSource("top", "view"))
    pos = UniformSpec("cam_pos", "vec3", source=UniformSource("top", "position"))
    out = tex("v", fmt="rgba32f")
    p = pass2d("peek", (OutputSpec(out, "v = vec4(cam_view[3].z, cam_pos.z, 0.0, 1.0);"),), uniforms=(u, pos))
    r = run(make_effect([p], "v", cameras={"top": cam}))
    r.frame(0.0)
    f = r.read_float()
    np.testing.assert_allclose(f[0, 0, :2], [-5.0, 5.0], atol=1e-5)


def test_uniform_values_from_a_light_node_with_the_direction_normalised(run):
    from codegen.ir import LightSpec

    lamp = LightSpec("lamp", kind="spot", position=(1.0, 2.0, 3.0), direction=(0.0, 0.0, -4.0))
    pos = UniformSpec("lamp_pos", "vec3", source=UniformSource("lamp", "position"))
    dirn = UniformSpec("lamp_dir", "vec3", source=UniformSource("lamp", "direction"))
    out = tex("v", fmt="rgba32f")
    p = pass2d("peek", (OutputSpec(out, "v = vec4(lamp_pos.xy, lamp_pos.z + lamp_dir.z * 10.0, lamp_dir.x);"),),
                uniforms=(pos, dirn))
    r = run(make_effect([p], "v", lights={"lamp": lamp}))
    for _ in range(2):     # the values are written once, and stay on the next frame
        r.frame(0.0)
        np.testing.assert_allclose(r.read_float()[0, 0], [1.0, 2.0, -7.0, 0.0], atol=1e-6)


def test_uniform_source_that_is_not_a_camera_or_light_is_an_error(ctx):
    u = UniformSpec("m", "mat4", source=UniformSource("nobody", "view"), origin="m_node")
    p = pass2d("peek", (OutputSpec(tex("v"), "v = m[0];"),), uniforms=(u,))
    r = EffectRenderer(ctx, make_effect([p], "v"))
    with pytest.raises(RenderError, match="'nobody' is not a camera or light") as info:
        r.build()
    assert info.value.diagnostics[0].node == "m_node"
    r.release()
