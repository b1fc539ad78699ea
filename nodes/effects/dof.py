"""The ``dof`` effect node: depth of field by reverse mapping (a gather blur sized by the circle of confusion).

A thin lens focused at distance ``f`` images a point at distance ``z`` as a
disc whose diameter grows with ``|z - f| / z`` (thesis 2.5). The macro
expands into two 2D passes:

1. **circle of confusion** — reads the depth, turns it into a distance from
   the camera and writes the disc's radius, as a fraction of ``max_radius``,
   into a one-channel float texture;
2. **gather** — each pixel averages samples of the image on a disc of its
   own radius (a golden-angle spiral of ``samples`` points). A sample counts
   only as far as its *own* circle reaches back to the pixel, so a sharp
   object in front of a blurred background does not smear into it.

This is the "reverse mapping" of the thesis's survey (blur by the CoC, on the
GPU), as opposed to forward mapping (splatting discs) or the accumulation
buffer. A known limit of gathering: a blurred object in front of a sharp one
keeps a sharp silhouette.

Radii are given as fractions of the image height, as a lens's circle is a
fraction of its sensor, so an image looks the same at every resolution.

No OpenGL, no document and no GUI here: the expansion is plain dicts.
"""

from __future__ import annotations

import math

from codegen.ir import SEMANTICS
from nodes.glsl_types import float_literal
from nodes.macros import COLOR_FORMATS, Expansion, MacroType, add_pass, check_color_format, check_size, spec_problems
from nodes.registry import ParamSpec, PinSpec, register

DEPTH_KINDS = ("depth", "linear")
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


def _lit(x: float) -> str:
    return float_literal(round(float(x), 6))


def coc_function(name: str, focus_distance: float, focus_range: float, aperture: float, max_radius: float,
                 near: float, far: float, depth_kind: str = "depth") -> str:
    """GLSL of ``float name(sampler2D depth, vec2 uv)``: the circle of confusion at ``uv``.

    The result is the blur radius divided by ``max_radius`` (0 in focus, 1 at
    the largest blur), so it fits any texture format.

    Parameters
    ----------
    name : str
        The GLSL function name.
    focus_distance : float
        Distance from the camera that is sharp.
    focus_range : float
        Half the depth of the band around ``focus_distance`` kept fully sharp.
    aperture : float
        Blur radius of a point at infinity, as a fraction of the image
        height: the radius is ``aperture * (|z - focus| - range) / z``.
    max_radius : float
        Largest blur radius, as a fraction of the image height (near
        objects are clamped to it).
    near, far : float
        The camera's clip planes, to turn a depth buffer value into a distance.
    depth_kind : str
        ``"depth"``: the texture is a depth buffer (0..1, perspective);
        ``"linear"``: its red channel already holds the distance.

    Example
    -------
    >>> code = coc_function("coc", 5.0, 0.5, 0.015, 0.02, 0.1, 50.0)
    >>> code.splitlines()[0]
    'float coc(sampler2D depth, vec2 uv)'
    """
    if depth_kind == "linear":
        distance = "    float z = texture(depth, uv).r;"
    else:
        n, f = _lit(near), _lit(far)
        distance = "\n".join([
            "    // depth buffer value -> distance along the view axis (perspective projection)",
            "    float ndc = texture(depth, uv).r * 2.0 - 1.0;",
            f"    float z = 2.0 * {n} * {f} / ({f} + {n} - ndc * ({f} - {n}));",
        ])
    return "\n".join([
        f"float {name}(sampler2D depth, vec2 uv)",
        "{",
        f"    // focus at {_lit(focus_distance)} +- {_lit(focus_range)}, aperture {_lit(aperture)}, "
        f"at most {_lit(max_radius)} (of the image height)",
        distance,
        f"    float defocus = max(abs(z - {_lit(focus_distance)}) - {_lit(focus_range)}, 0.0);",
        f"    float radius = {_lit(aperture)} * defocus / max(z, 1e-4);",
        f"    return clamp(radius / {_lit(max_radius)}, 0.0, 1.0);",
        "}",
    ])


def gather_function(name: str, max_radius: float, samples: int = 32) -> str:
    """GLSL of ``vec4 name(sampler2D image, sampler2D coc, vec2 uv)``: the defocused colour.

    ``coc`` holds what :func:`coc_function` wrote; ``max_radius`` is the
    same fraction of the image height. The samples lie on a golden-angle
    spiral filling the pixel's disc evenly (radius ``sqrt`` of the sample's
    index), so any count covers the disc without rings; the direction is
    turned by a constant rotation per sample, so no sample needs a sine.

    Example
    -------
    >>> 'for (int i = 0; i < 24; ++i)' in gather_function("g", 0.02, 24)
    True
    """
    samples = max(1, int(samples))
    return "\n".join([
        f"vec4 {name}(sampler2D image, sampler2D coc, vec2 uv)",
        "{",
        f"    // reverse-mapped depth of field: {samples} samples on a golden-angle spiral",
        "    vec2 size = vec2(textureSize(image, 0));",
        "    vec2 texel = 1.0 / size;",
        "    // radii in pixels of the image: the texture holds fractions of max_radius",
        f"    float to_pixels = {_lit(max_radius)} * size.y;",
        "    float radius = texture(coc, uv).r * to_pixels;",
        "    vec4 center = textureLod(image, uv, 0.0);",
        "    if (radius < 0.5) {",
        "        return center;  // in focus: the disc is smaller than the pixel",
        "    }",
        "    vec4 sum = center;",
        "    float total = 1.0;",
        "    // the spiral's direction turns by the golden angle each sample: a rotation, no sin or cos",
        f"    const mat2 turn = mat2({_lit(math.cos(GOLDEN_ANGLE))}, {_lit(math.sin(GOLDEN_ANGLE))}, "
        f"{_lit(-math.sin(GOLDEN_ANGLE))}, {_lit(math.cos(GOLDEN_ANGLE))});",
        "    vec2 dir = vec2(1.0, 0.0);",
        f"    for (int i = 0; i < {samples}; ++i) {{",
        f"        float r = radius * sqrt((float(i) + 0.5) / {float_literal(float(samples))});",
        "        vec2 suv = uv + dir * r * texel;",
        "        dir = turn * dir;",
        "        // explicit level 0: these reads sit in non-uniform control flow, where",
        "        // implicit derivatives are undefined (and costly on software rasterisers)",
        "        float sample_radius = textureLod(coc, suv, 0.0).r * to_pixels;",
        "        // a sample contributes only where its own circle reaches this pixel:",
        "        // sharp foreground does not bleed into the blurred background",
        "        float w = clamp(sample_radius - r + 1.0, 0.0, 1.0);",
        "        sum += textureLod(image, suv, 0.0) * w;",
        "        total += w;",
        "    }",
        "    return sum / total;",
        "}",
    ])


@register
class Dof(MacroType):
    """Depth of field: circle of confusion from depth and a focal plane, then a gather blur."""

    type_name = "dof"
    category = "effects"
    doc = ("Depth of field: the circle of confusion from depth and a focal distance, "
           "then a blur of each pixel over its own circle (reverse mapping). Two 2D passes.")
    params = (
        ParamSpec("focus_distance", "float", 5.0, minimum=0.0, doc="distance from the camera that is sharp"),
        ParamSpec("focus_range", "float", 0.5, minimum=0.0, doc="half depth of the band kept fully sharp"),
        ParamSpec("aperture", "float", 0.015, minimum=0.0,
                  doc="blur radius of a point at infinity, as a fraction of the image height"),
        ParamSpec("max_radius", "float", 0.02, minimum=0.0005, maximum=0.1,
                  doc="largest blur radius, as a fraction of the image height"),
        ParamSpec("samples", "int", 32, minimum=1, maximum=256, doc="samples of the gather blur per pixel"),
        ParamSpec("depth_kind", "enum", "depth", choices=DEPTH_KINDS,
                  doc="depth: a depth buffer (needs near and far); linear: a texture holding the distance"),
        ParamSpec("near", "float", 0.01, minimum=0.0, doc="the camera's near plane (depth_kind depth)"),
        ParamSpec("far", "float", 100.0, minimum=0.0, doc="the camera's far plane (depth_kind depth)"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS),
        ParamSpec("size", "size", "viewport", doc="size of the result"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (
        PinSpec("image", "texture", optional=False, doc="the sharp image"),
        PinSpec("depth", "texture", optional=False, doc="its depth buffer (or linear distance, see depth_kind)"),
    )
    output_pins = (
        PinSpec("read", "texture", multi=True, doc="the defocused image (named after this node)"),
        PinSpec("coc", "texture", multi=True, doc="the circle of confusion, 0 (sharp) to 1 (max_radius)"),
    )

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = check_color_format(params) + check_size(params)
        problems += spec_problems(cls, params, ("focus_distance", "focus_range", "aperture", "near", "far",
                                                "max_radius", "samples", "depth_kind"))
        near, far = params.get("near"), params.get("far")
        if (params.get("depth_kind") == "depth" and not spec_problems(cls, params, ("near", "far"))
                and not 0 < near < far):
            problems.append(f"near and far must satisfy 0 < near < far (the camera's planes), "
                            f"got near {near} and far {far}")
        return problems

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        exp = Expansion()
        coc_tex = f"{node_id}_coc"
        coc_fn = add_pass(exp, f"{node_id}_coc_pass",
                          coc_function(f"{node_id}_circle", p["focus_distance"], p["focus_range"], p["aperture"],
                                       p["max_radius"], p["near"], p["far"], p["depth_kind"]),
                          coc_tex, {"format": "r16f", "size": p["size"]}, p["semantics"])
        gather_fn = add_pass(exp, f"{node_id}_blur_pass", gather_function(f"{node_id}_gather", p["max_radius"],
                                                                           p["samples"]),
                             node_id, {"format": p["format"], "size": p["size"]}, p["semantics"])
        exp.links.append((f"{coc_tex}.read", f"{gather_fn}.coc"))
        exp.input_map["image"] = [f"{gather_fn}.image"]
        exp.input_map["depth"] = [f"{coc_fn}.depth"]
        exp.output_map["read"] = f"{node_id}.read"
        exp.output_map["coc"] = f"{coc_tex}.read"
        return exp
