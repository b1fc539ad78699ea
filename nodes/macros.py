"""Macro (effect) nodes: node types that expand into primitive nodes before scheduling.

A macro type defines ``expand(node_id, params)`` returning the primitive
nodes and links that replace it, plus where its own pins lead inside. The
graph layer (``nodegraph.expand``) performs the replacement on a copy of the
document, so everything downstream sees primitives only.

This module holds the mechanism, what every macro builds its expansion
and checks its parameters with (:func:`add_pass`, :func:`spec_problems`,
:func:`check_color_format`, :func:`check_size`), and one macro, ``blur``
(a separable Gaussian blur: two 2D passes and an intermediate texture, or,
blurring several times, a ``repeat`` node of ``nodes.repeat``); the other
effect nodes are in ``nodes.effects``. No document, no OpenGL and no
GUI here: expansions are plain dicts and ``"node.pin"`` strings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from codegen.glsl_types import CHANNEL_TYPES
from codegen.ir import SEMANTICS, TEXTURE_FORMATS
from nodes.errors import ParamValueError
from nodes.glsl_types import float_literal
from nodes.params import param_message, parse_size
from nodes.registry import NodeType, ParamSpec, PinSpec, register
from nodes.textures import format_kind

#: The colour (not depth) texture formats, for a macro's ``format`` parameter.
COLOR_FORMATS = tuple(f for f in TEXTURE_FORMATS if format_kind(f) == "color")
#: The swizzle that takes the channels of a texture with 1 to 4 channels from a ``vec4``.
SWIZZLES = {1: ".r", 2: ".rg", 3: ".rgb", 4: ""}


@dataclass
class Expansion:
    """What a macro node becomes.

    ``nodes`` maps new node ids to ``{"type": ..., "params": ...}``;
    ``links`` are ``("node.pin", "node.pin")`` pairs among them;
    ``input_map`` sends each of the macro's input pins to the inner input
    pins its links are moved to; ``output_map`` sends each output pin to the
    inner output pin its links now leave from. New ids should start with the
    macro's id, which keeps them apart from the ids of other nodes and
    readable in generated code; which macro a node came from is recorded by
    the expansion itself (``nodegraph.expand.ExpandedDocument.origins``),
    never read back from its id.
    """

    nodes: dict[str, dict] = field(default_factory=dict)
    links: list[tuple[str, str]] = field(default_factory=list)
    input_map: dict[str, list[str]] = field(default_factory=dict)
    output_map: dict[str, str] = field(default_factory=dict)

    def __iter__(self):
        # allows ``nodes, links, input_map, output_map = macro.expand(...)``
        return iter((self.nodes, self.links, self.input_map, self.output_map))


class MacroType(NodeType):
    """Base of macro node types; subclasses implement :meth:`expand`."""

    role = "macro"

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        """The primitives replacing node ``node_id`` with (resolved) ``params``."""
        raise NotImplementedError(f"macro type '{cls.type_name}' does not implement expand()")


def add_pass(exp: Expansion, pass_id: str, code: str, target: str, target_params: dict,
             semantics: str = "post", defaults: dict | None = None) -> str:
    """Add a 2D pass that writes the value of one function into a new texture.

    Adds nodes ``pass_id`` (pass2d), ``pass_id + "_fn"`` (function with
    ``code``; its ``uv`` parameter defaults to ``texcoord`` unless
    ``defaults`` says otherwise), ``pass_id + "_out"`` (output) and
    ``target`` (texture with ``target_params``), linked pass -> output <-
    function, output -> texture. Returns the function node's id, whose
    parameter pins the caller links.
    """
    fn_id = f"{pass_id}_fn"
    out_id = f"{pass_id}_out"
    exp.nodes[pass_id] = {"type": "pass2d", "params": {"semantics": semantics}}
    exp.nodes[fn_id] = {"type": "function", "params": {"code": code, "defaults": dict(defaults or {"uv": "texcoord"})}}
    exp.nodes[out_id] = {"type": "output", "params": {}}
    exp.nodes[target] = {"type": "texture", "params": dict(target_params)}
    exp.links += [
        (f"{pass_id}.outputs", f"{out_id}.pass"),
        (f"{fn_id}.result", f"{out_id}.value"),
        (f"{out_id}.target", f"{target}.write"),
    ]
    return fn_id


def spec_problems(cls: type[NodeType], params: dict, names) -> list[str]:
    """Problems with the parameters ``names`` of ``params``, judged by their :class:`ParamSpec`.

    The same judgement and the same words as the graph's own checks of every
    parameter (:func:`nodes.params.param_message`). A macro's ``check`` calls
    this, so that the limits written in its parameter list are the ones it
    enforces when it expands, also when it is asked directly.

    Example
    -------
    >>> for line in spec_problems(Blur, {"radius": 40, "sigma": -1.0}, ("radius", "sigma")):
    ...     print(line)
    parameter 'radius' expects a whole number from 1 to 32, got 40
    parameter 'sigma' expects a number >= 0.0, got -1.0
    """
    found = (param_message(cls.param(name), params.get(name)) for name in names)
    return [message for message in found if message is not None]


def check_color_format(params: dict, key: str = "format") -> list[str]:
    """A problem message when ``params[key]`` is not a colour texture format."""
    fmt = params.get(key)
    if fmt not in COLOR_FORMATS:
        return [f"{key} must be a colour format ({', '.join(COLOR_FORMATS)}), got {fmt!r}"]
    return []


def check_size(params: dict, key: str = "size") -> list[str]:
    """A problem message when ``params[key]`` is not a texture size."""
    try:
        parse_size(params.get(key))
    except ParamValueError as exc:
        return [f"{key}: {exc.message}"]
    return []


def gaussian_weights(radius: int, sigma: float) -> list[float]:
    """Normalised weights of taps 0..radius of a 1D Gaussian (tap 0 is the centre).

    The weights of taps -radius..radius sum to 1.

    Example
    -------
    >>> w = gaussian_weights(2, 1.0)
    >>> round(w[0] + 2 * (w[1] + w[2]), 12)
    1.0
    """
    raw = [math.exp(-(i * i) / (2.0 * sigma * sigma)) for i in range(radius + 1)]
    total = raw[0] + 2.0 * sum(raw[1:])
    return [w / total for w in raw]


def blur_function(name: str, radius: int, sigma: float, offset: str, channels: int,
                  iteration: bool = False) -> str:
    """GLSL of one direction of the blur: ``T name(sampler2D src, vec2 uv)``.

    ``offset`` is the one-texel step, a GLSL ``vec2`` expression
    (``tex_offset_hor`` or ``tex_offset_vert``). The taps are unrolled with
    their weights as literals, so the code needs no uniforms and no loop.
    With ``iteration`` the function takes a third parameter ``int
    iteration`` (a ``repeat`` run's index), which ``offset`` may read.

    Example
    -------
    >>> print(blur_function("b", 1, 1.0, "tex_offset_hor", 1))
    float b(sampler2D src, vec2 uv)
    {
        // separable Gaussian: radius 1, sigma 1.0, 3 taps
        vec2 texel = tex_offset_hor;
        float sum = texture(src, uv).r * 0.45186276;
        sum += (texture(src, uv + 1.0 * texel).r + texture(src, uv - 1.0 * texel).r) * 0.27406862;
        return sum;
    }
    """
    t = CHANNEL_TYPES[channels]
    swz = SWIZZLES[channels]
    w = gaussian_weights(radius, sigma)
    extra = ", int iteration" if iteration else ""
    lines = [
        f"{t} {name}(sampler2D src, vec2 uv{extra})",
        "{",
        f"    // separable Gaussian: radius {radius}, sigma {float_literal(round(sigma, 6))}, {2 * radius + 1} taps",
        f"    vec2 texel = {offset};",
        f"    {t} sum = texture(src, uv){swz} * {float_literal(round(w[0], 8))};",
    ]
    for i in range(1, radius + 1):
        d = float_literal(float(i))
        lines.append(f"    sum += (texture(src, uv + {d} * texel){swz} + texture(src, uv - {d} * texel){swz})"
                     f" * {float_literal(round(w[i], 8))};")
    lines += ["    return sum;", "}"]
    return "\n".join(lines)


#: The most times one blur node blurs (``iterations``): 128 runs of its repeat, both directions.
MAX_BLUR_ITERATIONS = 64
# the one-texel step of a repeat run blurring both directions: horizontal on even runs, vertical on odd ones
_ALTERNATE = "(iteration % 2 == 0) ? tex_offset_hor : tex_offset_vert"


@register
class Blur(MacroType):
    """A separable Gaussian blur of a texture (thesis 2.x glow: 2n reads instead of n²).

    With ``iterations`` N > 1 the image is blurred N times, as N blur nodes
    in a chain would blur it, but through one ``repeat`` node whose runs
    ping-pong between two GPU textures; N Gaussians of sigma s make one of
    sigma s * sqrt(N).
    """

    type_name = "blur"
    category = "effects"
    doc = "Separable Gaussian blur: a horizontal and a vertical 2D pass with an intermediate texture."
    params = (
        ParamSpec("radius", "int", 4, minimum=1, maximum=32, doc="taps on each side of the centre"),
        ParamSpec("sigma", "float", 0.0, minimum=0.0, doc="standard deviation in texels (0: radius / 2)"),
        ParamSpec("direction", "enum", "both", choices=("both", "horizontal", "vertical")),
        ParamSpec("iterations", "int", 1, minimum=1, maximum=MAX_BLUR_ITERATIONS,
                  doc="times to blur (sigma grows with its square root); above 1 a repeat node: two textures"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS),
        ParamSpec("size", "size", "viewport", doc="size of the blurred texture"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (PinSpec("image", "texture", optional=False, doc="the texture to blur"),)
    output_pins = (PinSpec("read", "texture", multi=True, doc="the blurred texture (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = spec_problems(cls, params, ("radius", "sigma", "iterations"))
        fmt = params.get("format")
        if fmt not in COLOR_FORMATS:
            problems.append(f"format must be a colour format, got {fmt!r}")
        try:
            parse_size(params.get("size"))
        except ParamValueError as exc:
            problems.append(exc.message)
        return problems

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        radius = int(p["radius"])
        sigma = float(p["sigma"]) or radius / 2.0
        channels = TEXTURE_FORMATS[p["format"]][0]
        steps = {"both": ("h", "v"), "horizontal": ("h",), "vertical": ("v",)}[p["direction"]]
        if int(p["iterations"]) > 1:
            return cls._repeated(node_id, p, radius, sigma, channels, steps)
        exp = Expansion()
        source_pins: list[str] = []
        previous: str | None = None  # texture the next step reads
        for i, step in enumerate(steps):
            tex_id = node_id if i == len(steps) - 1 else f"{node_id}_tmp"
            offset = "tex_offset_hor" if step == "h" else "tex_offset_vert"
            fn_id = add_pass(exp, f"{node_id}_{step}",
                             blur_function(f"{node_id}_blur_{step}", radius, sigma, offset, channels),
                             tex_id, {"format": p["format"], "size": p["size"]}, p["semantics"])
            if previous is None:
                source_pins.append(f"{fn_id}.src")
            else:
                exp.links.append((f"{previous}.read", f"{fn_id}.src"))
            previous = tex_id
        exp.input_map["image"] = source_pins
        exp.output_map["read"] = f"{node_id}.read"
        return exp

    @classmethod
    def _repeated(cls, node_id: str, p: dict, radius: int, sigma: float, channels: int, steps) -> Expansion:
        """``iterations`` blurs as one ``repeat`` node of one run per direction per blur, named ``node_id``.

        One function serves every run (with both directions, the run's
        index picks the step), and each run's texture is read only by the
        next, so the renderer gives them two GPU textures used in turn. The
        taps and weights are those of the one-blur expansion, so N blurs
        here equal N blur nodes chained, pixel for pixel.
        """
        offset = {"h": "tex_offset_hor", "v": "tex_offset_vert"}[steps[0]] if len(steps) == 1 else _ALTERNATE
        code = blur_function(f"{node_id}_blur", radius, sigma, offset, channels, iteration=len(steps) > 1)
        exp = Expansion()
        # the repeat keeps the blur's id: its last run writes the texture 'node_id', as the one-blur expansion does
        exp.nodes[node_id] = {"type": "repeat", "params": {
            "iterations": int(p["iterations"]) * len(steps), "code": code, "format": p["format"],
            "size": p["size"], "semantics": p["semantics"]}}
        exp.input_map["image"] = [f"{node_id}.image"]
        exp.output_map["read"] = f"{node_id}.read"
        return exp
