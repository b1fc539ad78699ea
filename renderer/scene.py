"""Scenes: meshes from model files (through trimesh) or built-in primitives, and their GPU buffers.

Loading gives :class:`MeshData` (numpy arrays: triangulated, indexed,
normals generated where missing, tangents when asked for) with a
:class:`~renderer.materials.Material` each; :class:`Scene` holds the meshes
of all models with each model's transform. :class:`GpuScene` uploads every
mesh as one interleaved vertex buffer and one index buffer, and makes a
vertex array per (program, mesh) binding only the attributes the program
reads, by the names of docs/generated-glsl.md.

Built-in sources need no files: ``builtin:default`` (a ground plane with a
sphere, a cube, a torus, a cylinder and a cone, laid out for the tutorial
light at (10, 10, 10) and the viewer at (0, 1.5, 5)) and the primitives
``builtin:plane``, ``cube``, ``sphere``, ``torus``, ``cylinder``, ``cone``,
``capsule`` (each about one unit across, centred at the origin; the plane is
the XZ square at y = 0); their names are ``codegen.paths.BUILTIN_MODELS``.

Every file a model reaches is opened through the model's
:class:`codegen.paths.PathPolicy` (``ModelSpec.paths``): the model file
itself, and through a trimesh resolver of our own every file it names (an
OBJ's MTL library and texture maps, glTF buffers and images, a PLY's
texture). A name the policy refuses ends the load with a
:class:`~codegen.errors.RenderError` naming the model and the name; nothing
here joins a folder and a name any other way.

No GUI here. Only :class:`GpuScene` touches OpenGL.
"""

from __future__ import annotations

import contextlib
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codegen.errors import RenderError
from codegen.ir import ModelSpec, SceneSpec
from codegen.paths import (
    ANYWHERE, BUILTIN_MODELS, BUILTIN_PREFIX, PathPolicy, PathRefused, file_problem, shown,
)
from renderer.materials import DEFAULT_MATERIAL, GpuMaterial, Material, TextureLayer

MODEL_SUFFIXES = {".obj": "obj", ".gltf": "gltf", ".glb": "glb", ".ply": "ply", ".stl": "stl", ".off": "off"}

# Interleaved vertex layout: (attribute name, float count).
LAYOUT = (("position", 3), ("normal", 3), ("texcoord", 2), ("color", 4))
TANGENT = ("tangent", 4)


@dataclass
class MeshData:
    """One mesh on the CPU: float32 vertex arrays, uint32 triangle indices, one material."""

    positions: np.ndarray                 # (n, 3)
    normals: np.ndarray                   # (n, 3)
    indices: np.ndarray                   # (m, 3)
    texcoords: np.ndarray | None = None   # (n, 2)
    colors: np.ndarray | None = None      # (n, 4)
    tangents: np.ndarray | None = None    # (n, 4): xyz tangent, w handedness
    material: Material = field(default_factory=lambda: DEFAULT_MATERIAL)
    name: str = ""

    def bounds(self, matrix: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned (min, max) of the positions, transformed by ``matrix`` if given."""
        p = self.positions.astype(np.float64)
        if matrix is not None:
            p = p @ matrix[:3, :3].T + matrix[:3, 3]
        return p.min(axis=0), p.max(axis=0)

    def interleaved(self, with_tangents: bool = False) -> np.ndarray:
        """The vertex buffer: position, normal, texcoord, colour (and tangent) per vertex, float32."""
        n = len(self.positions)
        tex = self.texcoords if self.texcoords is not None else np.zeros((n, 2), np.float32)
        col = self.colors if self.colors is not None else np.ones((n, 4), np.float32)
        parts = [self.positions, self.normals, tex, col]
        if with_tangents:
            if self.tangents is None:
                self.tangents = compute_tangents(self)
            parts.append(self.tangents)
        return np.ascontiguousarray(np.hstack([np.asarray(a, np.float32) for a in parts]))


def compute_tangents(mesh: MeshData) -> np.ndarray:
    """Per-vertex tangents (xyz, w = handedness) from positions, normals and texcoords.

    Each triangle's tangent follows its texture's u direction; vertex
    tangents are the normalised sums, made orthogonal to the normal. A mesh
    without texcoords (or a degenerate mapping) gets any vector
    perpendicular to the normal.
    """
    p = mesh.positions.astype(np.float64)
    n = mesh.normals.astype(np.float64)
    tan = np.zeros_like(p)
    bit = np.zeros_like(p)
    if mesh.texcoords is not None:
        uv = mesh.texcoords.astype(np.float64)
        i0, i1, i2 = mesh.indices[:, 0], mesh.indices[:, 1], mesh.indices[:, 2]
        e1, e2 = p[i1] - p[i0], p[i2] - p[i0]
        d1, d2 = uv[i1] - uv[i0], uv[i2] - uv[i0]
        det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
        r = np.where(np.abs(det) > 1e-12, 1.0 / np.where(det == 0, 1.0, det), 0.0)[:, None]
        t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
        b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
        for idx in (i0, i1, i2):
            np.add.at(tan, idx, t)
            np.add.at(bit, idx, b)
    # Gram-Schmidt against the normal; fall back where the sum vanished.
    tan = tan - n * np.sum(n * tan, axis=1, keepdims=True)
    length = np.linalg.norm(tan, axis=1)
    bad = length < 1e-9
    if np.any(bad):
        helper = np.where(np.abs(n[bad, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        alt = np.cross(n[bad], helper)
        alt = np.cross(alt, n[bad])
        tan[bad] = alt
        length = np.linalg.norm(tan, axis=1)
    tan = tan / np.maximum(length, 1e-12)[:, None]
    w = np.where(np.sum(np.cross(n, tan) * bit, axis=1) < 0.0, -1.0, 1.0)
    return np.hstack([tan, w[:, None]]).astype(np.float32)


CREASE_DEG = 30.0


def crease_normals(positions: np.ndarray, faces: np.ndarray, crease_deg: float = CREASE_DEG
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertex normals for a mesh that has none: smooth across gentle bends, split at creases.

    Each corner of a triangle gets the area-weighted sum of the normals of
    the triangles around the same position whose normals are within
    ``crease_deg`` of its own triangle's; corners of one vertex whose normals
    then differ become separate vertices. A box's 8 corners thus become 24
    vertices with flat faces, while a finely tessellated sphere stays
    smooth. Corners are grouped by position, not by vertex index, so a
    vertex split only for its texture coordinates (a UV seam) still shades
    smoothly.

    Parameters
    ----------
    positions : (n, 3) array
    faces : (m, 3) int array
    crease_deg : float
        Triangles whose normals differ by more than this do not share a vertex normal.

    Returns
    -------
    (normals, faces, source) : ((k, 3) float32, (m, 3) uint32, (k,) int64)
        ``source[i]`` is the input vertex that output vertex ``i`` copies
        (take positions, texture coordinates and colours through it).

    Examples
    --------
    >>> p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    >>> f = np.array([[0, 2, 1], [0, 1, 3]])         # two faces at a right angle
    >>> normals, faces, source = crease_normals(p, f)
    >>> source.tolist()                                # the shared edge's two vertices are split
    [0, 0, 1, 1, 2, 3]
    >>> normals[faces[0]].tolist(), normals[faces[1]].tolist()
    ([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0], [0.0, 0.0, -1.0]], [[0.0, -1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 0.0]])
    """
    positions = np.asarray(positions, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    cross = np.cross(positions[faces[:, 1]] - positions[faces[:, 0]], positions[faces[:, 2]] - positions[faces[:, 0]])
    length = np.linalg.norm(cross, axis=1)
    unit = cross / np.maximum(length, 1e-300)[:, None]
    corner_vertex = faces.ravel()
    corner_face = np.repeat(np.arange(len(faces)), 3)
    # Corners at one position, grouped: every pair within a group is a candidate to share.
    _, place = _unique_rows(positions + 0.0)           # + 0.0 makes -0.0 equal to 0.0
    corner_place = place[corner_vertex]
    order = np.argsort(corner_place, kind="stable")
    sorted_place = corner_place[order]
    starts = np.flatnonzero(np.r_[True, sorted_place[1:] != sorted_place[:-1]])
    sizes = np.diff(np.r_[starts, len(order)])
    size_of = np.repeat(sizes, sizes)                  # group size of each sorted corner
    mine = np.repeat(order, size_of)                   # each corner once per member of its group
    offsets = np.arange(len(mine)) - np.repeat(np.cumsum(size_of) - size_of, size_of)
    other = order[np.repeat(np.repeat(starts, sizes), size_of) + offsets]
    fi, fj = corner_face[mine], corner_face[other]
    # A triangle with two corners at one position has no area, so adds nothing twice.
    near = np.einsum("ij,ij->i", unit[fi], unit[fj]) >= math.cos(math.radians(crease_deg)) - 1e-9
    mine, fj = mine[near], fj[near]
    count = len(corner_vertex)
    normals = np.stack([np.bincount(mine, weights=cross[fj, k], minlength=count) for k in range(3)], axis=1)
    n = np.linalg.norm(normals, axis=1)
    flat = n < 1e-20                                   # a degenerate triangle alone: any unit vector
    normals[flat] = (0.0, 1.0, 0.0)
    normals[~flat] /= n[~flat, None]
    # Corners of one vertex with (nearly) the same normal stay one vertex.
    key = np.column_stack([corner_vertex, np.round(normals * 1e5).astype(np.int64)])
    first, inverse = _unique_rows(key)
    return (normals[first].astype(np.float32), inverse.reshape(-1, 3).astype(np.uint32),
            corner_vertex[first].astype(np.int64))


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(index of each distinct row's first occurrence, id of every row's distinct row), by exact bytes."""
    rows = np.ascontiguousarray(rows)
    as_bytes = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(as_bytes, return_index=True, return_inverse=True)
    return first, inverse.ravel()


# ---------------------------------------------------------------- primitives

def _mesh(pos, nrm, uv, idx, name, material=None) -> MeshData:
    pos = np.asarray(pos, np.float32).reshape(-1, 3)
    nrm = np.asarray(nrm, np.float32).reshape(-1, 3)
    idx = np.asarray(idx, np.uint32).reshape(-1, 3)
    # Make every triangle counter-clockwise seen from the side its normals
    # face, so back-face culling works without per-generator care.
    e = np.cross(pos[idx[:, 1]] - pos[idx[:, 0]], pos[idx[:, 2]] - pos[idx[:, 0]])
    facing = np.sum(e * (nrm[idx[:, 0]] + nrm[idx[:, 1]] + nrm[idx[:, 2]]), axis=1)
    flip = facing < 0
    idx[flip] = idx[flip][:, [0, 2, 1]]
    return MeshData(pos, nrm, idx, np.asarray(uv, np.float32).reshape(-1, 2), None, None,
                    material or DEFAULT_MATERIAL, name)


def _grid(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a (rows+1) × (cols+1) vertex grid, row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).ravel()
    b, d = a + cols + 1, a + 1
    return np.stack([np.stack([a, b, d], 1), np.stack([d, b, b + 1], 1)], 1).reshape(-1, 3)


def make_plane(size: float = 1.0, segments: int = 1, material=None) -> MeshData:
    """The XZ square ``size`` across at y = 0, normal +y, in ``segments``² cells."""
    t = np.linspace(-size / 2.0, size / 2.0, segments + 1)
    x, z = np.meshgrid(t, t, indexing="xy")
    pos = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], 1)
    nrm = np.tile([0.0, 1.0, 0.0], (x.size, 1))
    uv = np.stack([(x.ravel() / size) + 0.5, 0.5 - (z.ravel() / size)], 1)
    return _mesh(pos, nrm, uv, _grid(segments, segments), "plane", material)


def make_cube(size: float = 1.0, material=None) -> MeshData:
    """A cube ``size`` across with flat faces (24 vertices) and a 0..1 UV square per face."""
    pos, nrm, uv, idx = [], [], [], []
    h = size / 2.0
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            base = len(pos)
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append(n * h + u * su * h + v * sv * h)
                nrm.append(n)
                uv.append(((su + 1) / 2.0, (sv + 1) / 2.0))
            idx += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return _mesh(pos, nrm, uv, idx, "cube", material)


def _revolve(profile: np.ndarray, normals: np.ndarray, segments: int, name: str, material,
             v_coords: np.ndarray | None = None) -> MeshData:
    """Revolve a (radius, y) profile and its 2D normals around the y axis."""
    rings = len(profile)
    phi = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    cos, sin = np.cos(phi), np.sin(phi)
    r, y = profile[:, 0:1], profile[:, 1:2]
    pos = np.stack([r * sin, np.repeat(y, segments + 1, 1), r * cos], -1).reshape(-1, 3)
    nr, ny = normals[:, 0:1], normals[:, 1:2]
    nrm = np.stack([nr * sin, np.repeat(ny, segments + 1, 1), nr * cos], -1).reshape(-1, 3)
    nrm = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    v = v_coords if v_coords is not None else np.linspace(1.0, 0.0, rings)
    uu, vv = np.meshgrid(phi / (2.0 * math.pi), v, indexing="xy")
    uv = np.stack([uu.ravel(), vv.ravel()], 1)
    return _mesh(pos, nrm, uv, _grid(rings - 1, segments), name, material)


def _merge(parts: list[MeshData], name: str, material=None) -> MeshData:
    pos, nrm, uv, idx, base = [], [], [], [], 0
    for m in parts:
        pos.append(m.positions)
        nrm.append(m.normals)
        uv.append(m.texcoords)
        idx.append(m.indices + base)
        base += len(m.positions)
    return MeshData(np.vstack(pos), np.vstack(nrm), np.vstack(idx).astype(np.uint32), np.vstack(uv),
                    None, None, material or DEFAULT_MATERIAL, name)


def make_sphere(radius: float = 0.5, rings: int = 24, segments: int = 48, material=None) -> MeshData:
    """A UV sphere."""
    theta = np.linspace(0.0, math.pi, rings + 1)
    n = np.stack([np.sin(theta), np.cos(theta)], 1)
    return _revolve(n * radius, n, segments, "sphere", material)


def make_torus(major: float = 0.35, minor: float = 0.15, rings: int = 24, segments: int = 48,
               material=None) -> MeshData:
    """A torus around the y axis (lying flat), ``major`` + ``minor`` wide in each half."""
    a = np.linspace(0.0, 2.0 * math.pi, rings + 1)
    n = np.stack([np.cos(a), np.sin(a)], 1)
    profile = np.stack([major + minor * n[:, 0], minor * n[:, 1]], 1)
    return _revolve(profile, n, segments, "torus", material)


def _disc(radius: float, y: float, up: bool, segments: int) -> MeshData:
    phi = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    ring = np.stack([radius * np.sin(phi), np.full_like(phi, y), radius * np.cos(phi)], 1)
    pos = np.vstack([[0.0, y, 0.0], ring])
    ny = 1.0 if up else -1.0
    nrm = np.tile([0.0, ny, 0.0], (len(pos), 1))
    uv = np.vstack([[0.5, 0.5], np.stack([0.5 + 0.5 * np.sin(phi), 0.5 + 0.5 * np.cos(phi)], 1)])
    idx = [(0, i + 1, i + 2) for i in range(segments)]
    return _mesh(pos, nrm, uv, idx, "disc")


def make_cylinder(radius: float = 0.5, height: float = 1.0, segments: int = 48, material=None) -> MeshData:
    """A capped cylinder along y."""
    h = height / 2.0
    side = _revolve(np.array([[radius, h], [radius, -h]]), np.array([[1.0, 0.0], [1.0, 0.0]]), segments,
                    "side", None)
    return _merge([side, _disc(radius, h, True, segments), _disc(radius, -h, False, segments)],
                  "cylinder", material)


def make_cone(radius: float = 0.5, height: float = 1.0, segments: int = 48, material=None) -> MeshData:
    """A cone along y with its tip at +height/2 and a capped base."""
    h = height / 2.0
    slope = np.array([height, radius]) / math.hypot(height, radius)
    side = _revolve(np.array([[0.0, h], [radius, -h]]), np.array([slope, slope]), segments, "side", None)
    return _merge([side, _disc(radius, -h, False, segments)], "cone", material)


def make_capsule(radius: float = 0.25, height: float = 1.0, rings: int = 12, segments: int = 48,
                 material=None) -> MeshData:
    """A capsule along y, ``height`` tall in all (two hemispheres joined by a cylinder)."""
    half = max(height / 2.0 - radius, 0.0)
    top = np.linspace(0.0, math.pi / 2.0, rings + 1)
    bottom = np.linspace(math.pi / 2.0, math.pi, rings + 1)
    n = np.vstack([np.stack([np.sin(top), np.cos(top)], 1), np.stack([np.sin(bottom), np.cos(bottom)], 1)])
    offset = np.concatenate([np.full(rings + 1, half), np.full(rings + 1, -half)])
    profile = np.stack([n[:, 0] * radius, n[:, 1] * radius + offset], 1)
    v = 0.5 + profile[:, 1] / max(height, 1e-6)
    return _revolve(profile, n, segments, "capsule", material, v_coords=v)


def make_primitive(name: str, material=None) -> MeshData:
    """A built-in primitive by name (one of ``codegen.paths.PRIMITIVE_MODELS``)."""
    makers = {"plane": lambda: make_plane(1.0, 8, material), "cube": lambda: make_cube(1.0, material),
              "sphere": lambda: make_sphere(0.5, material=material),
              "torus": lambda: make_torus(material=material), "cylinder": lambda: make_cylinder(material=material),
              "cone": lambda: make_cone(material=material), "capsule": lambda: make_capsule(material=material)}
    if name not in makers:
        raise RenderError(f"built-in model 'builtin:{name}' does not exist; expected one of "
                          f"{', '.join(BUILTIN_PREFIX + n for n in BUILTIN_MODELS)}")
    mesh = makers[name]()
    mesh.name = name
    return mesh


def _material(name, diffuse, shininess=32.0, specular=(0.5, 0.5, 0.5)) -> Material:
    return Material(name=name, diffuse=diffuse, ambient=tuple(0.25 * c for c in diffuse),
                    specular=specular, shininess=shininess)


def default_scene_meshes() -> list[tuple[MeshData, np.ndarray]]:
    """The meshes of ``builtin:default`` with their model matrices.

    A 12×12 ground plane and five objects standing on it at different
    depths (so depth of field has near and far things), with contact points
    and gaps for ambient occlusion, and room behind them for the shadows of
    a light at (10, 10, 10).
    """
    ground = make_plane(12.0, 12, _material("ground", (0.75, 0.75, 0.72), 8.0, (0.1, 0.1, 0.1)))
    items = [
        (ground, model_matrix()),
        (make_sphere(0.6, material=_material("red", (0.8, 0.2, 0.15), 64.0)), model_matrix((-1.3, 0.6, 0.2))),
        (make_cube(0.9, _material("blue", (0.2, 0.35, 0.8), 16.0)), model_matrix((0.3, 0.45, -0.6), (0, 30, 0))),
        (make_torus(0.4, 0.16, material=_material("gold", (0.85, 0.65, 0.2), 96.0)),
         model_matrix((1.5, 0.56, 0.4), (90, 0, 0))),
        (make_cylinder(0.35, 1.6, material=_material("green", (0.25, 0.7, 0.3), 24.0)),
         model_matrix((-0.6, 0.8, -2.4))),
        (make_cone(0.35, 0.8, material=_material("white", (0.9, 0.9, 0.9), 32.0)), model_matrix((0.5, 0.4, 1.6))),
    ]
    for (mesh, _), name in zip(items, ("ground", "sphere", "cube", "torus", "cylinder", "cone")):
        mesh.name = name
    return items


# ---------------------------------------------------------------- transforms

def model_matrix(translate=(0.0, 0.0, 0.0), rotate_deg=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """``T @ Rz @ Ry @ Rx @ S``: scale, then rotate about x, y, z (degrees), then translate."""
    rx, ry, rz = (math.radians(a) for a in rotate_deg)

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        m = np.identity(4)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    t = np.identity(4)
    t[:3, 3] = translate
    s = np.diag([*scale, 1.0])
    return t @ rot(2, rz) @ rot(1, ry) @ rot(0, rx) @ s


# ---------------------------------------------------------------- files

def _color(value, default):
    """An RGB colour as floats: integer values are 0..255 bytes, float values are taken as they are.

    Float colours (MTL's ``Kd``/``Ke``, glTF's factors) may exceed 1 (HDR
    emission); only the type tells bytes from floats, never the size.
    """
    if value is None:
        return default
    raw = np.asarray(value)
    if raw.dtype.kind in "US":       # numbers still as text (trimesh keeps unknown MTL keys so)
        raw = raw.astype(np.float64)
    arr = raw.astype(np.float64).ravel()
    if arr.size == 0:
        return default
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    if raw.dtype.kind in "uib":
        arr = arr / 255.0
    return tuple(float(x) for x in arr[:3])


def _mtl_color(extra: dict, key: str, fallback):
    """An MTL colour from the file's own numbers (trimesh keeps them under the lower-case key).

    trimesh also stores ``Kd``/``Ka``/``Ks`` as RGBA bytes, clipped to 1 and
    rounded to 8 bits; the file's floats are preferred.
    """
    value = extra.get(key)
    if value is None:
        return fallback
    try:
        return _color([float(x) for x in np.asarray(value).ravel()], fallback)
    except (TypeError, ValueError):
        return fallback


def _pil_layer(image) -> TextureLayer:
    return TextureLayer(pixels=np.asarray(image.convert("RGBA"), dtype=np.uint8).copy())


# MTL keys trimesh keeps as extra arguments -> our texture kinds.
_MTL_MAPS = {"map_ka": "ambient", "map_ks": "specular", "map_ke": "emissive", "map_ns": "shininess",
             "map_d": "alpha", "map_bump": "normal", "bump": "normal", "norm": "normal", "disp": "height",
             "map_disp": "height"}

# Options a texture statement of an MTL file may put before its file name,
# with how many values each takes (least, most): the MTL specification's list.
_MTL_MAP_OPTIONS = {"-blendu": (1, 1), "-blendv": (1, 1), "-bm": (1, 1), "-boost": (1, 1), "-cc": (1, 1),
                    "-clamp": (1, 1), "-imfchan": (1, 1), "-mm": (2, 2), "-o": (1, 3), "-s": (1, 3),
                    "-t": (1, 3), "-texres": (1, 1), "-type": (1, 1)}


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def mtl_map_file(arguments: str) -> str:
    """The file name of an MTL texture statement's arguments, past its options.

    Examples
    --------
    >>> mtl_map_file("-bm 0.5 -s 2 2 maps/bump.png")
    'maps/bump.png'
    >>> mtl_map_file("brick wall.png")
    'brick wall.png'
    """
    words = arguments.split()
    i = 0
    while i < len(words) and words[i].lower() in _MTL_MAP_OPTIONS:
        least, most = _MTL_MAP_OPTIONS[words[i].lower()]
        i += 1
        taken = 0
        while i < len(words) and taken < most and (taken < least or _is_number(words[i])):
            i += 1
            taken += 1
    return " ".join(words[i:])


class _ModelFiles:
    """The files one model names, each through the model's path policy; trimesh's resolver for the model.

    trimesh asks a resolver for every file a model file names (``get``):
    an OBJ's ``mtllib``, the ``map_Kd`` of its MTL (options included), glTF
    buffers and images by URI (``data:`` URIs it decodes itself), a PLY's
    texture. Names are taken from the model's folder. trimesh swallows some
    errors of a resolver (a missing MTL or texture is skipped), so each
    refusal is also kept in ``refused`` and the load ends with the first.
    """

    def __init__(self, model: Path, paths: PathPolicy):
        self.folder = model.parent
        self.paths = paths
        self.file_name = model.name        # trimesh names unnamed geometry after it
        root = paths.root
        self.model_name = model.relative_to(root) if root is not None and model.is_relative_to(root) else model
        self.refused: list[str] = []

    def path(self, name: str) -> Path:
        """The file ``name`` leads to; refused (and noted) when the policy says no."""
        try:
            return self.paths.resolve(name.strip(), self.folder)
        except PathRefused as exc:
            self.refused.append(exc.describe(f"model '{self.model_name}' refers to '{shown(name.strip())}', which"))
            raise

    def get(self, name: str) -> bytes:
        """The bytes of the file ``name``; FileNotFoundError when it is missing (trimesh then skips it)."""
        if name.lstrip().startswith("-"):       # map_Kd reaches here with its options
            name = mtl_map_file(name) or name
        if not name.strip():                    # nothing named: nothing to refuse, and nothing to read
            raise FileNotFoundError(2, "no file named", name)
        path = self.path(name)
        if not path.is_file():
            raise FileNotFoundError(2, "no such file", str(path))
        return path.read_bytes()

    __getitem__ = get


def _material_from_trimesh(visual, files: _ModelFiles, name: str) -> Material:
    import trimesh

    mat = getattr(visual, "material", None)
    if mat is None:
        return DEFAULT_MATERIAL
    out = Material(name=getattr(mat, "name", None) or name)
    if isinstance(mat, trimesh.visual.material.PBRMaterial):
        factor = mat.baseColorFactor
        out.diffuse = _color(factor, (1.0, 1.0, 1.0))
        if factor is not None:
            alpha = np.asarray(factor, dtype=np.float64).ravel()[3]
            out.alpha = float(alpha / 255.0 if np.asarray(factor).dtype.kind in "ui" else alpha)
        out.ambient = tuple(0.2 * c for c in out.diffuse)
        rough = 1.0 if mat.roughnessFactor is None else float(mat.roughnessFactor)
        out.shininess = float(min(256.0, 2.0 / max(rough, 0.05) ** 4 - 2.0)) if rough < 1.0 else 4.0
        out.specular = (0.04, 0.04, 0.04)
        out.emissive = _color(mat.emissiveFactor, (0.0, 0.0, 0.0))
        for attr, kind in (("baseColorTexture", "diffuse"), ("normalTexture", "normal"),
                           ("emissiveTexture", "emissive")):
            image = getattr(mat, attr, None)
            if image is not None:
                out.textures[kind] = [_pil_layer(image)]
        return out
    extra = getattr(mat, "kwargs", {}) or {}
    out.diffuse = _mtl_color(extra, "kd", _color(getattr(mat, "diffuse", None), out.diffuse))
    out.ambient = _mtl_color(extra, "ka", _color(getattr(mat, "ambient", None), out.ambient))
    out.specular = _mtl_color(extra, "ks", _color(getattr(mat, "specular", None), out.specular))
    gloss = getattr(mat, "glossiness", None)
    if gloss is not None:
        out.shininess = float(np.asarray(gloss).ravel()[0])
    if getattr(mat, "image", None) is not None:
        out.textures["diffuse"] = [_pil_layer(mat.image)]
    for key, kind in _MTL_MAPS.items():
        value = extra.get(key)
        if value and kind not in out.textures:
            # trimesh keeps the statement's words, options (such as "-bm 1.0") first.
            words = value if isinstance(value, (list, tuple)) else [value]
            file = mtl_map_file(" ".join(str(w) for w in words))
            path = files.path(file) if file else None
            if path is not None and path.is_file():
                out.textures[kind] = [TextureLayer(path=str(path))]
    if "d" in extra:
        try:
            out.alpha = float(extra["d"][0])
        except (TypeError, ValueError, IndexError):
            pass
    out.emissive = _mtl_color(extra, "ke", out.emissive)
    return out


def _mesh_from_trimesh(geometry, transform: np.ndarray, files: _ModelFiles, name: str) -> MeshData | None:
    import trimesh

    if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
        return None
    positions = np.asarray(geometry.vertices, dtype=np.float64)
    faces = np.asarray(geometry.faces, dtype=np.int64)
    # trimesh keeps normals read from the file in its cache; without any there,
    # its own would be smooth everywhere (a box would look rounded).
    has_normals = "vertex_normals" in geometry._cache
    normals = np.asarray(geometry.vertex_normals, dtype=np.float64) if has_normals else None
    visual = geometry.visual
    texcoords = colors = None
    material = DEFAULT_MATERIAL
    if isinstance(visual, trimesh.visual.TextureVisuals):
        if visual.uv is not None and len(visual.uv) == len(positions):
            texcoords = np.asarray(visual.uv, dtype=np.float32)[:, :2]
        material = _material_from_trimesh(visual, files, name)
    elif isinstance(visual, trimesh.visual.ColorVisuals):
        if visual.kind == "vertex":
            colors = np.asarray(visual.vertex_colors, dtype=np.float32) / 255.0
        elif visual.kind == "face":
            # Unshare vertices so each face keeps its own colour.
            face_colors = np.asarray(visual.face_colors, dtype=np.float32) / 255.0
            if normals is None:
                normals, faces, source = crease_normals(positions, faces)
                positions = positions[source]
            positions = positions[faces].reshape(-1, 3)
            normals = normals[faces].reshape(-1, 3)
            colors = np.repeat(face_colors, 3, axis=0)
            faces = np.arange(len(positions)).reshape(-1, 3)
    if normals is None:
        normals, faces, source = crease_normals(positions, faces)
        positions = positions[source]
        texcoords = texcoords[source] if texcoords is not None else None
        colors = colors[source] if colors is not None else None
    if not np.allclose(transform, np.identity(4)):
        positions = positions @ transform[:3, :3].T + transform[:3, 3]
        nm = np.linalg.inv(transform[:3, :3]).T
        normals = normals @ nm.T
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    return MeshData(positions.astype(np.float32), normals.astype(np.float32), faces.astype(np.uint32),
                    texcoords, colors, None, material, name)


@contextlib.contextmanager
def _quiet_trimesh():
    """trimesh logs tracebacks for fallbacks it handles itself (no scipy for smoothing normals):
    keep them off the user's terminal."""
    logger = logging.getLogger("trimesh")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def load_model_file(path: str | Path, paths: PathPolicy = ANYWHERE, folder: str | Path | None = None
                    ) -> list[MeshData]:
    """Read a model file (OBJ with MTL and textures, glTF/GLB, PLY, STL, OFF) into meshes.

    Parameters
    ----------
    path : path
        The model file.
    paths : PathPolicy
        Where the model file and every file it names may lie (default: anywhere).
    folder : path, optional
        What a relative ``path`` is relative to (default: the working folder).

    Raises
    ------
    RenderError
        The file is missing, has an unknown suffix, or cannot be parsed; the
        message names the file. Or the policy refuses the file or a file it
        names; the message names the model and the name it wrote.
    """
    import trimesh

    try:
        real = paths.resolve(str(path), Path.cwd() if folder is None else folder)
    except PathRefused as exc:
        raise RenderError(exc.describe(f"model file '{shown(str(path))}'")) from None
    problem = file_problem(real)
    if problem is not None:
        raise RenderError(f"model file '{real}' {problem}")
    suffix = Path(path).suffix       # the name given tells the format, not a link's target
    kind = MODEL_SUFFIXES.get(suffix.lower())
    if kind is None:
        raise RenderError(f"model file '{real}' has suffix '{suffix}'; expected one of "
                          f"{', '.join(sorted(MODEL_SUFFIXES))}")
    path = real
    files = _ModelFiles(real, paths)
    with _quiet_trimesh():
        try:
            # trimesh opens the file the policy let through (resolved: no link to
            # follow) and every file it names through ``files``.
            loaded = trimesh.load(str(path), file_type=kind, resolver=files, force="scene", process=False)
        except Exception as exc:  # trimesh's parsers raise many unrelated types on bad input
            if files.refused:     # a refused glTF buffer ends the load inside trimesh
                raise RenderError(files.refused[0]) from None
            raise RenderError(f"model file '{path}' cannot be read as {kind.upper()}: {exc}") from None
        if files.refused:         # trimesh skipped a refused MTL or image; the user must hear of it
            raise RenderError(files.refused[0])
        meshes = []
        try:
            for node in loaded.graph.nodes_geometry:
                transform, geom_name = loaded.graph[node]
                geometry = loaded.geometry.get(geom_name)
                mesh = _mesh_from_trimesh(geometry, np.asarray(transform, dtype=np.float64), files, str(geom_name))
                if mesh is not None:
                    meshes.append(mesh)
        except PathRefused:       # a texture map of the MTL that trimesh left to us
            raise RenderError(files.refused[0]) from None
    if not meshes:
        raise RenderError(f"model file '{path}' holds no triangles")
    return meshes


# ---------------------------------------------------------------- scene

@dataclass
class SceneMesh:
    """A mesh placed in the world by its model's matrix."""

    mesh: MeshData
    matrix: np.ndarray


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


def load_model(spec: ModelSpec, base_dir: str | Path | None = None) -> list[SceneMesh]:
    """The meshes of one model, each with the model's translate/rotate/scale matrix.

    A file source (absolute, or relative to ``base_dir``) is read through
    the model's path policy (``spec.paths``).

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
            return [SceneMesh(mesh, matrix @ m) for mesh, m in default_scene_meshes()]
        return [SceneMesh(make_primitive(name), matrix)]
    return [SceneMesh(mesh, matrix) for mesh in load_model_file(source, spec.paths, base_dir)]


def load_scene(spec: SceneSpec, base_dir: str | Path | None = None) -> Scene:
    """All models of a scene; a scene with no models is the built-in default scene."""
    models = spec.models or (ModelSpec("builtin:default"),)
    meshes = []
    for model in models:
        meshes.extend(load_model(model, base_dir))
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

    def layout(self, program) -> tuple[str, list[str]]:
        """moderngl buffer format and attribute names: what the program reads, padding for the rest."""
        import moderngl

        attrs = LAYOUT + ((TANGENT,) if self.with_tangents else ())
        fmt, names = [], []
        for name, count in attrs:
            if isinstance(program.get(name, None), moderngl.Attribute):
                fmt.append(f"{count}f")
                names.append(name)
            else:
                fmt.append(f"{4 * count}x")
        return " ".join(fmt), names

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

    def vertex_array(self, program, mesh: GpuMesh):
        """The vertex array binding ``mesh``'s buffers to ``program``'s inputs (cached)."""
        key = (program.glo, id(mesh))
        vao = self._vaos.get(key)
        if vao is None:
            fmt, names = mesh.layout(program)
            content = [(mesh.vbo, fmt, *names)] if names else []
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
