"""A graph's paths from file to render: the graph's policy travels with its models, ``render --scene FILE``
allows that one file, and ``validate`` refuses names that can be no file, one line each, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

import renderer
from nodegraph import cli
from nodegraph.compiler import compile_file
from nodes.errors import GraphFormatError
from renderer.errors import RenderError
from renderer.scene import load_scene

ROOT = Path(__file__).resolve().parents[2]
SHADOW = ROOT / "examples" / "shadow_mapping.json"

OBJ = "mtllib {mtl}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n"


def _model(folder: Path, texture: str, name: str = "tri") -> Path:
    """An OBJ with an MTL whose map_Kd is ``texture``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.obj").write_text(OBJ.format(mtl=f"{name}.mtl"))
    (folder / f"{name}.mtl").write_text(f"newmtl m\nKd 1 1 1\nmap_Kd {texture}\n")
    return folder / f"{name}.obj"


def _shadow_graph(folder: Path, source: str, **settings) -> Path:
    """The shadow-mapping example in ``folder`` with one model, ``source``."""
    data = json.loads(SHADOW.read_text(encoding="utf-8"))
    (scene,) = [n for n in data["nodes"].values() if n["type"] == "scene"]
    scene["params"]["models"] = [{"source": source}]
    data["settings"].update(settings)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "g.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def _image_graph(folder: Path, image: str) -> Path:
    """A 2D pass showing the image file ``image`` (node 'pic')."""
    data = {
        "passgraph": 1,
        "nodes": {"post": {"type": "pass2d"},
                  "out": {"type": "output", "params": {"code": "result = texture(pic, texcoord);"}},
                  "result": {"type": "texture"}, "screen": {"type": "screen"},
                  "pic": {"type": "image", "params": {"path": image}}},
        "links": [{"from": "post.outputs", "to": "out.pass"}, {"from": "out.target", "to": "result.write"},
                  {"from": "result.read", "to": "screen.image"}, {"from": "pic.read", "to": "post.textures"}],
    }
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "g.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def _png(path: Path, rgb=(200, 40, 40)) -> Path:
    Image.new("RGB", (2, 2), rgb).save(path)
    return path


def _run(capsys, *argv):
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return status, out, err


# ---- the graph's policy reaches the files its models name ------------------------------------------

def test_a_model_inside_the_graph_folder_may_not_name_a_texture_outside_it(tmp_path):
    _png(tmp_path / "secret.png")
    _model(tmp_path / "graph" / "models", "../../secret.png", "bunny")
    effect = compile_file(_shadow_graph(tmp_path / "graph", "models/bunny.obj")).effect
    (model,) = effect.scenes["scene"].models
    assert model.paths.root == str((tmp_path / "graph").resolve())
    with pytest.raises(RenderError) as info:
        load_scene(effect.scenes["scene"])
    assert info.value.message == (
        f"model 'models/bunny.obj' refers to '../../secret.png', which leaves the graph's folder "
        f"({(tmp_path / 'graph').resolve()}); keep it inside, or set settings 'allow_outside_paths' to true")


def test_allow_outside_paths_lets_the_model_name_it(tmp_path):
    _png(tmp_path / "secret.png")
    _model(tmp_path / "graph" / "models", "../../secret.png", "bunny")
    graph = _shadow_graph(tmp_path / "graph", "models/bunny.obj", allow_outside_paths=True)
    effect = compile_file(graph).effect
    assert effect.scenes["scene"].models[0].paths.root is None
    (item,) = load_scene(effect.scenes["scene"]).meshes
    assert set(item.mesh.material.textures) == {"diffuse"}


def test_built_in_models_carry_no_folder(tmp_path):
    effect = compile_file(_shadow_graph(tmp_path, "builtin:default")).effect
    assert effect.scenes["scene"].models[0].paths.root is None


@pytest.mark.parametrize("source", ["builtin:../..", "builtin:teapot", "http://example.com/bunny.obj"])
def test_sources_that_name_nothing_readable_are_refused_when_compiling(tmp_path, source):
    with pytest.raises(GraphFormatError) as info:
        compile_file(_shadow_graph(tmp_path, source))
    (d,) = info.value.diagnostics
    assert (d.node, d.node_type) == ("scene", "scene")
    assert d.message.startswith(f"model 0 source '{source}' of node 'scene' is ")


# ---- render --scene FILE ------------------------------------------------------------------------

@pytest.fixture()
def fake_render(monkeypatch):
    calls = []

    def render_png(effect, path, **kwargs):
        calls.append(effect)
        Path(path).write_bytes(b"\x89PNG stand-in")
        return {}

    monkeypatch.setattr(renderer, "render_png", render_png, raising=False)
    return calls


def test_render_scene_allows_that_file_and_its_own_folder_only(fake_render, tmp_path, capsys):
    model = _model(tmp_path / "elsewhere", "tex.png")
    graph = _shadow_graph(tmp_path / "graph", "builtin:default")
    status, _, err = _run(capsys, "render", graph, "-o", tmp_path / "x.png", "--scene", model)
    assert (status, err) == (0, "")
    (effect,) = fake_render
    ground, shown = effect.scenes["scene"].models  # the model on the built-in ground
    assert ground.source == "builtin:plane"
    assert shown.source == str(model.resolve())
    assert shown.paths.root == str(model.parent.resolve())
    assert all(p.scene.models == (ground, shown) for p in effect.passes if p.scene is not None)
    # the files the model names: its own folder, not the graph's, and not above it
    _png(tmp_path / "elsewhere" / "tex.png")
    assert len(load_scene(effect.scenes["scene"]).meshes) == 2
    (tmp_path / "elsewhere" / "tri.mtl").write_text("newmtl m\nmap_Kd ../graph/g.png\n")
    with pytest.raises(RenderError, match=r"refers to '\.\./graph/g\.png', which leaves the folder of the "
                                          r"--scene model \(.*elsewhere\); keep the files it names in that folder"):
        load_scene(effect.scenes["scene"])


def test_render_scene_does_not_let_the_graph_images_out(fake_render, tmp_path, capsys):
    _png(tmp_path / "outside.png")
    model = _model(tmp_path / "elsewhere", "tex.png")
    graph = _image_graph(tmp_path / "graph", "../outside.png")
    status, _, err = _run(capsys, "render", graph, "-o", tmp_path / "x.png", "--scene", model)
    assert status == 1
    assert err == (f"{graph}: node 'pic' (image): error: image path '../outside.png' of node 'pic' leaves the "
                   f"graph's folder ({graph.parent.resolve()}); keep it inside, or set settings "
                   f"'allow_outside_paths' to true\n")
    assert fake_render == []


def test_render_scene_ignores_the_models_it_replaces(fake_render, tmp_path, capsys):
    model = _model(tmp_path / "elsewhere", "tex.png")
    graph = _shadow_graph(tmp_path / "graph", "../not/allowed.obj")
    status, _, err = _run(capsys, "render", graph, "-o", tmp_path / "x.png", "--scene", model)
    assert (status, err) == (0, "")


@pytest.mark.gl
def test_render_scene_outside_the_graph_folder_renders_for_real(tmp_path):
    model = _model(tmp_path / "elsewhere", "tex.png")
    _png(tmp_path / "elsewhere" / "tex.png", (250, 250, 250))
    graph = _shadow_graph(tmp_path / "graph", "builtin:default")
    png = tmp_path / "shot.png"
    command = [sys.executable, "-m", "nodegraph.cli", "render", str(graph), "-o", str(png), "--size", "32x24",
               "--scene", str(model)]
    proc = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with Image.open(png) as im:
        assert im.size == (32, 24)
    # the model naming a file above its folder is refused by the renderer, naming node, model and name
    (tmp_path / "elsewhere" / "tri.mtl").write_text("newmtl m\nmap_Kd ../secret.png\n")
    _png(tmp_path / "secret.png")
    proc = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 1
    assert proc.stderr == (f"{graph}: node 'scene' (scene): error: scene node 'scene': model 'tri.obj' refers to "
                           f"'../secret.png', which leaves the folder of the --scene model "
                           f"({model.parent.resolve()}); keep the files it names in that folder\n")


# ---- validate: one line per refused name, naming the node ------------------------------------------

def _one_line(capsys, graph, node, node_type):
    status, out, err = _run(capsys, "validate", "--no-glslang", graph)
    assert (status, out) == (1, "")
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), err
    assert lines[0].startswith(f"{graph}: node '{node}' ({node_type}): error: ")
    return lines[0].split(": error: ", 1)[1]


@pytest.mark.parametrize(("source", "ending"), [
    ("a\0b.obj", "holds a NUL character (no file name can)"),
    ("http://example.com/bunny.obj", "is a URL ('http://'); name a file by its path"),
    ("https://example.com/bunny.obj", "is a URL ('https://'); name a file by its path"),
    ("file:///etc/passwd", "is a URL ('file://'); name a file by its path"),
    ("builtin:../..", "is not a built-in model; expected one of builtin:default, builtin:plane, builtin:cube, "
                      "builtin:sphere, builtin:torus, builtin:cylinder, builtin:cone, builtin:capsule"),
])
def test_validate_refuses_model_sources_that_name_no_file(tmp_path, capsys, source, ending):
    message = _one_line(capsys, _shadow_graph(tmp_path, source), "scene", "scene")
    assert message.startswith("model 0 source '")
    assert message.endswith(f" of node 'scene' {ending}")
    assert "\0" not in message


@pytest.mark.parametrize(("make", "ending"), [
    (lambda folder: (folder / "models").mkdir(parents=True), "is a folder, not a file"),
    (lambda folder: None, "does not exist"),
])
def test_validate_refuses_a_model_source_that_is_a_folder_or_missing(tmp_path, capsys, make, ending):
    make(tmp_path)
    message = _one_line(capsys, _shadow_graph(tmp_path, "models"), "scene", "scene")
    assert message == f"model 0 source '{(tmp_path / 'models').resolve()}' of node 'scene' {ending}"


@pytest.mark.parametrize(("image", "ending"), [
    ("a\0b.png", "holds a NUL character (no file name can)"),
    ("http://example.com/a.png", "is a URL ('http://'); name a file by its path"),
    ("maps", "is a folder, not a file"),
    ("ghost.png", "does not exist"),
    ("../outside.png", "leaves the graph's folder"),
])
def test_validate_refuses_image_paths_that_name_no_readable_file(tmp_path, capsys, image, ending):
    graph = _image_graph(tmp_path / "graph", image)
    (graph.parent / "maps").mkdir()
    _png(tmp_path / "outside.png")
    message = _one_line(capsys, graph, "pic", "image")
    assert message.startswith("image path '")
    assert f" of node 'pic' {ending}" in message


def test_validate_accepts_the_files_that_are_there(tmp_path, capsys):
    _png(tmp_path / "wood.png")
    _model(tmp_path / "models", "../wood.png")
    images = tmp_path / "images"
    images.mkdir()
    _png(images / "wood.png")
    for graph in (_shadow_graph(tmp_path, "models/tri.obj"), _image_graph(images, "wood.png")):
        status, out, err = _run(capsys, "validate", "--no-glslang", graph)
        assert (status, err) == (0, "")
        assert out.startswith(f"{graph}: ok")
