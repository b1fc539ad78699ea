"""The passgraph command line: outputs, exit statuses, and the documented message for each bad input,
never a traceback."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

import renderer
from nodegraph import cli

ROOT = Path(__file__).resolve().parents[2]
SHADOW = ROOT / "examples" / "shadow_mapping.json"
BLUR = ROOT / "examples" / "blur.json"

BASE = {
    "passgraph": 1,
    "name": "Gradient",
    "nodes": {
        "post": {"type": "pass2d"},
        "shade": {"type": "function", "params": {"code": "vec4 shade(vec2 uv, vec3 tint) { return vec4(uv * tint.xy, tint.z, 1.0); }",
                                                 "defaults": {"uv": "texcoord"}}},
        "tint": {"type": "constant", "params": {"type": "vec3", "value": [1.0, 0.5, 0.25]}},
        "out": {"type": "output"},
        "final": {"type": "texture"},
        "screen": {"type": "screen"},
    },
    "links": [
        {"from": "post.outputs", "to": "out.pass"},
        {"from": "tint.value", "to": "shade.tint"},
        {"from": "shade.result", "to": "out.value"},
        {"from": "out.target", "to": "final.write"},
        {"from": "final.read", "to": "screen.image"},
    ],
}


def _write(tmp_path, data, name="g.json") -> str:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data, indent=2), encoding="utf-8")
    return str(path)


def _run(capsys, *argv):
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return status, out, err


def _variant(edit):
    data = copy.deepcopy(BASE)
    edit(data)
    return data


def _add_pass(data, pid, reads, writes):
    data["nodes"][pid] = {"type": "pass2d"}
    data["nodes"][f"{pid}_out"] = {"type": "output", "params": {"code": f"{writes} = texture({reads}, texcoord);"}}
    data["nodes"].setdefault(writes, {"type": "texture"})
    data["nodes"].setdefault(reads, {"type": "texture"})
    data["links"] += [{"from": f"{reads}.read", "to": f"{pid}.textures"},
                      {"from": f"{pid}.outputs", "to": f"{pid}_out.pass"},
                      {"from": f"{pid}_out.target", "to": f"{writes}.write"}]


def _cycle(data):
    _add_pass(data, "blur_h", "tmp2", "tmp")
    _add_pass(data, "blur_v", "tmp", "tmp2")
    data["links"].append({"from": "tmp2.read", "to": "post.textures"})


def _self_read(data):
    data["links"].append({"from": "final.read", "to": "post.textures"})


def _wrong_type(data):
    data["nodes"]["tint"]["params"] = {"type": "vec2", "value": [1, 0]}


def _function_named_main(data):
    data["nodes"]["shade"]["params"]["code"] = "vec4 main(vec2 uv, vec3 tint) { return vec4(uv * tint.xy, tint.z, 1.0); }"


def _uniform(name):
    def edit(data):
        data["nodes"]["k"] = {"type": "uniform", "params": {"type": "float", "value": 1.0, "name": name}}
        data["links"].append({"from": "k.value", "to": "post.uniforms"})
    return edit


BAD = {
    "malformed JSON": ('{\n  "passgraph": 1,\n  "nodes": {\n    "a": {"type": "screen"},,\n  }\n}',
                       "g.json: error: malformed JSON at line 4, column 29: Expecting property name enclosed in double quotes"),
    "duplicate node id": (json.dumps(BASE, indent=2).replace('"tint": {', '"tint": {"type": "constant"},\n    "tint": {', 1),
                          "g.json: node 'tint': error: duplicate node id 'tint' (line "),
    "unknown node type": (_variant(lambda d: d["nodes"]["post"].update(type="pass2", params={})),
                          "g.json: node 'post' (pass2): error: unknown node type 'pass2'; did you mean pass2d, pass3d?"),
    "unknown parameter": (_variant(lambda d: d["nodes"]["final"].update(params={"colour": "red"})),
                          "g.json: node 'final' (texture): error: unknown parameter 'colour' (parameters of texture: "),
    "link to a missing pin": (_variant(lambda d: d["links"].append({"from": "final.read", "to": "post.texture"})),
                              "g.json: node 'post' (pass2d): error: node 'post' (pass2d) has no input pin 'texture'; "
                              "its input pins are: scene, camera, textures, uniforms, functions, after"),
    "wrong pin types": (_variant(_wrong_type),
                        "g.json: node 'shade' (function): error: pin 'tint' of node 'shade' expects vec3, got vec2 from 'tint.value'"),
    "cycle": (_variant(_cycle), "g.json: node 'blur_h' (pass2d): error: cycle: blur_h -> tmp -> blur_v -> tmp2 -> blur_h"),
    "pass reads its own target": (_variant(_self_read),
                                  "g.json: node 'post' (pass2d): error: pass 'post' reads and writes texture 'final'"),
    "missing screen": (_variant(lambda d: (d["nodes"].pop("screen"), d["links"].pop())),
                       "g.json: error: the graph has no 'screen' node: nothing is shown"),
    "function named main": (_variant(_function_named_main),
                            "g.json: node 'shade' (function): error: a function may not be called 'main' "
                            "(reserved for the generated entry point)"),
    "name collides with a built-in": (_variant(_uniform("resolution")),
                                      "g.json: node 'k' (uniform): error: uniform 'resolution' of node 'k' collides with "
                                      "the built-in uniform 'resolution' of the generated shader"),
    "two user symbols of one name": (_variant(_uniform("shade")),
                                     "g.json: node 'shade' (function): error: function 'shade' of node 'shade' collides "
                                     "with uniform 'shade' of node 'k'; rename one of them"),
    "newer format": (_variant(lambda d: d.update(passgraph=2)),
                     "g.json: error: graph format 2 is newer than this passgraph understands (1); upgrade passgraph"),
}


@pytest.mark.parametrize("command", ["compile", "validate"])
@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_each_bad_input_gives_its_message_and_exit_status_1(case, command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text, expected = BAD[case]
    _write(tmp_path, text)
    status, out, err = _run(capsys, command, "g.json")
    assert status == 1
    assert expected in err, err
    assert err.splitlines()[0].startswith("g.json: ")
    assert "ok" not in out


def test_the_base_graph_of_the_bad_inputs_is_good(tmp_path, capsys):
    status, out, err = _run(capsys, "validate", _write(tmp_path, BASE))
    assert status == 0
    assert "error:" not in err  # a warning (a 2D pass with no input texture) is fine
    assert out.endswith("g.json: ok (1 pass, GLSL compiled by glslangValidator)\n")


def test_bad_input_through_the_console_script_prints_no_traceback(tmp_path):
    path = _write(tmp_path, BAD["cycle"][0])
    proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", "compile", path], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().endswith("error: cycle: blur_h -> tmp -> blur_v -> tmp2 -> blur_h")


# ---- usage and files ------------------------------------------------------

@pytest.mark.parametrize("argv, fragment", [
    ([], "the following arguments are required: COMMAND"),
    (["compile"], "the following arguments are required: GRAPH"),
    (["compile", "g.json", "--glsl", "460"], "invalid choice: '460'"),
    (["render", "g.json", "--size", "big"], "size must be WIDTHxHEIGHT, like 800x600, got 'big'"),
    (["render", "g.json", "--frames", "0"], "expects a whole number of at least 1, got '0'"),
    (["combine", "g.json"], "combine needs at least two graphs"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
])
def test_wrong_usage_exits_2(argv, fragment, capsys):
    status, out, err = _run(capsys, *argv)
    assert status == 2
    assert fragment in err


def test_help_exits_0(capsys):
    status, out, _ = _run(capsys, "--help")
    assert status == 0 and "compile" in out and "validate" in out


def test_a_missing_file_is_one_line_naming_it(tmp_path, capsys):
    missing = str(tmp_path / "nope.json")
    status, out, err = _run(capsys, "compile", missing)
    assert status == 1
    assert err == f"{missing}: error: No such file or directory\n"


# ---- compile ----------------------------------------------------------------

def test_compile_writes_shaders_per_live_pass_and_a_plan(tmp_path, capsys):
    out_dir = tmp_path / "out"
    status, out, err = _run(capsys, "compile", str(SHADOW), "-o", str(out_dir))
    assert (status, err) == (0, "")
    # plan format 2 writes the geometry of the scene the passes draw beside the plan
    assert sorted(p.name for p in out_dir.iterdir()) == [
        "plan.json", "scene_scene.bin", "shadow_pass.frag", "shadow_pass.vert", "surface.frag", "surface.vert"]
    assert (out_dir / "surface.vert").read_text().startswith("#version 330 core\n")
    plan = json.loads((out_dir / "plan.json").read_text())
    assert plan["format"] == 2 and plan["scenes"]["scene"]["geometry"] == "scene_scene.bin"
    assert plan["order"] == ["shadow_pass", "surface"]
    assert plan["culled"] == []
    assert plan["lifetimes"] == {"color_buffer": [1, 1], "shadow_map": [0, 1]}
    shadow, surface = plan["passes"]
    assert (shadow["kind"], shadow["semantics"], shadow["state"]["cull"]) == ("3d", "pre", "front")
    assert shadow["depth"]["format"] == "depth32f" and shadow["depth"]["size"] == [1024, 1024]
    assert [i["name"] for i in surface["inputs"]] == ["shadow_map"]
    assert surface["outputs"][0]["name"] == "color_buffer" and surface["outputs"][0]["location"] == 0
    sources = {u["name"]: u["source"] for u in surface["uniforms"]}
    assert sources["light_vp_matrix"] == {"node": "light_cam", "pin": "view_projection"}
    assert f"wrote 6 files to {out_dir}" in out


def test_compile_for_another_target(tmp_path, capsys):
    status, _, _ = _run(capsys, "compile", str(BLUR), "-o", str(tmp_path), "--glsl", "300es")
    assert status == 0
    assert (tmp_path / "blur_h.frag").read_text().startswith("#version 300 es\n")
    assert json.loads((tmp_path / "plan.json").read_text())["glsl"] == "300es"


def test_compile_without_output_prints_the_shaders_with_headers(capsys):
    status, out, err = _run(capsys, "compile", str(BLUR))
    assert status == 0 and err == ""
    assert out.splitlines()[0] == f"// {BLUR}: GLSL 330, passes in order: surface, blur_h, blur_v"
    headers = [line for line in out.splitlines() if line.startswith("// ===== ")]
    assert headers == [f"// ===== {n}.{s} =====" for n in ("surface", "blur_h", "blur_v") for s in ("vert", "frag")]


def test_compile_is_deterministic(tmp_path, capsys):
    _run(capsys, "compile", str(SHADOW), "-o", str(tmp_path / "a"))
    _run(capsys, "compile", str(SHADOW), "-o", str(tmp_path / "b"))
    for p in (tmp_path / "a").iterdir():
        assert p.read_bytes() == (tmp_path / "b" / p.name).read_bytes()


def test_culled_passes_are_warnings_and_listed(tmp_path, capsys):
    data = copy.deepcopy(BASE)
    _add_pass(data, "unused", "final", "junk")
    status, out, err = _run(capsys, "compile", _write(tmp_path, data), "-o", str(tmp_path / "out"))
    assert status == 0
    assert "node 'unused' (pass2d): warning: pass 'unused' is culled" in err
    assert json.loads((tmp_path / "out" / "plan.json").read_text())["culled"] == ["unused"]


def test_compile_never_imports_opengl_or_the_gui(tmp_path):
    code = ("import sys; from nodegraph import cli; "
            f"status = cli.main(['compile', {str(SHADOW)!r}, '-o', {str(tmp_path)!r}]); "
            "assert status == 0, status; "
            "bad = [m for m in ('moderngl', 'dearpygui', 'glcontext') if m in sys.modules]; "
            "assert not bad, bad")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr


# ---- validate -------------------------------------------------------------

def test_validate_several_graphs_reports_each_and_fails_if_one_fails(tmp_path, capsys):
    bad = _write(tmp_path, BAD["missing screen"][0])
    status, out, err = _run(capsys, "validate", str(SHADOW), bad, str(BLUR))
    assert status == 1
    compiled = ", GLSL compiled by glslangValidator"
    assert out.splitlines() == [f"{SHADOW}: ok (2 passes{compiled})", f"{BLUR}: ok (3 passes{compiled})"]
    assert err == f"{bad}: error: the graph has no 'screen' node: nothing is shown\n"


def test_validate_prints_every_problem_of_a_graph(tmp_path, capsys):
    data = _variant(lambda d: d["nodes"]["final"].update(params={"colour": 1, "format": "rgb9"}))
    status, _, err = _run(capsys, "validate", _write(tmp_path, data))
    assert status == 1
    assert len(err.splitlines()) == 2
    assert "parameter 'format' expects one of" in err


# ---- render, combine, edit, demo (the renderer and editor replaced by stand-ins) ----

@pytest.fixture()
def fake_render(monkeypatch):
    calls = []

    def render_png(effect, path, size, frames, time, profile, base_dir, sources=None):
        calls.append(dict(effect=effect, path=Path(path), size=tuple(size), frames=frames, time=time,
                          profile=profile, base_dir=Path(base_dir), sources=sources))
        Path(path).write_bytes(b"\x89PNG stand-in")
        rows = [{"pass": p.name, "node": p.origin, "gpu_ms": 1.25, "cpu_us": 80.0} for p in effect.passes]
        return {"passes": rows if profile else [], "path": str(path)}

    monkeypatch.setattr(renderer, "render_png", render_png, raising=False)
    return calls


def test_render_passes_the_effect_and_options_to_the_renderer(fake_render, tmp_path, capsys):
    png = tmp_path / "shot.png"
    status, out, err = _run(capsys, "render", str(SHADOW), "-o", str(png), "--size", "320x200", "--frames", "3",
                            "--time", "1.5", "--profile")
    assert (status, err) == (0, "")
    (call,) = fake_render
    assert [p.name for p in call["effect"].passes] == ["shadow_pass", "surface"]
    assert (call["path"], call["size"], call["frames"], call["time"], call["profile"]) == (png, (320, 200), 3, 1.5, True)
    assert call["base_dir"] == SHADOW.parent
    assert [s.name for s in call["sources"]] == ["shadow_pass", "surface"]  # the compile's GLSL, not again
    assert out.splitlines()[1].split() == ["shadow_pass", "1.250", "80.0"]  # renderer.format_profile's table
    assert out.endswith(f"wrote {png}\n")


def test_render_without_a_graph_renders_the_shadow_example_into_out(fake_render, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, _ = _run(capsys, "render")
    assert status == 0
    assert fake_render[0]["path"] == Path("out") / "shadow_mapping.png"
    assert fake_render[0]["size"] == (800, 600)
    assert (tmp_path / "out" / "shadow_mapping.png").is_file()


def test_render_scene_option_replaces_the_models(fake_render, tmp_path, capsys):
    model = tmp_path / "thing.obj"
    model.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    sub = tmp_path / "graphs"
    sub.mkdir()
    graph = _write(sub, json.loads(SHADOW.read_text()))  # the model lies outside the graph's folder
    status, _, err = _run(capsys, "render", graph, "-o", str(tmp_path / "x.png"), "--scene", str(model))
    assert status == 0, err
    (scene,) = fake_render[0]["effect"].scenes.values()
    assert [m.source for m in scene.models] == ["builtin:plane", str(model.resolve())]  # on the built-in ground


def test_render_with_a_missing_scene_file_names_it(fake_render, tmp_path, capsys):
    status, _, err = _run(capsys, "render", str(SHADOW), "--scene", str(tmp_path / "none.obj"))
    assert status == 1
    assert err == f"{tmp_path / 'none.obj'}: error: no such file\n"
    assert fake_render == []


def test_render_errors_of_the_renderer_are_diagnostics(monkeypatch, tmp_path, capsys):
    from renderer.errors import RenderError

    def failing(*args, **kwargs):
        raise RenderError("cannot create a headless EGL context")

    monkeypatch.setattr(renderer, "render_png", failing, raising=False)
    status, _, err = _run(capsys, "render", str(SHADOW), "-o", str(tmp_path / "x.png"))
    assert status == 1
    assert err == f"{SHADOW}: error: cannot create a headless EGL context\n"


def test_combine_prints_the_merge_log_and_writes_the_combined_shaders(tmp_path, capsys):
    status, out, err = _run(capsys, "combine", str(SHADOW), str(BLUR), "-o", str(tmp_path))
    assert status == 0, err
    assert "'surface' (Shadow mapping) and 'surface' (Separable blur)" in out
    # the blur reads the shadow-mapping image, so its own scene pass is culled
    assert "culled 'surface_2': nothing shown depends on it" in out.splitlines()
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert plan["order"] == ["shadow_pass", "surface", "blur_h", "blur_v"]
    for name in plan["order"]:
        assert (tmp_path / f"{name}.vert").is_file() and (tmp_path / f"{name}.frag").is_file()


def test_combine_stops_at_the_first_bad_graph(tmp_path, capsys):
    bad = _write(tmp_path, BAD["cycle"][0])
    status, out, err = _run(capsys, "combine", str(SHADOW), bad)
    assert status == 1 and out == ""
    assert "cycle: blur_h" in err


@pytest.fixture()
def fake_editor(monkeypatch):
    opened = []
    app = types.ModuleType("nodegraph.editor.app")
    app.run = lambda path=None: opened.append(path) or 0
    monkeypatch.setitem(sys.modules, "nodegraph.editor.app", app)
    return opened


def test_edit_opens_the_editor_on_the_graph(fake_editor, capsys):
    assert _run(capsys, "edit", str(SHADOW))[0] == 0
    assert _run(capsys, "edit")[0] == 0
    assert fake_editor == [str(SHADOW), None]


def test_edit_of_a_missing_file_is_an_error(fake_editor, tmp_path, capsys):
    status, _, err = _run(capsys, "edit", str(tmp_path / "none.json"))
    assert status == 1 and fake_editor == []
    assert err == f"{tmp_path / 'none.json'}: error: no such file\n"


def test_demo_opens_the_editor_with_a_display(fake_editor, fake_render, monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":99")
    assert _run(capsys, "demo")[0] == 0
    assert fake_editor == [str(SHADOW)] and fake_render == []


def test_demo_renders_a_png_without_a_display(fake_editor, fake_render, monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    status, out, _ = _run(capsys, "demo")
    assert status == 0 and fake_editor == []
    assert out.splitlines()[-1] == f"wrote {Path('out') / 'shadow_mapping.png'}"
    assert (tmp_path / "out" / "shadow_mapping.png").is_file()


@pytest.mark.gl
def test_render_draws_the_shadow_example_for_real(tmp_path):
    from PIL import Image

    png = tmp_path / "shadow.png"
    # In its own process, as a user runs it: the renderer makes (and drops) its own
    # headless context, which must not disturb the test session's shared one.
    proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", "render", str(SHADOW), "-o", str(png),
                           "--size", "96x64"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with Image.open(png) as im:
        assert im.size == (96, 64)
        colours = len(im.convert("RGB").getcolors(maxcolors=1 << 20))
    assert colours > 10  # a lit, shadowed scene, not a cleared target
    assert proc.stdout == f"wrote {png}\n"


def test_validate_compiles_the_generated_glsl_and_names_the_node_and_line(tmp_path, capsys, glslang):
    data = copy.deepcopy(BASE)
    data["nodes"]["shade"]["params"]["code"] = ("vec4 shade(vec2 uv, vec3 tint)\n{\n"
                                                "    return vec4(uv * tint, 1.0);\n}")
    path = _write(tmp_path, data)
    status, out, err = _run(capsys, "validate", path)
    assert status == 1
    assert f"{path}: node 'shade' (function) line 3: error: " in err
    assert "return vec4(uv * tint, 1.0);" in err
    status, out, err = _run(capsys, "validate", "--no-glslang", path)
    assert status == 0 and out.strip() == f"{path}: ok (1 pass)"


def test_validate_without_glslang_says_the_shaders_were_not_compiled(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli.glslang, "available", lambda: False)
    path = _write(tmp_path, BASE)
    status, out, err = _run(capsys, "validate", path)
    assert status == 0
    assert "glslangValidator not found, so the generated GLSL is not compiled" in err
    assert out.strip() == f"{path}: ok (1 pass)"


# ---- characters of GLSL code ------------------------------------------------

_SHADE = "vec4 shade(vec2 uv, vec3 tint) {\n    return vec4(uv * tint.xy, tint.z, 1.0);\n}"
_REFUSED = "is not allowed in GLSL code: only ASCII, comments included"


def _validate_in_a_subprocess(path: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONIOENCODING": "utf-8"}
    return subprocess.run([sys.executable, "-m", "nodegraph.cli", "validate", path], capture_output=True,
                          encoding="utf-8", cwd=ROOT, timeout=120, env=env)


@pytest.mark.parametrize("code, line, shown", [
    (_SHADE.replace("{\n", "{\n    float caf\u00e9 = 1.0;\n", 1), 2, "'\u00e9' (U+00E9)"),
    ("// shades with caf\u00e9 au lait\n" + _SHADE, 1, "'\u00e9' (U+00E9)"),
    (_SHADE.replace("1.0);", "1.0); // \U0001F600"), 2, "'\U0001F600' (U+1F600)"),
    (_SHADE.replace("1.0);", "1.0);\x07"), 2, "(U+0007)"),
], ids=["in code", "in a comment", "emoji", "control character"])
def test_validate_refuses_a_non_ascii_character_in_function_code_naming_node_and_line(tmp_path, glslang, code,
                                                                                        line, shown):
    data = copy.deepcopy(BASE)
    data["nodes"]["shade"]["params"]["code"] = code
    path = _write(tmp_path, data)
    proc = _validate_in_a_subprocess(path)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert proc.stderr.splitlines() == [
        f"{path}: node 'shade' (function): error: parameter 'code' line {line}: character {shown} {_REFUSED}"]
    assert proc.stdout == ""


def test_validate_refuses_a_lone_surrogate_in_function_code_without_a_traceback(tmp_path, glslang):
    # "\udc80" in the JSON text is a lone surrogate: a character UTF-8 cannot write
    text = json.dumps(_variant(lambda d: d["nodes"]["shade"]["params"].update(code=_SHADE + " // \udc80")))
    assert "\\udc80" in text
    proc = _validate_in_a_subprocess(_write(tmp_path, text))
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and "U+DC80" in proc.stderr


@pytest.mark.parametrize("edit, where", [
    (lambda d: d["nodes"]["out"].update(params={"code": "final = vec4(1.0); // \u00b0"}),
     "node 'out' (output): error: parameter 'code' line 1: character '\u00b0' (U+00B0) "),
    (lambda d: d["nodes"]["shade"]["params"]["defaults"].update(uv="texcoord * \u00bd"),
     "node 'shade' (function): error: default of 'uv': character '\u00bd' (U+00BD) "),
], ids=["output code", "function default"])
def test_every_piece_of_glsl_in_a_graph_is_held_to_ascii(tmp_path, capsys, edit, where):
    path = _write(tmp_path, _variant(edit))
    status, out, err = _run(capsys, "validate", "--no-glslang", path)
    assert status == 1
    assert err.splitlines() == [f"{path}: {where}{_REFUSED}"]


# ---- values the GPU cannot hold ---------------------------------------------

def _shadow_with(edit) -> dict:
    data = json.loads(SHADOW.read_text())
    edit(data)
    return data


def _uniform_value(value, type_name="float"):
    def edit(data):
        data["nodes"]["k"] = {"type": "uniform", "params": {"type": type_name, "value": value}}
        data["links"].append({"from": "k.value", "to": "surface.uniforms"})
    return edit


@pytest.mark.parametrize("edit, where", [
    (lambda d: d["nodes"]["light"]["params"].update(position=[0, 1e39, 0]),
     "node 'light' (light): error: parameter 'position' component 1e+39 does not fit a 32-bit float (max 3.4e38)"),
    (lambda d: d["nodes"]["viewer"]["params"].update(far=1e39),
     "node 'viewer' (camera): error: parameter 'far' value 1e+39 does not fit a 32-bit float (max 3.4e38)"),
    (_uniform_value(-4e38),
     "node 'k' (uniform): error: value does not fit type float: a float component -4e+38 does not fit a 32-bit float "
     "(max 3.4e38)"),
    (_uniform_value(2**31, "int"),
     "node 'k' (uniform): error: value does not fit type int: a int component 2147483648 does not fit a 32-bit signed "
     "integer (-2147483648 to 2147483647)"),
    (lambda d: d["nodes"]["scene"]["params"]["models"][0].update(translate=[0, 0, 5e38]),
     "node 'scene' (scene): error: models[0].translate component 5e+38 does not fit a 32-bit float (max 3.4e38)"),
], ids=["light position", "camera far", "float uniform", "int uniform", "model translate"])
def test_a_value_beyond_32_bits_is_refused_by_validate_and_before_render(fake_render, tmp_path, capsys, edit, where):
    path = _write(tmp_path, _shadow_with(edit))
    status, _, err = _run(capsys, "validate", "--no-glslang", path)
    assert status == 1
    assert err.splitlines() == [f"{path}: {where}"]
    status, _, err = _run(capsys, "render", path, "-o", str(tmp_path / "x.png"))
    assert status == 1 and err.splitlines() == [f"{path}: {where}"]
    assert fake_render == []


def test_render_of_a_light_at_1e39_ends_in_one_diagnostic_not_a_traceback(tmp_path):
    path = _write(tmp_path, _shadow_with(lambda d: d["nodes"]["light"]["params"].update(position=[1e39, 0, 0])))
    proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", "render", path, "-o", str(tmp_path / "x.png")],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 1
    assert proc.stderr.splitlines() == [f"{path}: node 'light' (light): error: parameter 'position' component 1e+39 "
                                        f"does not fit a 32-bit float (max 3.4e38)"]
    assert not (tmp_path / "x.png").exists()


# ---- limits ---------------------------------------------------------------------

_OVER_BUDGET = ("error: the render targets need 2052.0 MiB at viewport 16384x16384, more than the memory budget of "
                "2048 MiB (largest: the depth buffer of pass 'surface' 1024.0 MiB, 'color_buffer' 1024.0 MiB, "
                "'shadow_map' 4.0 MiB); lower the sizes or raise settings 'memory_budget_mb'")


def test_render_at_a_size_over_the_memory_budget_is_refused_before_rendering(fake_render, tmp_path, capsys):
    status, _, err = _run(capsys, "render", str(SHADOW), "-o", str(tmp_path / "x.png"), "--size", "16384x16384")
    assert status == 1
    assert err.splitlines() == [f"{SHADOW}: {_OVER_BUDGET}"]
    assert fake_render == []
    graph = _write(tmp_path, _shadow_with(lambda d: d["settings"].update(memory_budget_mb=4096)))
    status, _, err = _run(capsys, "render", graph, "-o", str(tmp_path / "x.png"), "--size", "16384x16384")
    assert (status, err) == (0, "")
    assert fake_render[0]["size"] == (16384, 16384)


def test_combine_render_at_a_size_over_the_memory_budget_is_refused_before_rendering(fake_render, tmp_path, capsys):
    status, out, err = _run(capsys, "combine", str(SHADOW), str(BLUR), "--render", str(tmp_path / "x.png"),
                            "--size", "16384x16384")
    assert status == 1
    assert err.splitlines()[0].startswith(f"{SHADOW} + {BLUR}: error: the render targets need ")
    assert "more than the memory budget of 2048 MiB" in err
    assert fake_render == []


def test_render_size_above_the_largest_texture_side_is_a_usage_error(capsys):
    status = cli.main(["render", str(SHADOW), "--size", "16385x16"])
    assert status == 2
    assert "size must be from 1x1 to 16384x16384, got '16385x16'" in capsys.readouterr().err
