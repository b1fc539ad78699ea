"""Mesh data on the CPU: vertex arrays, the interleaved vertex layout, tangents, crease normals, placement.

:class:`MeshData` holds one mesh as numpy arrays (triangulated, indexed,
float32 vertices, uint32 indices) with its
:class:`~renderer.materials.Material`; ``LAYOUT`` and ``TANGENT`` are the
interleaved vertex layout the GPU buffers use, by the attribute names of
docs/generated-glsl.md. :func:`compute_tangents` and :func:`crease_normals`
fill in what a model file leaves out; :func:`model_matrix` is the matrix
that places a model's meshes in the world.

Pure numpy: this module never imports moderngl (nor any GUI); uploading is
:class:`renderer.scene.GpuScene`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from renderer.materials import DEFAULT_MATERIAL, Material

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


# ---------------------------------------------------------------- placement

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
