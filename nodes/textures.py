"""Texture node types: ``texture`` (a render target passes write and read) and ``image`` (a file).

The ``size`` parameter every node making a texture has is read by
``nodes.params.parse_size``. No OpenGL, no file access and no GUI here: an
image path is only checked for shape; ``nodegraph.lower`` resolves it
against the graph's folder.
"""

from __future__ import annotations

from codegen.errors import ParamValueError
from codegen.ir import TEXTURE_FORMATS
from nodes.params import name_problems, parse_size
from nodes.registry import NodeType, ParamSpec, PinSpec, register

KINDS = ("color", "depth", "depth_stencil")
FILTERS = ("linear", "nearest")
WRAPS = ("clamp", "repeat", "mirror")


def format_kind(fmt: str) -> str:
    """The texture kind a format belongs to: ``"color"``, ``"depth"`` or ``"depth_stencil"``."""
    _, is_depth, has_stencil, _, _ = TEXTURE_FORMATS[fmt]
    if has_stencil:
        return "depth_stencil"
    return "depth" if is_depth else "color"


@register
class Texture(NodeType):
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
        ParamSpec("filter", "enum", "linear", choices=FILTERS),
        ParamSpec("wrap", "enum", "clamp", choices=WRAPS),
        ParamSpec("mipmaps", "bool", False),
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
        return problems


@register
class Image(NodeType):
    """A texture loaded from an image file (PNG, JPEG ...), relative to the graph file."""

    type_name = "image"
    category = "textures"
    role = "texture"
    doc = "An image file used as a texture."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("path", "path", "", doc="image file, relative to the graph file"),
        ParamSpec("srgb", "bool", False),
        ParamSpec("filter", "enum", "linear", choices=FILTERS),
        ParamSpec("wrap", "enum", "repeat", choices=WRAPS),
        ParamSpec("mipmaps", "bool", False),
    )
    output_pins = (PinSpec("read", "texture", multi=True),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = name_problems(params)
        path = params.get("path")
        if not isinstance(path, str) or not path.strip():
            problems.append(f"path must name an image file, got {path!r}")
        return problems
