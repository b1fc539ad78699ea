"""Texture node types: ``texture`` (a render target passes write and read) and ``image`` (a file).

The ``size`` parameter every node making a texture has is read by
``nodes.params.parse_size``. No OpenGL, no file access and no GUI here: an
image path is only checked for shape, and resolved against the graph's folder
by the lowering context (``nodes.hooks.LoweringContext.resolve_path``).
"""

from __future__ import annotations

from codegen.ir import TEXTURE_FORMATS, TextureSpec
from codegen.samplers import COMPARES, FILTERS, MAX_ANISOTROPY, MIN_FILTERS, WRAPS
from nodes.errors import GraphFormatError, ParamValueError
from nodes.hooks import glsl_name
from nodes.params import name_problems, parse_size
from nodes.registry import NodeType, ParamSpec, PinSpec, register

KINDS = ("color", "depth", "depth_stencil")


def sampling_params(wrap: str) -> tuple[ParamSpec, ...]:
    """The sampler-state parameters every sampled texture node has, ``wrap`` defaulting to ``wrap``."""
    return (
        ParamSpec("filter", "enum", "linear", choices=FILTERS,
                  doc="magnification filter, and minification when min_filter is auto"),
        ParamSpec("min_filter", "enum", "auto", choices=MIN_FILTERS,
                  doc="auto: filter, trilinear with mipmaps; a *_mipmap_* filter needs mipmaps"),
        ParamSpec("wrap", "enum", wrap, choices=WRAPS, doc="border: clamp to border_color outside [0, 1]"),
        ParamSpec("border_color", "vec4", [0.0, 0.0, 0.0, 0.0], doc="RGBA read outside [0, 1] with wrap border"),
        ParamSpec("mipmaps", "bool", False),
        ParamSpec("anisotropy", "float", 1.0, minimum=1.0, maximum=MAX_ANISOTROPY,
                  doc="max anisotropy; 1: none (ignored where the driver has no anisotropic filtering)"),
    )


def sampling_problems(params: dict) -> list[str]:
    """Why the sampler-state parameters do not go together (a mipmapped min_filter without mipmaps)."""
    chosen = params.get("min_filter", "auto")
    if isinstance(chosen, str) and "mipmap" in chosen and params.get("mipmaps") is not True:
        return [f"min_filter '{chosen}' reads mip levels: set mipmaps to true, or choose nearest or linear"]
    return []


def sampling_fields(p: dict) -> dict:
    """The :class:`codegen.ir.TextureSpec` fields of the sampler-state parameters ``p`` (resolved)."""
    return {"filter": p["filter"], "min_filter": p["min_filter"], "wrap": p["wrap"],
            "border_color": tuple(float(c) for c in p["border_color"]), "mipmaps": bool(p["mipmaps"]),
            "anisotropy": float(p["anisotropy"])}


def format_kind(fmt: str) -> str:
    """The texture kind a format belongs to: ``"color"``, ``"depth"`` or ``"depth_stencil"``."""
    _, is_depth, has_stencil, _, _ = TEXTURE_FORMATS[fmt]
    if has_stencil:
        return "depth_stencil"
    return "depth" if is_depth else "color"


class Sampled(NodeType):
    """What every texture node type shares: its ``read`` pin feeds sampler parameters by name."""

    @classmethod
    def value_expression(cls, node, pin, ctx):
        if pin != "read":
            return None
        ctx.use_texture(node.id)
        return glsl_name(node), "texture"

    @classmethod
    def glsl_symbols(cls, node):
        return (glsl_name(node),)


@register
class Texture(Sampled):
    """A render target: written by passes (through outputs or a depth pin), read by others."""

    type_name = "texture"
    category = "textures"
    role = "texture"
    doc = "A texture passes render into and later passes sample."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("kind", "enum", "color", choices=KINDS),
        ParamSpec("format", "enum", "rgba8", choices=tuple(TEXTURE_FORMATS)),
        ParamSpec("size", "size", "viewport", doc="[w, h], \"viewport\" or {\"scale\": s}"),
        ParamSpec("samples", "int", 0, minimum=0, maximum=16),
        ParamSpec("semantic", "str", "", doc="the thesis's texture semantic: surface, shadow, normal ..."),
        *sampling_params("clamp"),
        ParamSpec("compare", "enum", "none", choices=COMPARES,
                  doc="depth textures: compare with this function, read as sampler2DShadow (hardware PCF)"),
        ParamSpec("keep", "bool", False, doc="keep the passes that write it even when nothing shown reads it"),
    )
    input_pins = (PinSpec("write", "target", multi=True, doc="from an output's target or a pass3d's depth"),)
    output_pins = (PinSpec("read", "texture", multi=True),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = name_problems(params)
        fmt = params.get("format")
        kind = params.get("kind")
        if fmt not in TEXTURE_FORMATS:
            problems.append(f"unknown texture format {fmt!r} (expected one of {', '.join(TEXTURE_FORMATS)})")
        elif kind in KINDS and format_kind(fmt) != kind:
            fitting = [f for f in TEXTURE_FORMATS if format_kind(f) == kind]
            problems.append(f"format '{fmt}' does not fit kind '{kind}' (expected one of {', '.join(fitting)})")
        try:
            parse_size(params.get("size"))
        except ParamValueError as exc:
            problems.append(exc.message)
        compare = params.get("compare", "none")
        if compare != "none" and compare in COMPARES and fmt in TEXTURE_FORMATS:
            if not TEXTURE_FORMATS[fmt][1]:
                problems.append(f"compare '{compare}' needs a depth texture (kind depth), got format '{fmt}'")
            elif params.get("samples"):
                problems.append(f"compare '{compare}' needs a single-sampled texture (samples 0), "
                                f"got samples {params.get('samples')}")
        return problems + sampling_problems(params)

    @classmethod
    def lower(cls, node, ctx) -> TextureSpec:
        p = ctx.params(node.id)
        try:
            size = parse_size(p["size"])
        except ParamValueError as exc:
            raise ctx.fail(GraphFormatError, f"texture '{node.id}': {exc}", node.id) from None
        return TextureSpec(name=glsl_name(node), kind=p["kind"], format=p["format"], size=size,
                           samples=int(p["samples"]), semantic=p["semantic"] or "", **sampling_fields(p),
                           compare=p["compare"], keep=bool(p["keep"]), origin=node.id)


@register
class Image(Sampled):
    """A texture loaded from an image file (PNG, JPEG ...), relative to the graph file."""

    type_name = "image"
    category = "textures"
    role = "texture"
    doc = "An image file used as a texture."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("path", "path", "", doc="image file, relative to the graph file"),
        ParamSpec("srgb", "bool", False),
        *sampling_params("repeat"),
    )
    output_pins = (PinSpec("read", "texture", multi=True),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = name_problems(params)
        path = params.get("path")
        if not isinstance(path, str) or not path.strip():
            problems.append(f"path must name an image file, got {path!r}")
        return problems + sampling_problems(params)

    @classmethod
    def lower(cls, node, ctx) -> TextureSpec:
        p = ctx.params(node.id)
        if not isinstance(p["path"], str) or not p["path"].strip():
            raise ctx.fail(GraphFormatError, f"image node '{node.id}' has no path", node.id)
        return TextureSpec(name=glsl_name(node), kind="color", format="rgba8", **sampling_fields(p),
                           image=ctx.resolve_path(node.id, p["path"], "image path"), srgb=bool(p["srgb"]),
                           origin=node.id)
