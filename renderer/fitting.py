"""Fitting a model into the built-in scene: where a model file stands on the default ground, and how large.

The built-in scene (``builtin:default``) is a ground plane with objects
standing on it; its lights and the example cameras look at those objects.
:func:`fit_placement` gives the uniform scale and the translation that put
any model in their place: its base on the ground, its centre over the
centre of their bounding box and, unless an explicit scale is asked for,
as large as fits inside that box. :func:`fit_viewer` moves a viewer camera
so the placed model fills a good part of its frame, looking at it from the
camera's own direction. :func:`builtin_stage` measures the ground and the
objects from the built-in meshes themselves, so the numbers follow
:mod:`renderer.primitives`.

Pure numpy: this module never imports moderngl (nor any GUI) and reads no
files; the meshes it measures come from the caller.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from codegen.ir import CameraSpec
from renderer.errors import RenderError
from renderer.mesh import MeshData
from renderer.primitives import default_scene_meshes


@dataclass(frozen=True)
class Stage:
    """The built-in scene measured: its ground's bounds and its objects' bounds, world space."""

    ground_lo: np.ndarray
    ground_hi: np.ndarray
    objects_lo: np.ndarray
    objects_hi: np.ndarray

    @property
    def ground_height(self) -> float:
        """The y of the ground plane's top."""
        return float(self.ground_hi[1])


@dataclass(frozen=True)
class Placement:
    """A model's uniform scale and its translation (applied after the scale, as ``ModelSpec`` does)."""

    scale: float
    translate: tuple[float, float, float]


def meshes_bounds(meshes: Iterable[MeshData]) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned (min, max) of the positions of ``meshes`` in their own (model) space.

    Raises
    ------
    RenderError
        No mesh has a vertex.
    """
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for mesh in meshes:
        if len(mesh.positions) == 0:
            continue
        a, b = mesh.bounds()
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    if not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
        raise RenderError("the model has no vertices to place")
    return lo, hi


def builtin_stage() -> Stage:
    """The ground and the objects of ``builtin:default``, measured from its meshes.

    The first mesh of :func:`renderer.primitives.default_scene_meshes` is the
    ground; the others are the objects standing on it.
    """
    (ground, ground_matrix), *objects = default_scene_meshes()
    g_lo, g_hi = ground.bounds(ground_matrix)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for mesh, matrix in objects:
        a, b = mesh.bounds(matrix)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    return Stage(g_lo, g_hi, lo, hi)


def fit_placement(lo, hi, stage: Stage, scale: float | None = None) -> Placement:
    """Where a model with model-space bounds ``(lo, hi)`` stands on ``stage``'s ground.

    Parameters
    ----------
    lo, hi : array-like of 3 floats
        The model's bounding box in its own space (:func:`meshes_bounds`).
    stage : Stage
        The ground and the objects the model takes the place of (:func:`builtin_stage`).
    scale : float, optional
        An explicit uniform scale (1: the model's own size). None fits the
        model inside the objects' bounding box: the largest scale at which
        no side of the model's box exceeds theirs.

    Returns
    -------
    Placement
        The scaled model's lowest point is on the ground (y = ground
        height) and the centre of its box is over the centre of the
        objects' box in x and z.

    Raises
    ------
    RenderError
        ``scale`` is not a positive finite number, or the model has no
        extent to fit (every vertex at one point) and no scale was given.
    """
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    if scale is None:
        size = hi - lo
        room = stage.objects_hi - stage.objects_lo
        # Only the sides the model has limit it: a flat model is fitted by its width alone.
        ratios = [r / s for r, s in zip(room, size) if s > 0.0]
        if not ratios:
            raise RenderError("the model has no extent to scale (all its vertices are at one point); "
                              "give an explicit scale")
        scale = min(ratios)
    elif not (np.isfinite(scale) and scale > 0.0):
        raise RenderError(f"a model's scale must be a positive number, not {scale}")
    scale = float(scale)
    centre = (lo + hi) / 2.0
    target = (stage.objects_lo + stage.objects_hi) / 2.0
    translate = (float(target[0] - scale * centre[0]),
                 float(stage.ground_height - scale * lo[1]),
                 float(target[2] - scale * centre[2]))
    return Placement(scale, translate)


#: How much of the frame a fitted viewer camera gives the model: the share of
#: the frame's width or height (whichever is tighter) that the model's box
#: spans, seen from the camera. At 0.9 the models of the framing tests cover
#: 22% (a bunny-like figure) to 56% (a chunky box) of a 4:3 frame, with
#: the ground around them and their shadow in view.
FRAME_FILL = 0.9


def _basis(direction: np.ndarray, up) -> tuple[np.ndarray, np.ndarray]:
    """The camera's right and up axes for a camera looking along ``-direction`` (as ``look_at`` makes them)."""
    up = np.asarray(up, np.float64)
    right = np.cross(up, direction)
    if np.linalg.norm(right) < 1e-9:   # looking straight along up: any right will do
        right = np.cross(np.array([0.0, 0.0, 1.0]) if abs(direction[2]) < 0.9 else np.array([1.0, 0.0, 0.0]),
                         direction)
    right /= np.linalg.norm(right)
    return right, np.cross(direction, right)


def fit_viewer(spec: CameraSpec, lo, hi, aspect: float, fill: float = FRAME_FILL) -> CameraSpec:
    """``spec`` moved to look at the box ``(lo, hi)`` from its own direction, so the box fills the frame.

    The camera keeps the direction it looks from (``position - target``),
    its up vector and its angle of view; it aims at the centre of the box
    and stands back just far enough that every corner of the box lies
    within ``fill`` of the frame's half width and half height from the
    centre: the box spans ``fill`` of the frame on its tighter side. An
    orthographic camera's ``ortho_size`` is chosen the same way. ``near``
    shrinks when the box would cut it and ``far`` grows when the box lies
    beyond it.

    Parameters
    ----------
    spec : CameraSpec
        A viewer (or static) camera.
    lo, hi : array-like of 3 floats
        The placed model's box, world space.
    aspect : float
        Width over height of the frame it is drawn in.
    fill : float
        In (0, 1]: see :data:`FRAME_FILL`.

    Returns
    -------
    CameraSpec
        A copy of ``spec`` with ``position``, ``target``, ``near``, ``far``
        (and ``ortho_size``) fitted.

    Examples
    --------
    A unit cube standing at the origin, seen by the example cameras' default
    (from (0, 1.5, 5), 60 degrees):

    >>> cam = fit_viewer(CameraSpec("viewer"), (-0.5, 0, -0.5), (0.5, 1, 0.5), 4 / 3)
    >>> cam.target, round(float(np.linalg.norm(np.subtract(cam.position, cam.target))), 3)
    ((0.0, 0.5, 0.0), 1.533)
    """
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    centre = (lo + hi) / 2.0
    direction = np.asarray(spec.position, np.float64) - np.asarray(spec.target, np.float64)
    length = float(np.linalg.norm(direction))
    # a camera standing on its target has no direction: look from the example cameras' one
    direction = direction / length if length > 0.0 else np.array([0.0, 0.2873, 0.9578])
    right, up = _basis(direction, spec.up)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - centre
    across, upwards, towards = np.abs(corners @ right), np.abs(corners @ up), corners @ direction
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-9)
    changes = {}
    if spec.projection == "orthographic":
        distance = 3.0 * radius
        changes["ortho_size"] = max(float(upwards.max()), float(across.max()) / aspect, 1e-9) / fill
    else:
        tan_v = math.tan(math.radians(60.0 if spec.fov_deg is None else float(spec.fov_deg)) / 2.0)
        tan_h = tan_v * aspect
        # a corner offset ``towards`` the camera is nearer it: it needs the camera that much further back
        distance = float(np.max(towards + np.maximum(across / (fill * tan_h), upwards / (fill * tan_v))))
        distance = max(distance, float(towards.max()) + 1e-6, 1e-9)
    eye = centre + direction * distance
    near = min(float(spec.near), 0.5 * max(distance - radius, distance * 1e-3))
    far = max(float(spec.far), 4.0 * (distance + radius))
    return dataclasses.replace(spec, position=tuple(float(v) for v in eye),
                               target=tuple(float(v) for v in centre), near=near, far=far, **changes)
