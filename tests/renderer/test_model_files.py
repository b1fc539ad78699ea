"""Model files: each format from small files written here, their materials, and normals made where missing."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from codegen.errors import RenderError
from renderer.model_files import load_model_file


QUAD_OBJ = """\
mtllib quad.mtl
v -1 0 -1
v 1 0 -1
v 1 0 1
v -1 0 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 1 0
usemtl brick
f 1/1/1 4/4/1 3/3/1 2/2/1
"""


QUAD_MTL = """\
newmtl brick
Ka 0.1 0.1 0.1
Kd 0.8 0.4 0.2
Ks 0.3 0.3 0.3
Ns 50
map_Kd brick.png
map_Ks spec.png
"""


def _write_obj(folder):
    (folder / "quad.obj").write_text(QUAD_OBJ)
    (folder / "quad.mtl").write_text(QUAD_MTL)
    Image.new("RGB", (4, 4), (200, 10, 10)).save(folder / "brick.png")
    Image.new("RGB", (2, 2), (50, 50, 50)).save(folder / "spec.png")
    return folder / "quad.obj"


def test_obj_with_mtl_and_textures(tmp_path):
    meshes = load_model_file(_write_obj(tmp_path))
    assert len(meshes) == 1
    m = meshes[0]
    assert m.indices.shape == (2, 3)                 # the quad is triangulated
    assert m.positions.shape == (4, 3)               # and indexed: 4 shared vertices
    np.testing.assert_allclose(m.normals, np.tile([0, 1, 0], (4, 1)), atol=1e-6)
    assert m.texcoords is not None and m.texcoords.shape == (4, 2)
    mat = m.material
    assert mat.diffuse == pytest.approx((0.8, 0.4, 0.2), abs=1 / 255)
    assert mat.shininess == pytest.approx(50.0)
    assert set(mat.textures) == {"diffuse", "specular"}
    assert mat.flags == (1 << 24) | (1 << 26)
    assert mat.textures["diffuse"][0].load()[0, 0, 0] == pytest.approx(200 / 255)
    assert mat.textures["specular"][0].path.endswith("spec.png")


def test_stl_without_normals_gets_generated_normals(tmp_path):
    path = tmp_path / "tri.stl"
    path.write_text("solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                    "endloop\nendfacet\nendsolid t\n")
    (m,) = load_model_file(path)
    assert m.indices.shape == (1, 3)
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1], (3, 1)), atol=1e-6)
    assert m.texcoords is None


def test_off_polygon_is_triangulated(tmp_path):
    path = tmp_path / "quad.off"
    path.write_text("OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
    (m,) = load_model_file(path)
    assert m.positions.shape == (4, 3)
    assert m.indices.shape == (2, 3)


def test_ply_keeps_vertex_colours(tmp_path):
    path = tmp_path / "tri.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                    "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n")
    (m,) = load_model_file(path)
    assert m.colors is not None
    np.testing.assert_allclose(m.colors[:, :3], np.identity(3), atol=1e-6)


def test_glb_with_scene_transform(tmp_path):
    import trimesh

    scene = trimesh.Scene()
    box = trimesh.creation.box(extents=(1, 1, 1))
    transform = np.identity(4)
    transform[:3, 3] = (0.0, 5.0, 0.0)
    scene.add_geometry(box, transform=transform)
    path = tmp_path / "box.glb"
    scene.export(path)
    (m,) = load_model_file(path)
    lo, hi = m.bounds()
    np.testing.assert_allclose(lo, [-0.5, 4.5, -0.5], atol=1e-5)
    np.testing.assert_allclose(hi, [0.5, 5.5, 0.5], atol=1e-5)
    assert m.indices.shape == (12, 3)


def test_missing_unknown_and_unreadable_files_are_named(tmp_path):
    with pytest.raises(RenderError, match="model file '.*ghost.obj' does not exist"):
        load_model_file(tmp_path / "ghost.obj")
    (tmp_path / "thing.fbx").write_text("x")
    with pytest.raises(RenderError, match="thing.fbx' has suffix '.fbx'"):
        load_model_file(tmp_path / "thing.fbx")
    (tmp_path / "broken.glb").write_bytes(b"glTF\x02\x00\x00\x00garbage")
    with pytest.raises(RenderError, match="broken.glb' cannot be read as GLB"):
        load_model_file(tmp_path / "broken.glb")
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    with pytest.raises(RenderError, match="empty.obj'"):
        load_model_file(tmp_path / "empty.obj")


def test_generating_normals_logs_nothing(tmp_path, caplog):
    import logging

    path = tmp_path / "pyramid.off"
    path.write_text("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n")
    with caplog.at_level(logging.DEBUG):
        (m,) = load_model_file(path)
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-5)
    assert [r for r in caplog.records if r.name.startswith("trimesh") and r.levelno >= logging.WARNING] == []


HDR_OBJ = """\
mtllib lamp.mtl
v 0 0 0
v 1 0 0
v 0 1 0
usemtl lamp
f 1 2 3
"""


HDR_MTL = """\
newmtl lamp
Ka 0.05 0.1 0.2
Kd 0.5 0.25 0.125
Ks 2.0 1.5 0.5
Ke 4.0 2.0 0.5
Ns 40
"""


def test_mtl_colours_are_floats_and_may_exceed_one(tmp_path):
    (tmp_path / "lamp.obj").write_text(HDR_OBJ)
    (tmp_path / "lamp.mtl").write_text(HDR_MTL)
    (m,) = load_model_file(tmp_path / "lamp.obj")
    mat = m.material
    assert mat.emissive == pytest.approx((4.0, 2.0, 0.5))
    assert mat.specular == pytest.approx((2.0, 1.5, 0.5))
    # the file's own floats, not 8-bit copies of them
    assert mat.diffuse == pytest.approx((0.5, 0.25, 0.125), abs=1e-9)
    assert mat.ambient == pytest.approx((0.05, 0.1, 0.2), abs=1e-9)


def test_colour_bytes_are_scaled_and_float_colours_kept():
    from renderer.model_files import _color

    assert _color(np.array([255, 128, 0, 255], np.uint8), None) == pytest.approx((1.0, 128 / 255, 0.0))
    assert _color([4.0, 2.0, 0.5], None) == (4.0, 2.0, 0.5)
    assert _color(["3.0", "1", "0.25"], None) == (3.0, 1.0, 0.25)
    assert _color(2.5, None) == (2.5, 2.5, 2.5)
    assert _color(None, (0.1, 0.2, 0.3)) == (0.1, 0.2, 0.3)


CUBE_OBJ = "\n".join([f"v {x} {y} {z}" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)] + [
    # vertex i = 4 * (x > 0) + 2 * (y > 0) + (z > 0) + 1; two triangles per face, outward
    "f 1 2 4", "f 1 4 3",        # -x
    "f 5 7 8", "f 5 8 6",        # +x
    "f 1 5 6", "f 1 6 2",        # -y
    "f 3 4 8", "f 3 8 7",        # +y
    "f 1 3 7", "f 1 7 5",        # -z
    "f 2 6 8", "f 2 8 4",        # +z
]) + "\n"


@pytest.mark.parametrize("suffix", [".obj", ".off", ".ply"])
def test_eight_vertex_cube_file_without_normals_gets_flat_faces(tmp_path, suffix):
    import trimesh

    path = tmp_path / "cube.obj"
    path.write_text(CUBE_OBJ)
    if suffix != ".obj":
        mesh = trimesh.load(path, force="mesh", process=False)
        path = tmp_path / f"cube{suffix}"
        mesh.export(path)
    (m,) = load_model_file(path)
    assert m.indices.shape == (12, 3)
    assert m.positions.shape == (24, 3)              # each corner split into its three faces
    tri = m.positions[m.indices]
    face_normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    face_normal /= np.linalg.norm(face_normal, axis=1, keepdims=True)
    for corner in range(3):
        np.testing.assert_allclose(m.normals[m.indices[:, corner]], face_normal, atol=1e-6)
    # outward and axis-aligned: one of the six face directions each
    assert sorted(map(tuple, np.unique(np.round(m.normals), axis=0).tolist())) == sorted(
        [(-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0), (0.0, 0.0, 1.0)])
    centre = tri.mean(axis=1)
    assert np.all(np.sum(face_normal * centre, axis=1) > 0)


def test_finely_tessellated_sphere_file_without_normals_stays_smooth(tmp_path):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    path = tmp_path / "ball.off"
    sphere.export(path)
    (m,) = load_model_file(path)
    assert len(m.positions) == len(sphere.vertices)  # no crease: no vertex is split
    radial = m.positions / np.linalg.norm(m.positions, axis=1, keepdims=True)
    assert np.min(np.sum(m.normals * radial, axis=1)) > 0.999


def test_file_normals_are_kept_as_they_are(tmp_path):
    # A quad whose file normals lean: they are used, not replaced by generated ones.
    path = tmp_path / "lean.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nvn 0.6 0.8 0\nf 1//1 4//1 3//1 2//1\n")
    (m,) = load_model_file(path)
    assert m.positions.shape == (4, 3)
    np.testing.assert_allclose(m.normals, np.tile([0.6, 0.8, 0.0], (4, 1)), atol=1e-6)
