"""The ``data_texture`` node: a texture made from data, with no image file and no pass.

Seeded noise (a 4x4 signed RGBA32F rotation texture for SSAO, say), an SSAO
hemisphere kernel of N samples as an N x 1 texture, or a float image from a
``.npy`` or ``.exr`` file. The texels themselves are made by ``codegen.data_textures``
(the renderer and ``plan.json`` call it); this module only checks the
parameters and lowers the node. No OpenGL and no file reading here.
"""

from __future__ import annotations

from codegen.data_textures import DISTRIBUTIONS, FILE_SUFFIXES, KINDS, MAX_TEXELS
from codegen.ir import TEXTURE_FORMATS, DataSource, Size, TextureSpec
from nodes.errors import GraphFormatError, ParamValueError
from nodes.hooks import glsl_name
from nodes.params import name_problems, parse_size
from nodes.registry import ParamSpec, PinSpec, register
from nodes.textures import Sampled, format_kind, sampling_fields, sampling_params, sampling_problems

COLOR_FORMATS = tuple(f for f in TEXTURE_FORMATS if format_kind(f) == "color")
MAX_KERNEL = 1024


def _data_problems(p: dict) -> list[str]:
    problems = []
    fmt, kind = p.get("format"), p.get("data")
    if fmt not in COLOR_FORMATS:
        return [f"format must be a colour format ({', '.join(COLOR_FORMATS)}), got {fmt!r}"]
    channels, _, _, is_float, _ = TEXTURE_FORMATS[fmt]
    if kind == "noise":
        try:
            size = parse_size(p.get("size"))
        except ParamValueError as exc:
            return [exc.message]
        if size.relative:
            problems.append(f"noise needs a size in texels [w, h], got {p.get('size')!r}")
        elif size.width * size.height > MAX_TEXELS:
            problems.append(f"noise of {size.width}x{size.height} texels is more than {MAX_TEXELS}")
        if p.get("distribution") == "signed" and not is_float:
            problems.append(f"signed noise needs a float format (r16f ... rgba32f); '{fmt}' holds 0..1")
    elif kind == "ssao_kernel":
        if channels < 3:
            problems.append(f"an SSAO kernel needs three channels (rgb16f, rgb32f, rgba16f, rgba32f), got '{fmt}'")
        elif not is_float:
            problems.append(f"an SSAO kernel holds signed values: it needs a float format, got '{fmt}'")
    elif kind == "file":
        path = p.get("path")
        if not isinstance(path, str) or not path.strip():
            problems.append(f"data 'file' needs path naming a .npy or .exr file, got {path!r}")
        elif not path.lower().endswith(FILE_SUFFIXES):
            problems.append(f"path '{path}' is neither a .npy nor an .exr file (data textures read NumPy arrays "
                            f"and OpenEXR images)")
    return problems


@register
class DataTexture(Sampled):
    """A texture whose texels are made from data: seeded noise, an SSAO kernel or a ``.npy`` array."""

    type_name = "data_texture"
    category = "textures"
    role = "texture"
    doc = "A texture made from data: seeded noise, an SSAO sample kernel or a .npy or .exr file."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("data", "enum", "noise", choices=KINDS,
                  doc="noise: seeded random texels; ssao_kernel: samples x 1 hemisphere points; file: a .npy array"),
        ParamSpec("format", "enum", "rgba32f", choices=COLOR_FORMATS, doc="the channel count and texel type"),
        ParamSpec("size", "size", [4, 4], doc="noise: [w, h] in texels"),
        ParamSpec("distribution", "enum", "uniform", choices=DISTRIBUTIONS,
                  doc="noise: uniform in [0, 1), signed in [-1, 1)"),
        ParamSpec("seed", "int", 0, minimum=0, maximum=2**31 - 1,
                  doc="noise, ssao_kernel: the same seed, the same texels"),
        ParamSpec("samples", "int", 64, minimum=1, maximum=MAX_KERNEL, doc="ssao_kernel: how many points"),
        ParamSpec("path", "path", "", doc="file: a .npy array (h, w) or (h, w, c), top row first, or an .exr image"),
        *sampling_params("repeat"),
    )
    output_pins = (PinSpec("read", "texture", multi=True),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        return name_problems(params) + _data_problems(params) + sampling_problems(params)

    @classmethod
    def lower(cls, node, ctx) -> TextureSpec:
        p = ctx.params(node.id)
        problems = _data_problems(p)
        if problems:
            raise ctx.fail(GraphFormatError, f"data_texture '{node.id}': {problems[0]}", node.id)
        kind = p["data"]
        if kind == "noise":
            size = parse_size(p["size"])
            source = DataSource("noise", seed=int(p["seed"]), distribution=p["distribution"])
        elif kind == "ssao_kernel":
            size = Size(int(p["samples"]), 1)
            source = DataSource("ssao_kernel", seed=int(p["seed"]), samples=int(p["samples"]))
        else:
            source = DataSource("file", path=ctx.resolve_path(node.id, p["path"], "data path"))
            size = Size(1, 1)    # the file's own size, read when it is loaded
        return TextureSpec(name=glsl_name(node), kind="color", format=p["format"], size=size, data=source,
                           **sampling_fields(p), origin=node.id)
