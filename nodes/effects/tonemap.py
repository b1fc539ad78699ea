"""The ``tonemap`` effect node: HDR colour to displayable colour (exposure, curve, gamma).

An HDR image (a float texture whose values exceed 1) is scaled by an
exposure, compressed by a tone curve into [0, 1] and gamma-encoded, in one
2D pass. Exposure and gamma are uniforms, so the editor's sliders change
them without recompiling.

No OpenGL, no document and no GUI here: the expansion is plain dicts.
"""

from __future__ import annotations

from codegen.ir import SEMANTICS
from nodes.macros import COLOR_FORMATS, Expansion, MacroType, add_pass, check_color_format, check_size, spec_problems
from nodes.registry import ParamSpec, PinSpec, register

# operator -> GLSL statements mapping ``vec3 c`` (exposed HDR) to ``vec3 c`` in [0, 1]
CURVES: dict[str, list[str]] = {
    # Reinhard: c / (1 + c), every value stays below 1
    "reinhard": ["    c = c / (1.0 + c);"],
    # Narkowicz's fit of the ACES filmic curve
    "aces": ["    c = clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);"],
    # Hable's filmic curve (Uncharted 2), normalised by its value at white 11.2
    "hable": [
        "    const float A = 0.15, B = 0.50, C = 0.10, D = 0.20, E = 0.02, F = 0.30, W = 11.2;",
        "    vec3 x = 2.0 * c;",
        "    c = ((x * (A * x + C * B) + D * E) / (x * (A * x + B) + D * F)) - E / F;",
        "    float white = ((W * (A * W + C * B) + D * E) / (W * (A * W + B) + D * F)) - E / F;",
        "    c = clamp(c / white, 0.0, 1.0);",
    ],
    # exposure only: values above 1 clip
    "clamp": ["    c = clamp(c, 0.0, 1.0);"],
}


def tonemap_function(name: str, operator: str, exposure: str, gamma: str) -> str:
    """GLSL of ``vec4 name(sampler2D src, vec2 uv)``: the tone-mapped colour at ``uv``.

    ``exposure`` and ``gamma`` are GLSL expressions (uniform names in the
    macro); alpha is passed through.

    Example
    -------
    >>> print(tonemap_function("tm", "reinhard", "1.0", "2.2"))
    vec4 tm(sampler2D src, vec2 uv)
    {
        vec4 hdr = texture(src, uv);
        vec3 c = max(hdr.rgb * 1.0, vec3(0.0));
        c = c / (1.0 + c);
        return vec4(pow(c, vec3(1.0 / 2.2)), hdr.a);
    }
    """
    if operator not in CURVES:
        raise ValueError(f"unknown tone curve {operator!r} (expected one of {', '.join(CURVES)})")
    lines = [
        f"vec4 {name}(sampler2D src, vec2 uv)",
        "{",
        "    vec4 hdr = texture(src, uv);",
        f"    vec3 c = max(hdr.rgb * {exposure}, vec3(0.0));",
        *CURVES[operator],
        f"    return vec4(pow(c, vec3(1.0 / {gamma})), hdr.a);",
        "}",
    ]
    return "\n".join(lines)


@register
class Tonemap(MacroType):
    """Tone mapping of an HDR texture into a displayable one (one 2D pass)."""

    type_name = "tonemap"
    category = "effects"
    doc = "Maps an HDR texture to [0, 1]: exposure, a tone curve (Reinhard, ACES, Hable) and gamma."
    params = (
        ParamSpec("operator", "enum", "aces", choices=tuple(CURVES), doc="the tone curve"),
        ParamSpec("exposure", "float", 1.0, minimum=0.0, doc="linear scale applied before the curve"),
        ParamSpec("gamma", "float", 2.2, minimum=0.1, doc="display gamma (1: none)"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS),
        ParamSpec("size", "size", "viewport"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (PinSpec("image", "texture", optional=False, doc="the HDR texture"),)
    output_pins = (PinSpec("read", "texture", multi=True, doc="the tone-mapped texture (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        return check_color_format(params) + check_size(params) + spec_problems(
            cls, params, ("operator", "exposure", "gamma"))

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        exp = Expansion()
        exposure, gamma = f"{node_id}_exposure", f"{node_id}_gamma"
        pass_id = f"{node_id}_pass"
        fn = add_pass(exp, pass_id, tonemap_function(f"{node_id}_curve", p["operator"], exposure, gamma),
                      node_id, {"format": p["format"], "size": p["size"]}, p["semantics"])
        for uid, value, rng in ((exposure, p["exposure"], [0.0, 8.0]), (gamma, p["gamma"], [1.0, 3.0])):
            exp.nodes[uid] = {"type": "uniform", "params": {"type": "float", "value": float(value), "ui_range": rng}}
            exp.links.append((f"{uid}.value", f"{pass_id}.uniforms"))
        exp.input_map["image"] = [f"{fn}.src"]
        exp.output_map["read"] = f"{node_id}.read"
        return exp

