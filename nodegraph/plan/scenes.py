"""The plan's scenes, lights and cameras: their entries in ``plan.json`` and each scene's geometry file.

Each scene a pass draws is loaded once, as the renderer loads it
(:func:`renderer.scene_export.scene_arrays`), named uniquely, and written
into ``scene_ID.bin`` exactly as the renderer uploads it; lights and cameras
are resolved as the renderer resolves them for its first frame
(:mod:`renderer.lights`, :mod:`renderer.camera`,
:mod:`renderer.frame_cameras`), so the plan and ``passgraph render`` agree.

This module never imports moderngl or any GUI, and writes no files: it
returns the bytes of a geometry file for :func:`nodegraph.plan.write_plan`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from codegen.ir import CameraSpec, Effect, LightSpec, ModelSpec, SceneSpec
from codegen.names import MATERIAL_TEXTURES
from nodegraph.plan.values import relative, rows, sampling, vec
from renderer.camera import Camera, light_camera
from renderer.errors import RenderError
from renderer.frame_cameras import FrameCameras, all_cameras
from renderer.lights import LIGHT_TYPES
from renderer.mesh import model_matrix
from renderer.scene_export import scene_arrays


# ---------------------------------------------------------------------------
# scenes

def _scene_key(spec: SceneSpec) -> tuple:
    """What tells scenes apart, as the renderer's scene cache has it: their models (none: the default scene)."""
    return spec.models or (ModelSpec("builtin:default"),)


class Scenes:
    """The scenes of an effect, each loaded once (as arrays) and named uniquely in the plan."""

    def __init__(self):
        self.loaded: dict[tuple, object] = {}     # scene key -> SceneArrays
        self.names: dict[tuple, str] = {}         # scene key -> name in the plan
        self.specs: dict[str, SceneSpec] = {}     # name -> the first spec of that name

    def arrays(self, spec: SceneSpec):
        """The scene's arrays (:func:`renderer.scene_export.scene_arrays`), loaded on first use."""
        key = _scene_key(spec)
        if key not in self.loaded:
            try:
                self.loaded[key] = scene_arrays(spec)
            except RenderError as exc:
                raise RenderError(f"scene node '{spec.id}': {exc.message}", node=spec.id) from None
        return self.loaded[key]

    def name(self, spec: SceneSpec) -> str:
        """The scene's name in the plan: its id, with a number added when two different scenes share one."""
        key = _scene_key(spec)
        if key not in self.names:
            name, n = spec.id, 2
            while name in self.specs:
                name, n = f"{spec.id}_{n}", n + 1
            self.names[key] = name
            self.specs[name] = spec
        return self.names[key]

    def bounds(self, spec: SceneSpec) -> tuple[np.ndarray, np.ndarray]:
        """The scene's bounding box (lowest and highest corner), which fits a directional light's camera."""
        return self.arrays(spec).bounds


def scene_entry(name: str, spec: SceneSpec, arrays, directory: Path) -> tuple[dict, bytes]:
    """A scene's entry in the plan and the bytes of its geometry file.

    Parameters
    ----------
    name : str
        The scene's name in the plan (:meth:`Scenes.name`); its file is ``scene_NAME.bin``.
    spec : codegen.ir.SceneSpec
        The scene.
    arrays : renderer.scene_export.SceneArrays
        The scene as the renderer uploads it (:meth:`Scenes.arrays`).
    directory : pathlib.Path
        The plan's folder: model paths are written relative to it.

    Returns
    -------
    tuple of (dict, bytes)
        The entry, whose buffer views point into the bytes.
    """
    blob = bytearray()

    def put(array: np.ndarray, dtype: str) -> dict:
        data = np.ascontiguousarray(array, dtype=dtype)
        view = {"offset": len(blob), "length": data.nbytes, "type": dtype, "shape": list(data.shape)}
        blob.extend(data.tobytes())
        return view

    materials = []
    for m in arrays.materials:
        mat = m.material
        textures = {}
        for kind in MATERIAL_TEXTURES:
            if kind in m.textures:
                # bottom row first: what glTexImage2D takes for texture coordinate (0, 0) at the bottom left
                textures[kind] = {**put(m.textures[kind][::-1], "uint8"), "format": "rgba8",
                                  "sampling": sampling("linear", True, "repeat")}
        materials.append({
            "name": mat.name, "ambient": vec(mat.ambient), "diffuse": vec(mat.diffuse),
            "specular": vec(mat.specular), "emissive": vec(mat.emissive), "alpha": float(mat.alpha),
            "shininess": float(mat.shininess), "shininess_strength": float(mat.shininess_strength),
            "flags": int(mat.flags), "textures": textures})
    meshes = []
    for mesh in arrays.meshes:
        count = len(mesh.arrays["position"])
        meshes.append({
            "name": mesh.name, "material": mesh.material, "model": mesh.model, "matrix": rows(mesh.matrix),
            "vertices": count, "triangles": len(mesh.indices),
            "attributes": {name: put(a, "float32") for name, a in mesh.arrays.items()},
            "indices": put(mesh.indices, "uint32")})
    models = []
    for model in spec.models or ():
        source = model.source if model.source.startswith("builtin:") else relative(model.source, directory)
        models.append({"source": source, "translate": vec(model.translate), "rotate_deg": vec(model.rotate_deg),
                       "scale": vec(model.scale),
                       "matrix": rows(model_matrix(model.translate, model.rotate_deg, model.scale)),
                       **model_parameters(model, directory)})
    lo, hi = arrays.bounds
    entry = {"id": spec.id, "models": models, "lights": list(spec.lights), "geometry": f"scene_{name}.bin",
             "bounds": [vec(lo), vec(hi)], "materials": materials, "meshes": meshes}
    return entry, bytes(blob)


def model_parameters(model: ModelSpec, directory: Path) -> dict:
    """A model's per-model parameters as the plan records them.

    The material override and flipped normals are already in the scene's
    materials and normals; they are recorded for the reader. The uniform
    values and the culling are what a driver applies while drawing the
    model's meshes (each pass lists its own in ``model_uniforms`` and
    ``model_cull``).
    """
    material = {}
    for key, value in model.material:
        if key == "textures":
            value = {kind: relative(path, directory) for kind, path in value}
        elif isinstance(value, tuple):
            value = vec(value)
        material[key] = value
    return {"name": model.name or None, "tags": list(model.tags),
            "uniforms": {name: list(values) for name, values in model.uniforms}, "material": material,
            "cull": model.cull, "flip_normals": model.flip_normals}


# ---------------------------------------------------------------------------
# cameras and lights

def light_entry(light: LightSpec) -> dict:
    """A light's entry: its node's values, the direction normalised and the cutoff's cosine (as renderer.lights)."""
    d = np.asarray(light.direction, dtype=np.float64)
    norm = float(np.linalg.norm(d))
    direction = d / norm if norm > 0.0 else np.array([0.0, -1.0, 0.0])
    cutoff = math.cos(math.radians(min(max(light.cutoff_deg, 0.0), 180.0)))
    return {"id": light.id, "kind": light.kind, "type": LIGHT_TYPES[light.kind], "position": vec(light.position),
            "direction": vec(direction), "intensity": vec(light.intensity),
            "attenuation": vec(light.attenuation), "cutoff_deg": float(light.cutoff_deg),
            "spot_cutoff": cutoff, "exponent": float(light.exponent), "enabled": bool(light.enabled)}


def _look_at_up(eye, target, up) -> np.ndarray:
    """The up vector lookAt really uses (renderer.camera.look_at replaces one parallel to the view)."""
    f = np.asarray(target, np.float64) - np.asarray(eye, np.float64)
    f = f / np.linalg.norm(f)
    up = np.asarray(up, np.float64)
    if abs(float(np.dot(f, up / np.linalg.norm(up)))) > 0.999:
        return np.array([0.0, 0.0, -1.0]) if abs(f[1]) > 0.5 else np.array([0.0, 1.0, 0.0])
    return up


def camera_entries(effect: Effect, used: list[str], scenes: Scenes, size: tuple[int, int]) -> dict:
    """Every camera a pass or a uniform uses, resolved as the renderer resolves it for its first frame.

    Parameters
    ----------
    effect : codegen.ir.Effect
        The compiled effect.
    used : list of str
        The ids of the cameras to resolve (:func:`used_cameras`).
    scenes : Scenes
        The effect's scenes, whose bounds fit a directional light's camera.
    size : tuple of int
        The plan's viewport size, which gives the aspect ratio.

    Returns
    -------
    dict
        Camera id -> its entry, in the order of ``used``.

    Raises
    ------
    RenderError
        A light camera without its light, or a scene that cannot be loaded.
    """
    cams = all_cameras(effect)
    viewer_spec = next((c for c in cams.values() if c.mode == "viewer"), CameraSpec(id="viewer"))
    viewer = Camera.from_spec(viewer_spec)
    frames = FrameCameras(effect, cams, viewer, scenes.bounds)
    aspect = size[0] / size[1]
    out = {}
    for cid in used:
        spec = cams[cid]
        if spec.mode == "viewer":
            cam = viewer
        elif spec.mode == "light":
            light = effect.lights.get(spec.light or "")
            if light is None:
                raise RenderError(f"light camera '{spec.id}' has no light; link a light node to its light pin",
                                  node=spec.id)
            cam = light_camera(light, spec, frames.light_bounds(light) if light.kind == "directional" else None)
        else:
            cam = Camera.from_spec(spec)
        view = cam.view()
        proj = cam.projection_matrix(aspect)
        out[cid] = {
            "id": cid, "mode": spec.mode, "light": spec.light,
            "follows": viewer_spec.id if spec.mode == "viewer" else None,
            "projection": cam.projection, "eye": vec(cam.eye), "target": vec(cam.target),
            "up": vec(_look_at_up(cam.eye, cam.target, cam.up)),
            "fov_deg": float(cam.fov_deg) if cam.projection == "perspective" else None,
            "ortho_half_height": float(cam.ortho_size) if cam.projection == "orthographic" else None,
            "aspect": float(cam.aspect) if cam.aspect is not None else "viewport",
            "near": float(cam.near), "far": float(cam.far),
            "view": rows(view), "projection_matrix": rows(proj), "view_projection": rows(proj @ view),
        }
    return out


def used_cameras(effect: Effect) -> list[str]:
    """Ids of the cameras passes draw through or uniforms take values from, in order of first use."""
    cams = all_cameras(effect)
    used: list[str] = []
    for p in effect.passes:
        if p.camera is not None and p.camera.id not in used:
            used.append(p.camera.id)
        for u in p.uniforms:
            if u.source is not None and u.source.node in cams and u.source.node not in used:
                used.append(u.source.node)
    return used
