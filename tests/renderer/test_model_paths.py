"""The files a model names (MTL libraries and texture maps, glTF buffers and images, a PLY's texture) are
read through the model's path policy: one outside the root is refused with a message naming the model and the
name, and read when the policy allows it."""

from __future__ import annotations

import base64
import json
import os

import numpy as np
import pytest
from PIL import Image

from codegen.errors import RenderError
from codegen.ir import ModelSpec, SceneSpec
from codegen.paths import PathPolicy, shown
from renderer.model_files import load_model_file, mtl_map_file
from renderer.scene import load_scene

OBJ = """\
mtllib {mtllib}
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
vt 1 0
vt 0 1
usemtl m
f 1/1 2/2 3/3
"""

OUTSIDE_RGB = (10, 200, 30)

# MTL statement -> the texture kind it gives a material
MAPS = {"map_Kd": "diffuse", "map_Ks": "specular", "map_Ka": "ambient", "map_Ke": "emissive",
        "map_Ns": "shininess", "map_d": "alpha", "bump": "normal", "norm": "normal", "disp": "height"}


@pytest.fixture()
def folders(tmp_path):
    """(graph folder, the folder above it holding 'outside.png')."""
    graph = tmp_path / "graph"
    graph.mkdir()
    Image.new("RGB", (2, 2), OUTSIDE_RGB).save(tmp_path / "outside.png")
    Image.new("RGB", (2, 2), (90, 90, 90)).save(graph / "inside.png")
    return graph, tmp_path


def _obj(graph, mtl_text, mtllib="quad.mtl"):
    (graph / "quad.obj").write_text(OBJ.format(mtllib=mtllib))
    (graph / "quad.mtl").write_text(f"newmtl m\nKd 1 1 1\n{mtl_text}\n")
    return graph / "quad.obj"


def _strict(graph):
    return PathPolicy.for_graph(graph, allow_outside=False)


def _refusal(graph, name, how="leaves the graph's folder"):
    return (f"model 'quad.obj' refers to '{name}', which {how} ({graph.resolve()})")


@pytest.mark.parametrize("statement", sorted(MAPS))
@pytest.mark.parametrize("options", ["", "-bm 0.5 ", "-s 1 1 1 -o 0.5 "])
def test_an_mtl_map_outside_the_graph_folder_is_refused(folders, statement, options):
    graph, _ = folders
    model = _obj(graph, f"{statement} {options}../outside.png")
    with pytest.raises(RenderError) as info:
        load_model_file(model, _strict(graph))
    assert info.value.message == (f"{_refusal(graph, '../outside.png')}; keep it inside, "
                                  f"or set settings 'allow_outside_paths' to true")


@pytest.mark.parametrize("statement", sorted(MAPS))
def test_the_same_maps_are_read_when_outside_paths_are_allowed(folders, statement):
    graph, _ = folders
    model = _obj(graph, f"{statement} -bm 0.5 ../outside.png")
    (mesh,) = load_model_file(model, PathPolicy.for_graph(graph, allow_outside=True))
    (layer,) = mesh.material.textures[MAPS[statement]]
    assert layer.load()[0, 0, :3] * 255 == pytest.approx(OUTSIDE_RGB, abs=0.5)


def test_an_absolute_map_path_outside_is_refused(folders):
    graph, above = folders
    name = str((above / "outside.png").resolve())
    with pytest.raises(RenderError) as info:
        load_model_file(_obj(graph, f"map_Ks {name}"), _strict(graph))
    assert info.value.message.startswith(_refusal(graph, name))


@pytest.mark.parametrize("statement", ["map_Kd", "norm"])
def test_a_link_inside_the_folder_that_points_outside_is_refused(folders, statement):
    graph, above = folders
    os.symlink(above / "outside.png", graph / "innocent.png")
    with pytest.raises(RenderError) as info:
        load_model_file(_obj(graph, f"{statement} innocent.png"), _strict(graph))
    assert info.value.message.startswith(
        f"{_refusal(graph, 'innocent.png')} through a symbolic link (to {(above / 'outside.png').resolve()})")


def test_an_mtl_library_outside_is_refused(folders):
    graph, above = folders
    (above / "shared.mtl").write_text("newmtl m\nKd 1 0 0\n")
    with pytest.raises(RenderError) as info:
        load_model_file(_obj(graph, "", mtllib="../shared.mtl"), _strict(graph))
    assert info.value.message.startswith(_refusal(graph, "../shared.mtl"))


def test_maps_inside_are_read_past_their_options(folders):
    graph, _ = folders
    model = _obj(graph, "map_Kd -blendu off -mm 0 1 inside.png\nbump -bm 0.5 inside.png")
    (mesh,) = load_model_file(model, _strict(graph))
    assert set(mesh.material.textures) == {"diffuse", "normal"}
    assert mesh.material.textures["normal"][0].path == str((graph / "inside.png").resolve())


def test_a_missing_map_inside_is_skipped_as_before(folders):
    graph, _ = folders
    (mesh,) = load_model_file(_obj(graph, "map_Kd ghost.png\nmap_Ks ghost.png"), _strict(graph))
    assert mesh.material.textures == {}


@pytest.mark.parametrize(("name", "how"), [
    ("a\0b.png", "holds a NUL character (no file name can)"),
    ("http://example.com/x.png", "is a URL ('http://'); name a file by its path"),
])
def test_a_map_that_can_be_no_file_is_refused_even_when_outside_paths_are_allowed(folders, name, how):
    graph, _ = folders
    with pytest.raises(RenderError) as info:
        load_model_file(_obj(graph, f"map_Ka {name}"), PathPolicy.for_graph(graph, allow_outside=True))
    # no root to name the model from: its whole path; a NUL shown as an escape, on one line
    assert info.value.message == f"model '{graph.resolve() / 'quad.obj'}' refers to '{shown(name)}', which {how}"


# ---- glTF -----------------------------------------------------------------------------------------

_POSITIONS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
_UVS = np.array([[0, 0], [1, 0], [0, 1]], np.float32)
_BLOB = _POSITIONS.tobytes() + _UVS.tobytes() + np.array([0, 1, 2], np.uint16).tobytes() + b"\0\0"


def _gltf(folder, buffer_uri, image_uri=None):
    tree = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2}]}],
        "buffers": [{"uri": buffer_uri, "byteLength": len(_BLOB)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 24},
                        {"buffer": 0, "byteOffset": 60, "byteLength": 6}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
                      {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    }
    if image_uri is not None:
        tree["images"] = [{"uri": image_uri}]
        tree["textures"] = [{"source": 0}]
        tree["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        tree["meshes"][0]["primitives"][0]["material"] = 0
    (folder / "tri.gltf").write_text(json.dumps(tree))
    return folder / "tri.gltf"


def test_a_gltf_buffer_outside_is_refused(folders):
    graph, above = folders
    (above / "x.bin").write_bytes(_BLOB)
    with pytest.raises(RenderError) as info:
        load_model_file(_gltf(graph, "../x.bin"), _strict(graph))
    assert info.value.message.startswith(
        f"model 'tri.gltf' refers to '../x.bin', which leaves the graph's folder ({graph.resolve()})")


def test_a_gltf_image_outside_is_refused(folders):
    graph, _ = folders
    (graph / "tri.bin").write_bytes(_BLOB)
    with pytest.raises(RenderError) as info:
        load_model_file(_gltf(graph, "tri.bin", "../outside.png"), _strict(graph))
    assert info.value.message.startswith("model 'tri.gltf' refers to '../outside.png', which leaves the graph's")


def test_gltf_files_outside_are_read_when_allowed_and_data_uris_need_no_file(folders):
    graph, above = folders
    (above / "x.bin").write_bytes(_BLOB)
    (mesh,) = load_model_file(_gltf(graph, "../x.bin", "../outside.png"), PathPolicy.for_graph(graph, True))
    assert mesh.positions.shape == (3, 3)
    assert mesh.material.textures["diffuse"][0].load()[0, 0, :3] * 255 == pytest.approx(OUTSIDE_RGB, abs=0.5)
    data = "data:application/octet-stream;base64," + base64.b64encode(_BLOB).decode()
    (mesh,) = load_model_file(_gltf(graph, data), _strict(graph))
    assert mesh.indices.shape == (1, 3)


def test_a_ply_texture_outside_is_refused(folders):
    graph, _ = folders
    (graph / "tri.ply").write_text(
        "ply\nformat ascii 1.0\ncomment TextureFile ../outside.png\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nproperty float s\nproperty float t\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n")
    with pytest.raises(RenderError, match="model 'tri.ply' refers to '../outside.png', which leaves"):
        load_model_file(graph / "tri.ply", _strict(graph))


# ---- the model file itself, and the scene a graph gives --------------------------------------------

def test_the_model_file_itself_is_checked(folders):
    graph, above = folders
    (above / "quad.obj").write_text(OBJ.format(mtllib="none.mtl"))
    with pytest.raises(RenderError, match=r"^model file '\.\./quad\.obj' leaves the graph's folder"):
        load_model_file("../quad.obj", _strict(graph), folder=graph)
    (graph / "models").mkdir()
    with pytest.raises(RenderError, match=r"^model file '.*models' is a folder, not a file$"):
        load_model_file(graph / "models", _strict(graph))


def test_a_scene_reads_each_model_through_the_models_own_policy(folders):
    graph, _ = folders
    model = _obj(graph, "map_Kd ../outside.png")
    strict = SceneSpec("s", models=(ModelSpec(str(model), paths=_strict(graph)),))
    with pytest.raises(RenderError, match="refers to '../outside.png'"):
        load_scene(strict)
    allowed = SceneSpec("s", models=(ModelSpec(str(model), paths=PathPolicy.for_graph(graph, True)),))
    (item,) = load_scene(allowed).meshes
    assert set(item.mesh.material.textures) == {"diffuse"}


@pytest.mark.parametrize(("arguments", "file"), [
    ("brick.png", "brick.png"),
    ("-bm 0.5 maps/bump.png", "maps/bump.png"),
    ("-s 2 2 -o 0.5 -clamp on brick.png", "brick.png"),
    ("-o 1 brick.png", "brick.png"),
    ("-mm 0 1 -imfchan l height.png", "height.png"),
    ("brick wall.png", "brick wall.png"),
    ("-bm 0.5", ""),
])
def test_mtl_map_file_skips_the_options_of_a_texture_statement(arguments, file):
    assert mtl_map_file(arguments) == file
