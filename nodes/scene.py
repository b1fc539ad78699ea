"""Scene node types: ``scene`` (models and their lights), ``light`` and ``camera``.

Lights and cameras also have value pins (a camera's matrices and position, a
light's position and direction) that feed uniforms, which the renderer
updates every frame. Each type lowers itself to its IR table entry
(``codegen.ir.SceneSpec``, ``LightSpec``, ``CameraSpec``). No OpenGL, no
file loading and no GUI here: a model's path is only resolved against the
graph's folder through the lowering context.
"""

from __future__ import annotations

import math

from nodes.numbers import is_number
from codegen.ir import CameraSpec, LightSpec, ModelSpec, SceneSpec
from nodes.glsl_types import float32_problem
from nodes.model_params import MODEL_PARAM_KEYS, model_fields, model_problems
from nodes.registry import NodeType, ParamSpec, PinSpec, register

LIGHT_KINDS = ("directional", "point", "spot")
CAMERA_MODES = ("viewer", "static", "light")
PROJECTIONS = ("perspective", "orthographic")
MODEL_KEYS = ("source", "translate", "rotate_deg", "scale", *MODEL_PARAM_KEYS)
CAMERA_VALUE_PINS = {"view_projection": "mat4", "view": "mat4", "projection": "mat4", "position": "vec3"}
LIGHT_VALUE_PINS = {"position": "vec3", "direction": "vec3"}


def _vec(value, n: int) -> bool:
    return isinstance(value, list) and len(value) == n and all(is_number(v) for v in value)


def _vec3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _frame_value(cls: type[NodeType], node, pin: str, ctx) -> tuple[str, str] | None:
    """A camera's or light's value pin in code: a uniform the renderer fills each frame."""
    vtype = cls.frame_value_pins.get(pin)
    if vtype is None:
        return None
    return ctx.implicit_uniform(node.id, pin, vtype), vtype


@register
class Scene(NodeType):
    """Models to draw (files or built-ins) and the lights that shine on them."""

    type_name = "scene"
    category = "scene"
    role = "scene"
    doc = "Models (OBJ, glTF/GLB, PLY, STL, OFF or builtin:NAME) and their lights."
    params = (
        ParamSpec("models", "list", [{"source": "builtin:default"}],
                  doc="list of {source, translate, rotate_deg, scale, name, tags, uniforms, material, cull, "
                      "flip_normals}; source is a file or builtin:NAME"),
    )
    input_pins = (PinSpec("lights", "light", multi=True),)
    output_pins = (PinSpec("scene", "scene", multi=True),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        models = params.get("models")
        if not isinstance(models, list):
            return [f"models must be a list of {{source, translate, rotate_deg, scale}}, got {models!r}"]
        problems = []
        for i, m in enumerate(models):
            if not isinstance(m, dict):
                problems.append(f"models[{i}] must be an object with 'source', got {m!r}")
                continue
            for key in m:
                if key not in MODEL_KEYS:
                    problems.append(f"models[{i}] has unknown key '{key}' (expected {', '.join(MODEL_KEYS)})")
            src = m.get("source")
            if not isinstance(src, str) or not src.strip():
                problems.append(f"models[{i}].source must be a file path or builtin:NAME, got {src!r}")
            for key in ("translate", "rotate_deg", "scale"):
                if key not in m:
                    continue
                # a value of the wrong shape (a number no graph can hold included) gets that one message
                if not (_vec(m[key], 3) or key == "scale" and is_number(m[key])):
                    shape = "a number or [x, y, z]" if key == "scale" else "[x, y, z]"
                    problems.append(f"models[{i}].{key} must be {shape}, got {m[key]!r}")
                    continue
                too_big = float32_problem(m[key])
                if too_big:
                    problems.append(f"models[{i}].{key} {too_big}")
            problems.extend(model_problems(i, m))
        return problems

    @classmethod
    def lower(cls, node, ctx) -> SceneSpec:
        models = []
        for i, m in enumerate(ctx.params(node.id)["models"]):
            source, paths = ctx.model_source(node.id, m["source"], f"model {i} source")
            scale = m.get("scale", (1.0, 1.0, 1.0))
            if isinstance(scale, (int, float)):
                scale = (scale, scale, scale)
            models.append(ModelSpec(source=source, translate=_vec3(m.get("translate", (0, 0, 0))),
                                    rotate_deg=_vec3(m.get("rotate_deg", (0, 0, 0))), scale=_vec3(scale),
                                    paths=paths, **model_fields(node.id, i, m, ctx)))
        lights = tuple(ctx.lowered(link.src).id for link in ctx.linked(node.id, "lights"))
        return SceneSpec(id=node.id, models=tuple(models), lights=lights)


@register
class Light(NodeType):
    """A directional, point or spot light."""

    type_name = "light"
    category = "scene"
    role = "light"
    doc = "A light; link it into a scene's lights, and into a light camera."
    params = (
        ParamSpec("kind", "enum", "point", choices=LIGHT_KINDS),
        ParamSpec("position", "vec3", [0.0, 5.0, 0.0]),
        ParamSpec("target", "vec3", None, doc="point the light aims at (spot, directional); wins over direction"),
        ParamSpec("direction", "vec3", None, doc="direction from the light into the scene, when no target is given"),
        ParamSpec("intensity", "color", [1.0, 1.0, 1.0]),
        ParamSpec("attenuation", "vec3", [1.0, 0.0, 0.0], doc="constant, linear, quadratic"),
        ParamSpec("cutoff_deg", "float", 180.0, minimum=0.0, maximum=180.0, doc="spot cone half angle"),
        ParamSpec("exponent", "float", 0.0, minimum=0.0),
        ParamSpec("enabled", "bool", True),
    )
    output_pins = (
        PinSpec("light", "light", multi=True),
        PinSpec("position", "vec3", multi=True),
        PinSpec("direction", "vec3", multi=True),
    )
    frame_value_pins = LIGHT_VALUE_PINS

    @classmethod
    def direction_of(cls, params: dict) -> tuple[float, float, float]:
        """The normalised direction from the light into the scene."""
        p = cls.resolved_params(params)
        # Halves of floats: a difference of two graph numbers (up to 1.8e308)
        # then stays finite, and hypot never squares, so no step overflows.
        if p.get("target") is not None:
            d = [float(t) / 2 - float(s) / 2 for t, s in zip(p["target"], p["position"], strict=True)]
        elif p.get("direction") is not None:
            d = [float(v) for v in p["direction"]]
        else:
            d = [0.0 - float(v) for v in p["position"]]  # aim at the origin (0.0 - 0.0 is 0.0, not -0.0)
        n = math.hypot(*d)
        if n == 0:
            return (0.0, -1.0, 0.0)
        return (d[0] / n, d[1] / n, d[2] / n)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = []
        for key in ("position", "intensity", "attenuation"):
            if not _vec(params.get(key), 3):
                problems.append(f"{key} must be [x, y, z], got {params.get(key)!r}")
        for key in ("target", "direction"):
            if params.get(key) is not None and not _vec(params[key], 3):
                problems.append(f"{key} must be [x, y, z] or null, got {params[key]!r}")
        if not problems:
            if params.get("target") is not None and list(params["target"]) == list(params["position"]):
                problems.append("target equals position: the light has no direction")
            if (params.get("target") is None and params.get("direction") is not None
                    and not any(params["direction"])):
                problems.append("direction must not be [0, 0, 0]")
        for key in ("cutoff_deg", "exponent"):
            if not is_number(params.get(key)):
                problems.append(f"{key} must be a number, got {params.get(key)!r}")
        return problems

    @classmethod
    def value_expression(cls, node, pin, ctx):
        return _frame_value(cls, node, pin, ctx)

    @classmethod
    def lower(cls, node, ctx) -> LightSpec:
        p = ctx.params(node.id)
        return LightSpec(id=node.id, kind=p["kind"], position=_vec3(p["position"]),
                         direction=cls.direction_of(node.params), intensity=_vec3(p["intensity"]),
                         attenuation=_vec3(p["attenuation"]), cutoff_deg=float(p["cutoff_deg"]),
                         exponent=float(p["exponent"]), enabled=bool(p["enabled"]))


@register
class Camera(NodeType):
    """A camera: the viewer's, a static one, or one made from a light."""

    type_name = "camera"
    category = "scene"
    role = "camera"
    doc = "A viewer (mouse-driven), static or light camera; its value pins feed uniforms."
    params = (
        ParamSpec("mode", "enum", "viewer", choices=CAMERA_MODES),
        ParamSpec("position", "vec3", [0.0, 1.5, 5.0]),
        ParamSpec("target", "vec3", [0.0, 0.0, 0.0]),
        ParamSpec("up", "vec3", [0.0, 1.0, 0.0]),
        ParamSpec("projection", "enum", "perspective", choices=PROJECTIONS),
        ParamSpec("fov_deg", "float", None, minimum=0.0, maximum=179.0,
                  doc="vertical field of view (null: 60, or derived from the light for mode light)"),
        ParamSpec("near", "float", 0.01, minimum=0.0),
        ParamSpec("far", "float", 100.0, minimum=0.0),
        ParamSpec("ortho_size", "float", None, minimum=0.0, doc="half height of an orthographic view (null: fit the scene)"),
    )
    output_pins = (
        PinSpec("camera", "camera", multi=True),
        *(PinSpec(name, t, multi=True) for name, t in CAMERA_VALUE_PINS.items()),
    )
    frame_value_pins = CAMERA_VALUE_PINS

    @classmethod
    def inputs(cls, params: dict) -> tuple[PinSpec, ...]:
        light_mode = cls.param_value(params, "mode") == "light"
        return (PinSpec("light", "light", optional=not light_mode, doc="the light a light camera follows"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = []
        for key in ("position", "target", "up"):
            if not _vec(params.get(key), 3):
                problems.append(f"{key} must be [x, y, z], got {params.get(key)!r}")
        near, far = params.get("near"), params.get("far")
        if not (is_number(near) and is_number(far)):
            problems.append(f"near and far must be numbers, got {near!r} and {far!r}")
        elif not 0 < near < far:
            problems.append(f"near and far must satisfy 0 < near < far, got near {near} and far {far}")
        fov = params.get("fov_deg")
        if fov is not None and not (is_number(fov) and 0 < fov < 180):
            problems.append(f"fov_deg must be between 0 and 180 degrees, got {fov!r}")
        if params.get("mode") != "light" and not problems and params["position"] == params["target"]:
            problems.append("target equals position: the camera has no direction")
        return problems

    @classmethod
    def value_expression(cls, node, pin, ctx):
        return _frame_value(cls, node, pin, ctx)

    @classmethod
    def lower(cls, node, ctx) -> CameraSpec:
        p = ctx.params(node.id)
        fields = dict(id=node.id, mode=p["mode"], position=_vec3(p["position"]), target=_vec3(p["target"]),
                      up=_vec3(p["up"]), projection=p["projection"],
                      fov_deg=float(p["fov_deg"]) if p["fov_deg"] is not None else None, near=float(p["near"]),
                      far=float(p["far"]), ortho_size=p["ortho_size"])
        if p["mode"] == "light":
            fields.update(cls._following(ctx.lowered(ctx.one_linked(node.id, "light", required=True).src), p))
        elif p["fov_deg"] is None:
            fields["fov_deg"] = 60.0
        return CameraSpec(**fields)

    @staticmethod
    def _following(light: LightSpec, p: dict) -> dict:
        """The fields of a light camera that come from its light: where it stands, looks and how wide."""
        fields = {"light": light.id, "position": light.position,
                  "target": tuple(a + b for a, b in zip(light.position, light.direction, strict=True))}
        if abs(light.direction[1]) > 0.999:  # looking straight up or down: 'up' must not be parallel
            fields["up"] = (0.0, 0.0, -1.0)
        if light.kind == "directional":
            fields["projection"] = "orthographic"
        elif p["fov_deg"] is None:
            # A spot's camera covers its cone (the thesis: 2 x cutoff); a point light looks 90 degrees.
            fields["fov_deg"] = 2.0 * light.cutoff_deg if light.kind == "spot" else 90.0
        return fields
