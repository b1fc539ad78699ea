"""The ``ssao`` effect node: screen-space ambient occlusion from a view-space G-buffer.

Thesis 2.x (ambient occlusion): for each pixel, points of a hemisphere
kernel around the surface are projected into the screen and compared with
the depth stored there; the share of points that lie behind the stored
surface is how occluded the pixel is, ``Ia = 1/N sum v(p, w_i) (N . w_i)``
(the kernel is cosine-weighted, so the ``N . w`` factor is in the
distribution of the points). The expansion is:

* ``ID_kernel``, a ``vec3[samples]`` uniform: the hemisphere kernel,
  generated here from ``seed`` (denser near the centre, all above the
  tangent plane);
* ``ID_pass``: a 2D pass that reads the positions and normals and writes
  the raw occlusion into ``ID_raw``. The kernel is turned about the normal
  by one of 16 angles laid out in a 4x4 tile (a Bayer pattern), which
  trades banding for a fine regular noise;
* ``ID_blur``: a 4x4 box filter, exactly one period of that tile, so the
  noise averages out; it writes the texture ``ID`` (1 = open, 0 = occluded).

The positions texture must hold view-space positions with ``w = 1`` where
there is geometry and ``w = 0`` elsewhere (give it ``nearest`` filtering, so
a lookup at an edge never blends a near and a far surface), the normals
texture view-space normals; the camera must be the one that rendered them
(its projection matrix maps kernel points to the screen).

No OpenGL, no document and no GUI here: the expansion is plain dicts.
"""

from __future__ import annotations

import math
import random

from codegen.ir import SEMANTICS
from nodes.macros import COLOR_FORMATS, Expansion, MacroType, add_pass, check_color_format, check_size, spec_problems
from nodes.registry import ParamSpec, PinSpec, register

# 4x4 Bayer matrix: neighbouring pixels get very different kernel rotations
BAYER4 = (0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5)
MIN_ELEVATION = 0.15  # smallest z of a kernel direction: points on the tangent plane self-occlude


def hemisphere_kernel(samples: int, seed: int = 1) -> list[list[float]]:
    """Points in the unit hemisphere about +z for an SSAO kernel.

    Directions are cosine-weighted (so the kernel's mean already carries
    the ``N . w`` of the occlusion integral) and kept above
    ``MIN_ELEVATION``; lengths grow with the index from 0.1 to 1,
    quadratically, so more points sit near the centre where occlusion
    matters most. Deterministic for a given ``seed``.

    Example
    -------
    >>> k = hemisphere_kernel(8, seed=3)
    >>> len(k), all(p[2] > 0 and math.dist(p, (0, 0, 0)) <= 1.0 for p in k)
    (8, True)
    """
    rng = random.Random(seed)
    points = []
    for i in range(samples):
        while True:
            u1, u2 = rng.random(), rng.random()
            z = math.sqrt(1.0 - u1)
            if z >= MIN_ELEVATION:
                break
        r = math.sqrt(u1)
        phi = 2.0 * math.pi * u2
        t = (i + rng.random()) / samples
        length = 0.1 + 0.9 * t * t
        points.append([round(length * r * math.cos(phi), 6), round(length * r * math.sin(phi), 6),
                       round(length * z, 6)])
    return points


def occlusion_function(name: str, samples: int, kernel: str, radius: str, bias: str, power: str) -> str:
    """GLSL of ``float name(sampler2D positions, sampler2D normals, vec2 uv)``: 1 open, 0 occluded.

    ``kernel`` names the ``vec3[samples]`` uniform; ``radius``, ``bias``
    and ``power`` are GLSL expressions. Uses ``projection_matrix``, so the
    pass needs the camera that rendered the G-buffer.
    """
    order = ", ".join(str(v) for v in BAYER4)
    return "\n".join([
        f"float {name}(sampler2D positions, sampler2D normals, vec2 uv)",
        "{",
        "    vec4 p = texture(positions, uv);",
        "    if (p.w == 0.0)",
        "        return 1.0;  // background: nothing here to occlude",
        "    vec3 n = normalize(texture(normals, uv).xyz);",
        "    // turn the kernel about the normal by an angle from a 4x4 tile; the blur averages the tile away",
        f"    const int order[16] = int[16]({order});",
        "    ivec2 cell = ivec2(gl_FragCoord.xy) % 4;",
        "    float angle = float(order[cell.y * 4 + cell.x]) * (6.28318530718 / 16.0);",
        "    vec3 r = vec3(cos(angle), sin(angle), 0.0);",
        "    vec3 t = r - n * dot(r, n);",
        "    if (dot(t, t) < 1e-4)",
        "        t = vec3(0.0, -r.y, r.x) - n * dot(vec3(0.0, -r.y, r.x), n);  // r was along n",
        "    t = normalize(t);",
        "    mat3 tbn = mat3(t, cross(n, t), n);",
        "    float occluded = 0.0;",
        f"    for (int i = 0; i < {samples}; ++i) {{",
        f"        vec3 s = p.xyz + tbn * ({kernel}[i] * {radius});",
        "        vec4 clip = projection_matrix * vec4(s, 1.0);",
        "        vec2 suv = clip.xy / clip.w * 0.5 + 0.5;",
        "        vec4 q = texture(positions, suv);",
        "        if (q.w == 0.0)",
        "            continue;",
        "        // a surface far in front of the point (another object) fades out instead of darkening a halo",
        f"        float range = smoothstep(0.0, 1.0, {radius} / max(abs(p.z - q.z), 1e-4));",
        f"        occluded += (q.z >= s.z + {bias} ? 1.0 : 0.0) * range;",
        "    }",
        f"    return pow(clamp(1.0 - occluded / {float(samples)!r}, 0.0, 1.0), {power});",
        "}",
    ])


def box4_function(name: str) -> str:
    """GLSL of ``float name(sampler2D src, vec2 uv)``: the mean of a 4x4 block of texels.

    Four bilinear taps, each between four texels, cover texels -2..1 on
    both axes: one period of the 4x4 rotation tile.
    """
    return "\n".join([
        f"float {name}(sampler2D src, vec2 uv)",
        "{",
        "    vec2 texel = 1.0 / vec2(textureSize(src, 0));",
        "    float sum = texture(src, uv + vec2(-1.5, -1.5) * texel).r;",
        "    sum += texture(src, uv + vec2(0.5, -1.5) * texel).r;",
        "    sum += texture(src, uv + vec2(-1.5, 0.5) * texel).r;",
        "    sum += texture(src, uv + vec2(0.5, 0.5) * texel).r;",
        "    return sum * 0.25;",
        "}",
    ])


@register
class SSAO(MacroType):
    """Screen-space ambient occlusion: a hemisphere kernel, rotation noise and a 4x4 blur."""

    type_name = "ssao"
    category = "effects"
    doc = ("Ambient occlusion from view-space positions (w = 1 on geometry) and normals: "
           "an occlusion pass and a 4x4 blur. 1 = open, 0 = occluded.")
    params = (
        ParamSpec("samples", "int", 16, minimum=4, maximum=64, doc="points in the hemisphere kernel"),
        ParamSpec("radius", "float", 0.5, minimum=0.0, doc="kernel radius in view-space units"),
        ParamSpec("bias", "float", 0.025, minimum=0.0, doc="depth a point must lie behind a surface to count"),
        ParamSpec("power", "float", 1.5, minimum=0.0, doc="exponent that deepens the occlusion"),
        ParamSpec("seed", "int", 1, doc="seed of the kernel's random points"),
        ParamSpec("blur", "bool", True, doc="4x4 blur that removes the rotation noise"),
        ParamSpec("format", "enum", "r8", choices=COLOR_FORMATS),
        ParamSpec("size", "size", "viewport", doc="size of the occlusion textures"),
        ParamSpec("semantics", "enum", "pre", choices=SEMANTICS),
    )
    input_pins = (
        PinSpec("position", "texture", optional=False, doc="view-space positions, w = 1 on geometry"),
        PinSpec("normal", "texture", optional=False, doc="view-space normals"),
        PinSpec("camera", "camera", optional=False, doc="the camera that rendered the positions"),
    )
    output_pins = (PinSpec("read", "texture", multi=True, doc="the occlusion (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = check_color_format(params) + check_size(params)
        problems += spec_problems(cls, params, ("samples", "radius", "bias", "power"))
        # a radius of 0 fits the spec's minimum but samples nothing around the point
        if isinstance(params.get("radius"), (int, float)) and params.get("radius") == 0:
            problems.append("radius must be greater than 0")
        return problems + spec_problems(cls, params, ("seed", "blur"))

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        samples = int(p["samples"])
        exp = Expansion()
        u = {k: f"{node_id}_{k}" for k in ("kernel", "radius", "bias", "power")}
        exp.nodes[u["kernel"]] = {"type": "uniform", "params": {
            "type": f"vec3[{samples}]", "value": hemisphere_kernel(samples, int(p["seed"]))}}
        for key, rng in (("radius", [0.05, 4.0]), ("bias", [0.0, 0.2]), ("power", [0.25, 4.0])):
            exp.nodes[u[key]] = {"type": "uniform",
                                 "params": {"type": "float", "value": float(p[key]), "ui_range": rng}}
        pass_id = f"{node_id}_pass"
        raw = f"{node_id}_raw" if p["blur"] else node_id
        target = {"format": p["format"], "size": p["size"]}
        fn = add_pass(exp, pass_id,
                      occlusion_function(f"{node_id}_occlusion", samples, u["kernel"], u["radius"], u["bias"],
                                         u["power"]),
                      raw, target, p["semantics"])
        exp.links += [(f"{uid}.value", f"{pass_id}.uniforms") for uid in u.values()]
        if p["blur"]:
            blur_fn = add_pass(exp, f"{node_id}_blur", box4_function(f"{node_id}_box4"), node_id, target,
                               p["semantics"])
            exp.links.append((f"{raw}.read", f"{blur_fn}.src"))
        exp.input_map["position"] = [f"{fn}.positions"]
        exp.input_map["normal"] = [f"{fn}.normals"]
        exp.input_map["camera"] = [f"{pass_id}.camera"]
        exp.output_map["read"] = f"{node_id}.read"
        return exp
