"""The ``fxaa`` effect node: fast approximate antialiasing in one 2D pass.

FXAA (thesis 2.4) smooths the stair steps of an already rendered image using
its luminance only: where the local contrast is high enough it decides
whether the edge runs horizontally or vertically, walks along it in both
directions to find where it ends, and re-reads the image up to half a texel
across the edge: most near the nearer end of the run, where the stair step
is, fading to nothing at its middle. A second, sub-pixel term blurs isolated
one-pixel features. It needs no geometry and no extra samples, only the
finished image.

The macro expands into one ``pass2d``, one ``function`` node and the result
texture. The thresholds are written into the GLSL as literals (a parameter
change re-expands the macro), like the ``blur`` macro's weights.

No OpenGL, no document and no GUI here: the expansion is plain dicts.
"""

from __future__ import annotations

from codegen.ir import SEMANTICS
from nodes.glsl_types import float_literal
from nodes.macros import COLOR_FORMATS, Expansion, MacroType, add_pass, check_color_format, check_size, spec_problems
from nodes.registry import ParamSpec, PinSpec, register

# Search distance multipliers along the edge: one-texel steps first, then
# longer strides, so a long, shallow step is found in a dozen reads.
SEARCH_STEPS = (1.0, 1.0, 1.0, 1.0, 1.0, 1.5, 2.0, 2.0, 2.0, 2.0, 4.0, 8.0)


def _search_steps(count: int) -> str:
    """The walk along the edge after its first step, unrolled with the stride of each step as a literal.

    Unrolled on purpose: a loop indexing a table of strides costs software
    rasterisers (llvmpipe) several times the reads themselves.
    """
    lines = []
    for stride in SEARCH_STEPS[1:count]:
        k = float_literal(stride)
        lines += [
            "    if (!(done_neg && done_pos)) {",
            "        if (!done_neg) {",
            f"            uv_neg -= along * {k};",
            "            end_neg = dot(textureLod(image, uv_neg, 0.0).rgb, luma_weights) - luma_local;",
            "            done_neg = abs(end_neg) >= grad_scaled;",
            "        }",
            "        if (!done_pos) {",
            f"            uv_pos += along * {k};",
            "            end_pos = dot(textureLod(image, uv_pos, 0.0).rgb, luma_weights) - luma_local;",
            "            done_pos = abs(end_pos) >= grad_scaled;",
            "        }",
            "    }",
        ]
    return "\n".join(lines)


def fxaa_function(name: str, edge_threshold: float = 0.125, edge_threshold_min: float = 0.0312,
                  subpix: float = 0.75, search: int = 12) -> str:
    """GLSL of ``vec4 name(sampler2D image, vec2 uv)``: the antialiased colour at ``uv``.

    Parameters
    ----------
    name : str
        The GLSL function name. The luminance is computed inline, so the
        node stays one self-contained function.
    edge_threshold : float
        Local contrast, relative to the brightest neighbour, below which a
        pixel is left alone (0.063 slow and thorough … 0.333 fast).
    edge_threshold_min : float
        Absolute contrast below which dark areas are left alone.
    subpix : float
        Amount of sub-pixel smoothing, 0 (off) to 1 (soft).
    search : int
        Reads in each direction along an edge (1 to 12).

    Returns
    -------
    str
        One whole GLSL function. The image must be sampled with linear
        filtering: the final read lands between texels on purpose.

    Example
    -------
    >>> code = fxaa_function("aa")
    >>> code.splitlines()[0]
    'vec4 aa(sampler2D image, vec2 uv)'
    """
    search = max(1, min(int(search), len(SEARCH_STEPS)))
    et = float_literal(round(float(edge_threshold), 6))
    etm = float_literal(round(float(edge_threshold_min), 6))
    sp = float_literal(round(float(subpix), 6))
    return f"""vec4 {name}(sampler2D image, vec2 uv)
{{
    // FXAA: edge threshold {et}, minimum {etm}, sub-pixel {sp}, {search} search steps
    // every read at level 0: most of them sit in non-uniform control flow, where
    // implicit derivatives are undefined (and costly on software rasterisers)
    const vec3 luma_weights = vec3(0.299, 0.587, 0.114);
    vec2 texel = 1.0 / vec2(textureSize(image, 0));
    vec4 center = textureLod(image, uv, 0.0);
    float luma_m = dot(center.rgb, luma_weights);
    float luma_n = dot(textureLod(image, uv + vec2(0.0, texel.y), 0.0).rgb, luma_weights);
    float luma_s = dot(textureLod(image, uv - vec2(0.0, texel.y), 0.0).rgb, luma_weights);
    float luma_e = dot(textureLod(image, uv + vec2(texel.x, 0.0), 0.0).rgb, luma_weights);
    float luma_w = dot(textureLod(image, uv - vec2(texel.x, 0.0), 0.0).rgb, luma_weights);
    float luma_min = min(luma_m, min(min(luma_n, luma_s), min(luma_e, luma_w)));
    float luma_max = max(luma_m, max(max(luma_n, luma_s), max(luma_e, luma_w)));
    float range = luma_max - luma_min;
    // flat areas (relative or absolute contrast too low) stay as they are
    if (range < max({etm}, luma_max * {et})) {{
        return center;
    }}
    float luma_ne = dot(textureLod(image, uv + texel, 0.0).rgb, luma_weights);
    float luma_sw = dot(textureLod(image, uv - texel, 0.0).rgb, luma_weights);
    float luma_nw = dot(textureLod(image, uv + vec2(-texel.x, texel.y), 0.0).rgb, luma_weights);
    float luma_se = dot(textureLod(image, uv + vec2(texel.x, -texel.y), 0.0).rgb, luma_weights);

    // sub-pixel aliasing: how much the centre differs from its 3x3 neighbourhood
    float luma_avg = (2.0 * (luma_n + luma_s + luma_e + luma_w) + luma_ne + luma_nw + luma_se + luma_sw) / 12.0;
    float subpix_a = clamp(abs(luma_avg - luma_m) / range, 0.0, 1.0);
    float subpix_b = smoothstep(0.0, 1.0, subpix_a);
    float subpix_offset = subpix_b * subpix_b * {sp};

    // orientation: second differences across rows (a horizontal edge) against columns
    float across_rows = abs(luma_nw + luma_sw - 2.0 * luma_w) + 2.0 * abs(luma_n + luma_s - 2.0 * luma_m)
                      + abs(luma_ne + luma_se - 2.0 * luma_e);
    float across_cols = abs(luma_nw + luma_ne - 2.0 * luma_n) + 2.0 * abs(luma_w + luma_e - 2.0 * luma_m)
                      + abs(luma_sw + luma_se - 2.0 * luma_s);
    bool horizontal = across_rows >= across_cols;

    // which side of the pixel the edge lies on: the neighbour with the larger step
    float luma_neg = horizontal ? luma_s : luma_w;
    float luma_pos = horizontal ? luma_n : luma_e;
    float grad_neg = abs(luma_neg - luma_m);
    float grad_pos = abs(luma_pos - luma_m);
    float step_across = horizontal ? texel.y : texel.x;
    float luma_local;
    if (grad_neg >= grad_pos) {{
        step_across = -step_across;
        luma_local = 0.5 * (luma_neg + luma_m);
    }} else {{
        luma_local = 0.5 * (luma_pos + luma_m);
    }}
    float grad_scaled = 0.25 * max(grad_neg, grad_pos);

    // walk along the edge, half a texel across it, in both directions until it ends
    vec2 edge_uv = uv;
    vec2 along;
    if (horizontal) {{
        edge_uv.y += 0.5 * step_across;
        along = vec2(texel.x, 0.0);
    }} else {{
        edge_uv.x += 0.5 * step_across;
        along = vec2(0.0, texel.y);
    }}
    vec2 uv_neg = edge_uv - along;
    vec2 uv_pos = edge_uv + along;
    float end_neg = dot(textureLod(image, uv_neg, 0.0).rgb, luma_weights) - luma_local;
    float end_pos = dot(textureLod(image, uv_pos, 0.0).rgb, luma_weights) - luma_local;
    bool done_neg = abs(end_neg) >= grad_scaled;
    bool done_pos = abs(end_pos) >= grad_scaled;
{_search_steps(search)}
    // the nearer end decides; blend only when the luma there changes the way the centre's does
    float dist_neg = horizontal ? (uv.x - uv_neg.x) : (uv.y - uv_neg.y);
    float dist_pos = horizontal ? (uv_pos.x - uv.x) : (uv_pos.y - uv.y);
    bool nearer_neg = dist_neg < dist_pos;
    float dist = min(dist_neg, dist_pos);
    float span = dist_neg + dist_pos;
    float edge_offset = 0.5 - dist / span;
    bool center_darker = luma_m < luma_local;
    bool right_way = ((nearer_neg ? end_neg : end_pos) < 0.0) != center_darker;
    float offset = max(right_way ? edge_offset : 0.0, subpix_offset);

    vec2 final_uv = uv;
    if (horizontal) {{
        final_uv.y += offset * step_across;
    }} else {{
        final_uv.x += offset * step_across;
    }}
    return vec4(textureLod(image, final_uv, 0.0).rgb, center.a);
}}"""


@register
class Fxaa(MacroType):
    """FXAA: antialiasing of a finished image from its luminance, in one 2D pass."""

    type_name = "fxaa"
    category = "effects"
    doc = ("Fast approximate antialiasing: finds high-contrast edges in the image's luminance, "
           "walks along them and blends across them. One 2D pass.")
    params = (
        ParamSpec("edge_threshold", "float", 0.125, minimum=0.0, maximum=1.0,
                  doc="contrast, relative to the brightest neighbour, needed to process a pixel"),
        ParamSpec("edge_threshold_min", "float", 0.0312, minimum=0.0, maximum=1.0,
                  doc="absolute contrast below which dark pixels are skipped"),
        ParamSpec("subpix", "float", 0.75, minimum=0.0, maximum=1.0, doc="sub-pixel smoothing, 0 (off) to 1"),
        ParamSpec("search", "int", 12, minimum=1, maximum=len(SEARCH_STEPS),
                  doc="reads along an edge in each direction"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS),
        ParamSpec("size", "size", "viewport", doc="size of the result (normally the image's own)"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (PinSpec("image", "texture", optional=False,
                          doc="the aliased image (sampled with linear filtering)"),)
    output_pins = (PinSpec("read", "texture", multi=True, doc="the antialiased image (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        return check_color_format(params) + check_size(params) + spec_problems(
            cls, params, ("edge_threshold", "edge_threshold_min", "subpix", "search"))

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        exp = Expansion()
        code = fxaa_function(f"{node_id}_fxaa", p["edge_threshold"], p["edge_threshold_min"],
                             p["subpix"], p["search"])
        fn = add_pass(exp, f"{node_id}_pass", code, node_id, {"format": p["format"], "size": p["size"]},
                      p["semantics"])
        exp.input_map["image"] = [f"{fn}.image"]
        exp.output_map["read"] = f"{node_id}.read"
        return exp
