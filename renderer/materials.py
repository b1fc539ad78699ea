"""Materials: parameters, the eight texture kinds, layer blending and the std140 block.

The ``MaterialBlock`` (docs/generated-glsl.md, "Materials") is 64 bytes::

    0  vec3 ambient   12 float alpha
    16 vec3 diffuse   28 float shininess
    32 vec3 specular  44 float shininess_strength
    48 vec3 emissive  60 uint  flags

Flag bits 24–31 say which texture a material has (24 diffuse, 25 ambient,
26 specular, 27 emissive, 28 shininess, 29 alpha, 30 normal, 31 height);
bits 0–23 are the user's. Several layers of one texture kind are blended
once, when the material is loaded, as the thesis did:
``result = result OP (factor × texel)``, starting from ``factor × texel`` of
the first layer.

:class:`Material` and the packing functions are pure (numpy, Pillow); only
:class:`GpuMaterial` touches OpenGL, through moderngl. No GUI here.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codegen.names import MATERIAL_FLAG_BIT, MATERIAL_TEXTURES
from renderer.errors import RenderError

TEXTURE_KINDS = MATERIAL_TEXTURES   # the generator's flag-bit order (docs/generated-glsl.md)
FLAG_BITS = {kind: 1 << MATERIAL_FLAG_BIT[kind] for kind in TEXTURE_KINDS}
USER_FLAGS_MASK = (1 << 24) - 1
MATERIAL_SIZE = 64
LAYER_OPS = ("multiply", "add", "subtract", "divide", "smooth_add", "signed_add", "replace")
_MATERIAL = struct.Struct("<3ff3ff3ff3fI")
assert _MATERIAL.size == MATERIAL_SIZE


@dataclass
class TextureLayer:
    """One layer of a material texture: an image file or pixels, with its blend op and factor.

    ``pixels`` is uint8 ``(height, width, 4)``, top row first (as Pillow
    gives it); ``path`` is read when ``pixels`` is None.
    """

    path: str | None = None
    pixels: np.ndarray | None = None
    op: str = "multiply"
    factor: float = 1.0

    def load(self) -> np.ndarray:
        """The layer's pixels as float32 RGBA in 0..1."""
        if self.pixels is None:
            self.pixels = load_image(self.path)
        return self.pixels.astype(np.float32) / 255.0


@dataclass
class Material:
    """A surface's parameters and textures (colours are linear RGB in 0..1)."""

    name: str = "default"
    ambient: tuple[float, float, float] = (0.2, 0.2, 0.2)
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: tuple[float, float, float] = (0.5, 0.5, 0.5)
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    alpha: float = 1.0
    shininess: float = 32.0
    shininess_strength: float = 1.0
    user_flags: int = 0
    textures: dict[str, list[TextureLayer]] = field(default_factory=dict)

    @property
    def flags(self) -> int:
        """User bits 0–23 plus one bit per texture kind present."""
        bits = self.user_flags & USER_FLAGS_MASK
        for kind, layers in self.textures.items():
            if layers:
                bits |= FLAG_BITS[kind]
        return bits

    def key(self) -> tuple:
        """A hashable identity: meshes whose materials have equal keys are drawn as one group."""
        tex = tuple(sorted((kind, layers_key(layers)) for kind, layers in self.textures.items()))
        return (self.ambient, self.diffuse, self.specular, self.emissive, self.alpha,
                self.shininess, self.shininess_strength, self.user_flags, tex)


DEFAULT_MATERIAL = Material()


def layers_key(layers: list[TextureLayer]) -> tuple:
    """What makes a texture kind's layers the same image: files by path, pixel arrays by identity."""
    return tuple((layer.path, id(layer.pixels) if layer.path is None else 0, layer.op, layer.factor)
                 for layer in layers)


def pack_material(material: Material) -> bytes:
    """The 64 std140 bytes of a material's ``MaterialBlock``.

    Examples
    --------
    >>> data = pack_material(Material(diffuse=(1.0, 0.0, 0.0)))
    >>> len(data), struct.unpack_from("<3f", data, 16)
    (64, (1.0, 0.0, 0.0))
    """
    return _MATERIAL.pack(*material.ambient, material.alpha, *material.diffuse, material.shininess,
                          *material.specular, material.shininess_strength, *material.emissive,
                          material.flags)


def load_image(path: str | Path) -> np.ndarray:
    """Read an image file with Pillow as uint8 RGBA ``(height, width, 4)``, top row first.

    Raises
    ------
    RenderError
        When the file is missing or Pillow cannot read it; the message names the file.
    """
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if not path.is_file():
        raise RenderError(f"image file '{path}' does not exist")
    try:
        with Image.open(path) as img:
            return np.asarray(img.convert("RGBA"), dtype=np.uint8).copy()
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise RenderError(f"image file '{path}' cannot be read: {exc}") from None


def _resize(pixels: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    from PIL import Image

    img = Image.fromarray(np.clip(pixels * 255.0 + 0.5, 0, 255).astype(np.uint8), "RGBA")
    return np.asarray(img.resize(size, Image.Resampling.BILINEAR), dtype=np.float32) / 255.0


def blend_layers(layers: list[TextureLayer]) -> np.ndarray:
    """Blend a texture kind's layers into one image, once, at load time.

    ``result = factor0 × texel0``, then for each further layer
    ``result = result OP (factor × texel)``, clamped to 0..1. Later layers
    are resized to the first layer's size.

    Parameters
    ----------
    layers : list of TextureLayer
        At least one; ``op`` is one of ``LAYER_OPS``.

    Returns
    -------
    numpy.ndarray
        uint8 ``(height, width, 4)``, top row first.

    Raises
    ------
    RenderError
        An unknown operation.
    """
    if not layers:
        raise RenderError("a material texture needs at least one layer")
    result = layers[0].load() * layers[0].factor
    height, width = result.shape[:2]
    for layer in layers[1:]:
        texel = layer.load()
        if texel.shape[:2] != (height, width):
            texel = _resize(texel, (width, height))
        b = texel * layer.factor
        if layer.op == "multiply":
            result = result * b
        elif layer.op == "add":
            result = result + b
        elif layer.op == "subtract":
            result = result - b
        elif layer.op == "divide":
            result = result / np.maximum(b, 1.0 / 255.0)
        elif layer.op == "smooth_add":
            result = result + b - result * b
        elif layer.op == "signed_add":
            result = result + b - 0.5
        elif layer.op == "replace":
            result = b
        else:
            raise RenderError(f"texture layer operation '{layer.op}' is unknown; expected one of "
                              f"{', '.join(LAYER_OPS)}")
        result = np.clip(result, 0.0, 1.0)
    return np.clip(result * 255.0 + 0.5, 0, 255).astype(np.uint8)


def upload_texture(ctx, pixels: np.ndarray, mipmaps: bool = True, filter: str = "linear",
                   wrap: str = "repeat", srgb: bool = False):
    """Create a moderngl RGBA8 texture from top-row-first pixels (flipped for OpenGL).

    With ``mipmaps`` the texture is trilinear; otherwise bilinear (or
    nearest with ``filter="nearest"``).
    """
    from renderer import gl as G

    height, width = pixels.shape[:2]
    data = np.ascontiguousarray(pixels[::-1]).tobytes()
    tex = ctx.texture((width, height), 4, data, internal_format=G.SRGB8_ALPHA8 if srgb else None)
    if mipmaps:
        tex.build_mipmaps()
    set_sampling(tex, filter, mipmaps, wrap)
    return tex


def set_sampling(tex, filter: str = "linear", mipmaps: bool = False, wrap: str = "repeat") -> None:
    """Set a moderngl texture's filter and wrap.

    With ``mipmaps`` the filter is trilinear (nearest-mipmap-nearest with
    ``filter="nearest"``); without, bilinear or nearest.
    """
    import moderngl

    one = moderngl.NEAREST if filter == "nearest" else moderngl.LINEAR
    if mipmaps:
        tex.filter = (moderngl.NEAREST_MIPMAP_NEAREST if one == moderngl.NEAREST else moderngl.LINEAR_MIPMAP_LINEAR,
                      one)
    else:
        tex.filter = (one, one)
    set_wrap(tex, wrap)


def set_wrap(tex, wrap: str) -> None:
    """Apply ``"clamp"``, ``"repeat"`` or ``"mirror"`` to a moderngl texture."""
    if wrap == "repeat":
        tex.repeat_x = tex.repeat_y = True
    elif wrap == "mirror":
        tex.repeat_x = tex.repeat_y = True
        # moderngl has no mirrored-repeat switch: set it by hand
        from renderer import gl as G

        gl = G.GL.get()
        gl.use_scratch_unit(tex.ctx)
        gl.glBindTexture(G.TEXTURE_2D, tex.glo)
        gl.glTexParameteri(G.TEXTURE_2D, G.TEXTURE_WRAP_S, G.MIRRORED_REPEAT)
        gl.glTexParameteri(G.TEXTURE_2D, G.TEXTURE_WRAP_T, G.MIRRORED_REPEAT)
        gl.glBindTexture(G.TEXTURE_2D, 0)
    else:
        tex.repeat_x = tex.repeat_y = False


class GpuMaterial:
    """A material on the GPU: its 64-byte uniform buffer and one texture per kind present.

    Parameters
    ----------
    ctx : moderngl.Context
    material : Material
    texture_cache : dict, optional
        Shared between materials so that an image used twice is uploaded once.
    """

    def __init__(self, ctx, material: Material, texture_cache: dict | None = None):
        self.material = material
        self.buffer = ctx.buffer(pack_material(material))
        self.textures: dict[str, object] = {}
        cache = texture_cache if texture_cache is not None else {}
        for kind, layers in material.textures.items():
            if not layers:
                continue
            key = layers_key(layers)
            if key not in cache:
                cache[key] = upload_texture(ctx, blend_layers(layers), mipmaps=True)
            self.textures[kind] = cache[key]

    def release(self) -> None:
        """Free the uniform buffer (textures belong to the shared cache)."""
        self.buffer.release()
