"""The few OpenGL entry points moderngl does not expose, called through ctypes.

moderngl covers buffers, programs, vertex arrays, colour textures, queries
and framebuffers; it has no stencil state, no per-attachment blending, no
depth-stencil or 32-bit float depth textures and no per-stage shader
compile, and no way to give vertex inputs their locations before a program
links. This module resolves exactly those functions from the driver (via
``eglGetProcAddress``, falling back to ``libGL``'s ``glXGetProcAddressARB``)
and nothing else. The pointers are glvnd dispatch stubs, so they act on
whatever context is current on the calling thread — the same one moderngl
uses.

It must never create contexts or GL objects behind moderngl's back except
where a caller asks for one explicitly, and it must never import GUI code.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, c_char_p, c_float, c_int, c_ubyte, c_uint, c_void_p

# GL enums used by the renderer (values from the OpenGL registry).
BLEND = 0x0BE2
CULL_FACE = 0x0B44
DEPTH_TEST = 0x0B71
STENCIL_TEST = 0x0B90
SCISSOR_TEST = 0x0C11
MULTISAMPLE = 0x809D
FRONT = 0x0404
BACK = 0x0405
FRONT_AND_BACK = 0x0408
COLOR = 0x1800
DEPTH = 0x1801
STENCIL = 0x1802
DEPTH_STENCIL = 0x84F9
TEXTURE_2D = 0x0DE1
TEXTURE0 = 0x84C0
TEXTURE_WRAP_S = 0x2802
TEXTURE_WRAP_T = 0x2803
MIRRORED_REPEAT = 0x8370
CLAMP_TO_BORDER = 0x812D
TEXTURE_BORDER_COLOR = 0x1004
TEXTURE_2D_MULTISAMPLE = 0x9100
FRAMEBUFFER = 0x8D40
READ_FRAMEBUFFER = 0x8CA8
DRAW_FRAMEBUFFER = 0x8CA9
FRAMEBUFFER_COMPLETE = 0x8CD5
STENCIL_ATTACHMENT = 0x8D20
COLOR_BUFFER_BIT = 0x4000
DEPTH_BUFFER_BIT = 0x0100
STENCIL_BUFFER_BIT = 0x0400
NEAREST = 0x2600
LINEAR = 0x2601
FLOAT = 0x1406
UNSIGNED_INT_24_8 = 0x84FA
DEPTH_COMPONENT = 0x1902
DEPTH_COMPONENT16 = 0x81A5
DEPTH_COMPONENT24 = 0x81A6
DEPTH_COMPONENT32F = 0x8CAC
DEPTH24_STENCIL8 = 0x88F0
TEXTURE_INTERNAL_FORMAT = 0x1003
TEXTURE_COMPARE_MODE = 0x884C
CULL_FACE_MODE = 0x0B45
BLEND_SRC_RGB = 0x80C9
BLEND_DST_RGB = 0x80C8
VERTEX_SHADER = 0x8B31
FRAGMENT_SHADER = 0x8B30
COMPILE_STATUS = 0x8B81
LINK_STATUS = 0x8B82
INFO_LOG_LENGTH = 0x8B84
SRGB8_ALPHA8 = 0x8C43

COMPARE = {
    "never": 0x0200, "less": 0x0201, "equal": 0x0202, "lequal": 0x0203, "less_equal": 0x0203,
    "greater": 0x0204, "notequal": 0x0205, "not_equal": 0x0205, "gequal": 0x0206,
    "greater_equal": 0x0206, "always": 0x0207,
}
STENCIL_OPS = {
    "keep": 0x1E00, "zero": 0, "replace": 0x1E01, "incr": 0x1E02, "decr": 0x1E03,
    "invert": 0x150A, "incr_wrap": 0x8507, "decr_wrap": 0x8508,
}
BLEND_FACTORS = {
    "zero": 0, "one": 1, "src_color": 0x0300, "one_minus_src_color": 0x0301,
    "src_alpha": 0x0302, "one_minus_src_alpha": 0x0303, "dst_alpha": 0x0304,
    "one_minus_dst_alpha": 0x0305, "dst_color": 0x0306, "one_minus_dst_color": 0x0307,
    "src_alpha_saturate": 0x0308, "constant_color": 0x8001, "one_minus_constant_color": 0x8002,
    "constant_alpha": 0x8003, "one_minus_constant_alpha": 0x8004,
}
BLEND_OPS = {
    "add": 0x8006, "subtract": 0x800A, "reverse_subtract": 0x800B, "min": 0x8007, "max": 0x8008,
}

_B4 = c_ubyte * 4

# name -> (restype, argtypes)
_SIGNATURES: dict[str, tuple] = {
    "glGetError": (c_uint, ()),
    "glGetIntegerv": (None, (c_uint, POINTER(c_int))),
    "glGetBooleanv": (None, (c_uint, POINTER(_B4))),
    "glGetBooleani_v": (None, (c_uint, c_uint, POINTER(_B4))),
    "glIsEnabled": (c_ubyte, (c_uint,)),
    "glIsEnabledi": (c_ubyte, (c_uint, c_uint)),
    "glEnable": (None, (c_uint,)),
    "glDisable": (None, (c_uint,)),
    "glEnablei": (None, (c_uint, c_uint)),
    "glDisablei": (None, (c_uint, c_uint)),
    "glCullFace": (None, (c_uint,)),
    "glDepthFunc": (None, (c_uint,)),
    "glDepthMask": (None, (c_ubyte,)),
    "glColorMaski": (None, (c_uint, c_ubyte, c_ubyte, c_ubyte, c_ubyte)),
    "glBlendFuncSeparate": (None, (c_uint, c_uint, c_uint, c_uint)),
    "glBlendEquationSeparate": (None, (c_uint, c_uint)),
    "glBlendFuncSeparatei": (None, (c_uint, c_uint, c_uint, c_uint, c_uint)),
    "glBlendEquationSeparatei": (None, (c_uint, c_uint, c_uint)),
    "glStencilFuncSeparate": (None, (c_uint, c_uint, c_int, c_uint)),
    "glStencilOpSeparate": (None, (c_uint, c_uint, c_uint, c_uint)),
    "glStencilMaskSeparate": (None, (c_uint, c_uint)),
    "glClear": (None, (c_uint,)),
    "glClearColor": (None, (c_float, c_float, c_float, c_float)),
    "glClearDepth": (None, (ctypes.c_double,)),
    "glClearStencil": (None, (c_int,)),
    "glClearBufferfv": (None, (c_uint, c_int, POINTER(c_float))),
    "glClearBufferiv": (None, (c_uint, c_int, POINTER(c_int))),
    "glBindTexture": (None, (c_uint, c_uint)),
    "glActiveTexture": (None, (c_uint,)),
    "glTexImage2D": (None, (c_uint, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint, c_void_p)),
    "glTexImage2DMultisample": (None, (c_uint, c_int, c_uint, c_int, c_int, c_ubyte)),
    "glTexParameteri": (None, (c_uint, c_uint, c_int)),
    "glTexParameterfv": (None, (c_uint, c_uint, POINTER(c_float))),
    "glGetTexParameterfv": (None, (c_uint, c_uint, POINTER(c_float))),
    "glGetTexLevelParameteriv": (None, (c_uint, c_int, c_uint, POINTER(c_int))),
    "glGetTexParameteriv": (None, (c_uint, c_uint, POINTER(c_int))),
    "glBindFramebuffer": (None, (c_uint, c_uint)),
    "glFramebufferTexture2D": (None, (c_uint, c_uint, c_uint, c_uint, c_int)),
    "glCheckFramebufferStatus": (c_uint, (c_uint,)),
    "glBlitFramebuffer": (None, (c_int, c_int, c_int, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint)),
    "glCreateShader": (c_uint, (c_uint,)),
    "glShaderSource": (None, (c_uint, c_int, POINTER(c_char_p), POINTER(c_int))),
    "glCompileShader": (None, (c_uint,)),
    "glGetShaderiv": (None, (c_uint, c_uint, POINTER(c_int))),
    "glGetShaderInfoLog": (None, (c_uint, c_int, POINTER(c_int), c_char_p)),
    "glDeleteShader": (None, (c_uint,)),
    "glBindAttribLocation": (None, (c_uint, c_uint, c_char_p)),
    "glLinkProgram": (None, (c_uint,)),
    "glGetProgramiv": (None, (c_uint, c_uint, POINTER(c_int))),
    "glGetProgramInfoLog": (None, (c_uint, c_int, POINTER(c_int), c_char_p)),
    "glGetUniformLocation": (c_int, (c_uint, c_char_p)),
    "glGetAttribLocation": (c_int, (c_uint, c_char_p)),
    "glGetUniformBlockIndex": (c_uint, (c_uint, c_char_p)),
}


class GLUnavailable(RuntimeError):
    """No library could resolve an OpenGL entry point (no EGL and no libGL)."""


def _resolver():
    """Return a function mapping a GL function name to its address."""
    for lib, getter in (("libEGL.so.1", "eglGetProcAddress"), ("libGL.so.1", "glXGetProcAddressARB")):
        try:
            handle = ctypes.CDLL(lib)
        except OSError:
            continue
        get = getattr(handle, getter)
        get.restype = c_void_p
        get.argtypes = [c_char_p]
        return lambda name, _get=get: _get(name.encode())
    raise GLUnavailable("neither libEGL.so.1 nor libGL.so.1 can be loaded "
                        "(on Debian: apt install libegl1 libegl-mesa0 libgl1-mesa-dri)")


class GL:
    """OpenGL functions resolved once per process; attribute access gives a callable.

    Examples
    --------
    >>> gl = GL.get()                                  # doctest: +SKIP
    >>> gl.glStencilFuncSeparate(FRONT_AND_BACK, COMPARE["always"], 1, 0xFF)  # doctest: +SKIP
    """

    _instance: GL | None = None

    def __init__(self):
        resolve = _resolver()
        for name, (restype, argtypes) in _SIGNATURES.items():
            address = resolve(name)
            if not address:
                # Missing in this driver (e.g. per-buffer blending before GL 4.0).
                setattr(self, name, None)
                continue
            proto = ctypes.CFUNCTYPE(restype, *argtypes)
            setattr(self, name, proto(address))

    @classmethod
    def get(cls) -> GL:
        """The process-wide function table, resolved on first use."""
        if cls._instance is None:
            cls._instance = GL()
        return cls._instance

    # -- small typed helpers used by the renderer and its tests ---------------
    def get_int(self, pname: int) -> int:
        """``glGetIntegerv`` for one value."""
        value = c_int()
        self.glGetIntegerv(pname, ctypes.byref(value))
        return value.value

    def is_enabled(self, cap: int, index: int | None = None) -> bool:
        """``glIsEnabled`` / ``glIsEnabledi``."""
        if index is None:
            return bool(self.glIsEnabled(cap))
        return bool(self.glIsEnabledi(cap, index))

    def use_scratch_unit(self, ctx) -> None:
        """Make the last texture unit active, as moderngl does for its own uploads.

        Binding a texture there to change it by hand leaves the units the
        renderer's passes sample from alone.
        """
        self.glActiveTexture(TEXTURE0 + ctx.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"] - 1)

    def clear_color(self, drawbuffer: int, rgba) -> None:
        """Clear one colour attachment of the bound draw framebuffer (honours its colour mask)."""
        self.glClearBufferfv(COLOR, drawbuffer, (c_float * 4)(*rgba))

    def clear_depth(self, depth: float) -> None:
        """Clear the bound depth buffer (honours the depth write mask)."""
        self.glClearBufferfv(DEPTH, 0, (c_float * 1)(depth))

    def clear_stencil(self, value: int) -> None:
        """Clear the bound stencil buffer (honours the stencil write mask)."""
        self.glClearBufferiv(STENCIL, 0, (c_int * 1)(value))

    def compile_status(self, stage: int, source: str) -> tuple[bool, str]:
        """Compile one shader stage on its own and return (ok, info log).

        Used only to report every stage's status when moderngl's combined
        compile-and-link stops at the first failing stage.
        """
        shader = self.glCreateShader(stage)
        data = source.encode()
        self.glShaderSource(shader, 1, (c_char_p * 1)(data), (c_int * 1)(len(data)))
        self.glCompileShader(shader)
        status = c_int()
        self.glGetShaderiv(shader, COMPILE_STATUS, ctypes.byref(status))
        length = c_int()
        self.glGetShaderiv(shader, INFO_LOG_LENGTH, ctypes.byref(length))
        log = ""
        if length.value > 1:
            buf = ctypes.create_string_buffer(length.value)
            self.glGetShaderInfoLog(shader, length.value, None, buf)
            log = buf.value.decode(errors="replace")
        self.glDeleteShader(shader)
        return bool(status.value), log

    def relink_with_attribute_locations(self, program: int, locations: dict[str, int]) -> tuple[bool, str]:
        """Bind vertex inputs to ``locations`` (``glBindAttribLocation``) and link ``program`` again.

        The bindings take effect at the next link, so the program is linked
        once more; its uniforms' values are reset by that, which is why only
        a program no value was set in yet is relinked. Returns (ok, info log).
        """
        for name, location in locations.items():
            self.glBindAttribLocation(program, location, name.encode())
        self.glLinkProgram(program)
        status = c_int()
        self.glGetProgramiv(program, LINK_STATUS, ctypes.byref(status))
        log = ""
        if not status.value:
            length = c_int()
            self.glGetProgramiv(program, INFO_LOG_LENGTH, ctypes.byref(length))
            if length.value > 1:
                buf = ctypes.create_string_buffer(length.value)
                self.glGetProgramInfoLog(program, length.value, None, buf)
                log = buf.value.decode(errors="replace")
        return bool(status.value), log

    def uniform_location(self, program: int, name: str) -> int:
        """``glGetUniformLocation``: -1 when the program has no such active uniform."""
        return int(self.glGetUniformLocation(program, name.encode()))

    def uniform_block_index(self, program: int, name: str) -> int:
        """``glGetUniformBlockIndex`` (``0xFFFFFFFF`` when there is no such block)."""
        return int(self.glGetUniformBlockIndex(program, name.encode()))

    def attribute_location(self, program: int, name: str) -> int:
        """``glGetAttribLocation``: where the linked ``program`` reads vertex input ``name`` (-1: nowhere)."""
        return int(self.glGetAttribLocation(program, name.encode()))
