"""Scene node types: ``scene`` (models and their lights), ``light`` and ``camera``.

Lights and cameras also have value pins (a camera's matrices and position, a
light's position and direction) that feed uniforms, which the renderer
updates every frame. No OpenGL, no file loading and no GUI here.
"""

from __future__ import annotations

import math

from nodes.numbers import is_number
from nodes.registry import NodeType, ParamSpec, PinSpec, register

LIGHT_KINDS = ("directional", "point", "spot")
CAMERA_MODES = ("viewer", "static", "light")
PROJECTIONS = ("perspective", "orthographic")
MODEL_KEYS = ("source", "translate", "rotate_deg", "scale")
CAMERA_VALUE_PINS = {"view_projection": "mat4", "view": "mat4", "projection": "mat4", "position": "vec3"}
LIGHT_VALUE_PINS = {"position": "vec3", "direction": "vec3"}


def _vec(value, n: int) -> bool:
    return isinstance(value, list) and len(value) == n and all(is_number(v) for v in value)


@register
class Scene(NodeType):
    """Models to draw (files or built-ins) and the lights that shine on them."""

    type_name = "scene"
    category = "scene"
    role = "scene"
    doc = "Models (OBJ, glTF/GLB, PLY, STL, OFF or builtin:NAME) and their lights."
    params = (
        ParamSpec("models", "list", [{"source": "builtin:default"}],
                  doc="list of {source, translate, rotate_deg, scale}; source is a file or builtin:NAME"),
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
            elif "\0" in src:
                problems.append(f"models[{i}].source holds a NUL character, which no file name can hold: {src!r}")
            for key in ("translate", "rotate_deg"):
                if key in m and not _vec(m[key], 3):
                    problems.append(f"models[{i}].{key} must be [x, y, z], got {m[key]!r}")
            if "scale" in m and not (_vec(m["scale"], 3) or is_number(m["scale"])):
                problems.append(f"models[{i}].scale must be a number or [x, y, z], got {m['scale']!r}")
        return problems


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

    @classmethod
    def direction_of(cls, params: dict) -> tuple[float, float, float]:
        """The normalised direction from the light into the scene."""
        p = cls.resolved_params(params)
        if p.get("target") is not None:
            d = [t - s for t, s in zip(p["target"], p["position"], strict=True)]
        elif p.get("direction") is not None:
            d = list(p["direction"])
        else:
            d = [-v for v in p["position"]]  # aim at the origin
        n = math.sqrt(sum(v * v for v in d))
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
