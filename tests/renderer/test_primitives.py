"""Built-in models: the primitives' normals, winding and texture coordinates, and the default scene's layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from codegen.ir import CameraSpec, LightSpec
from codegen.paths import PRIMITIVE_MODELS
from renderer.camera import Camera, light_camera
from renderer.primitives import default_scene_meshes, make_primitive


@pytest.mark.parametrize("name", PRIMITIVE_MODELS)
def test_primitives_have_unit_normals_and_counter_clockwise_faces(name):
    m = make_primitive(name)
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-5)
    p = m.positions.astype(np.float64)
    e = np.cross(p[m.indices[:, 1]] - p[m.indices[:, 0]], p[m.indices[:, 2]] - p[m.indices[:, 0]])
    area = np.linalg.norm(e, axis=1)
    real = area > 1e-9
    avg = m.normals[m.indices].sum(axis=1)
    facing = np.sum(e * avg, axis=1)
    assert np.all(facing[real] > 0), f"{name}: {np.sum(facing[real] <= 0)} triangles wound the wrong way"
    lo, hi = m.bounds()
    assert np.all(hi - lo <= 1.0 + 1e-6) and np.all(hi - lo > 0.0) | (name == "plane")
    assert m.texcoords is not None and m.texcoords.min() >= 0.0 and m.texcoords.max() <= 1.0


def test_closed_primitives_have_outward_normals():
    for name in ("cube", "sphere", "cylinder", "cone", "capsule"):
        m = make_primitive(name)
        assert np.all(np.sum(m.positions * m.normals, axis=1) > -1e-6), name


def test_default_scene_stands_on_the_ground_inside_light_and_view():
    items = default_scene_meshes()
    names = [m.name for m, _ in items]
    assert names == ["ground", "sphere", "cube", "torus", "cylinder", "cone"]
    d = tuple(-c / math.sqrt(3) for c in (1, 1, 1))
    light = light_camera(LightSpec(id="l", kind="spot", position=(10, 10, 10), direction=d, cutoff_deg=30),
                         CameraSpec(id="c", mode="light", fov_deg=None, near=1, far=31))
    viewer = Camera.from_spec(CameraSpec(id="v"))
    for mesh, matrix in items[1:]:
        lo, hi = mesh.bounds(matrix)
        assert lo[1] >= -1e-6, mesh.name                       # nothing sinks into the ground
        assert lo[1] < 0.01, mesh.name                         # and everything touches it (contact AO)
        for vp in (light.view_projection(1.0), viewer.view_projection(4 / 3)):
            for corner in [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]:
                c = vp @ [*corner, 1.0]
                assert np.all(np.abs(c[:3] / c[3]) < 1.0), (mesh.name, corner)
    depths = [matrix[2, 3] for _, matrix in items[1:]]
    assert max(depths) - min(depths) > 3.0                     # near and far objects, for depth of field
