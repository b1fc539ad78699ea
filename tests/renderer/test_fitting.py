"""renderer.fitting: a model's place and size on the built-in ground, from its bounds alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codegen.ir import ModelSpec
from codegen.paths import BUILTIN_MODELS, BUILTIN_PREFIX
from renderer.errors import RenderError
from renderer.fitting import builtin_stage, fit_placement, meshes_bounds
from renderer.mesh import model_matrix
from renderer.primitives import default_scene_meshes, make_cube, make_plane
from renderer.scene import Scene, load_model

ROOT = Path(__file__).resolve().parents[2]


def _placed_bounds(lo, hi, placement):
    m = model_matrix(placement.translate, scale=(placement.scale,) * 3)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    world = corners @ m[:3, :3].T + m[:3, 3]
    return world.min(axis=0), world.max(axis=0)


def test_the_stage_is_measured_from_the_built_in_scene():
    stage = builtin_stage()
    np.testing.assert_allclose(stage.ground_lo, [-6, 0, -6], atol=1e-6)
    np.testing.assert_allclose(stage.ground_hi, [6, 0, 6], atol=1e-6)
    assert stage.ground_height == pytest.approx(0.0, abs=1e-6)
    objects = default_scene_meshes()[1:]
    lo = np.min([mesh.bounds(m)[0] for mesh, m in objects], axis=0)
    hi = np.max([mesh.bounds(m)[1] for mesh, m in objects], axis=0)
    np.testing.assert_allclose(stage.objects_lo, lo)
    np.testing.assert_allclose(stage.objects_hi, hi)
    assert stage.objects_hi[1] == pytest.approx(1.6, abs=1e-5)  # the cylinder is the tallest


def test_a_tiny_far_model_is_fitted_into_the_objects_box_standing_on_the_ground():
    stage = builtin_stage()
    lo, hi = np.array([49.995, 19.995, -0.005]), np.array([50.005, 20.005, 0.005])  # a 0.01 cube at (50, 20, 0)
    placement = fit_placement(lo, hi, stage)
    room = stage.objects_hi - stage.objects_lo
    assert placement.scale == pytest.approx(min(room) / 0.01)
    a, b = _placed_bounds(lo, hi, placement)
    assert a[1] == pytest.approx(stage.ground_height, abs=1e-9)
    assert np.all(b - a <= room + 1e-9)
    assert np.max((b - a) / room) == pytest.approx(1.0)  # touches the box on its tightest side
    centre, target = (a + b) / 2, (stage.objects_lo + stage.objects_hi) / 2
    np.testing.assert_allclose(centre[[0, 2]], target[[0, 2]], atol=1e-9)


def test_a_flat_model_is_fitted_by_its_width_alone():
    stage = builtin_stage()
    lo, hi = meshes_bounds([make_plane(2.0)])
    placement = fit_placement(lo, hi, stage)
    room = stage.objects_hi - stage.objects_lo
    assert placement.scale == pytest.approx(min(room[0], room[2]) / 2.0)


def test_an_explicit_scale_keeps_the_size_and_still_stands_on_the_ground():
    stage = builtin_stage()
    lo, hi = np.array([10.0, -3.0, 4.0]), np.array([14.0, 5.0, 6.0])
    placement = fit_placement(lo, hi, stage, scale=1.0)
    assert placement.scale == 1.0
    a, b = _placed_bounds(lo, hi, placement)
    np.testing.assert_allclose(b - a, hi - lo)
    assert a[1] == pytest.approx(0.0)
    target = (stage.objects_lo + stage.objects_hi) / 2
    np.testing.assert_allclose(((a + b) / 2)[[0, 2]], target[[0, 2]])
    assert fit_placement(lo, hi, stage, scale=0.5).scale == 0.5


def test_meshes_bounds_spans_every_mesh():
    a, b = make_cube(1.0), make_cube(2.0)
    a.positions = a.positions + np.float32(5.0)
    lo, hi = meshes_bounds([a, b])
    np.testing.assert_allclose(lo, [-1, -1, -1])
    np.testing.assert_allclose(hi, [5.5, 5.5, 5.5])


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf")])
def test_a_scale_that_is_not_a_positive_number_is_refused(scale):
    with pytest.raises(RenderError, match="positive number"):
        fit_placement(np.zeros(3), np.ones(3), builtin_stage(), scale=scale)


def test_a_model_without_extent_cannot_be_fitted():
    with pytest.raises(RenderError, match="no extent"):
        fit_placement(np.ones(3), np.ones(3), builtin_stage())
    with pytest.raises(RenderError, match="no vertices"):
        cube = make_cube()
        cube.positions = cube.positions[:0]
        meshes_bounds([cube])


def test_the_format_page_gives_every_built_in_model_with_its_measured_extent():
    page = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    rows = {line.split("|")[1].strip(): line.split("|")[2] for line in page.splitlines()
            if line.startswith(f"| `{BUILTIN_PREFIX}")}
    assert sorted(rows) == sorted(f"`{BUILTIN_PREFIX}{name}`" for name in BUILTIN_MODELS)
    for name in BUILTIN_MODELS:
        lo, hi = Scene(load_model(ModelSpec(BUILTIN_PREFIX + name))).bounds()
        written = [float(x) for x in rows[f"`{BUILTIN_PREFIX}{name}`"].split("×")]
        np.testing.assert_allclose(written, hi - lo, atol=5e-3, err_msg=name)
    stage = builtin_stage()
    objects = stage.objects_hi - stage.objects_lo
    assert f"span {objects[0]:.2f} × {objects[1]:.1f} × {objects[2]:.1f}" in page


def _corners_in_frame(spec, lo, hi, aspect):
    from renderer.camera import Camera

    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    clip = np.c_[corners, np.ones(8)] @ Camera.from_spec(spec).view_projection(aspect).T
    return clip[:, :3] / clip[:, 3:4]


@pytest.mark.parametrize("aspect", [4 / 3, 0.5])
@pytest.mark.parametrize("box", [((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5)), ((10.0, 0.0, 3.0), (10.4, 3.0, 3.1)),
                                 ((-2.0, 0.0, -0.01), (2.0, 0.02, 0.01))])
def test_a_fitted_viewer_frames_the_box_from_its_own_direction(box, aspect):
    from codegen.ir import CameraSpec
    from renderer.fitting import FRAME_FILL, fit_viewer

    lo, hi = np.array(box[0]), np.array(box[1])
    spec = CameraSpec("viewer", position=(0.0, 1.5, 5.0), target=(0.0, 0.0, 0.0), fov_deg=60.0)
    fitted = fit_viewer(spec, lo, hi, aspect)
    np.testing.assert_allclose(fitted.target, (lo + hi) / 2)
    before, after = np.subtract(spec.position, spec.target), np.subtract(fitted.position, fitted.target)
    np.testing.assert_allclose(after / np.linalg.norm(after), before / np.linalg.norm(before), atol=1e-12)
    ndc = _corners_in_frame(fitted, lo, hi, aspect)
    # every corner inside FRAME_FILL of the frame, one on that line, all between near and far
    assert np.max(np.abs(ndc[:, :2])) == pytest.approx(FRAME_FILL, abs=0.02)
    assert np.all(np.abs(ndc[:, :2]) <= FRAME_FILL + 1e-9)
    assert np.all(np.abs(ndc[:, 2]) < 1.0)


def test_a_fitted_orthographic_viewer_sizes_its_view_to_the_box():
    from codegen.ir import CameraSpec
    from renderer.fitting import FRAME_FILL, fit_viewer

    lo, hi = np.array([-1.0, 0.0, -1.0]), np.array([1.0, 0.5, 1.0])
    spec = CameraSpec("viewer", position=(0.0, 0.0, 5.0), projection="orthographic", ortho_size=20.0)
    fitted = fit_viewer(spec, lo, hi, 1.0)
    assert fitted.ortho_size == pytest.approx(1.0 / FRAME_FILL)   # the box's half width, seen from the front
    ndc = _corners_in_frame(fitted, lo, hi, 1.0)
    assert np.max(np.abs(ndc[:, :2])) == pytest.approx(FRAME_FILL)
    assert np.all(np.abs(ndc[:, 2]) < 1.0)
