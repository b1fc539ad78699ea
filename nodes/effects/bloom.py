"""The ``bloom`` effect node: bright parts of an HDR image bleed light around them.

Thesis 2.3: bloom is glow whose mask comes from thresholding a bright image.
The expansion is a chain, all on float textures:

1. ``ID_bright`` (1/2 size): a box-filtered reduction of the image with a
   soft-knee threshold, keeping only what is brighter than ``threshold``;
2. for each of ``levels`` levels: a separable Gaussian (the ``blur`` macro's
   two passes), and before every level after the first a further 2x
   reduction (``ID_d1``, ``ID_d2`` ...) of the previous blurred level, so
   each level spreads twice as far as the one before for the same taps;
3. ``ID_combine`` (the image's size): the image plus ``strength`` times the
   average of the blurred levels, read with bilinear filtering.

The result is still HDR: follow it with ``tonemap``. Threshold, knee and
strength are uniforms, so they change without recompiling.

No OpenGL, no document and no GUI here: the expansion is plain dicts.
"""

from __future__ import annotations

from dataclasses import replace

from codegen.ir import SEMANTICS, TEXTURE_FORMATS
from nodes.effects.downsample import box_body, downsample_function
from nodes.macros import Blur, Expansion, MacroType, add_pass, check_size, spec_problems
from nodes.registry import ParamSpec, PinSpec, register


def bright_function(name: str, threshold: str, knee: str) -> str:
    """GLSL of ``vec4 name(sampler2D src, vec2 uv)``: reduced colour above the threshold.

    ``threshold`` and ``knee`` are GLSL expressions. Below
    ``threshold - knee`` the result is black, above ``threshold + knee``
    it is the colour minus the threshold (by its brightest channel), and in
    between a quadratic ramp joins the two, so the mask has no hard edge.
    """
    lines = [f"vec4 {name}(sampler2D src, vec2 uv)", "{"]
    lines += box_body("src", "uv")
    lines += [
        "    vec3 c = sum.rgb;",
        "    float brightness = max(c.r, max(c.g, c.b));",
        f"    float soft = clamp(brightness - {threshold} + {knee}, 0.0, 2.0 * {knee});",
        f"    soft = soft * soft / (4.0 * {knee} + 1e-5);",
        f"    float weight = max(soft, brightness - {threshold}) / max(brightness, 1e-5);",
        "    return vec4(c * weight, 1.0);",
        "}",
    ]
    return "\n".join(lines)


def combine_function(name: str, levels: int, strength: str) -> str:
    """GLSL of ``vec4 name(sampler2D src, sampler2D level0, ..., vec2 uv)``.

    Returns the image plus ``strength`` times the mean of the levels;
    bilinear filtering of the small levels does the upsampling.
    """
    samplers = ", ".join(f"sampler2D level{k}" for k in range(levels))
    taps = " + ".join(f"texture(level{k}, uv).rgb" for k in range(levels))
    return "\n".join([
        f"vec4 {name}(sampler2D src, {samplers}, vec2 uv)",
        "{",
        "    vec4 base = texture(src, uv);",
        f"    vec3 glow = ({taps}) * {1.0 / levels!r};",
        f"    return vec4(base.rgb + {strength} * glow, base.a);",
        "}",
    ])


# the chain's passes write colour with alpha, so its textures have four channels
RGBA_FORMATS = tuple(f for f, (ch, depth, _, _, _) in TEXTURE_FORMATS.items() if ch == 4 and not depth)


def level_size(k: int) -> dict:
    """Size of bloom level ``k``: half the viewport, then half again per level."""
    return {"scale": 0.5 ** (k + 1)}


@register
class Bloom(MacroType):
    """Bloom of an HDR texture: threshold, a chain of blurred reductions, and their sum."""

    type_name = "bloom"
    category = "effects"
    doc = ("Threshold an HDR image, blur it at several reduced sizes and add the result back: "
           "3 * levels + 1 2D passes. Follow with tonemap.")
    params = (
        ParamSpec("threshold", "float", 1.0, minimum=0.0, doc="brightness (brightest channel) where bloom starts"),
        ParamSpec("knee", "float", 0.5, minimum=0.0, doc="half width of the soft ramp around the threshold"),
        ParamSpec("strength", "float", 0.8, minimum=0.0, doc="how much of the blurred light is added back"),
        ParamSpec("levels", "int", 3, minimum=1, maximum=6, doc="reductions of the chain (1/2, 1/4, 1/8 ...)"),
        # handed to the blur macro for every level: its limits are the blur's own
        replace(Blur.param("radius"), doc="blur taps each side, per level"),
        replace(Blur.param("sigma"), doc="blur standard deviation in texels (0: radius / 2)"),
        ParamSpec("format", "enum", "rgba16f", choices=RGBA_FORMATS, doc="format of the chain and the result"),
        ParamSpec("size", "size", "viewport", doc="size of the result"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (PinSpec("image", "texture", optional=False, doc="the HDR image"),)
    output_pins = (PinSpec("read", "texture", multi=True, doc="the image with bloom added (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = check_size(params)
        if params.get("format") not in RGBA_FORMATS:
            problems.append(f"format must be a four-channel colour format ({', '.join(RGBA_FORMATS)}), "
                            f"got {params.get('format')!r}")
        return problems + spec_problems(cls, params, ("threshold", "knee", "strength", "sigma", "levels", "radius"))

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        levels, fmt, sem = int(p["levels"]), p["format"], p["semantics"]
        exp = Expansion()
        u = {k: f"{node_id}_{k}" for k in ("threshold", "knee", "strength")}
        for key, rng in (("threshold", [0.0, 8.0]), ("knee", [0.0, 4.0]), ("strength", [0.0, 4.0])):
            exp.nodes[u[key]] = {"type": "uniform",
                                 "params": {"type": "float", "value": float(p[key]), "ui_range": rng}}

        bright_pass = f"{node_id}_bright"
        bright_fn = add_pass(exp, bright_pass, bright_function(f"{node_id}_threshold_fn", u["threshold"], u["knee"]),
                             f"{node_id}_l0", {"format": fmt, "size": level_size(0)}, sem)
        exp.links += [(f"{u['threshold']}.value", f"{bright_pass}.uniforms"),
                      (f"{u['knee']}.value", f"{bright_pass}.uniforms")]

        blurred: list[str] = []
        source = f"{node_id}_l0"
        for k in range(levels):
            if k:
                down_fn = add_pass(exp, f"{node_id}_d{k}",
                                   downsample_function(f"{node_id}_reduce{k}", 4),
                                   f"{node_id}_l{k}", {"format": fmt, "size": level_size(k)}, sem)
                exp.links.append((f"{blurred[-1]}.read", f"{down_fn}.src"))
                source = f"{node_id}_l{k}"
            blur_id = f"{node_id}_b{k}"
            inner = Blur.expand(blur_id, {"radius": p["radius"], "sigma": p["sigma"], "format": fmt,
                                          "size": level_size(k), "semantics": sem})
            exp.nodes.update(inner.nodes)
            exp.links += list(inner.links)
            exp.links += [(f"{source}.read", pin) for pin in inner.input_map["image"]]
            blurred.append(inner.output_map["read"].split(".")[0])

        combine_pass = f"{node_id}_combine"
        combine_fn = add_pass(exp, combine_pass, combine_function(f"{node_id}_add", levels, u["strength"]),
                              node_id, {"format": fmt, "size": p["size"]}, sem)
        exp.links.append((f"{u['strength']}.value", f"{combine_pass}.uniforms"))
        exp.links += [(f"{tex}.read", f"{combine_fn}.level{k}") for k, tex in enumerate(blurred)]
        exp.input_map["image"] = [f"{bright_fn}.src", f"{combine_fn}.src"]
        exp.output_map["read"] = f"{node_id}.read"
        return exp
