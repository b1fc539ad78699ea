"""Fitting a model into the built-in scene: where a model file stands on the default ground, and how large.

The built-in scene (``builtin:default``) is a ground plane with objects
standing on it; its lights and the example cameras look at those objects.
:func:`fit_placement` gives the uniform scale and the translation that put
any model in their place: its base on the ground, its centre over the
centre of their bounding box and, unless an explicit scale is asked for,
as large as fits inside that box. :func:`builtin_stage` measures the ground
and the objects from the built-in meshes themselves, so the numbers follow
:mod:`renderer.primitives`.

Pure numpy: this module never imports moderngl (nor any GUI) and reads no
files; the meshes it measures come from the caller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np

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
