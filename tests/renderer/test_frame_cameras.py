"""Per-frame cameras (renderer.frame_cameras): view-space lights and camera position, and the viewer
camera following its controller from frame to frame."""

from __future__ import annotations

import numpy as np
import pytest
from effect_builders import make_effect, pass2d, tex

from codegen.ir import (
    CameraSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    UniformSource,
    UniformSpec,
)

pytestmark = pytest.mark.gl


def test_view_space_pass_gets_lights_and_camera_in_view_space(run):
    from codegen.ir import LightSpec

    light = LightSpec("lamp", kind="point", position=(0.0, 5.0, 0.0))
    cam = CameraSpec("front", mode="static", position=(0, 0, 5), target=(0, 0, 0), near=0.1, far=50)
    scene = SceneSpec("s", models=(ModelSpec("builtin:cube", scale=(20, 20, 20)),), lights=("lamp",))
    out = tex("v", fmt="rgba32f")
    p = Pass("view_pass", kind="3d", state=RenderState(cull="front"), camera=cam, scene=scene, lights=1,
             space="view", attributes=("position",),
             outputs=(OutputSpec(out, "v = vec4(lights[0].position + camera_position, float(light_count));"),),
             origin="view_pass")
    r = run(make_effect([p], "v", lights={"lamp": light}, scenes={"s": scene}))
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0], [0.0, 5.0, -5.0, 1.0], atol=1e-5)


def test_view_space_lights_follow_the_viewer_camera_when_it_moves(run):
    from codegen.ir import LightSpec

    light = LightSpec("lamp", kind="point", position=(0.0, 5.0, 0.0))
    viewer = CameraSpec("viewer", mode="viewer", position=(0, 0, 5), target=(0, 0, 0), near=0.1, far=50)
    scene = SceneSpec("s", models=(ModelSpec("builtin:cube", scale=(20, 20, 20)),), lights=("lamp",))
    p = Pass("view_pass", kind="3d", state=RenderState(cull="front"), camera=viewer, scene=scene, lights=1,
             space="view", attributes=("position",),
             outputs=(OutputSpec(tex("v", fmt="rgba32f"), "v = vec4(lights[0].position, 1.0);"),),
             origin="view_pass")
    r = run(make_effect([p], "v", lights={"lamp": light}, scenes={"s": scene}, cameras={"viewer": viewer}))
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [0.0, 5.0, -5.0], atol=1e-5)
    r.camera_controller.zoom(-1)       # one step away: the lamp is further down the view axis
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [0.0, 5.0, -5.0 / 0.9], atol=1e-4)


def test_orbit_controller_moves_the_viewer_camera(run):
    viewer = CameraSpec("viewer", mode="viewer", position=(0, 0, 5), target=(0, 0, 0))
    u = UniformSpec("eye", "vec3", source=UniformSource("viewer", "position"))
    out = tex("e", fmt="rgba32f")
    r = run(make_effect([pass2d("peek", (OutputSpec(out, "e = vec4(eye, 1.0);"),), uniforms=(u,))], "e",
                    cameras={"viewer": viewer}))
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [0.0, 0.0, 5.0], atol=1e-5)
    r.camera_controller.degrees_per_pixel = 1.0
    r.camera_controller.rotate(-90, 0)
    r.frame(0.0)
    np.testing.assert_allclose(r.read_float()[0, 0, :3], [5.0, 0.0, 0.0], atol=1e-5)
    r.camera_controller.zoom(-1)       # one step away
    r.frame(0.0)
    assert r.read_float()[0, 0, 0] == pytest.approx(5.0 / 0.9, rel=1e-5)
