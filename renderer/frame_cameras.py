"""Per-frame cameras: the matrices every camera of an effect has in the frame being drawn.

A camera spec becomes a :class:`CameraFrame`: a viewer camera follows the
interactive viewer camera, a light camera looks from its light (a
directional light's view fitted to the bounds of the scenes it lights), a
static camera stands where its spec puts it. :class:`FrameCameras` resolves
each camera once per frame and keeps its frame from one frame to the next
while nothing it depends on changed; a frame caches the bytes of its
matrices and of every mesh's per-mesh matrices, so the passes sharing a
camera compute them once.

Pure numpy: no OpenGL here (the passes upload the bytes).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from codegen.ir import CameraSpec, Effect, LightSpec, SceneSpec
from renderer.camera import Camera, gl_bytes, light_camera, normal_matrix
from renderer.errors import RenderError

_SERIALS = itertools.count(1)


@dataclass
class CameraFrame:
    """One camera's matrices in one camera state, and the bytes made from them.

    ``serial`` tells camera states apart: a new state gets a new frame and
    so a new serial (view-space lights are packed again when it changes).
    """

    view: np.ndarray
    projection: np.ndarray
    view_projection: np.ndarray
    position: np.ndarray
    value_cache: dict = field(default_factory=dict, repr=False)   # value pin -> bytes
    mesh_cache: dict = field(default_factory=dict, repr=False)    # (id(mesh), view space) -> per-mesh bytes
    serial: int = field(default_factory=lambda: next(_SERIALS))

    def value_bytes(self, what: str) -> bytes:
        """The bytes of ``view``, ``projection``, ``view_projection`` or ``position`` as a uniform takes them."""
        data = self.value_cache.get(what)
        if data is None:
            value = getattr(self, what)
            data = gl_bytes(value) if value.ndim == 2 else np.asarray(value, np.float32).tobytes()
            self.value_cache[what] = data
        return data

    def mesh_bytes(self, mesh, view_space: bool) -> tuple[bytes, bytes, bytes, bytes]:
        """A mesh's model, model-view, model-view-projection and normal matrix bytes.

        The normal matrix is the model-view one's in view space, the model
        one's otherwise.
        """
        key = (id(mesh), view_space)
        data = self.mesh_cache.get(key)
        if data is None:
            model = mesh.matrix
            mv = self.view @ model
            nm = normal_matrix(mv if view_space else model)
            data = (gl_bytes(model), gl_bytes(mv), gl_bytes(self.projection @ mv), gl_bytes(nm))
            self.mesh_cache[key] = data
        return data


def all_cameras(effect: Effect) -> dict[str, CameraSpec]:
    """Every camera of an effect by id: its camera nodes, then the passes' own cameras."""
    cams = dict(effect.cameras)
    for p in effect.passes:
        if p.camera is not None:
            cams.setdefault(p.camera.id, p.camera)
    return cams


class FrameCameras:
    """The cameras of one effect, resolved frame by frame.

    Parameters
    ----------
    effect : Effect
        Its lights place the light cameras; its scenes bound a directional light's view.
    cameras : dict
        Every camera of the effect by id (:func:`all_cameras`).
    viewer : Camera
        The interactive camera that viewer-mode cameras follow.
    scene_bounds : callable
        ``scene_bounds(scene_spec) -> (lo, hi)``: a scene's bounding box in world space.
    """

    def __init__(self, effect: Effect, cameras: dict[str, CameraSpec], viewer: Camera,
                 scene_bounds: Callable[[SceneSpec], tuple[np.ndarray, np.ndarray]]):
        self.effect = effect
        self.by_id = cameras
        self.viewer = viewer
        self._scene_bounds = scene_bounds
        self._kept: dict[str, tuple] = {}       # camera id -> (what its frame depends on, CameraFrame)
        self._now: dict[str, CameraFrame] = {}
        self._aspect = 1.0

    def begin_frame(self, size: tuple[int, int]) -> None:
        """Start a frame drawn at ``size`` pixels: every camera is resolved again (once)."""
        self._now = {}
        self._aspect = size[0] / size[1]

    def of_node(self, node: str) -> CameraFrame:
        """This frame's matrices of the camera with id ``node``."""
        return self.of(self.by_id[node])

    def of(self, spec: CameraSpec) -> CameraFrame:
        """This frame's matrices of a camera (kept from frame to frame while the camera stands still).

        Raises
        ------
        RenderError
            A light camera whose light is not a light of the effect.
        """
        frame = self._now.get(spec.id)
        if frame is not None:
            return frame
        aspect = self._aspect
        light = None
        if spec.mode == "viewer":
            v = self.viewer
            signature = (spec, aspect, tuple(v.eye.tolist()), tuple(v.target.tolist()), tuple(v.up.tolist()),
                         v.projection, v.fov_deg, v.near, v.far, v.ortho_size)
        elif spec.mode == "light":
            light = self.effect.lights.get(spec.light or "")
            if light is None:
                raise RenderError(f"light camera '{spec.id}' has no light; link a light node to its light pin",
                                  node=spec.id)
            signature = (spec, light)
        else:
            signature = (spec, aspect)
        kept = self._kept.get(spec.id)
        if kept is not None and kept[0] == signature:
            self._now[spec.id] = kept[1]
            return kept[1]
        if spec.mode == "viewer":
            cam = self.viewer
        elif light is not None:
            cam = light_camera(light, spec, self.light_bounds(light) if light.kind == "directional" else None)
        else:
            cam = Camera.from_spec(spec)
        view = cam.view()
        proj = cam.projection_matrix(aspect)
        frame = CameraFrame(view, proj, proj @ view, np.asarray(cam.eye, dtype=np.float64))
        self._kept[spec.id] = (signature, frame)
        self._now[spec.id] = frame
        return frame

    def stand_in(self, camera_id: str, frame: CameraFrame) -> None:
        """Let ``frame`` be camera ``camera_id``'s in this frame until replaced (a cube pass's face camera)."""
        self._now[camera_id] = frame

    def light_bounds(self, light: LightSpec) -> tuple[np.ndarray, np.ndarray] | None:
        """The bounds of the scenes a light lights (every scene when none names it); None without scenes."""
        effect = self.effect
        scenes = [s for s in effect.scenes.values() if light.id in s.lights] or list(effect.scenes.values())
        if not scenes:
            scenes = [p.scene for p in effect.passes if p.scene is not None]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for spec in scenes:
            a, b = self._scene_bounds(spec)
            lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        if not np.all(np.isfinite(lo)):
            return None
        return lo, hi
