"""The ``repeat`` node: one 2D pass run N times, each run reading what the one before wrote (ping-pong).

A ping-pong blur, a Kawase blur, an iterated diffusion or jump-flood step:
the same function applied to its own result N times. The node is a macro
(``nodes.macros``): before scheduling it unrolls into N 2D passes, run
``i`` reading the texture run ``i - 1`` wrote (run 0 reads ``image``) and
writing a texture of its own, and ``read`` gives the texture the last run
wrote. Each texture is read only by the next run, so its lifetime ends one
pass after it starts and the renderer's aliasing puts the N textures into
two GPU textures used in turn: the ping-pong pair, without a cycle for the
scheduler to refuse and without N textures in memory.

The function is the run's code: ``T name(sampler2D src, vec2 uv)``, and
optionally an ``int iteration`` parameter, given the run's index 0..N-1 (a
bloom alternating horizontal and vertical taps reads ``iteration % 2``).
Every run also samples the textures, uniforms and functions linked into the
node's ``textures``, ``uniforms`` and ``functions`` pins.

No document, no OpenGL and no GUI here.
"""

from __future__ import annotations

from codegen.diagnostics import CodegenError
from codegen.functions import parse_function
from codegen.ir import SEMANTICS
from nodes.macros import COLOR_FORMATS, Expansion, MacroType, check_color_format, check_size, spec_problems
from nodes.registry import ParamSpec, PinSpec, register
from nodes.textures import sampling_params, sampling_problems

MAX_ITERATIONS = 256
# the parameters of the run's function the node itself fills
_SOURCE, _UV, _ITERATION = "src", "uv", "iteration"

_DEFAULT_CODE = """vec4 box3(sampler2D src, vec2 uv)
{
    // one run: here a 3x3 box blur of what the run before wrote
    vec2 t = tex_offset_hor + tex_offset_vert;
    vec4 sum = vec4(0.0);
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x)
            sum += texture(src, uv + vec2(x, y) * t);
    return sum / 9.0;
}"""


def _function_problems(code) -> list[str]:
    """Why ``code`` is not a run's function: ``T name(sampler2D src, vec2 uv[, int iteration])``."""
    if not isinstance(code, str):
        return [f"code must be a GLSL function, got {code!r}"]
    try:
        fn = parse_function(code)
    except CodegenError as exc:
        return [f"code: {exc.message}"]
    params = {p.name: p.type for p in fn.params}
    problems = []
    if params.get(_SOURCE) != "sampler2D":
        problems.append(f"code: function '{fn.name}' needs a parameter 'sampler2D {_SOURCE}' (what the run before "
                        f"wrote), got ({', '.join(f'{t} {n}' for n, t in params.items())})")
    if _UV in params and params[_UV] != "vec2":
        problems.append(f"code: parameter '{_UV}' must be a vec2, got {params[_UV]}")
    if _ITERATION in params and params[_ITERATION] != "int":
        problems.append(f"code: parameter '{_ITERATION}' must be an int (the run's index), got {params[_ITERATION]}")
    others = [n for n in params if n not in (_SOURCE, _UV, _ITERATION)]
    if others:
        problems.append(f"code: function '{fn.name}' may take only {_SOURCE}, {_UV} and {_ITERATION}; "
                        f"'{others[0]}' has no value (read uniforms through the uniforms pin instead)")
    if fn.return_type not in ("float", "vec2", "vec3", "vec4"):
        problems.append(f"code: function '{fn.name}' must return float, vec2, vec3 or vec4, got {fn.return_type}")
    return problems


@register
class Repeat(MacroType):
    """A 2D pass run ``iterations`` times, each run reading the previous run's texture (ping-pong)."""

    type_name = "repeat"
    category = "effects"
    doc = "A 2D pass run N times, each run reading what the one before wrote; two textures used in turn."
    params = (
        ParamSpec("iterations", "int", 4, minimum=1, maximum=MAX_ITERATIONS, doc="how many runs"),
        ParamSpec("code", "glsl", _DEFAULT_CODE,
                  doc="T name(sampler2D src, vec2 uv[, int iteration]): one run; src is the previous run's result"),
        ParamSpec("format", "enum", "rgba8", choices=COLOR_FORMATS, doc="format of the ping-pong textures"),
        ParamSpec("size", "size", "viewport", doc="size of the ping-pong textures"),
        *(p for p in sampling_params("clamp") if p.name != "mipmaps"),
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS),
    )
    input_pins = (
        PinSpec("image", "texture", optional=False, doc="what the first run reads as src"),
        PinSpec("textures", "texture", multi=True, doc="more textures every run samples"),
        PinSpec("uniforms", "uniform", multi=True, doc="uniforms every run reads"),
        PinSpec("functions", "function", multi=True, doc="library functions every run may call"),
    )
    output_pins = (PinSpec("read", "texture", multi=True, doc="what the last run wrote (named after this node)"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = spec_problems(cls, params, ("iterations",))
        problems += check_color_format(params) + check_size(params) + sampling_problems(params)
        return problems + _function_problems(params.get("code"))

    @classmethod
    def expand(cls, node_id: str, params: dict) -> Expansion:
        p = cls.resolved_params(params)
        n = int(p["iterations"])
        fn = parse_function(p["code"])
        takes = {q.name for q in fn.params}
        texture = {k: p[k] for k in ("format", "size", "filter", "min_filter", "wrap", "border_color", "anisotropy")}
        exp = Expansion(input_map={"image": [], "textures": [], "uniforms": [], "functions": []})
        previous = None
        for i in range(n):
            run = f"{node_id}_run{i}"
            target = node_id if i == n - 1 else f"{node_id}_{i}"
            fn_id, out_id = f"{run}_fn", f"{run}_out"
            defaults = {}
            if _UV in takes:
                defaults[_UV] = "texcoord"
            if _ITERATION in takes:
                defaults[_ITERATION] = str(i)
            # a full-screen pass that clears first: the renderer may then give its texture the memory of one
            # whose last reader has run (the ping-pong pair)
            exp.nodes[run] = {"type": "pass2d", "params": {"semantics": p["semantics"],
                                                          "clear": {"color": [0.0, 0.0, 0.0, 0.0]}}}
            exp.nodes[fn_id] = {"type": "function", "params": {"code": p["code"], "defaults": defaults}}
            exp.nodes[out_id] = {"type": "output", "params": {}}
            exp.nodes[target] = {"type": "texture", "params": dict(texture)}
            exp.links += [(f"{run}.outputs", f"{out_id}.pass"), (f"{fn_id}.result", f"{out_id}.value"),
                          (f"{out_id}.target", f"{target}.write")]
            if previous is None:
                exp.input_map["image"].append(f"{fn_id}.{_SOURCE}")
            else:
                exp.links.append((f"{previous}.read", f"{fn_id}.{_SOURCE}"))
            for pin in ("textures", "uniforms", "functions"):
                exp.input_map[pin].append(f"{run}.{pin}")
            previous = target
        exp.output_map["read"] = f"{node_id}.read"
        return exp
