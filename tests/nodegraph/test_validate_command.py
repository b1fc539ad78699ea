"""``passgraph validate``: what it checks with no OpenGL — any GLSL target, the files a graph names loaded
(images by Pillow, models by trimesh), and one diagnostic per node and message naming the passes it is in."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from codegen.targets import target_names
from nodegraph import cli, validation

ROOT = Path(__file__).resolve().parents[2]
SHADOW = ROOT / "examples" / "shadow_mapping.json"
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def _two_passes(code: str) -> dict:
    """Two 2D passes, 'first' and 'second', that both declare the function node 'f' (``code``) and call it."""
    return {
        "passgraph": 1,
        "name": "Two passes",
        "nodes": {
            "f": {"type": "function", "params": {"code": code}},
            "first": {"type": "pass2d"},
            "first_fn": {"type": "function", "params": {
                "code": "vec4 first_fn(vec2 uv) { return vec4(f(uv.x), uv.y, 0.0, 1.0); }",
                "defaults": {"uv": "texcoord"}}},
            "first_out": {"type": "output"},
            "mid": {"type": "texture"},
            "second": {"type": "pass2d"},
            "second_fn": {"type": "function", "params": {
                "code": "vec4 second_fn(vec2 uv) { return texture(mid, uv) * f(0.5); }",
                "defaults": {"uv": "texcoord"}}},
            "second_out": {"type": "output"},
            "final": {"type": "texture"},
            "screen": {"type": "screen"},
        },
        "links": [
            {"from": "f.result", "to": "first.functions"},
            {"from": "f.result", "to": "second.functions"},
            {"from": "first.outputs", "to": "first_out.pass"},
            {"from": "first_fn.result", "to": "first_out.value"},
            {"from": "first_out.target", "to": "mid.write"},
            {"from": "mid.read", "to": "second.textures"},
            {"from": "second.outputs", "to": "second_out.pass"},
            {"from": "second_fn.result", "to": "second_out.value"},
            {"from": "second_out.target", "to": "final.write"},
            {"from": "final.read", "to": "screen.image"},
        ],
    }


def _write(folder: Path, data: dict, name: str = "g.json") -> str:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    return str(path)


def _run(capsys, *argv):
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return status, out, err


def _errors(err: str) -> list[str]:
    return [line for line in err.splitlines() if ": error: " in line]


def _shadow_with_model(folder: Path, source: str, name: str = "g.json") -> str:
    """The shadow-mapping example in ``folder`` with one model, ``source``."""
    data = json.loads(SHADOW.read_text(encoding="utf-8"))
    (scene,) = [n for n in data["nodes"].values() if n["type"] == "scene"]
    scene["params"]["models"] = [{"source": source}]
    return _write(folder, data, name)


def _image_graph(folder: Path, image: str, name: str = "g.json") -> str:
    """A 2D pass showing the image file ``image`` (node 'pic')."""
    return _write(folder, {
        "passgraph": 1,
        "nodes": {"post": {"type": "pass2d"},
                  "out": {"type": "output", "params": {"code": "result = texture(pic, texcoord);"}},
                  "result": {"type": "texture"}, "screen": {"type": "screen"},
                  "pic": {"type": "image", "params": {"path": image}}},
        "links": [{"from": "post.outputs", "to": "out.pass"}, {"from": "out.target", "to": "result.write"},
                  {"from": "result.read", "to": "screen.image"}, {"from": "pic.read", "to": "post.textures"}],
    }, name)


# ---- --glsl TARGET ------------------------------------------------------------

def test_validate_glsl_checks_for_the_target_asked_for(tmp_path, capsys, glslang):
    # GLSL ES converts no int to float: what 330 accepts, 300es refuses
    path = _write(tmp_path, _two_passes("float f(float a)\n{\n    return a * 2;\n}"))
    status, out, _ = _run(capsys, "validate", path)
    assert status == 0 and out == f"{path}: ok (2 passes, GLSL compiled by glslangValidator)\n"
    status, out, err = _run(capsys, "validate", "--glsl", "300es", path)
    assert status == 1 and out == ""
    (line,) = _errors(err)
    assert line.startswith(f"{path}: node 'f' (function) line 3: error: ")
    assert "return a * 2;" in line and line.endswith(" (in passes first, second)")


@pytest.mark.parametrize("target", target_names())
def test_validate_glsl_passes_a_correct_graph_for_every_target(tmp_path, capsys, glslang, target):
    path = _write(tmp_path, _two_passes("float f(float a)\n{\n    return a * 2.0;\n}"))
    status, out, err = _run(capsys, "validate", "--glsl", target, path)
    assert (status, _errors(err)) == (0, [])
    assert out == f"{path}: ok (2 passes, GLSL compiled by glslangValidator)\n"


def test_validate_refuses_an_unknown_target_as_usage(tmp_path, capsys):
    path = _write(tmp_path, _two_passes("float f(float a) { return a; }"))
    status, _, err = _run(capsys, "validate", "--glsl", "110", path)
    assert status == 2 and "invalid choice: '110'" in err


# ---- one diagnostic per node and message ----------------------------------------

def test_an_error_in_a_function_two_passes_share_is_one_line_naming_both(tmp_path, capsys, glslang):
    path = _write(tmp_path, _two_passes("float f(float a)\n{\n    return a * 2.0 + x;\n}"))
    status, _, err = _run(capsys, "validate", path)
    assert status == 1
    assert _errors(err) == [(
        f"{path}: node 'f' (function) line 3: error: fragment shader, line 3 of its code: 'x' : undeclared "
        f"identifier in `return a * 2.0 + x;` (in passes first, second)")]


def test_an_error_in_one_pass_names_that_pass_and_keeps_its_shader_line(tmp_path, capsys, glslang):
    data = _two_passes("float f(float a) { return a; }")
    data["nodes"]["second_fn"]["params"]["code"] = "vec4 second_fn(vec2 uv) { return texture(mid, uv) * y; }"
    path = _write(tmp_path, data)
    status, _, err = _run(capsys, "validate", path)
    assert status == 1
    (line,) = _errors(err)
    assert line.startswith(f"{path}: node 'second_fn' (function) line 1: error: fragment shader line ")
    assert line.endswith(" (in pass second)")


def test_merging_keeps_problems_apart_that_differ_in_node_line_or_message():
    from codegen.diagnostics import Diagnostic

    a = Diagnostic("fragment shader line 20, line 3 of its code: 'x' : undeclared", node="f", line=3)
    moved = Diagnostic("fragment shader line 31, line 3 of its code: 'x' : undeclared", node="f", line=3)
    other = Diagnostic("fragment shader line 21, line 4 of its code: 'y' : undeclared", node="f", line=4)
    merged = validation.merge_passes([("p", [a, other]), ("q", [moved]), ("r", [a])])
    assert [d.message for d in merged] == [
        "fragment shader, line 3 of its code: 'x' : undeclared (in passes p, q, r)",
        "fragment shader line 21, line 4 of its code: 'y' : undeclared (in pass p)"]
    assert [(d.node, d.line) for d in merged] == [("f", 3), ("f", 4)]


# ---- model and image files loaded -----------------------------------------------

def test_validate_loads_a_good_model_and_image(tmp_path, capsys):
    (tmp_path / "tri.obj").write_text(TRIANGLE)
    Image.new("RGBA", (2, 2), (255, 0, 0, 255)).save(tmp_path / "pic.png")
    for path in (_shadow_with_model(tmp_path, "tri.obj", "m.json"), _image_graph(tmp_path, "pic.png", "i.json")):
        status, out, err = _run(capsys, "validate", "--no-glslang", path)
        assert (status, _errors(err)) == (0, []), err
        assert out.startswith(f"{path}: ok (")


def test_validate_refuses_a_corrupt_png_naming_the_node_and_the_file(tmp_path, capsys):
    good = tmp_path / "good.png"
    Image.new("RGB", (4, 4), (0, 128, 255)).save(good)
    (tmp_path / "pic.png").write_bytes(good.read_bytes()[:40] + b"\0" * 30)   # chunks cut and zeroed
    (tmp_path / "text.png").write_text("not an image")
    for name in ("pic.png", "text.png"):
        path = _image_graph(tmp_path, name, f"{name}.json")
        status, out, err = _run(capsys, "validate", "--no-glslang", path)
        assert status == 1 and out == ""
        (line,) = err.splitlines()
        shown = (tmp_path / name).resolve()
        assert line.startswith(f"{path}: node 'pic' (image): error: image path '{shown}' of node 'pic' "
                               f"cannot be read as an image: ")


def test_validate_refuses_a_broken_obj_naming_the_node_and_the_file(tmp_path, capsys):
    (tmp_path / "broken.obj").write_text("this is not\na model\n")
    path = _shadow_with_model(tmp_path, "broken.obj")
    status, out, err = _run(capsys, "validate", "--no-glslang", path)
    assert status == 1 and out == ""
    (line,) = err.splitlines()
    shown = (tmp_path / "broken.obj").resolve()
    assert line == (f"{path}: node 'scene' (scene): error: model 0 of node 'scene' cannot be loaded: "
                    f"model file '{shown}' holds no triangles")


def test_validating_models_and_images_imports_no_opengl(tmp_path):
    (tmp_path / "tri.obj").write_text(TRIANGLE)
    Image.new("RGBA", (2, 2)).save(tmp_path / "pic.png")
    graphs = [_shadow_with_model(tmp_path, "tri.obj", "m.json"), _image_graph(tmp_path, "pic.png", "i.json")]
    probe = (f"import sys\nfrom nodegraph import cli\nstatus = cli.main(['validate', '--no-glslang', *{graphs!r}])\n"
             f"print(status, sorted({{m.split('.')[0] for m in sys.modules}} & {{'moderngl', 'glcontext'}}))")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT, timeout=120,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "0 []", proc.stderr
