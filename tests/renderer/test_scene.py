"""Scenes: models placed by their transforms, built-in sources, the default scene, and the GPU scene."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.ir import ModelSpec, SceneSpec
from codegen.paths import BUILTIN_MODELS
from renderer.errors import RenderError
from renderer.scene import GpuScene, load_model, load_scene
from test_model_files import _write_obj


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
            vertex_shader="#version 330 core\nlayout(location = 0) in vec3 position;\n"
                          "layout(location = 2) in vec4 tangent; out float t;\n"
                          "void main() { t = tangent.w; gl_Position = vec4(position, 1.0); }",
            fragment_shader="#version 330 core\nin float t; out vec4 c; void main() { c = vec4(t); }")
        mesh = gpu.meshes[0]
        # the table's locations; normal has one but the program does not read it: padding
        table = {"position": 0, "normal": 1, "tangent": 2}
        fmt, fed = mesh.layout(program, table)
        assert fed == [0, 2]
        assert fmt == "3f 12x 8x 16x 4f"
        assert gpu.vertex_array(program, mesh, table) is gpu.vertex_array(program, mesh, table)
        gpu.forget_program(program)
        program.release()
    finally:
        gpu.release()
