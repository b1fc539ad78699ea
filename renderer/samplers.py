"""Give a moderngl texture the sampler state its :class:`codegen.ir.TextureSpec` asks for.

The state itself (which filter, which wrap mode, which compare function) is
decided by :func:`codegen.samplers.sampler_state`, the same rule ``plan.json``
writes; this module only sets it on the GL texture: filters and anisotropy
through moderngl, the wrap modes moderngl has no switch for (mirrored
repeat, clamp to border) and the border colour through ``renderer.gl``, and
the depth comparison of a ``sampler2DShadow`` through moderngl's
``compare_func``. It never creates textures.
"""

from __future__ import annotations

import ctypes

from codegen.samplers import SamplerState, sampler_state

# codegen.samplers' filter words -> GL enums
_FILTERS = {"nearest": 0x2600, "linear": 0x2601, "nearest_mipmap_nearest": 0x2700, "linear_mipmap_nearest": 0x2701,
            "nearest_mipmap_linear": 0x2702, "linear_mipmap_linear": 0x2703}
_WRAPS = {"clamp_to_edge": 0x812F, "repeat": 0x2901, "mirrored_repeat": 0x8370, "clamp_to_border": 0x812D}
# codegen.samplers' compare words -> moderngl's compare_func strings
_COMPARE_FUNCS = {"lequal": "<=", "less": "<", "gequal": ">=", "greater": ">", "equal": "==", "notequal": "!=",
                  "always": "1", "never": "0"}


def apply_sampler(tex, spec) -> SamplerState:
    """Set the sampler state of ``spec`` (a :class:`codegen.ir.TextureSpec`) on moderngl texture ``tex``.

    Anisotropy is clamped by moderngl to what the driver supports and is
    left alone where it has none.

    Returns
    -------
    codegen.samplers.SamplerState
        The state set.
    """
    state = sampler_state(spec)
    apply_state(tex, state)
    return state


def apply_state(tex, state: SamplerState) -> None:
    """Set ``state`` on moderngl texture ``tex`` (single-sampled, 2D)."""
    from renderer import gl as G

    tex.filter = (_FILTERS[state.min_filter], _FILTERS[state.mag_filter])
    if state.max_anisotropy > 1.0 and _anisotropic(tex.ctx):
        tex.anisotropy = state.max_anisotropy
    if state.compare_mode is not None:
        # a depth texture: a shadow sampler compares, any other reads depth as a value
        tex.compare_func = _COMPARE_FUNCS[state.compare_func] if state.compare_func else ""
    if state.wrap_s in ("repeat", "clamp_to_edge"):
        tex.repeat_x = tex.repeat_y = state.wrap_s == "repeat"
        return
    # moderngl has no mirrored-repeat or clamp-to-border switch: set them by hand
    gl = G.GL.get()
    gl.use_scratch_unit(tex.ctx)
    gl.glBindTexture(G.TEXTURE_2D, tex.glo)
    gl.glTexParameteri(G.TEXTURE_2D, G.TEXTURE_WRAP_S, _WRAPS[state.wrap_s])
    gl.glTexParameteri(G.TEXTURE_2D, G.TEXTURE_WRAP_T, _WRAPS[state.wrap_t])
    if state.border_color is not None:
        gl.glTexParameterfv(G.TEXTURE_2D, G.TEXTURE_BORDER_COLOR, (ctypes.c_float * 4)(*state.border_color))
    gl.glBindTexture(G.TEXTURE_2D, 0)


def border_color_of(tex) -> tuple[float, float, float, float]:
    """The border colour GL holds for moderngl texture ``tex`` (read back, for tests and checks)."""
    from renderer import gl as G

    gl = G.GL.get()
    out = (ctypes.c_float * 4)()
    gl.use_scratch_unit(tex.ctx)
    gl.glBindTexture(G.TEXTURE_2D, tex.glo)
    gl.glGetTexParameterfv(G.TEXTURE_2D, G.TEXTURE_BORDER_COLOR, out)
    gl.glBindTexture(G.TEXTURE_2D, 0)
    return tuple(out)


def _anisotropic(ctx) -> bool:
    ext = ctx.extensions
    return "GL_EXT_texture_filter_anisotropic" in ext or "GL_ARB_texture_filter_anisotropic" in ext
