"""The ``cube`` node type: a cube texture, six square faces sampled by direction (``samplerCube``).

A cube texture is either rendered (``source: "render"``): a ``pass3d``
writing it draws its scene six times, once per face, through a 90-degree
camera standing where the pass's camera stands and looking along each axis
(the renderer's ``renderer.cube_targets``); or loaded: from six images
(``source: "faces"``, in the order +x, -x, +y, -y, +z, -z) or from one
equirectangular (longitude-latitude) image (``source: "equirect"``)
resampled into six faces when it is loaded. No OpenGL and no file access
here: paths are resolved by the lowering context.
"""

from __future__ import annotations

from codegen.ir import TEXTURE_FORMATS, Size, TextureSpec
from codegen.samplers import FILTERS, MAX_ANISOTROPY, MIN_FILTERS
from nodes.errors import GraphFormatError
from nodes.hooks import glsl_name
from nodes.params import name_problems
from nodes.registry import ParamSpec, PinSpec, register
from nodes.textures import Sampled, sampling_problems

SOURCES = ("render", "faces", "equirect")
#: the faces of a cube texture in GL's order (GL_TEXTURE_CUBE_MAP_POSITIVE_X + i)
FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
COLOR_FORMATS = tuple(f for f, (_, depth, _, _, _) in TEXTURE_FORMATS.items() if not depth)
MAX_FACE = 16384


@register
class Cube(Sampled):
    """A cube texture: rendered face by face by a 3D pass, or loaded from six images or one panorama."""

    type_name = "cube"
    category = "textures"
    role = "texture"
    doc = "A cube texture (samplerCube): six faces drawn by a pass3d, six images, or one equirectangular image."
    params = (
        ParamSpec("name", "str", None, doc="GLSL name (default: the node id)"),
        ParamSpec("source", "enum", "render", choices=SOURCES,
                  doc="render: a pass3d draws it; faces: six images; equirect: one longitude-latitude image"),
        ParamSpec("faces", "list", [], doc="source faces: six image paths, +x -x +y -y +z -z"),
        ParamSpec("path", "path", "", doc="source equirect: the panorama image (2:1, longitude across)"),
        ParamSpec("size", "int", 256, minimum=1, maximum=MAX_FACE,
                  doc="pixels a side of each face (loaded images are resampled to it)"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS),
        ParamSpec("srgb", "bool", False, doc="loaded faces: decode sRGB"),
        ParamSpec("filter", "enum", "linear", choices=FILTERS),
        ParamSpec("min_filter", "enum", "auto", choices=MIN_FILTERS),
        ParamSpec("mipmaps", "bool", False),
        ParamSpec("anisotropy", "float", 1.0, minimum=1.0, maximum=MAX_ANISOTROPY),
        ParamSpec("semantic", "str", ""),
        ParamSpec("keep", "bool", False, doc="keep the pass that renders it even when nothing shown reads it"),
    )
    input_pins = (PinSpec("write", "target", multi=True, doc="from an output's target (source render)"),)
    output_pins = (PinSpec("read", "texture", multi=True, doc="feeds samplerCube parameters"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = name_problems(params) + sampling_problems(params)
        source = params.get("source", "render")
        faces = params.get("faces", [])
        path = params.get("path", "")
        if source == "faces":
            if (not isinstance(faces, list) or len(faces) != 6
                    or not all(isinstance(f, str) and f.strip() for f in faces)):
                problems.append(f"source 'faces' needs faces: six image paths (+x, -x, +y, -y, +z, -z), "
                                f"got {faces!r}")
        elif faces not in ([], None):
            problems.append(f"faces are read only with source 'faces' (source is '{source}')")
        if source == "equirect":
            if not isinstance(path, str) or not path.strip():
                problems.append(f"source 'equirect' needs path: an equirectangular image, got {path!r}")
        elif path not in ("", None):
            problems.append(f"path is read only with source 'equirect' (source is '{source}')")
        if source != "render" and params.get("format", "rgba8") != "rgba8":
            problems.append(f"loaded faces are 8-bit images: format must be 'rgba8' with source '{source}', "
                            f"got '{params.get('format')}'")
        return problems

    @classmethod
    def lower(cls, node, ctx) -> TextureSpec:
        p = ctx.params(node.id)
        n = int(p["size"])
        faces: tuple[str, ...] = ()
        image = None
        if p["source"] == "faces":
            faces = tuple(ctx.resolve_path(node.id, f, f"face {FACES[i]} path") for i, f in enumerate(p["faces"]))
        elif p["source"] == "equirect":
            if not isinstance(p["path"], str) or not p["path"].strip():
                raise ctx.fail(GraphFormatError, f"cube node '{node.id}' has source 'equirect' and no path", node.id)
            image = ctx.resolve_path(node.id, p["path"], "equirect path")
        return TextureSpec(name=glsl_name(node), kind="color", format=p["format"], size=Size(n, n),
                           semantic=p["semantic"] or "", filter=p["filter"], min_filter=p["min_filter"],
                           wrap="clamp", mipmaps=bool(p["mipmaps"]), anisotropy=float(p["anisotropy"]),
                           image=image, faces=faces, srgb=bool(p["srgb"]), shape="cube", keep=bool(p["keep"]),
                           origin=node.id)
