"""plan.json format 2: its content, its JSON Schema, and the moderngl-only driver of docs/plan_driver.py
drawing what ``passgraph render`` draws from the plan and the shader files alone."""

from __future__ import annotations

import copy
import json
import math
import runpy
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from codegen.ir import CameraSpec, Clear, Effect, OutputSpec, Pass, RenderState, SceneSpec, TextureSpec
from nodegraph import cli
from nodegraph.compiler import compile_file
from nodegraph.examples import list_examples
from nodegraph.plan import PLAN_FORMAT, build_plan, uniform_data

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
DRIVER = ROOT / "docs" / "plan_driver.py"
SCHEMA = json.loads((ROOT / "nodegraph" / "plan.schema.json").read_text(encoding="utf-8"))
PASSGRAPH_PACKAGES = ("codegen", "nodes", "renderer", "nodegraph")

# Every key the driver and docs/plan.md rely on, exercised on features no example uses: a
# depth-stencil target shared by two passes (stencil write, then stencil test), depth written
# without testing, a scissored 2D pass blending into a colour-masked output, an image with
# mirrored wrapping and nearest mipmaps, a rendered texture with mipmaps, static vector and array
# uniforms, time and frame.
FEATURES = {
    "passgraph": 1,
    "name": "Plan features",
    "settings": {"size": [160, 120]},
    "nodes": {
        "light": {"type": "light", "params": {"kind": "point", "position": [4, 6, 4]}},
        "blob": {"type": "scene", "params": {"models": [
            {"source": "builtin:sphere", "scale": [3, 3, 3], "translate": [0, 0.5, 0]}]}},
        "full": {"type": "scene", "params": {"models": [{"source": "builtin:default"}]}},
        "viewer": {"type": "camera", "params": {"mode": "viewer", "position": [0, 1.5, 5]}},
        "mask_pass": {"type": "pass3d", "params": {"semantics": "pre", "cull": "none", "stencil": {
            "func": "always", "ref": 1, "mask": 255, "fail": "keep", "depth_fail": "keep",
            "depth_pass": "replace", "write_mask": 255}}},
        "ds": {"type": "texture", "params": {"kind": "depth_stencil", "format": "depth24_stencil8"}},
        "color_pass": {"type": "pass3d", "params": {
            "depth_test": False, "depth_write": True, "materials": True,
            "attributes": ["position", "normal", "texcoord"],
            "stencil": {"func": "equal", "ref": 1, "mask": 255, "fail": "keep", "depth_fail": "keep",
                        "depth_pass": "keep", "write_mask": 0},
            "clear": {"color": [0.1, 0.2, 0.3, 1.0], "depth": None, "stencil": None}}},
        "color_out": {"type": "output", "params": {
            "code": "final = vec4(get_diffuse() * (0.3 + 0.7 * max(normal.y, 0.0)), 1.0);"}},
        "final": {"type": "texture", "params": {"format": "rgba8"}},
        "brick": {"type": "image", "params": {"path": "brick.png", "wrap": "mirror", "filter": "nearest",
                                              "mipmaps": True}},
        "tint": {"type": "uniform", "params": {"type": "vec3", "value": [1.0, 0.8, 0.6]}},
        "weights": {"type": "uniform", "params": {"type": "float[3]", "value": [0.2, 0.3, 0.5]}},
        "mip_src": {"type": "pass2d"},
        "mip_out": {"type": "output", "params": {"code": "checker = vec4(step(0.5, fract(texcoord * 8.0)), 0.5, 1.0);"}},
        "checker": {"type": "texture", "params": {"size": [64, 64], "mipmaps": True, "filter": "nearest",
                                                  "wrap": "repeat"}},
        "overlay": {"type": "pass2d", "params": {"scissor": [4, 4, 60, 40]}},
        "overlay_out": {"type": "output", "params": {
            "code": "final = vec4((weights[0] + weights[2] * 0.2 * sin(time * 3.0 + float(frame))) * tint"
                    " * texture(brick, texcoord * 3.0 - 1.0).rgb + 0.25 * texture(checker, texcoord * 5.0).rgb, 0.0);",
            "blend": {"src": "one", "dst": "one", "op": "add"}, "color_mask": [True, True, False, True]}},
        "screen": {"type": "screen"},
    },
    "links": [
        {"from": "light.light", "to": "full.lights"},
        {"from": "blob.scene", "to": "mask_pass.scene"},
        {"from": "viewer.camera", "to": "mask_pass.camera"},
        {"from": "mask_pass.depth", "to": "ds.write"},
        {"from": "full.scene", "to": "color_pass.scene"},
        {"from": "viewer.camera", "to": "color_pass.camera"},
        {"from": "mask_pass.done", "to": "color_pass.after"},
        {"from": "color_pass.depth", "to": "ds.write"},
        {"from": "color_pass.outputs", "to": "color_out.pass"},
        {"from": "color_out.target", "to": "final.write"},
        {"from": "brick.read", "to": "overlay.textures"},
        {"from": "mip_src.outputs", "to": "mip_out.pass"},
        {"from": "mip_out.target", "to": "checker.write"},
        {"from": "checker.read", "to": "overlay.textures"},
        {"from": "tint.value", "to": "overlay.uniforms"},
        {"from": "weights.value", "to": "overlay.uniforms"},
        {"from": "color_pass.done", "to": "overlay.after"},
        {"from": "overlay.outputs", "to": "overlay_out.pass"},
        {"from": "overlay_out.target", "to": "final.write"},
        {"from": "final.read", "to": "screen.image"},
    ],
}


def _features_graph(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(EXAMPLES / "assets" / "brick.png", folder / "brick.png")
    path = folder / "features.json"
    path.write_text(json.dumps(FEATURES, indent=1), encoding="utf-8")
    return path


def _compile(capsys, graph, out_dir: Path) -> dict:
    status = cli.main(["compile", str(graph), "-o", str(out_dir)])
    out, err = capsys.readouterr()
    assert status == 0, err
    return json.loads((out_dir / "plan.json").read_text(encoding="utf-8"))


def _plan_of(name: str, directory: Path) -> dict:
    result = compile_file(EXAMPLES / f"{name}.json")
    return build_plan(result.effect, result.sources, result.schedule.culled, None, result.effect.glsl,
                      directory=directory).data


def _array(folder: Path, scene: dict, view: dict) -> np.ndarray:
    blob = (folder / scene["geometry"]).read_bytes()
    assert view["offset"] + view["length"] <= len(blob)
    return np.frombuffer(blob, view["type"], math.prod(view["shape"]), view["offset"]).reshape(view["shape"])


# ---- the schema -------------------------------------------------------------

def test_the_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("name", list_examples())
def test_every_examples_plan_matches_the_schema(name, tmp_path):
    plan = _plan_of(name, tmp_path)
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(plan)]
    assert errors == []
    assert plan["format"] == PLAN_FORMAT == 2


def test_the_schema_ships_in_the_package():
    import fnmatch
    import tomllib

    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["nodegraph"]
    assert any(fnmatch.fnmatch("plan.schema.json", pattern) for pattern in patterns)


def test_the_schema_refuses_keys_it_does_not_describe(tmp_path):
    plan = _plan_of("shadow_mapping", tmp_path)
    validator = jsonschema.Draft202012Validator(SCHEMA)
    for edit in (lambda p: p["passes"][1]["inputs"][0].update(filter_mode="x"),
                 lambda p: p["textures"]["shadow_map"].update(format="rgb9"),
                 lambda p: p["scenes"]["scene"]["meshes"][0].update(colour=1),
                 lambda p: p.pop("format")):
        broken = copy.deepcopy(plan)
        edit(broken)
        assert not validator.is_valid(broken)


def test_a_combined_plan_and_the_features_plan_match_the_schema(tmp_path, capsys):
    combined = tmp_path / "combined"
    status = cli.main(["combine", str(EXAMPLES / "combine_lighting.json"), str(EXAMPLES / "combine_shadow.json"),
                       "-o", str(combined)])
    capsys.readouterr()
    assert status == 0
    validator = jsonschema.Draft202012Validator(SCHEMA)
    plan = json.loads((combined / "plan.json").read_text())
    assert validator.is_valid(plan) and plan["merge_log"][0]["merged"] is True
    features = _compile(capsys, _features_graph(tmp_path / "g"), tmp_path / "out")
    assert validator.is_valid(features)


# ---- what a pass says -------------------------------------------------------

def test_the_tutorials_passes_state_inputs_builtins_and_blocks(tmp_path):
    plan = _plan_of("shadow_mapping", tmp_path)
    shadow, surface = plan["passes"]
    assert shadow["gl_state"]["cull_face"] == "front" and shadow["gl_state"]["depth_func"] == "less"
    assert shadow["depth"]["gl_format"] == "GL_DEPTH_COMPONENT32F" and shadow["depth"]["pixels"] == [1024, 1024]
    assert shadow["clears"] == {"color": [], "depth": 1.0, "stencil": None}
    assert shadow["private_depth"] is None and surface["private_depth"]["format"] == "depth24"
    (shadow_map,) = surface["inputs"]
    assert shadow_map["uniform"] == "shadow_map" and shadow_map["stages"] == ["fragment"]
    assert shadow_map["sampling"] == {"min_filter": "linear", "mag_filter": "linear", "wrap_s": "clamp_to_edge",
                                      "wrap_t": "clamp_to_edge", "mipmaps": False, "border_color": None,
                                      "max_anisotropy": 1.0, "compare_mode": "none", "compare_func": None}
    assert [(b["name"], b["stages"], b["per"]) for b in surface["builtins"]] == [
        ("model_matrix", ["vertex"], "mesh"), ("mvp_matrix", ["vertex"], "mesh"),
        ("normal_matrix", ["vertex"], "mesh"), ("light_count", ["fragment"], "pass")]
    assert [b["name"] for b in shadow["builtins"]] == ["mvp_matrix"]
    assert surface["light_block"] == {"block": "LightBlock", "binding": 0, "capacity": 1, "lights": ["light"],
                                      "count": 1, "space": "world", "declared": True}
    # the generator's binding table, as the renderer applies it
    assert surface["bindings"]["samplers"] == {"shadow_map": 0, "material_diffuse_map": 1}
    assert surface["bindings"]["blocks"] == {"LightBlock": 0, "MaterialBlock": 1}
    assert surface["bindings"]["attributes"] == {"position": 0, "normal": 1, "texcoord": 3}
    assert surface["bindings"]["outputs"] == {"color_buffer": 0} and surface["bindings"]["descriptor_set"] is None
    assert shadow["bindings"]["blocks"] == {} and shadow["light_block"] is None
    assert surface["material_block"]["samplers"] == [{"uniform": "material_diffuse_map", "kind": "diffuse"}]
    assert [v["name"] for v in surface["vertex_inputs"]] == ["position", "normal", "texcoord"]
    (light_vp,) = surface["uniforms"]
    assert light_vp["source"] == {"node": "light_cam", "pin": "view_projection"}
    assert light_vp["source_kind"] == "camera" and light_vp["data"] is None


def test_a_vulkan_plan_finds_the_builtins_inside_the_gathered_uniform_block(tmp_path, capsys):
    out = tmp_path / "out"
    status = cli.main(["compile", str(EXAMPLES / "deferred.json"), "-o", str(out), "--glsl", "vulkan"])
    capsys.readouterr()
    assert status == 0
    plan = json.loads((out / "plan.json").read_text())
    assert jsonschema.Draft202012Validator(SCHEMA).is_valid(plan)
    gbuffer, lighting = plan["passes"]
    assert gbuffer["bindings"]["descriptor_set"] == 0
    members = gbuffer["bindings"]["block_members"]["PassUniforms"]
    assert [b["name"] for b in gbuffer["builtins"]] == [m for m in members if m in ("model_matrix", "mvp_matrix",
                                                                                     "normal_matrix")]
    assert lighting["light_block"]["binding"] == lighting["bindings"]["blocks"]["LightBlock"]


def test_2d_passes_give_their_per_pass_builtins_at_the_plan_size(tmp_path):
    plan = _plan_of("bloom", tmp_path)
    half = next(p for p in plan["passes"] if p["viewport_scale"] == 0.5)
    w, h = half["viewport_pixels"]
    assert (w, h) == (400, 300) and half["gl_state"]["viewport"] == [0, 0, 400, 300]
    values = {b["name"]: b["value"] for b in half["builtins"]}
    assert values.get("tex_offset_hor", [1 / w, 0.0]) == [1 / w, 0.0]
    assert half["draw"] == "triangle" and half["vertex_inputs"] == [] and half["scene"] is None
    assert half["outputs"][0]["scale"] == 0.5 and half["outputs"][0]["pixels"] == [400, 300]


def test_view_space_passes_say_so_in_the_light_block_and_normal_matrix(tmp_path):
    plan = _plan_of("ssao", tmp_path)
    geometry = next(p for p in plan["passes"] if p["space"] == "view")
    normal = next(b for b in geometry["builtins"] if b["name"] == "normal_matrix")
    assert normal["formula"].startswith("transpose(inverse(mat3(V * M)))")


def test_outputs_give_locations_formats_blends_and_masks(tmp_path, capsys):
    plan = _compile(capsys, _features_graph(tmp_path / "g"), tmp_path / "out")
    mask, color, mip, overlay = plan["passes"]
    assert mip["after_draw"]["mipmaps"] == ["checker"]
    assert mask["depth"]["gl_format"] == "GL_DEPTH24_STENCIL8" and mask["clears"]["stencil"] == 0
    assert mask["gl_state"]["stencil"] == {"func": "always", "ref": 1, "mask": 255,
                                           "front": ["keep", "keep", "replace"], "back": ["keep", "keep", "replace"],
                                           "write_mask": 255}
    # depth written without testing: OpenGL needs the test on, with "always"
    assert color["gl_state"]["depth_test"] is True and color["gl_state"]["depth_func"] == "always"
    assert color["clears"] == {"color": [[0, [0.1, 0.2, 0.3, 1.0]]], "depth": None, "stencil": None}
    (out,) = overlay["outputs"]
    assert (out["location"], out["attachment"], out["variable"], out["gl_format"]) == (0, 0, "final", "GL_RGBA8")
    assert out["blend"] == {"src": "one", "dst": "one", "op": "add"}
    assert overlay["gl_state"]["color_mask"] == [[True, True, False, True]]
    assert overlay["gl_state"]["scissor"] == [4, 4, 60, 40] and overlay["clears"]["color"] == []
    uniforms = {u["name"]: u for u in overlay["uniforms"]}
    assert uniforms["tint"]["data"] == [1.0, 0.8, 0.6] and uniforms["weights"]["array"] == 3
    assert uniforms["weights"]["data"] == [0.2, 0.3, 0.5] and uniforms["weights"]["scalar"] == "float"
    assert [b["name"] for b in overlay["builtins"]] == ["time", "frame"]


def test_depth_write_without_a_depth_target_gets_a_private_buffer_cleared_to_one():
    state = RenderState(depth_test=True, depth_write=False, clear=Clear(depth=None))
    out = TextureSpec("color")
    p = Pass("draw", kind="3d", state=state, camera=CameraSpec("cam"), scene=SceneSpec("s"),
             outputs=(OutputSpec(out, "color = vec4(1.0);"),))
    plan = build_plan(Effect("e", passes=(p,), textures={"color": out}, screen="color"), []).data
    (entry,) = plan["passes"]
    assert entry["private_depth"] == {"format": "depth24", "gl_format": "GL_DEPTH_COMPONENT24", "samples": 0}
    assert entry["clears"]["depth"] == 1.0 and entry["gl_state"]["depth_mask"] is False
    assert entry["vertex"] is None     # no source given for it


def test_the_block_layouts_are_the_renderers_packing():
    import struct

    from codegen.ir import LightSpec
    from renderer.lights import pack_light
    from renderer.materials import Material, pack_material

    light = LightSpec("lamp", kind="spot", position=(1.0, 2.0, 3.0), direction=(0.0, 0.0, -2.0),
                      intensity=(0.5, 0.25, 0.125), attenuation=(1.0, 0.5, 0.25), cutoff_deg=60.0, exponent=4.0)
    plan = build_plan(Effect("e", lights={"lamp": light}), []).data
    entry, data = plan["lights"]["lamp"], pack_light(light)
    layout = {m["name"]: m["offset"] for m in plan["blocks"]["LightBlock"]["members"]}
    assert len(data) == plan["blocks"]["LightBlock"]["stride"] == 64
    assert struct.unpack_from("<3f", data, layout["position"]) == tuple(entry["position"])
    assert struct.unpack_from("<i", data, layout["type"]) == (entry["type"],) == (2,)
    assert struct.unpack_from("<3f", data, layout["direction"]) == (0.0, 0.0, -1.0) == tuple(entry["direction"])
    assert struct.unpack_from("<f", data, layout["spot_cutoff"])[0] == pytest.approx(entry["spot_cutoff"])
    assert struct.unpack_from("<f", data, layout["quadratic_attenuation"]) == (0.25,)
    material = Material(diffuse=(1.0, 0.5, 0.0), shininess=12.0, user_flags=5)
    data = pack_material(material)
    layout = {m["name"]: m["offset"] for m in plan["blocks"]["MaterialBlock"]["members"]}
    assert struct.unpack_from("<3f", data, layout["diffuse"]) == (1.0, 0.5, 0.0)
    assert struct.unpack_from("<f", data, layout["shininess"]) == (12.0,)
    assert struct.unpack_from("<I", data, layout["flags"]) == (5,)


def test_static_uniform_data_follows_the_renderers_rules():
    assert uniform_data("float", 0, None) == [0.0]
    assert uniform_data("ivec2", 0, (3,)) == [3, 3]
    assert uniform_data("mat3", 0, (2.0,)) == [2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0]
    assert uniform_data("float", 4, (1, 2, 3, 4)) == [1.0, 2.0, 3.0, 4.0]
    assert uniform_data("vec3", 0, (1.0, 2.0)) is None       # the renderer refuses it too


def test_the_modules_examples_run():
    import doctest

    import nodegraph.plan

    result = doctest.testmod(nodegraph.plan)
    assert (result.failed, result.attempted) == (0, 3)


# ---- cameras, lights, scenes, paths ------------------------------------------

def test_cameras_are_resolved_with_the_renderers_matrices(tmp_path):
    from renderer.camera import look_at, perspective

    plan = _plan_of("shadow_mapping", tmp_path)
    light_cam, viewer = plan["cameras"]["light_cam"], plan["cameras"]["viewer"]
    assert (light_cam["fov_deg"], light_cam["aspect"], light_cam["near"], light_cam["far"]) == (60.0, 1.0, 1.0, 31.0)
    assert light_cam["eye"] == [10.0, 10.0, 10.0]
    assert viewer["aspect"] == "viewport" and viewer["follows"] == "viewer"
    assert np.allclose(viewer["view"], look_at((0, 1.5, 5), (0, 0, 0)))
    assert np.allclose(viewer["projection_matrix"], perspective(60.0, 800 / 600, 0.01, 100.0))
    # the driver's matrices, written from docs/plan.md's formulas, give the plan's at the plan's size
    driver = runpy.run_path(str(DRIVER))
    for cam in (light_cam, viewer):
        mats = driver["camera_matrices"](cam, plan["size"])
        for key, plan_key in (("view", "view"), ("projection", "projection_matrix"),
                              ("view_projection", "view_projection")):
            assert np.allclose(mats[key], cam[plan_key], atol=1e-12), (cam["id"], key)
    spot = plan["lights"]["light"]
    assert spot["type"] == 2 and math.isclose(spot["spot_cutoff"], math.cos(math.radians(30.0)))
    assert np.allclose(spot["direction"], -np.ones(3) / math.sqrt(3.0))


def test_the_default_scenes_geometry_file_holds_the_renderers_meshes(tmp_path, capsys):
    from codegen.ir import ModelSpec
    from renderer.scene import load_scene

    out = tmp_path / "out"
    plan = _compile(capsys, EXAMPLES / "shadow_mapping.json", out)
    scene = plan["scenes"]["scene"]
    assert scene["geometry"] == "scene_scene.bin" and scene["models"][0]["source"] == "builtin:default"
    loaded = load_scene(SceneSpec("scene", (ModelSpec("builtin:default"),)))
    assert sorted(m["name"] for m in scene["meshes"]) == sorted(m.mesh.name for m in loaded.meshes)
    for entry in scene["meshes"]:
        mesh = next(m for m in loaded.meshes if m.mesh.name == entry["name"])
        assert np.array_equal(_array(out, scene, entry["attributes"]["position"]), mesh.mesh.positions)
        assert np.array_equal(_array(out, scene, entry["indices"]), mesh.mesh.indices)
        assert np.allclose(entry["matrix"], mesh.matrix)
        material = scene["materials"][entry["material"]]
        assert material["diffuse"] == list(mesh.mesh.material.diffuse)
    total = sum(v["length"] for m in scene["meshes"] for v in [*m["attributes"].values(), m["indices"]])
    assert total == (out / "scene_scene.bin").stat().st_size


def test_model_and_image_paths_are_relative_to_the_plan(tmp_path, capsys):
    out = tmp_path / "deep" / "out"
    plan = _compile(capsys, EXAMPLES / "phong.json", out)
    sources = [m["source"] for s in plan["scenes"].values() for m in s["models"]]
    files = [s for s in sources if not s.startswith("builtin:")]
    assert files and all(not Path(s).is_absolute() for s in files)
    assert {(out / s).resolve() for s in files} <= set((EXAMPLES / "assets").resolve().iterdir())
    textured = [m for s in plan["scenes"].values() for m in s["materials"] if m["textures"]]
    assert textured and textured[0]["flags"] & (1 << 24)         # bit 24: the diffuse texture exists
    features = _compile(capsys, _features_graph(tmp_path / "g"), tmp_path / "fout")
    brick = features["textures"]["brick"]
    assert brick["image"] == "../g/brick.png"
    assert brick["pixels"] == brick["size"] and brick["scale"] is None and brick["gl_format"] == "GL_RGBA8"
    assert brick["sampling"]["min_filter"] == "nearest_mipmap_nearest"
    assert brick["sampling"]["wrap_s"] == "mirrored_repeat"


def test_a_missing_model_file_stops_compile_with_one_line(tmp_path, capsys):
    data = json.loads((EXAMPLES / "blur.json").read_text())
    data["nodes"]["scene"]["params"]["models"] = [{"source": "gone.obj"}]
    graph = tmp_path / "g.json"
    graph.write_text(json.dumps(data))
    status = cli.main(["compile", str(graph), "-o", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert status == 1 and "Traceback" not in out + err
    assert "node 'scene'" in err and "gone.obj" in err and "does not exist" in err


# ---- the driver: the plan alone draws what passgraph render draws ------------

SIZE = "96x72"


def _render_with_passgraph(jobs: list[tuple[list[str], str]], cwd: Path) -> None:
    """Each job: passgraph arguments; run in one process."""
    code = ("import sys\nfrom nodegraph.cli import main\n"
            f"for argv, _ in {jobs!r}:\n"
            "    status = main(argv)\n"
            "    assert status == 0, (argv, status)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=600)
    assert proc.returncode == 0, proc.stderr


def _render_with_the_driver(jobs: list[tuple[str, str, list[str]]], cwd: Path) -> list[str]:
    """Run docs/plan_driver.py for each (folder, png, extra arguments) in one process with no passgraph on
    the path; return the passgraph modules that process had imported."""
    code = ("import runpy, sys\n"
            f"driver = runpy.run_path({str(DRIVER)!r})\n"
            f"for folder, png, extra in {jobs!r}:\n"
            "    assert driver['main']([folder, '-o', png, *extra]) == 0\n"
            f"loaded = sorted(m for m in sys.modules if m.split('.')[0] in {PASSGRAPH_PACKAGES!r})\n"
            "print('PASSGRAPH_MODULES', loaded)\n")
    env = {k: v for k, v in __import__("os").environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    line = next(line for line in proc.stdout.splitlines() if line.startswith("PASSGRAPH_MODULES"))
    return json.loads(line.split(" ", 1)[1].replace("'", '"'))


def _pixels(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as img:
        return np.asarray(img.convert("RGBA"), dtype=np.int16)


@pytest.mark.gl
def test_the_driver_renders_examples_from_the_plan_as_passgraph_render_does(tmp_path, capsys):
    """The tutorial, a 2D chain (blur), a deferred-style G-buffer with view-space lights and a textured OBJ
    (ssao), per-model uniform values (light_boxes) and a pass drawing a tagged subset (emissive_only), a
    combination of effects, and the features graph at another time and frame count."""
    work = tmp_path / "work"
    work.mkdir()
    features = _features_graph(tmp_path / "g")
    cases = {}       # name -> (passgraph argv making the reference, plan folder, driver extra arguments)
    for name in ("shadow_mapping", "blur", "ssao", "shadow_hw_pcf", "bloom_repeat", "ssao_data", "env_reflection",
                 "shadow_point", "light_boxes", "emissive_only"):
        folder = tmp_path / name
        _compile(capsys, EXAMPLES / f"{name}.json", folder)
        cases[name] = (["render", str(EXAMPLES / f"{name}.json"), "-o", str(folder / "ref.png"), "--size", SIZE],
                       folder, ["--size", SIZE])
    combined = tmp_path / "combined"
    cases["combined"] = (["combine", str(EXAMPLES / "combine_lighting.json"), str(EXAMPLES / "combine_shadow.json"),
                          str(EXAMPLES / "combine_glow.json"), "-o", str(combined),
                          "--render", str(combined / "ref.png"), "--size", SIZE], combined, ["--size", SIZE])
    folder = tmp_path / "features"
    _compile(capsys, features, folder)
    timing = ["--time", "1.25", "--frames", "2"]
    cases["features"] = (["render", str(features), "-o", str(folder / "ref.png"), "--size", "100x60", *timing],
                         folder, ["--size", "100x60", *timing])
    _render_with_passgraph([(argv, name) for name, (argv, _, _) in cases.items()], work)
    loaded = _render_with_the_driver([(str(f), str(f / "drv.png"), extra) for _, f, extra in cases.values()], work)
    assert loaded == []          # the driver imported none of passgraph's packages
    for name, (_, folder, _) in cases.items():
        reference, driven = _pixels(folder / "ref.png"), _pixels(folder / "drv.png")
        assert reference.shape == driven.shape, name
        # identical on llvmpipe; one step of 8 bits is what the plan promises
        assert int(np.abs(reference - driven).max()) <= 1, name
        assert len(np.unique(reference.reshape(-1, 4), axis=0)) > 16, name     # a real picture, not a blank
