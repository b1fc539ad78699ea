"""The ``downsample`` effect node: a box-filtered copy of a texture at a smaller size.

Glow and bloom blur a reduced copy of the image (thesis 2.3: 1/2 to 1/4 of
the size with bilinear filtering), which makes the same Gaussian reach
further for a fraction of the reads. The macro expands into one 2D pass, one
``function`` node and the smaller texture; the GLSL works out the reduction
from the two sizes, so it needs to know neither.

No OpenGL, no document and no GUI here: the expansion is plain dicts.
"""

from __future__ import annotations

from codegen.glsl_types import CHANNEL_TYPES
from codegen.ir import SEMANTICS, TEXTURE_FORMATS
from nodes.macros import (
    COLOR_FORMATS,
    SWIZZLES,
    Expansion,
    MacroType,
    add_pass,
    check_color_format,
    check_size,
    spec_problems,
)
from nodes.registry import ParamSpec, PinSpec, register

FILTERS = ("box", "bilinear")
MASKS = ("none", "alpha")


def box_body(src: str, uv: str, result: str = "sum", mask: str = "none") -> list[str]:
    """GLSL statements that average, into ``vec4 result``, the texels of ``src`` under this pixel.

    The ratio of the source's size to this pass's viewport is the footprint
    of one output pixel in source texels; bilinear taps two texels apart,
    each placed where four texels meet, read that footprint with a quarter
    of the fetches. For a 2x reduction it is one tap, for 4x four taps (16
    texels); for equal sizes it is a plain copy. With ``mask == "alpha"``
    each tap's colour is weighted by its alpha (the glow mask of thesis
    2.3) and the result's alpha is 1.
    """
    return [
        f"    vec2 src_size = vec2(textureSize({src}, 0));",
        "    vec2 src_texel = 1.0 / src_size;",
        "    // source texels per output pixel, from the pass's own one-texel steps",
        "    vec2 ratio = src_size * vec2(tex_offset_hor.x, tex_offset_vert.y);",
        "    ivec2 taps = max(ivec2(ceil(ratio * 0.5 - 0.01)), ivec2(1));",
        f"    vec4 {result} = vec4(0.0);",
        "    for (int y = 0; y < taps.y; ++y) {",
        "        for (int x = 0; x < taps.x; ++x) {",
        "            vec2 offset = vec2(float(2 * x - (taps.x - 1)), float(2 * y - (taps.y - 1)));",
        f"            vec4 tap = texture({src}, {uv} + offset * src_texel);",
        f"            {result} += {'vec4(tap.rgb * tap.a, 1.0)' if mask == 'alpha' else 'tap'};",
        "        }",
        "    }",
        f"    {result} /= float(taps.x * taps.y);",
    ]


def downsample_function(name: str, channels: int = 4, filter: str = "box", mask: str = "none") -> str:
    """GLSL of ``T name(sampler2D src, vec2 uv)``: the reduced texel at ``uv``.

    Parameters
    ----------
    name : str
        The GLSL function name.
    channels : int
        Channels of the target texture (1 to 4); picks ``T``.
    filter : str
        ``"box"`` averages every source texel under the pixel;
        ``"bilinear"`` takes one bilinear tap (cheaper; skips texels
        beyond a 2x reduction).
    mask : str
        ``"alpha"`` multiplies each colour by its alpha (a glow mask) and
        sets alpha to 1; ``"none"`` keeps the texels as they are.

    Example
    -------
    >>> print(downsample_function("shrink", 3, "bilinear"))
    vec3 shrink(sampler2D src, vec2 uv)
    {
        return texture(src, uv).rgb;
    }
    """
    t = CHANNEL_TYPES[channels]
    swz = SWIZZLES[channels]
    lines = [f"{t} {name}(sampler2D src, vec2 uv)", "{"]
    if filter == "bilinear":
        if mask == "alpha":
            lines += ["    vec4 tap = texture(src, uv);", f"    return vec4(tap.rgb * tap.a, 1.0){swz};"]
        else:
            lines.append(f"    return texture(src, uv){swz};")
    else:
        lines += box_body("src", "uv", mask=mask)
        lines.append(f"    return sum{swz};")
    lines.append("}")
    return "\n".join(lines)


@register
class Downsample(MacroType):
    """A smaller, box-filtered copy of a texture (one 2D pass)."""

    type_name = "downsample"
    category = "effects"
    doc = "Reduces a texture to a smaller size with a box filter: one 2D pass and the smaller texture."
    params = (
        ParamSpec("size", "size", {"scale": 0.5}, doc="size of the result: {\"scale\": s} of the viewport or [w, h]"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS),
        ParamSpec("filter", "enum", "box", choices=FILTERS,
                  doc="box: average every texel under the pixel; bilinear: one bilinear tap"),
        ParamSpec("mask", "enum", "none", choices=MASKS,
                  doc="alpha: weight each colour by its alpha (a glow mask) and write alpha 1"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (PinSpec("image", "texture", optional=False, doc="the texture to reduce"),)
    output_pins = (PinSpec("read", "texture", multi=True, doc="the reduced texture (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        return check_color_format(params) + check_size(params) + spec_problems(cls, params, ("filter", "mask"))

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        channels = TEXTURE_FORMATS[p["format"]][0]
        exp = Expansion()
        fn = add_pass(exp, f"{node_id}_pass", downsample_function(f"{node_id}_reduce", channels, p["filter"], p["mask"]),
                      node_id, {"format": p["format"], "size": p["size"]}, p["semantics"])
        exp.input_map["image"] = [f"{fn}.src"]
        exp.output_map["read"] = f"{node_id}.read"
        return exp
