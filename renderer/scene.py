"""Scenes: the meshes of a scene's models placed in the world, and their GPU buffers.

:func:`load_scene` gives a :class:`Scene`: the meshes of all models (from
model files through :mod:`renderer.model_files`, or built-in through
:mod:`renderer.primitives`), each with its model's transform.
:class:`GpuScene` uploads every mesh as one interleaved vertex buffer and
one index buffer (``renderer.mesh.LAYOUT``), and makes a vertex array per
(program, mesh) binding only the attributes the program reads, at the
locations of the pass's binding table (docs/generated-glsl.md).

No GUI here. Only :class:`GpuMesh` and :class:`GpuScene` touch OpenGL (the
one module of the scene loading that does; mesh data, primitives and model
files are pure).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from codegen.ir import ModelSpec, SceneSpec
from codegen.paths import BUILTIN_PREFIX
from renderer.materials import GpuMaterial, Material, TextureLayer
from renderer.mesh import LAYOUT, TANGENT, MeshData, model_matrix
from renderer.model_files import load_model_file
from renderer.primitives import default_scene_meshes, make_primitive


@dataclass
class SceneMesh:
    """A mesh placed in the world by its model's matrix; ``model`` is that model's index in its scene."""

    mesh: MeshData
    matrix: np.ndarray
    model: int = 0


@dataclass
class Scene:
    """All meshes of a scene's models, in world space through their matrices."""

    meshes: list[SceneMesh]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World-space axis-aligned bounds of every mesh."""
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        for item in self.meshes:
            a, b = item.mesh.bounds(item.matrix)
            lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        if not np.all(np.isfinite(lo)):
            return np.zeros(3), np.zeros(3)
        return lo, hi


def override_material(material: Material, fields: tuple) -> Material:
    """``material`` with a model's material fields (``ModelSpec.material``) put in place of its own.

    ``textures`` pairs give a texture kind one layer, the image file named;
    the material's other texture kinds stay.
    """
    if not fields:
        return material
    changes = dict(fields)
    textures = changes.pop("textures", ())
    if textures:
        changes["textures"] = {**material.textures, **{kind: [TextureLayer(path=path)] for kind, path in textures}}
    return replace(material, **changes)


def _per_model(mesh: MeshData, spec: ModelSpec) -> MeshData:
    """A model's mesh with its material override and flipped normals (the mesh itself when it has neither)."""
    if not spec.material and not spec.flip_normals:
        return mesh
    normals = -mesh.normals if spec.flip_normals else mesh.normals
    return replace(mesh, normals=normals, material=override_material(mesh.material, spec.material))


def load_model(spec: ModelSpec, base_dir: str | Path | None = None, index: int = 0) -> list[SceneMesh]:
    """The meshes of one model, each with the model's translate/rotate/scale matrix.

    A file source (absolute, or relative to ``base_dir``) is read through
    the model's path policy (``spec.paths``). The model's material override
    and ``flip_normals`` are applied to copies of its meshes; ``index`` (the
    model's place in its scene) is kept on each.

    Raises
    ------
    RenderError
        An unknown built-in, a file that cannot be read, or a file the
        policy refuses.
    """
    matrix = model_matrix(spec.translate, spec.rotate_deg, spec.scale)
    source = spec.source
    if source.startswith(BUILTIN_PREFIX):
        name = source[len(BUILTIN_PREFIX):]
        if name == "default":
            placed = [(mesh, matrix @ m) for mesh, m in default_scene_meshes()]
        else:
            placed = [(make_primitive(name), matrix)]
    else:
        placed = [(mesh, matrix) for mesh in load_model_file(source, spec.paths, base_dir)]
    return [SceneMesh(_per_model(mesh, spec), m, index) for mesh, m in placed]


def load_scene(spec: SceneSpec, base_dir: str | Path | None = None) -> Scene:
    """All models of a scene; a scene with no models is the built-in default scene."""
    models = spec.models or (ModelSpec("builtin:default"),)
    meshes = []
    for index, model in enumerate(models):
        meshes.extend(load_model(model, base_dir, index))
    return Scene(meshes)


# ---------------------------------------------------------------- GPU

class GpuMesh:
    """One mesh's interleaved vertex buffer and index buffer."""

    def __init__(self, ctx, item: SceneMesh, with_tangents: bool):
        self.item = item
        self.matrix = item.matrix
        self.with_tangents = with_tangents
        self.vbo = ctx.buffer(item.mesh.interleaved(with_tangents).tobytes())
        self.ibo = ctx.buffer(np.ascontiguousarray(item.mesh.indices, dtype=np.uint32).tobytes())
        self.count = item.mesh.indices.size

    def layout(self, program, locations: dict[str, int]) -> tuple[str, list[int]]:
        """moderngl buffer format and the locations it feeds: the program's inputs, padding for the rest.

        ``locations`` is the pass's binding table (``bindings.attributes``):
        each attribute of the vertex layout goes to the location the table
        gives it, when the program reads one there.
        """
        attrs = LAYOUT + ((TANGENT,) if self.with_tangents else ())
        active = program._attribute_types   # location -> the input the linked program reads there
        fmt, fed = [], []
        for name, count in attrs:
            location = locations.get(name)
            if location is not None and location in active:
                fmt.append(f"{count}f")
                fed.append(location)
            else:
                fmt.append(f"{4 * count}x")
        return " ".join(fmt), fed

    def release(self) -> None:
        self.vbo.release()
        self.ibo.release()


class GpuScene:
    """A scene on the GPU: meshes grouped by material, vertex arrays made per program on demand.

    Parameters
    ----------
    ctx : moderngl.Context
    scene : Scene
    with_tangents : bool
        Compute and upload tangents (some pass reads the ``tangent`` attribute).
    """

    def __init__(self, ctx, scene: Scene, with_tangents: bool = False):
        self.ctx = ctx
        self.scene = scene
        self.with_tangents = with_tangents
        self._texture_cache: dict = {}
        self.meshes = [GpuMesh(ctx, item, with_tangents) for item in scene.meshes]
        by_key: dict[tuple, list[GpuMesh]] = {}
        materials: dict[tuple, Material] = {}
        for mesh in self.meshes:
            key = mesh.item.mesh.material.key()
            by_key.setdefault(key, []).append(mesh)
            materials.setdefault(key, mesh.item.mesh.material)
        # Draw order: one group per material, so its block and textures bind once.
        self.groups: list[tuple[GpuMaterial, list[GpuMesh]]] = [
            (GpuMaterial(ctx, materials[key], self._texture_cache), meshes) for key, meshes in by_key.items()]
        self._vaos: dict[tuple[int, int], object] = {}

    def bounds(self):
        return self.scene.bounds()

    def vertex_array(self, program, mesh: GpuMesh, locations: dict[str, int]):
        """The vertex array binding ``mesh``'s buffers to ``program``'s inputs at the table's ``locations`` (cached)."""
        key = (program.glo, id(mesh))
        vao = self._vaos.get(key)
        if vao is None:
            fmt, fed = mesh.layout(program, locations)
            content = [(mesh.vbo, fmt, *fed)] if fed else []
            vao = self.ctx.vertex_array(program, content, index_buffer=mesh.ibo, index_element_size=4)
            self._vaos[key] = vao
        return vao

    def forget_program(self, program) -> None:
        """Release the vertex arrays made for a program that is going away."""
        for key in [k for k in self._vaos if k[0] == program.glo]:
            self._vaos.pop(key).release()

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for mesh in self.meshes:
            mesh.release()
        for material, _ in self.groups:
            material.release()
        for tex in self._texture_cache.values():
            tex.release()
        self._texture_cache.clear()
