"""Upload a data texture (noise, an SSAO kernel, a ``.npy`` array) as a moderngl texture.

The texels come from ``codegen.data_textures.texels``, the rule ``plan.json``
follows too; this module only uploads them at their format and sets the
sampler state. It renders nothing.
"""

from __future__ import annotations

import moderngl

from codegen.data_textures import DataTextureError, texels
from renderer.errors import RenderError
from renderer.samplers import apply_sampler

# the texel type of a format's suffix -> moderngl's dtype
_DTYPES = {"uint8": "f1", "float16": "f2", "float32": "f4"}


def upload_data_texture(ctx, spec) -> moderngl.Texture:
    """A texture holding the texels of data texture ``spec`` (a :class:`codegen.ir.TextureSpec` with ``data``).

    Raises
    ------
    RenderError
        The data cannot be made (a missing or malformed ``.npy`` file, say),
        naming the node.
    """
    try:
        array = texels(spec)
    except DataTextureError as exc:
        raise RenderError(f"data_texture '{spec.origin or spec.name}': {exc}", node=spec.origin or spec.name) from None
    h, w, channels = array.shape
    tex = ctx.texture((w, h), channels, array.tobytes(), dtype=_DTYPES[array.dtype.name])
    if spec.mipmaps:
        tex.build_mipmaps()
    apply_sampler(tex, spec)
    return tex
