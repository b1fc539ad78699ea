"""Data textures: seeded noise, SSAO kernels and .npy arrays, made without an image file or a pass.

The texel values are checked where they are made (reproducible from the
seed, in the stated range, exact in their format) and again after a real
render: a 2D pass copies the data texture into a float target with
texelFetch, and what is read back must equal the texels made, bit for bit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from codegen.data_textures import DataTextureError, noise, ssao_kernel, texels
from codegen.ir import DataSource, Size, TextureSpec
from nodegraph.compiler import compile_document
from nodegraph.fileformat import loads
from nodegraph.plan import build_plan, write_plan


def _spec(fmt="rgba32f", size=(4, 4), **data) -> TextureSpec:
    return TextureSpec("n", format=fmt, size=Size(*size), data=DataSource(**{"kind": "noise", **data}))


@pytest.mark.parametrize("fmt", ["r16f", "rg32f", "rgba16f", "rgba32f"])
@pytest.mark.parametrize("distribution,low,high", [("uniform", 0.0, 1.0), ("signed", -1.0, 1.0)])
def test_noise_is_reproducible_from_its_seed_and_in_its_stated_range(fmt, distribution, low, high):
    a = texels(_spec(fmt, (32, 32), seed=5, distribution=distribution))
    b = texels(_spec(fmt, (32, 32), seed=5, distribution=distribution))
    c = texels(_spec(fmt, (32, 32), seed=6, distribution=distribution))
    assert a.dtype == (np.float16 if fmt.endswith("16f") else np.float32)
    assert a.shape == (32, 32, {"r": 1, "rg": 2, "rgba": 4}[fmt.rstrip("0123456789f")])
    assert (a == b).all() and not (a == c).all()
    assert a.min() >= low and a.max() < high            # half open: 1.0 is never drawn
    # spread over the range: each quarter holds about a quarter of the values
    quarters = np.histogram(a.astype(np.float64), bins=4, range=(low, high))[0] / a.size
    assert np.all(np.abs(quarters - 0.25) < 0.05), quarters


def test_8_bit_noise_draws_bytes_and_refuses_signed_values():
    a = noise((16, 16), 4, seed=1, dtype=np.uint8)
    assert a.dtype == np.uint8 and a.min() == 0 and a.max() == 255
    with pytest.raises(DataTextureError, match="signed noise needs a float format"):
        noise((4, 4), 4, seed=1, distribution="signed", dtype=np.uint8)


def test_the_ssao_kernel_lies_in_the_unit_hemisphere_and_grows_outwards():
    k = ssao_kernel(64, seed=3)
    assert k.shape == (64, 3) and (k == ssao_kernel(64, seed=3)).all()
    assert (k[:, 2] >= 0).all() and (np.linalg.norm(k, axis=1) <= 1.0).all()
    lengths = np.linalg.norm(k, axis=1)
    assert lengths[:16].mean() < lengths[-16:].mean()   # denser near the centre
    assert lengths[:16].max() <= 0.1 + 0.9 * (15 / 64) ** 2 + 1e-6


def test_a_npy_file_is_read_top_row_first_and_padded_to_the_format(tmp_path):
    arr = np.arange(2 * 3 * 2, dtype=np.float32).reshape(2, 3, 2) / 10
    np.save(tmp_path / "a.npy", arr)
    spec = TextureSpec("f", format="rgba32f", data=DataSource("file", path=str(tmp_path / "a.npy")))
    got = texels(spec)
    assert got.shape == (2, 3, 4)
    assert (got[1, :, :2] == arr[0]).all() and (got[0, :, :2] == arr[1]).all()   # bottom row first for GL
    assert (got[..., 2:] == 0).all()


@pytest.mark.parametrize("contents,message", [
    (None, "does not exist"),
    (np.zeros((2, 2, 5), np.float32), "expected \\(h, w\\) or \\(h, w, c\\) with c from 1 to 4"),
    (np.array(["a", "b"]), "holds <U1 values; expected numbers"),
])
def test_a_bad_npy_file_says_what_is_wrong(tmp_path, contents, message):
    path = tmp_path / "bad.npy"
    if contents is not None:
        np.save(path, contents)
    spec = TextureSpec("f", format="rgba32f", data=DataSource("file", path=str(path)))
    with pytest.raises(DataTextureError, match=message):
        texels(spec)


# ---- in a graph, on real OpenGL ---------------------------------------------------------

def _copy_graph(data_params: dict, target_format: str, size) -> dict:
    """A graph whose one 2D pass copies data texture 'd' texel for texel into texture 'copy'."""
    return {"passgraph": 1, "name": "copy", "settings": {"size": list(size)},
            "nodes": {
                "d": {"type": "data_texture", "params": {"filter": "nearest", **data_params}},
                "copy_pass": {"type": "pass2d"},
                "out": {"type": "output", "params": {"code": "copy = vec4(texelFetch(d, ivec2(gl_FragCoord.xy), 0));"}},
                "copy": {"type": "texture", "params": {"format": target_format, "size": list(size), "filter": "nearest"}},
                "screen": {"type": "screen"}},
            "links": [{"from": "d.read", "to": "copy_pass.textures"}, {"from": "copy_pass.outputs", "to": "out.pass"},
                      {"from": "out.target", "to": "copy.write"}, {"from": "copy.read", "to": "screen.image"}]}


def _render_copy(ctx, graph: dict, tmp_path):
    from renderer.effect_renderer import EffectRenderer

    doc = loads(json.dumps(graph))
    doc.path = tmp_path / "copy.json"
    result = compile_document(doc)
    r = EffectRenderer(ctx, result.effect, size=tuple(graph["settings"]["size"]), base_dir=tmp_path)
    try:
        r.build()
        r.frame(0.0)
        return r.read_float("copy")[::-1], result       # bottom row first, as texels() gives
    finally:
        r.release()


@pytest.mark.gl
def test_signed_rgba32f_noise_reads_back_exactly_on_the_gpu(ctx, tmp_path):
    params = {"data": "noise", "format": "rgba32f", "size": [4, 4], "distribution": "signed", "seed": 11}
    got, result = _render_copy(ctx, _copy_graph(params, "rgba32f", (4, 4)), tmp_path)
    want = texels(result.effect.textures["d"])
    assert want.min() < 0 < want.max()
    assert got.shape == want.shape and (got == want).all()


@pytest.mark.gl
def test_r16f_noise_reads_back_exactly_on_the_gpu(ctx, tmp_path):
    params = {"data": "noise", "format": "r16f", "size": [8, 2], "seed": 2}
    got, result = _render_copy(ctx, _copy_graph(params, "rgba32f", (8, 2)), tmp_path)
    want = texels(result.effect.textures["d"]).astype(np.float32)
    assert (got[..., 0] == want[..., 0]).all()


@pytest.mark.gl
def test_an_ssao_kernel_texture_holds_the_kernel_one_sample_a_texel(ctx, tmp_path):
    params = {"data": "ssao_kernel", "format": "rgb32f", "samples": 16, "seed": 4}
    got, _ = _render_copy(ctx, _copy_graph(params, "rgba32f", (16, 1)), tmp_path)
    assert (got[0, :, :3] == ssao_kernel(16, seed=4)).all()


@pytest.mark.gl
def test_a_npy_file_reads_back_exactly_on_the_gpu(ctx, tmp_path):
    arr = np.random.default_rng(0).standard_normal((3, 5, 2)).astype(np.float32) * 100
    np.save(tmp_path / "field.npy", arr)
    params = {"data": "file", "format": "rg32f", "path": "field.npy"}
    got, _ = _render_copy(ctx, _copy_graph(params, "rgba32f", (5, 3)), tmp_path)
    assert (got[::-1, :, :2] == arr).all()


@pytest.mark.gl
def test_an_exr_image_reads_back_exactly_on_the_gpu(ctx, tmp_path):
    OpenEXR = pytest.importorskip("OpenEXR")
    rgb = (np.random.default_rng(2).random((3, 5, 3)) * 40.0).astype(np.float32)   # HDR: far above 1
    with OpenEXR.File({"type": OpenEXR.scanlineimage, "compression": OpenEXR.ZIP_COMPRESSION}, {"RGB": rgb}) as f:
        f.write(str(tmp_path / "sky.exr"))
    params = {"data": "file", "format": "rgba32f", "path": "sky.exr"}
    got, _ = _render_copy(ctx, _copy_graph(params, "rgba32f", (5, 3)), tmp_path)
    assert (got[::-1, :, :3] == rgb).all() and (got[..., 3] == 0).all()


def test_exr_channels_written_one_by_one_are_taken_in_rgba_order(tmp_path):
    OpenEXR = pytest.importorskip("OpenEXR")
    r, g = np.full((2, 2), 0.25, np.float32), np.full((2, 2), 3.5, np.float32)
    with OpenEXR.File({"type": OpenEXR.scanlineimage}, {"G": g, "R": r}) as f:
        f.write(str(tmp_path / "rg.exr"))
    spec = TextureSpec("f", format="rg32f", data=DataSource("file", path=str(tmp_path / "rg.exr")))
    got = texels(spec)
    assert got.shape == (2, 2, 2) and (got[..., 0] == 0.25).all() and (got[..., 1] == 3.5).all()


def test_without_the_openexr_package_an_exr_file_says_what_to_install(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "OpenEXR", None)      # import OpenEXR now raises ImportError
    (tmp_path / "sky.exr").write_bytes(b"not read")
    spec = TextureSpec("f", format="rgba32f", data=DataSource("file", path=str(tmp_path / "sky.exr")))
    with pytest.raises(DataTextureError, match=r"reading \.exr files needs the openexr package"):
        texels(spec)


def test_plan_json_names_the_texel_file_and_it_holds_the_texels(tmp_path):
    params = {"data": "noise", "format": "rgba16f", "size": [4, 4], "distribution": "signed", "seed": 9}
    doc = loads(json.dumps(_copy_graph(params, "rgba32f", (4, 4))))
    result = compile_document(doc)
    plan = build_plan(result.effect, result.sources, directory=tmp_path)
    write_plan(tmp_path, plan)
    entry = plan.data["textures"]["d"]
    assert entry["data"] == {"file": "data_d.bin", "type": "float16", "shape": [4, 4, 4], "source": "noise",
                             "seed": 9, "distribution": "signed", "samples": None}
    stored = np.frombuffer((tmp_path / "data_d.bin").read_bytes(), np.float16).reshape(4, 4, 4)
    assert (stored == texels(result.effect.textures["d"])).all()


def test_the_node_refuses_what_its_data_cannot_be():
    from nodes.registry import get_type

    t = get_type("data_texture")

    def problems(**p):
        return t.check(t.resolved_params(p))

    assert problems(data="noise", size="viewport") == ["noise needs a size in texels [w, h], got 'viewport'"]
    assert problems(data="ssao_kernel", format="rg32f") == [
        "an SSAO kernel needs three channels (rgb16f, rgb32f, rgba16f, rgba32f), got 'rg32f'"]
    assert problems(data="file", path="sky.hdr") == [
        "path 'sky.hdr' is neither a .npy nor an .exr file (data textures read NumPy arrays and OpenEXR images)"]
    assert problems(data="file", path="sky.exr") == []
    assert problems(data="noise", format="rgba8", distribution="signed") == [
        "signed noise needs a float format (r16f ... rgba32f); 'rgba8' holds 0..1"]
    assert problems(data="noise", format="rgba32f", distribution="signed", wrap="repeat") == []
