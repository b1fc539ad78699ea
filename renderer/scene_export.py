"""A scene as plain arrays, in the order the renderer draws it: what a plan's geometry file holds.

:func:`scene_arrays` loads a scene's models as the renderer does
(:func:`renderer.scene.load_scene`) and returns the values
:class:`renderer.scene.GpuScene` would upload: per mesh its vertex arrays
(texture coordinates 0 and colours 1 where the model has none, tangents as
:func:`renderer.scene.compute_tangents` makes them), its triangle indices and
its world matrix; per material its parameters and, for each texture kind it
has, the pixels after its layers are blended
(:func:`renderer.materials.blend_layers`). Meshes come grouped by material,
materials in the order of their first mesh, which is GpuScene's draw order.

Pure numpy (trimesh and Pillow for model and image files): no OpenGL here,
and nothing that writes files (the plan does, :mod:`nodegraph.plan`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codegen.ir import SceneSpec
from renderer.materials import Material, blend_layers
from renderer.mesh import LAYOUT, TANGENT
from renderer.scene import load_scene

#: The vertex arrays of a mesh, in the renderer's interleaving order, with their float counts.
VERTEX_ARRAYS: tuple[tuple[str, int], ...] = (*LAYOUT, TANGENT)


@dataclass
class MeshArrays:
    """One mesh: float32 vertex arrays by attribute name, uint32 ``(m, 3)`` indices, world matrix."""

    name: str
    arrays: dict[str, np.ndarray]
    indices: np.ndarray
    matrix: np.ndarray
    material: int
    model: int = 0              # the index of the scene's model the mesh belongs to


@dataclass
class MaterialArrays:
    """One material: its parameters and the blended pixels of each texture kind it has.

    Pixels are uint8 ``(height, width, 4)``, top row first (as Pillow gives them).
    """

    material: Material
    textures: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class SceneArrays:
    """A scene's meshes in draw order, its materials, and its world-space bounds ``(lo, hi)``."""

    meshes: list[MeshArrays]
    materials: list[MaterialArrays]
    bounds: tuple[np.ndarray, np.ndarray]


def scene_arrays(spec: SceneSpec, base_dir: str | Path | None = None) -> SceneArrays:
    """Load a scene and return its meshes and materials as the renderer uploads them.

    Parameters
    ----------
    spec : SceneSpec
        A scene without models is the built-in default scene.
    base_dir : path, optional
        Folder for relative model paths.

    Returns
    -------
    SceneArrays

    Raises
    ------
    RenderError
        A model file that is missing or cannot be read, or an unknown built-in.
    """
    scene = load_scene(spec, base_dir)
    groups: dict[tuple, list] = {}
    order: list[Material] = []
    for item in scene.meshes:
        key = item.mesh.material.key()
        if key not in groups:
            groups[key] = []
            order.append(item.mesh.material)
        groups[key].append(item)
    materials = []
    meshes = []
    for index, (key, items) in enumerate(groups.items()):
        material = order[index]
        textures = {kind: blend_layers(layers) for kind, layers in material.textures.items() if layers}
        materials.append(MaterialArrays(material, textures))
        for item in items:
            # The renderer's own vertex buffer, cut back into its columns: the same float32 values.
            data = item.mesh.interleaved(with_tangents=True)
            arrays, start = {}, 0
            for name, count in VERTEX_ARRAYS:
                arrays[name] = np.ascontiguousarray(data[:, start:start + count])
                start += count
            meshes.append(MeshArrays(item.mesh.name, arrays, np.ascontiguousarray(item.mesh.indices, np.uint32),
                                     np.asarray(item.matrix, np.float64), index, item.model))
    return SceneArrays(meshes, materials, scene.bounds())
