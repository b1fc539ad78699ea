"""Scenes: each model format from small files written here, built-in primitives and the default scene."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from codegen.errors import RenderError
from codegen.ir import CameraSpec, LightSpec, ModelSpec, SceneSpec
from codegen.paths import BUILTIN_MODELS, PRIMITIVE_MODELS
from renderer.camera import Camera, light_camera
from renderer.scene import (
    GpuScene,
    compute_tangents,
    default_scene_meshes,
    load_model,
    load_model_file,
    load_scene,
    make_primitive,
)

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


def test_relative_sources_resolve_against_base_dir(tmp_path):
    _write_obj(tmp_path)
    items = load_model(ModelSpec("quad.obj", translate=(0, 1, 0), scale=(2, 2, 2)), base_dir=tmp_path)
    lo, hi = items[0].mesh.bounds(items[0].matrix)
    np.testing.assert_allclose(lo, [-2, 1, -2], atol=1e-6)
    np.testing.assert_allclose(hi, [2, 1, 2], atol=1e-6)


def test_model_rotation_is_in_degrees_about_x_then_y_then_z():
    (item,) = load_model(ModelSpec("builtin:plane", rotate_deg=(90, 0, 0)))
    n = item.matrix[:3, :3] @ np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(n, [0, 0, 1], atol=1e-9)          # +y turned onto +z
    (item,) = load_model(ModelSpec("builtin:plane", rotate_deg=(90, 90, 0)))
    n = item.matrix[:3, :3] @ np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(n, [1, 0, 0], atol=1e-9)          # then +z onto +x


def test_unknown_builtin_lists_the_known_ones():
    with pytest.raises(RenderError, match="'builtin:teapot' does not exist.*builtin:torus"):
        load_model(ModelSpec("builtin:teapot"))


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


def test_tangents_follow_u_and_are_orthogonal_to_normals():
    m = make_primitive("plane")
    t = compute_tangents(m)
    np.testing.assert_allclose(t[:, :3], np.tile([1, 0, 0], (len(t), 1)), atol=1e-6)
    sphere = make_primitive("sphere")
    t = compute_tangents(sphere)
    assert np.allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, atol=1e-5)
    assert np.allclose(np.sum(t[:, :3] * sphere.normals, axis=1), 0.0, atol=1e-5)
    assert set(np.unique(t[:, 3])) <= {-1.0, 1.0}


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


def test_scene_with_no_models_is_the_default_scene():
    scene = load_scene(SceneSpec(id="s"))
    assert len(scene.meshes) == 6
    lo, hi = scene.bounds()
    assert lo[0] == pytest.approx(-6.0) and hi[0] == pytest.approx(6.0)
    assert "default" in BUILTIN_MODELS


@pytest.mark.gl
def test_gpu_scene_groups_by_material_and_binds_only_used_attributes(ctx):
    scene = load_scene(SceneSpec(id="s", models=(ModelSpec("builtin:cube"), ModelSpec("builtin:sphere"),
                                                 ModelSpec("builtin:default"))))
    gpu = GpuScene(ctx, scene, with_tangents=True)
    try:
        # the two primitives share the default material, the default scene has six of its own
        assert len(gpu.groups) == 7
        assert sum(len(meshes) for _, meshes in gpu.groups) == 8
        program = ctx.program(
            vertex_shader="#version 330 core\nin vec3 position; in vec4 tangent; out float t;\n"
                          "void main() { t = tangent.w; gl_Position = vec4(position, 1.0); }",
            fragment_shader="#version 330 core\nin float t; out vec4 c; void main() { c = vec4(t); }")
        mesh = gpu.meshes[0]
        fmt, names = mesh.layout(program)
        assert names == ["position", "tangent"]
        assert fmt == "3f 12x 8x 16x 4f"
        assert gpu.vertex_array(program, mesh) is gpu.vertex_array(program, mesh)
        gpu.forget_program(program)
        program.release()
    finally:
        gpu.release()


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
    from renderer.scene import _color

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


def test_creases_split_vertices_only_past_the_angle():
    from renderer.scene import crease_normals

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
    from renderer.scene import crease_normals

    # vertex 1 and 4 are the same point (split for texture coordinates); the fold is gentle
    p = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, -1], [0.5, 0.1, 1], [1, 0, 0]], float)
    f = np.array([[0, 1, 2], [0, 3, 4]])
    normals, faces, source = crease_normals(p, f)
    n1 = normals[faces[0, 1]]
    n4 = normals[faces[1, 2]]
    assert source[faces[0, 1]] == 1 and source[faces[1, 2]] == 4
    np.testing.assert_allclose(n1, n4, atol=1e-6)
