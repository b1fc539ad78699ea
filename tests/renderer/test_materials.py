"""MaterialBlock bytes, texture flag bits, layer blending, image loading and upload."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from PIL import Image

from renderer.errors import RenderError
from renderer.materials import (
    FLAG_BITS,
    MATERIAL_SIZE,
    TEXTURE_KINDS,
    GpuMaterial,
    Material,
    TextureLayer,
    blend_layers,
    load_image,
    pack_material,
    upload_texture,
)


def test_material_block_bytes_at_std140_offsets():
    m = Material(ambient=(0.1, 0.2, 0.3), alpha=0.5, diffuse=(0.4, 0.5, 0.6), shininess=20.0,
                 specular=(0.7, 0.8, 0.9), shininess_strength=2.0, emissive=(1.0, 0.0, 0.25), user_flags=5)
    data = pack_material(m)
    assert len(data) == MATERIAL_SIZE == 64
    assert struct.unpack_from("<3ff", data, 0) == pytest.approx((0.1, 0.2, 0.3, 0.5))
    assert struct.unpack_from("<3ff", data, 16) == pytest.approx((0.4, 0.5, 0.6, 20.0))
    assert struct.unpack_from("<3ff", data, 32) == pytest.approx((0.7, 0.8, 0.9, 2.0))
    assert struct.unpack_from("<3f", data, 48) == pytest.approx((1.0, 0.0, 0.25))
    assert struct.unpack_from("<I", data, 60)[0] == 5


def test_texture_flag_bits_24_to_31_in_kind_order():
    assert TEXTURE_KINDS == ("diffuse", "ambient", "specular", "emissive", "shininess", "alpha", "normal", "height")
    assert [FLAG_BITS[k].bit_length() - 1 for k in TEXTURE_KINDS] == list(range(24, 32))
    px = np.zeros((1, 1, 4), np.uint8)
    m = Material(user_flags=0x00FF_FFFF | 0x0100_0000,   # a stray texture bit in the user flags is dropped
                 textures={"diffuse": [TextureLayer(pixels=px)], "normal": [TextureLayer(pixels=px)]})
    assert m.flags == 0x00FF_FFFF | (1 << 24) | (1 << 30)
    assert struct.unpack_from("<I", pack_material(m), 60)[0] == m.flags


def _px(value):
    return np.full((2, 2, 4), value, np.uint8)


@pytest.mark.parametrize("op", ["multiply", "add", "subtract", "smooth_add", "signed_add", "replace"])
def test_layers_blend_once_with_operation_and_factor(op):
    base = TextureLayer(pixels=_px(130), factor=1.0)
    top = TextureLayer(pixels=_px(255), op=op, factor=0.4)
    out = blend_layers([base, top])
    a, b = 130 / 255, 0.4
    value = {"multiply": a * b, "add": a + b, "subtract": a - b, "smooth_add": a + b - a * b,
             "signed_add": a + b - 0.5, "replace": b}[op]
    assert out.dtype == np.uint8 and out.shape == (2, 2, 4)
    assert int(out[0, 0, 0]) == int(min(max(value, 0.0), 1.0) * 255 + 0.5)


def test_first_layer_is_scaled_by_its_factor_and_later_layers_resized():
    base = TextureLayer(pixels=_px(200), factor=0.5)
    top = TextureLayer(pixels=np.full((4, 4, 4), 255, np.uint8), op="multiply", factor=1.0)
    out = blend_layers([base, top])
    assert out.shape == (2, 2, 4)
    assert int(out[0, 0, 0]) == 100


def test_unknown_layer_operation_names_it():
    with pytest.raises(RenderError, match="'overlay' is unknown"):
        blend_layers([TextureLayer(pixels=_px(1)), TextureLayer(pixels=_px(1), op="overlay")])


def test_load_image_missing_and_unreadable_files_are_named(tmp_path):
    with pytest.raises(RenderError, match="nope.png' does not exist"):
        load_image(tmp_path / "nope.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(RenderError, match="bad.png' cannot be read"):
        load_image(bad)


def test_load_image_is_rgba_top_row_first(tmp_path):
    img = Image.new("RGB", (2, 2), (0, 0, 0))
    img.putpixel((0, 0), (255, 0, 0))
    img.save(tmp_path / "t.png")
    px = load_image(tmp_path / "t.png")
    assert px.shape == (2, 2, 4)
    assert px[0, 0].tolist() == [255, 0, 0, 255]


@pytest.mark.gl
def test_upload_flips_rows_for_opengl_and_builds_mipmaps(ctx):
    px = np.zeros((4, 4, 4), np.uint8)
    px[0] = (255, 0, 0, 255)       # top row red
    tex = upload_texture(ctx, px, mipmaps=True)
    try:
        data = np.frombuffer(tex.read(), np.uint8).reshape(4, 4, 4)
        assert data[3, 0].tolist() == [255, 0, 0, 255]     # OpenGL's last row is the image's top
        assert data[0, 0].tolist() == [0, 0, 0, 0]
        level2 = np.frombuffer(tex.read(level=2), np.uint8)
        assert level2.size == 4                            # 1x1 level exists
        assert level2[0] == pytest.approx(64, abs=1)       # a quarter of the texels were red
    finally:
        tex.release()


@pytest.mark.gl
def test_gpu_material_shares_one_upload_per_image(ctx):
    px = _px(10)
    layer = TextureLayer(pixels=px)
    cache = {}
    a = GpuMaterial(ctx, Material(textures={"diffuse": [layer]}), cache)
    b = GpuMaterial(ctx, Material(diffuse=(1, 0, 0), textures={"diffuse": [layer]}), cache)
    try:
        assert a.textures["diffuse"] is b.textures["diffuse"]
        assert len(cache) == 1
        assert a.buffer.read() == pack_material(a.material)
    finally:
        a.release()
        b.release()
        for tex in cache.values():
            tex.release()


def _tex_parameter(tex, pname: int, level: bool = False) -> int:
    import ctypes

    from renderer import gl as G

    gl = G.GL.get()
    tex.use(0)
    value = ctypes.c_int(-1)
    if level:
        gl.glGetTexLevelParameteriv(G.TEXTURE_2D, 0, pname, ctypes.byref(value))
    else:
        gl.glGetTexParameteriv(G.TEXTURE_2D, pname, ctypes.byref(value))
    gl.glBindTexture(G.TEXTURE_2D, 0)
    return value.value


@pytest.mark.gl
def test_upload_texture_sets_mirrored_repeat_and_srgb_storage(ctx):
    import moderngl

    from renderer import gl as G

    pixels = np.zeros((2, 2, 4), np.uint8)
    tex = upload_texture(ctx, pixels, mipmaps=False, filter="nearest", wrap="mirror", srgb=True)
    try:
        assert _tex_parameter(tex, G.TEXTURE_WRAP_S) == G.MIRRORED_REPEAT
        assert _tex_parameter(tex, G.TEXTURE_WRAP_T) == G.MIRRORED_REPEAT
        assert _tex_parameter(tex, G.TEXTURE_INTERNAL_FORMAT, level=True) == G.SRGB8_ALPHA8
        assert tex.filter == (moderngl.NEAREST, moderngl.NEAREST)
    finally:
        tex.release()
    tex = upload_texture(ctx, pixels, mipmaps=True, filter="nearest", wrap="clamp")
    try:
        assert tex.filter == (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
        assert (tex.repeat_x, tex.repeat_y) == (False, False)
    finally:
        tex.release()
