"""Mesh data: tangents from texture coordinates, and crease normals for meshes that have none."""

from __future__ import annotations

import math

import numpy as np

from renderer.mesh import compute_tangents
from renderer.primitives import make_primitive


def test_tangents_follow_u_and_are_orthogonal_to_normals():
    m = make_primitive("plane")
    t = compute_tangents(m)
    np.testing.assert_allclose(t[:, :3], np.tile([1, 0, 0], (len(t), 1)), atol=1e-6)
    sphere = make_primitive("sphere")
    t = compute_tangents(sphere)
    assert np.allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, atol=1e-5)
    assert np.allclose(np.sum(t[:, :3] * sphere.normals, axis=1), 0.0, atol=1e-5)
    assert set(np.unique(t[:, 3])) <= {-1.0, 1.0}


def test_creases_split_vertices_only_past_the_angle():
    from renderer.mesh import crease_normals

    # two triangles sharing the edge 0-1, folded by 20 degrees: one smooth normal per shared vertex
    fold = math.radians(20.0)
    p = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, -1], [0.5, math.sin(fold), math.cos(fold)]], float)
    f = np.array([[0, 1, 2], [0, 3, 1]])
    normals, faces, source = crease_normals(p, f)
    assert sorted(source.tolist()) == [0, 1, 2, 3]
    normals, _, source = crease_normals(p, f, crease_deg=10.0)
    assert sorted(source.tolist()) == [0, 0, 1, 1, 2, 3]
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)


def test_uv_seam_vertices_at_one_position_still_share_a_smooth_normal():
    from renderer.mesh import crease_normals

    # vertex 1 and 4 are the same point (split for texture coordinates); the fold is gentle
    p = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, -1], [0.5, 0.1, 1], [1, 0, 0]], float)
    f = np.array([[0, 1, 2], [0, 3, 4]])
    normals, faces, source = crease_normals(p, f)
    n1 = normals[faces[0, 1]]
    n4 = normals[faces[1, 2]]
    assert source[faces[0, 1]] == 1 and source[faces[1, 2]] == 4
    np.testing.assert_allclose(n1, n4, atol=1e-6)
