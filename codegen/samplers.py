"""Sampler state: how a texture is filtered, wrapped and compared when a shader samples it.

A :class:`codegen.ir.TextureSpec` carries the graph's words (``filter``,
``min_filter``, ``wrap``, ``border_color``, ``anisotropy``, ``compare``,
``mipmaps``); :func:`sampler_state` turns them into the GL sampler state an
engine sets (the renderer through ``renderer.samplers``, another engine from
``plan.json``), and :func:`sampler_type` names the GLSL type that reads the
texture: ``sampler2DShadow`` for a depth texture with a compare function
(hardware percentage-closer filtering), else ``sampler2D``.

This module is the one home of those rules and of the words they accept;
the node types list their choices from here. No OpenGL here.
"""

from __future__ import annotations

from dataclasses import dataclass

# the graph's wrap words, and the GL wrap mode each means
WRAPS = ("clamp", "repeat", "mirror", "border")
GL_WRAPS = {"clamp": "clamp_to_edge", "repeat": "repeat", "mirror": "mirrored_repeat", "border": "clamp_to_border"}
# magnification filters (also the default minification filter)
FILTERS = ("linear", "nearest")
# minification filters: "auto" follows ``filter`` and ``mipmaps``
MIN_FILTERS = ("auto", "nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
               "nearest_mipmap_linear", "linear_mipmap_linear")
# depth comparison functions of a shadow sampler; "none" reads depth as a plain value
COMPARES = ("none", "lequal", "less", "gequal", "greater", "equal", "notequal", "always", "never")
# the most anisotropy a graph may ask for (GL_MAX_TEXTURE_MAX_ANISOTROPY is at least 16 where it exists)
MAX_ANISOTROPY = 16.0


@dataclass(frozen=True)
class SamplerState:
    """The GL sampler state of one texture, GL names in lower case without ``GL_``.

    ``border_color`` is set only with ``clamp_to_border`` wrapping;
    ``compare_mode`` is ``"compare_ref_to_texture"`` for a shadow sampler,
    ``"none"`` for a depth texture read as a value and None for a colour
    texture; ``compare_func`` is the function of a shadow sampler, else None.
    ``max_anisotropy`` 1 is plain filtering; an engine without anisotropic
    filtering ignores it.
    """

    min_filter: str
    mag_filter: str
    wrap_s: str
    wrap_t: str
    mipmaps: bool
    border_color: tuple | None = None
    max_anisotropy: float = 1.0
    compare_mode: str | None = None
    compare_func: str | None = None

    def as_dict(self) -> dict:
        """The state as ``plan.json`` writes it (docs/plan.md, "Textures")."""
        return {"min_filter": self.min_filter, "mag_filter": self.mag_filter, "wrap_s": self.wrap_s,
                "wrap_t": self.wrap_t, "mipmaps": self.mipmaps,
                "border_color": None if self.border_color is None else list(self.border_color),
                "max_anisotropy": self.max_anisotropy, "compare_mode": self.compare_mode,
                "compare_func": self.compare_func}


def min_filter(filter: str, mipmaps: bool, chosen: str = "auto") -> str:
    """The minification filter: ``chosen`` unless it is ``"auto"``, else one that follows ``filter``.

    Examples
    --------
    >>> min_filter("linear", True)
    'linear_mipmap_linear'
    >>> min_filter("nearest", False, "linear")
    'linear'
    """
    if chosen != "auto":
        return chosen
    one = "nearest" if filter == "nearest" else "linear"
    if mipmaps:
        return "nearest_mipmap_nearest" if one == "nearest" else "linear_mipmap_linear"
    return one


def sampler_state(tex) -> SamplerState:
    """The sampler state of texture ``tex`` (a :class:`codegen.ir.TextureSpec`).

    A mipmapped ``min_filter`` is kept only with ``mipmaps`` on (without
    mip levels such a texture would be incomplete and sample black).

    Examples
    --------
    >>> from codegen.ir import TextureSpec
    >>> s = sampler_state(TextureSpec("m", kind="depth", format="depth24", wrap="border",
    ...                               border_color=(1.0, 1.0, 1.0, 1.0), compare="lequal"))
    >>> s.wrap_s, s.border_color, s.compare_mode, s.compare_func
    ('clamp_to_border', (1.0, 1.0, 1.0, 1.0), 'compare_ref_to_texture', 'lequal')
    """
    mips = bool(tex.mipmaps)
    chosen = tex.min_filter if mips or "mipmap" not in tex.min_filter else "auto"
    mag = "nearest" if tex.filter == "nearest" else "linear"
    wrap = GL_WRAPS.get(tex.wrap, "clamp_to_edge")
    border = tuple(float(c) for c in tex.border_color) if tex.wrap == "border" else None
    shadow = tex.is_depth and tex.compare != "none"
    compare_mode = ("compare_ref_to_texture" if shadow else "none") if tex.is_depth else None
    return SamplerState(min_filter=min_filter(tex.filter, mips, chosen), mag_filter=mag, wrap_s=wrap, wrap_t=wrap,
                        mipmaps=bool(tex.mipmaps), border_color=border, max_anisotropy=float(tex.anisotropy),
                        compare_mode=compare_mode, compare_func=tex.compare if shadow else None)


# every GLSL sampler type a texture is read as, and so a function parameter may take a texture
SAMPLER_TYPES = ("sampler2D", "sampler2DShadow", "samplerCube")


def sampler_type(tex) -> str:
    """The GLSL type that reads ``tex``: ``samplerCube`` for a cube texture, ``sampler2DShadow`` for a
    compared depth texture, else ``sampler2D``."""
    if getattr(tex, "shape", "2d") == "cube":
        return "samplerCube"
    return "sampler2DShadow" if tex.is_depth and tex.compare != "none" else "sampler2D"
