"""Camera matrices against values worked out by hand, light cameras, and the controllers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from codegen.ir import CameraSpec, LightSpec
from renderer.camera import (
    Camera,
    FreeFlyController,
    OrbitController,
    gl_bytes,
    light_camera,
    look_at,
    normal_matrix,
    orthographic,
    perspective,
)
from renderer.errors import RenderError


def test_look_at_from_positive_z_is_a_translation():
    m = look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    expected = np.identity(4)
    expected[2, 3] = -5.0
    np.testing.assert_allclose(m, expected, atol=1e-12)


def test_look_at_from_positive_x_turns_x_into_depth():
    m = look_at((3, 0, 0), (0, 0, 0), (0, 1, 0))
    # world +x points at the camera: it becomes view +z; the eye maps to the origin
    np.testing.assert_allclose(m @ [3, 0, 0, 1], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(m[:3, :3] @ [1, 0, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(m[:3, :3] @ [0, 0, -1], [1, 0, 0], atol=1e-12)


def test_look_at_straight_down_picks_a_valid_up():
    m = look_at((0, 10, 0), (0, 0, 0), (0, 1, 0))
    assert np.all(np.isfinite(m))
    np.testing.assert_allclose(m @ [0, 0, 0, 1], [0, 0, -10, 1], atol=1e-12)


def test_perspective_90_degrees_square():
    m = perspective(90.0, 1.0, 1.0, 3.0)
    expected = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -2, -3], [0, 0, -1, 0]], dtype=float)
    np.testing.assert_allclose(m, expected, atol=1e-12)
    near = m @ [0, 0, -1, 1]
    far = m @ [0, 0, -3, 1]
    assert near[2] / near[3] == pytest.approx(-1.0)
    assert far[2] / far[3] == pytest.approx(1.0)


def test_perspective_aspect_scales_x_only():
    m = perspective(60.0, 2.0, 0.1, 10.0)
    f = 1.0 / math.tan(math.radians(30.0))
    assert m[1, 1] == pytest.approx(f)
    assert m[0, 0] == pytest.approx(f / 2.0)


def test_perspective_rejects_bad_values():
    with pytest.raises(ValueError, match="bad perspective"):
        perspective(60.0, 1.0, 0.0, 10.0)


def test_orthographic_maps_box_corners_to_clip_corners():
    m = orthographic(-2, 2, -1, 1, 1, 5)
    np.testing.assert_allclose(m @ [-2, -1, -1, 1], [-1, -1, -1, 1], atol=1e-12)
    np.testing.assert_allclose(m @ [2, 1, -5, 1], [1, 1, 1, 1], atol=1e-12)


def test_gl_bytes_is_column_major_float32():
    m = np.arange(16, dtype=float).reshape(4, 4)
    data = np.frombuffer(gl_bytes(m), dtype=np.float32)
    assert data[:4].tolist() == [0.0, 4.0, 8.0, 12.0]     # first column


def test_normal_matrix_of_nonuniform_scale_is_inverse():
    m = np.diag([2.0, 4.0, 1.0, 1.0])
    np.testing.assert_allclose(normal_matrix(m), np.diag([0.5, 0.25, 1.0]))


def test_spot_light_camera_has_twice_the_cutoff_and_looks_along_direction():
    d = tuple(-c / math.sqrt(3) for c in (1, 1, 1))
    light = LightSpec(id="l", kind="spot", position=(10, 10, 10), direction=d, cutoff_deg=30)
    cam = light_camera(light, CameraSpec(id="c", mode="light", fov_deg=None, near=1, far=31, light="l"))
    assert cam.fov_deg == pytest.approx(60.0)
    assert cam.projection == "perspective"
    # the origin lies on the light's axis: centre of the shadow map
    clip = cam.view_projection(4.0 / 3.0) @ [0, 0, 0, 1]
    assert clip[0] / clip[3] == pytest.approx(0.0, abs=1e-9)
    assert clip[1] / clip[3] == pytest.approx(0.0, abs=1e-9)
    # the aspect is fixed at 1 whatever viewport asks
    np.testing.assert_allclose(cam.projection_matrix(2.0), cam.projection_matrix(1.0))


def test_spot_light_camera_far_from_the_origin_keeps_its_direction():
    # found by fuzzing: at x = 2**63 one unit along the direction was lost in rounding, a zero view direction
    light = LightSpec(id="l", kind="spot", position=(2.0**63, 10, 10), direction=(-1.0, 0.0, 0.0), cutoff_deg=30)
    cam = light_camera(light, CameraSpec(id="c", mode="light", fov_deg=None, near=1, far=31, light="l"))
    np.testing.assert_allclose(cam.view()[2, :3], [1.0, 0.0, 0.0])  # the view looks down -z: -f in row 2


def test_spot_light_camera_refuses_cutoff_over_90():
    light = LightSpec(id="wide", kind="spot", cutoff_deg=120)
    with pytest.raises(RenderError, match="light 'wide'.*cutoff 120"):
        light_camera(light, CameraSpec(id="c", mode="light", fov_deg=None, light="wide"))


def test_directional_light_camera_encloses_the_scene_bounds():
    light = LightSpec(id="sun", kind="directional", direction=(-1.0, -2.0, -0.5))
    lo, hi = np.array([-6.0, 0.0, -6.0]), np.array([6.0, 1.6, 6.0])
    cam = light_camera(light, None, (lo, hi))
    assert cam.projection == "orthographic"
    vp = cam.view_projection(1.0)
    for corner in [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]:
        c = vp @ [*corner, 1.0]
        assert np.all(np.abs(c[:3] / c[3]) <= 1.0 + 1e-9), corner


def test_directional_light_camera_without_bounds_is_an_error():
    with pytest.raises(RenderError, match="directional"):
        light_camera(LightSpec(id="sun", kind="directional"))


def test_point_light_camera_defaults_to_90_degrees():
    cam = light_camera(LightSpec(id="p", kind="point"), CameraSpec(id="c", mode="light", fov_deg=None))
    assert cam.fov_deg == 90.0


def _camera():
    return Camera(np.array([0.0, 0.0, 5.0]), np.zeros(3), np.array([0.0, 1.0, 0.0]))


def test_orbit_rotate_keeps_distance_and_turns_around_up():
    cam = _camera()
    orbit = OrbitController(cam, degrees_per_pixel=1.0)
    orbit.rotate(-90, 0)       # 90 degrees around +y: from +z to +x
    np.testing.assert_allclose(cam.eye, [5.0, 0.0, 0.0], atol=1e-9)
    orbit.rotate(0, 500)       # pitch is clamped short of the pole
    assert orbit.pitch == 89.0
    assert np.linalg.norm(cam.eye - cam.target) == pytest.approx(5.0)


def test_orbit_zoom_and_pan():
    cam = _camera()
    orbit = OrbitController(cam, pan_per_pixel=0.01)
    orbit.zoom(2)
    assert np.linalg.norm(cam.eye) == pytest.approx(5.0 * 0.81)
    orbit.pan(-10, 0)          # drag left: the view slides right
    assert cam.target[0] == pytest.approx(10 * 0.01 * 5.0 * 0.81)
    assert cam.eye[0] == pytest.approx(cam.target[0])


def test_free_fly_moves_along_view_direction_and_turns():
    cam = _camera()
    fly = FreeFlyController(cam, degrees_per_pixel=1.0)
    fly.move(forward=2.0)
    np.testing.assert_allclose(cam.eye, [0.0, 0.0, 3.0], atol=1e-9)
    fly.look(90, 0)            # turn right: now looking along +x
    np.testing.assert_allclose(cam.target - cam.eye, [1.0, 0.0, 0.0], atol=1e-9)
    fly.move(right=1.0)
    np.testing.assert_allclose(cam.eye, [0.0, 0.0, 4.0], atol=1e-9)


def test_camera_from_spec_orthographic():
    cam = Camera.from_spec(CameraSpec(id="top", mode="static", position=(0, 10, 0), projection="orthographic",
                                      ortho_size=2.0, near=1, far=20))
    m = cam.projection_matrix(1.0)
    assert m[0, 0] == pytest.approx(0.5)
    assert m[1, 1] == pytest.approx(0.5)
