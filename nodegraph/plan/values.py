"""Plain JSON values of the plan: sizes, vectors, matrices, paths, sampler state, uniform data, texture entries.

The smallest pieces of ``plan.json`` (docs/plan.md), shared by the entries
of :mod:`nodegraph.plan.scenes` and :mod:`nodegraph.plan.passes`: IR values
turned into JSON data, the sampler state the renderer gives a texture, the
scalars of a static uniform in upload order, and a texture's entry with its
size resolved at the plan's viewport.

This module never imports moderngl or any GUI, and knows nothing of passes,
scenes or cameras: it converts one value at a time.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from codegen.cube import FACES
from codegen.glsl_types import VALUE_TYPES
from codegen.ir import Size, TextureSpec
from codegen.data_textures import DataTextureError, texels
from codegen.samplers import sampler_state
from renderer.errors import RenderError

#: GL internal format of each texture format of the IR.
GL_FORMATS = {
    "r8": "GL_R8", "rg8": "GL_RG8", "rgb8": "GL_RGB8", "rgba8": "GL_RGBA8",
    "r16f": "GL_R16F", "rg16f": "GL_RG16F", "rgb16f": "GL_RGB16F", "rgba16f": "GL_RGBA16F",
    "r32f": "GL_R32F", "rg32f": "GL_RG32F", "rgb32f": "GL_RGB32F", "rgba32f": "GL_RGBA32F",
    "depth16": "GL_DEPTH_COMPONENT16", "depth24": "GL_DEPTH_COMPONENT24",
    "depth32f": "GL_DEPTH_COMPONENT32F", "depth24_stencil8": "GL_DEPTH24_STENCIL8",
}



# ---------------------------------------------------------------------------
# small conversions

def size_value(size: Size) -> object:
    """The format-1 size value: ``[w, h]``, ``"viewport"`` or ``{"scale": s}``."""
    if size.width is not None:
        return [size.width, size.height]
    if size.scale == 1.0:
        return "viewport"
    return {"scale": size.scale}


def plain(value):
    """Dataclasses, tuples and IR sizes as JSON data."""
    if isinstance(value, Size):
        return size_value(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    return value


def rows(m) -> list:
    """A matrix as a list of rows of floats (the mathematical layout, not GL's column-major upload)."""
    return [[float(x) for x in row] for row in np.asarray(m, dtype=np.float64)]


def vec(v) -> list[float]:
    """A vector as a list of plain floats."""
    return [float(x) for x in v]


def relative(path: str, directory: Path) -> str:
    """``path`` relative to ``directory``, with forward slashes (absolute when no relative path exists)."""
    try:
        return Path(os.path.relpath(path, directory)).as_posix()
    except ValueError:       # another drive on Windows
        return Path(path).as_posix()


def sampling(filter: str, mipmaps: bool, wrap: str, depth: bool = False) -> dict:
    """The GL sampler state of a texture given only filter, mipmaps and wrap (a material's texture, say).

    Examples
    --------
    >>> sampling("linear", True, "repeat")["min_filter"]
    'linear_mipmap_linear'
    """
    spec = TextureSpec("t", kind="depth" if depth else "color", format="depth24" if depth else "rgba8",
                       filter=filter, mipmaps=mipmaps, wrap=wrap)
    return sampler_state(spec).as_dict()


def uniform_data(type_name: str, array: int, value) -> list | None:
    """Every scalar of a static uniform value, in upload order (matrices column by column).

    As the renderer does: no value is zeros; one number fills a vector or
    is the diagonal of a square matrix. None when the value does not fit
    the type (the renderer refuses such a uniform) or the type is not a
    value type.

    Examples
    --------
    >>> uniform_data("vec3", 0, (0.5,))
    [0.5, 0.5, 0.5]
    >>> uniform_data("mat2", 0, (2.0,))
    [2.0, 0.0, 0.0, 2.0]
    """
    kind = VALUE_TYPES.get(type_name)
    if kind is None:
        return None
    count = kind.components * max(1, array)
    cast = float if kind.scalar == "float" else int
    if value is None:
        return [cast(0)] * count
    values = np.asarray(value, dtype=np.float64).ravel()
    if values.size == 1 and count > 1 and not array:
        if kind.components in (2, 3, 4) and not type_name.startswith("mat"):
            values = np.repeat(values, count)
        else:
            side = int(round(kind.components ** 0.5))
            values = (np.identity(side) * values[0]).T.ravel()
    if values.size != count:
        return None
    return [cast(x) for x in values]


# ---------------------------------------------------------------------------
# textures

def texture_entry(tex: TextureSpec, viewport: tuple[int, int], directory: Path, image_sizes: dict) -> dict:
    """A texture's entry: format 1's keys, then sampling, the GL format and the size in pixels.

    Parameters
    ----------
    tex : codegen.ir.TextureSpec
        The texture.
    viewport : tuple of int
        The plan's viewport size, which relative sizes are resolved at.
    directory : pathlib.Path
        The plan's folder: an image's path is written relative to it.
    image_sizes : dict
        Image file -> (width, height), filled as image files are read (each is read once).

    Returns
    -------
    dict
        The entry, as docs/plan.md describes it.

    Raises
    ------
    RenderError
        The texture's image file is missing or cannot be read.
    """
    entry = {"name": tex.name, "kind": tex.kind, "format": tex.format, "size": size_value(tex.size),
             "samples": tex.samples, "semantic": tex.semantic, "image": None, "origin": tex.origin,
             "filter": tex.filter, "wrap": tex.wrap, "mipmaps": tex.mipmaps, "srgb": tex.srgb, "keep": tex.keep,
             "gl_format": GL_FORMATS.get(tex.format), "scale": tex.size.scale if tex.size.relative else None,
             "pixels": list(tex.size.resolve(viewport)),
             "sampling": sampler_state(tex).as_dict(), "data": None}
    if tex.data is not None:
        entry.update(data_entry(tex))
    entry["shape"] = tex.shape
    entry["cube"] = None
    if tex.is_cube:
        entry.update(cube_keys(tex, directory))
        return entry
    if tex.image is not None:
        # An image is uploaded as 8-bit RGBA at the file's own size, whatever the node said.
        width, height = _image_size(tex, image_sizes)
        entry.update(image=relative(tex.image, directory), format="rgba8", size=[width, height], scale=None,
                     pixels=[width, height], samples=0, gl_format="GL_SRGB8_ALPHA8" if tex.srgb else "GL_RGBA8")
    return entry


def cube_keys(tex: TextureSpec, directory: Path) -> dict:
    """The ``cube`` object of a cube texture's entry, with the size keys of a loaded one."""
    if tex.faces:
        source, files = "faces", [relative(f, directory) for f in tex.faces]
    elif tex.image is not None:
        source, files = "equirect", [relative(tex.image, directory)]
    else:
        source, files = "render", []
    n = tex.size.width
    return {"cube": {"source": source, "files": files, "faces": [f.name for f in FACES],
                     "gl_target": "GL_TEXTURE_CUBE_MAP", "face_pixels": [n, n]},
            "image": None, "pixels": [n, n]}


def data_file(tex: TextureSpec) -> str:
    """The file beside ``plan.json`` holding the texels of data texture ``tex``."""
    return f"data_{tex.name}.bin"


def data_texels(tex: TextureSpec) -> np.ndarray:
    """The texels of data texture ``tex``, bottom row first (``codegen.data_textures.texels``).

    Raises
    ------
    RenderError
        They cannot be made (a missing or malformed ``.npy`` file).
    """
    try:
        return texels(tex)
    except DataTextureError as exc:
        raise RenderError(f"data_texture '{tex.origin or tex.name}': {exc}", node=tex.origin or tex.name) from None


def data_entry(tex: TextureSpec) -> dict:
    """The keys of a data texture's entry: its texel file, their type and shape, and the size they give."""
    array = data_texels(tex)
    h, w, c = array.shape
    src = tex.data
    data = {"file": data_file(tex), "type": array.dtype.name, "shape": [h, w, c], "source": src.kind,
            "seed": src.seed if src.kind != "file" else None,
            "distribution": src.distribution if src.kind == "noise" else None,
            "samples": src.samples if src.kind == "ssao_kernel" else None}
    return {"data": data, "size": [w, h], "pixels": [w, h], "scale": None}


def _image_size(tex: TextureSpec, known: dict) -> tuple[int, int]:
    """The size of the texture's image file, read once and kept in ``known``."""
    if tex.image not in known:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(tex.image) as img:
                known[tex.image] = img.size
        except FileNotFoundError:
            raise RenderError(f"image node '{tex.origin or tex.name}': image file '{tex.image}' does not exist",
                              node=tex.origin or tex.name) from None
        except (UnidentifiedImageError, OSError) as exc:
            raise RenderError(f"image node '{tex.origin or tex.name}': image file '{tex.image}' cannot be read: "
                              f"{exc}", node=tex.origin or tex.name) from None
    return known[tex.image]
