"""What a name in a graph or a generated shader may be, and the names a user symbol may not take.

Every name the user gives (node ids, pin and parameter names, the GLSL names
of uniforms, textures and functions) has the form :data:`IDENTIFIER_PATTERN`,
checked with :func:`is_identifier`; that form is also what makes
``"node.pin"`` unambiguous and node ids valid GLSL names.

Three groups of names are taken: the words GLSL itself owns (keywords,
words reserved for future use, built-in functions; every ``gl_`` name and
every name containing ``__``), and the names the passgraph generator declares itself (docs/generated-glsl.md):
built-in uniforms, attributes and their interpolated forms, the lights and
material blocks and the material accessors.

The sets cover every target the generator writes (GLSL 3.30 to 4.50 core and
GLSL ES 3.00), so a graph valid for one target does not break on another.
Data only: no OpenGL, no GUI, no imports from other layers.
"""

from __future__ import annotations

import re

#: The form of every name: a letter or ``_``, then letters, digits and ``_`` (a GLSL identifier).
IDENTIFIER_PATTERN = "[A-Za-z_][A-Za-z0-9_]*"
_IDENTIFIER = re.compile(rf"{IDENTIFIER_PATTERN}\Z")

_VECTOR_TYPES = [f"{p}vec{n}" for p in ("", "b", "i", "u", "d") for n in (2, 3, 4)]
_MATRIX_TYPES = [f"{p}mat{a}" for p in ("", "d") for a in (2, 3, 4)] + [
    f"{p}mat{a}x{b}" for p in ("", "d") for a in (2, 3, 4) for b in (2, 3, 4)
]
_SAMPLER_SHAPES = (
    "1D", "2D", "3D", "Cube", "2DRect", "1DArray", "2DArray", "CubeArray", "Buffer", "2DMS", "2DMSArray",
)
_OPAQUE_TYPES = (
    [f"{p}sampler{s}" for p in ("", "i", "u") for s in _SAMPLER_SHAPES]
    + [f"sampler{s}Shadow" for s in ("1D", "2D", "Cube", "2DRect", "1DArray", "2DArray", "CubeArray")]
    + [f"{p}image{s}" for p in ("", "i", "u") for s in _SAMPLER_SHAPES]
    + ["atomic_uint", "samplerExternalOES"]
)

#: Keywords of GLSL 3.30–4.50 and GLSL ES 3.00, types included.
KEYWORDS: frozenset[str] = frozenset(
    """
    attribute const uniform varying buffer shared coherent volatile restrict readonly writeonly
    layout centroid flat smooth noperspective patch sample subroutine
    break continue do for while switch case default if else discard return
    in out inout invariant precise precision lowp mediump highp
    float double int uint void bool true false struct
    """.split()
    + _VECTOR_TYPES
    + _MATRIX_TYPES
    + _OPAQUE_TYPES
)

#: Words GLSL reserves for future use (an error to use in every target).
RESERVED: frozenset[str] = frozenset(
    """
    common partition active asm class union enum typedef template this resource goto
    inline noinline public static extern external interface long short half fixed unsigned superp
    input output hvec2 hvec3 hvec4 fvec2 fvec3 fvec4 sampler3DRect filter sizeof cast namespace using
    iimage1D iimage2D uimage1D uimage2D
    """.split()
)

#: Built-in functions of GLSL 3.30–4.50 and GLSL ES 3.00 (desktop GLSL lets a
#: user function hide them, GLSL ES forbids it; either way it confuses readers).
BUILTIN_FUNCTIONS: frozenset[str] = frozenset(
    """
    radians degrees sin cos tan asin acos atan sinh cosh tanh asinh acosh atanh
    pow exp log exp2 log2 sqrt inversesqrt
    abs sign floor trunc round roundEven ceil fract mod modf min max clamp mix step smoothstep
    isnan isinf floatBitsToInt floatBitsToUint intBitsToFloat uintBitsToFloat fma frexp ldexp
    packUnorm2x16 packSnorm2x16 packUnorm4x8 packSnorm4x8 unpackUnorm2x16 unpackSnorm2x16
    unpackUnorm4x8 unpackSnorm4x8 packHalf2x16 unpackHalf2x16 packDouble2x32 unpackDouble2x32
    length distance dot cross normalize ftransform faceforward reflect refract
    matrixCompMult outerProduct transpose determinant inverse
    lessThan lessThanEqual greaterThan greaterThanEqual equal notEqual any all not
    uaddCarry usubBorrow umulExtended imulExtended bitfieldExtract bitfieldInsert bitfieldReverse
    bitCount findLSB findMSB
    textureSize textureQueryLod textureQueryLevels textureSamples
    texture textureProj textureLod textureOffset texelFetch texelFetchOffset textureProjOffset
    textureLodOffset textureProjLod textureProjLodOffset textureGrad textureGradOffset
    textureProjGrad textureProjGradOffset textureGather textureGatherOffset textureGatherOffsets
    texture1D texture1DProj texture1DLod texture1DProjLod texture2D texture2DProj texture2DLod
    texture2DProjLod texture3D texture3DProj texture3DLod texture3DProjLod textureCube textureCubeLod
    shadow1D shadow2D shadow1DProj shadow2DProj shadow1DLod shadow2DLod shadow1DProjLod shadow2DProjLod
    atomicCounterIncrement atomicCounterDecrement atomicCounter
    atomicAdd atomicMin atomicMax atomicAnd atomicOr atomicXor atomicExchange atomicCompSwap
    imageSize imageSamples imageLoad imageStore imageAtomicAdd imageAtomicMin imageAtomicMax
    imageAtomicAnd imageAtomicOr imageAtomicXor imageAtomicExchange imageAtomicCompSwap
    dFdx dFdy dFdxFine dFdyFine dFdxCoarse dFdyCoarse fwidth fwidthFine fwidthCoarse
    interpolateAtCentroid interpolateAtSample interpolateAtOffset noise1 noise2 noise3 noise4
    EmitStreamVertex EndStreamPrimitive EmitVertex EndPrimitive
    barrier memoryBarrier memoryBarrierAtomicCounter memoryBarrierBuffer memoryBarrierShared
    memoryBarrierImage groupMemoryBarrier
    """.split()
)

#: Built-in uniforms of docs/generated-glsl.md, in declaration order, with their types.
BUILTIN_UNIFORMS: dict[str, str] = {
    "model_matrix": "mat4",
    "view_matrix": "mat4",
    "projection_matrix": "mat4",
    "mv_matrix": "mat4",
    "mvp_matrix": "mat4",
    "normal_matrix": "mat3",
    "camera_position": "vec3",
    "time": "float",
    "frame": "int",
    "resolution": "vec2",
    "tex_offset_hor": "vec2",
    "tex_offset_vert": "vec2",
}

#: Standard vertex attributes and their types (``position`` is always an input of 3D passes).
ATTRIBUTE_TYPES: dict[str, str] = {
    "position": "vec3",
    "normal": "vec3",
    "tangent": "vec4",
    "texcoord": "vec2",
    "color": "vec4",
}

#: Material textures in flag-bit order: bit 24 + index marks that the texture exists.
MATERIAL_TEXTURES: tuple[str, ...] = (
    "diffuse", "ambient", "specular", "emissive", "shininess", "alpha", "normal", "height",
)
MATERIAL_SAMPLERS: tuple[str, ...] = tuple(f"material_{kind}_map" for kind in MATERIAL_TEXTURES)
MATERIAL_FLAG_BIT: dict[str, int] = {kind: 24 + i for i, kind in enumerate(MATERIAL_TEXTURES)}

#: Material accessors and their return types, in emission order.
MATERIAL_ACCESSORS: dict[str, str] = {
    "get_diffuse": "vec3",
    "get_ambient": "vec3",
    "get_specular": "vec3",
    "get_emissive": "vec3",
    "get_shininess": "float",
    "get_alpha": "float",
    "get_normal": "vec3",
}

#: Every name the generator declares itself, with what it is (for messages).
PROJECT_NAMES: dict[str, str] = {
    "main": "the shader entry point",
    **{name: "built-in uniform" for name in BUILTIN_UNIFORMS},
    **{name: "standard attribute" for name in ATTRIBUTE_TYPES},
    **{f"vs_{name}": "interpolated standard attribute" for name in ATTRIBUTE_TYPES},
    "Light": "light struct",
    "LightBlock": "lights uniform block",
    "lights": "lights array",
    "light_count": "built-in uniform",
    "MaterialBlock": "material uniform block",
    "material": "material block",
    "PassUniforms": "uniform block of the pass's uniforms (vulkan)",
    **{name: "material texture" for name in MATERIAL_SAMPLERS},
    **{name: "material accessor" for name in MATERIAL_ACCESSORS},
}

def is_identifier(name) -> bool:
    """True when ``name`` is a string of the form :data:`IDENTIFIER_PATTERN`.

    Examples
    --------
    >>> is_identifier("blur_h"), is_identifier("2x"), is_identifier(None)
    (True, False, False)
    """
    return isinstance(name, str) and _IDENTIFIER.match(name) is not None


def glsl_owner(name: str) -> str | None:
    """Say why GLSL itself owns ``name``, or return None when it is free.

    Examples
    --------
    >>> glsl_owner("filter")
    'a word GLSL reserves for future use'
    >>> glsl_owner("shade") is None
    True
    """
    if name in KEYWORDS:
        return "a GLSL keyword"
    if name in RESERVED:
        return "a word GLSL reserves for future use"
    if name in BUILTIN_FUNCTIONS:
        return "a GLSL built-in function"
    if name.startswith("gl_"):
        return "reserved by GLSL (names starting with 'gl_')"
    if "__" in name:
        return "reserved by GLSL (names containing '__')"
    return None


def project_owner(name: str) -> str | None:
    """Say which generated declaration owns ``name`` (``'built-in uniform'``...), or None."""
    return PROJECT_NAMES.get(name)
