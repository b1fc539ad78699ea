"""Pass node types: ``pass3d`` (draws the scene through a camera) and ``pass2d`` (a full-screen triangle).

A pass node gathers what its shaders need through its pins (scene, camera,
textures, uniforms, library functions, varyings) and hands colour targets to
``output`` nodes. This module only describes the pins and parameters and
checks parameter values; turning a pass into IR is ``nodegraph.lower``'s job.
No OpenGL and no GUI here.
"""

from __future__ import annotations

from codegen.ir import ATTRIBUTES, SEMANTICS
from nodes.numbers import is_number
from nodes.registry import NodeType, ParamSpec, PinSpec, register

CULL_MODES = ("none", "back", "front", "both")
DEPTH_FUNCS = ("less", "lequal", "equal", "greater", "gequal", "notequal", "always", "never")
STENCIL_FUNCS = DEPTH_FUNCS
STENCIL_OPS = ("keep", "zero", "replace", "incr", "incr_wrap", "decr", "decr_wrap", "invert")
STENCIL_KEYS = ("func", "ref", "mask", "fail", "depth_fail", "depth_pass", "back", "write_mask")
CLEAR_KEYS = ("color", "depth", "stencil")
SPACES = ("world", "view")
MODEL_SELECTION_KEYS = ("names", "tags")

_COMMON_PARAMS = (
    ParamSpec("scissor", "list", None, doc="[x, y, width, height] in pixels, or null for none"),
    ParamSpec("samples", "int", 0, minimum=0, maximum=16, doc="multisampling of the targets (0: off)"),
    ParamSpec("lights", "int", 0, minimum=0, maximum=256, doc="how many lights the shaders see (0: no lights block)"),
    ParamSpec("space", "enum", "world", choices=SPACES, doc="space of lights and geometry varyings"),
    ParamSpec("clear", "dict", None,
              doc="what to clear: {'color': [r,g,b,a] or null, 'depth': d or null, 'stencil': s or null}; null: the default"),
    ParamSpec("mergeable", "bool", True, doc="whether effect combination may merge this pass with another"),
)


def _check_common(params: dict) -> list[str]:
    problems = []
    sc = params.get("scissor")
    if sc is not None:
        if (not isinstance(sc, list) or len(sc) != 4
                or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in sc)):
            problems.append(f"scissor must be [x, y, width, height] of non-negative integers, got {sc!r}")
    clear = params.get("clear")
    if clear is not None:
        if not isinstance(clear, dict):
            problems.append(f"clear must be an object with keys {', '.join(CLEAR_KEYS)}, got {clear!r}")
        else:
            for key in clear:
                if key not in CLEAR_KEYS:
                    problems.append(f"clear has unknown key '{key}' (expected {', '.join(CLEAR_KEYS)})")
            col = clear.get("color")
            if col is not None and (not isinstance(col, list) or len(col) != 4
                                    or not all(is_number(v) for v in col)):
                problems.append(f"clear.color must be [r, g, b, a] or null, got {col!r}")
            depth = clear.get("depth")
            if depth is not None and not is_number(depth):
                problems.append(f"clear.depth must be a number or null, got {depth!r}")
            st = clear.get("stencil")
            if st is not None and not (isinstance(st, int) and not isinstance(st, bool)):
                problems.append(f"clear.stencil must be an integer or null, got {st!r}")
    return problems


def _check_models(selection) -> list[str]:
    """The shape of a pass3d's ``models`` selection (whether the names and tags exist is the lowering's check)."""
    if selection is None:
        return []
    if not isinstance(selection, dict) or not selection:
        return [f"models must be null or an object with keys {', '.join(MODEL_SELECTION_KEYS)}, got {selection!r}"]
    problems = []
    for key, value in selection.items():
        if key not in MODEL_SELECTION_KEYS:
            problems.append(f"models has unknown key '{key}' (expected {', '.join(MODEL_SELECTION_KEYS)})")
        elif not isinstance(value, list) or not all(isinstance(v, str) and v.strip() for v in value):
            problems.append(f"models.{key} must be a list of non-empty strings, got {value!r}")
    return problems


@register
class Pass3D(NodeType):
    """A 3D pass: draws the scene's meshes through a camera."""

    type_name = "pass3d"
    category = "passes"
    role = "pass"
    pass_kind = "3d"
    doc = "Draws the scene through a camera into its outputs and depth target."
    params = (
        ParamSpec("semantics", "enum", "surface", choices=SEMANTICS, doc="pre-pass, surface pass or post-processing"),
        ParamSpec("cull", "enum", "back", choices=CULL_MODES),
        ParamSpec("depth_test", "bool", True),
        ParamSpec("depth_write", "bool", True),
        ParamSpec("depth_func", "enum", "less", choices=DEPTH_FUNCS),
        ParamSpec("stencil", "dict", None,
                  doc="stencil test: {func, ref, mask, fail, depth_fail, depth_pass, back, write_mask}; null: off"),
        ParamSpec("early_depth", "bool", False),
        ParamSpec("materials", "bool", False, doc="add the material block and accessors such as get_diffuse()"),
        ParamSpec("attributes", "list", [], doc=f"standard attributes to interpolate: {', '.join(ATTRIBUTES)}"),
        ParamSpec("models", "dict", None,
                  doc="the scene's models drawn: {'names': [...], 'tags': [...]} (a model named or tagged so); "
                      "null: all"),
        *_COMMON_PARAMS,
    )
    input_pins = (
        PinSpec("scene", "scene", optional=False),
        PinSpec("camera", "camera", optional=False),
        PinSpec("textures", "texture", multi=True, doc="textures sampled in the shaders"),
        PinSpec("uniforms", "uniform", multi=True, doc="uniform nodes"),
        PinSpec("functions", "function", multi=True, doc="library functions the pass's code may call"),
        PinSpec("varyings", "varying", multi=True, doc="values interpolated from vertex to fragment"),
        PinSpec("after", "pass", multi=True, doc="passes this one must follow"),
    )
    output_pins = (
        PinSpec("outputs", "output", multi=True, doc="colour outputs (output nodes)"),
        PinSpec("depth", "target", doc="the depth(-stencil) texture written"),
        PinSpec("done", "pass", multi=True, doc="link to another pass's 'after'"),
    )

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = _check_common(params)
        attrs = params.get("attributes")
        if not isinstance(attrs, list):
            problems.append(f"attributes must be a list of {', '.join(ATTRIBUTES)}, got {attrs!r}")
        else:
            for a in attrs:
                if a not in ATTRIBUTES:
                    problems.append(f"unknown attribute {a!r} (expected one of {', '.join(ATTRIBUTES)})")
            if len(set(map(str, attrs))) != len(attrs):
                problems.append(f"attributes lists an attribute twice: {attrs!r}")
        problems.extend(_check_models(params.get("models")))
        st = params.get("stencil")
        if st is not None:
            if not isinstance(st, dict):
                problems.append(f"stencil must be an object with keys {', '.join(STENCIL_KEYS)}, got {st!r}")
            else:
                for key, val in st.items():
                    if key not in STENCIL_KEYS:
                        problems.append(f"stencil has unknown key '{key}' (expected {', '.join(STENCIL_KEYS)})")
                    elif key == "func" and val not in STENCIL_FUNCS:
                        problems.append(f"stencil.func must be one of {', '.join(STENCIL_FUNCS)}, got {val!r}")
                    elif key in ("fail", "depth_fail", "depth_pass") and val not in STENCIL_OPS:
                        problems.append(f"stencil.{key} must be one of {', '.join(STENCIL_OPS)}, got {val!r}")
                    elif key in ("ref", "mask", "write_mask") and not (isinstance(val, int) and not isinstance(val, bool)):
                        problems.append(f"stencil.{key} must be an integer, got {val!r}")
                    elif key == "back" and val is not None and (
                            not isinstance(val, list) or len(val) != 3 or any(v not in STENCIL_OPS for v in val)):
                        problems.append(f"stencil.back must be [fail, depth_fail, depth_pass] operations or null, got {val!r}")
        return problems


@register
class Pass2D(NodeType):
    """A 2D pass: one full-screen triangle over its targets."""

    type_name = "pass2d"
    category = "passes"
    role = "pass"
    pass_kind = "2d"
    doc = "Processes images: draws a full-screen triangle into its outputs."
    params = (
        ParamSpec("semantics", "enum", "post", choices=SEMANTICS, doc="pre-pass, surface pass or post-processing"),
        *_COMMON_PARAMS,
    )
    input_pins = (
        PinSpec("scene", "scene", doc="optional: for its lights"),
        PinSpec("camera", "camera", doc="optional: for its matrices"),
        PinSpec("textures", "texture", multi=True, doc="textures sampled in the shaders"),
        PinSpec("uniforms", "uniform", multi=True, doc="uniform nodes"),
        PinSpec("functions", "function", multi=True, doc="library functions the pass's code may call"),
        PinSpec("after", "pass", multi=True, doc="passes this one must follow"),
    )
    output_pins = (
        PinSpec("outputs", "output", multi=True, doc="colour outputs (output nodes)"),
        PinSpec("done", "pass", multi=True, doc="link to another pass's 'after'"),
    )

    @classmethod
    def check(cls, params: dict) -> list[str]:
        return _check_common(params)
