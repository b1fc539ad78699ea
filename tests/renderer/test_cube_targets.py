"""Cube textures: rendered face by face through the face cameras, loaded from six images or a panorama.

A pass3d inside a large box writes each fragment's world position into a
float cube from a point off the box's centre; read back, every texel of
every face must hold a point that lies, seen from that point, in the very
direction GL's cube map layout gives the texel (``renderer.cube_images``),
so each face looks along its own axis the right way up. The sky the
examples load as six images and as one equirectangular image must give the
same faces, and what cannot be drawn into a cube is refused naming the pass.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from codegen.ir import Size, TextureSpec
from codegen.memory import texture_bytes
from nodegraph.compiler import compile_document
from nodegraph.fileformat import loads
from nodes.errors import GraphFormatError, PinTypeError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EYE = (0.7, 0.4, -0.3)
N = 16


def probe_graph(size: int = N) -> dict:
    """A pass3d at ``EYE`` inside a 10-unit box writing world positions into the cube ``probe``."""
    return {"passgraph": 1, "name": "cube probe", "settings": {"size": [8, 8]},
            "nodes": {"room": {"type": "scene", "params": {"models": [{"source": "builtin:cube",
                                                                       "scale": [10.0, 10.0, 10.0]}]}},
                      "eye": {"type": "camera", "params": {"mode": "static", "position": list(EYE),
                                                           "near": 0.05, "far": 50.0}},
                      "faces": {"type": "pass3d", "params": {"cull": "none", "attributes": ["position"]}},
                      "where": {"type": "output", "params": {"code": "probe = vec4(position, 1.0);"}},
                      "probe": {"type": "cube", "params": {"format": "rgba32f", "size": size, "filter": "nearest",
                                                           "keep": True}}},
            "links": [{"from": "room.scene", "to": "faces.scene"}, {"from": "eye.camera", "to": "faces.camera"},
                      {"from": "faces.outputs", "to": "where.pass"}, {"from": "where.target", "to": "probe.write"}]}


def _faces(ctx, graph: dict, name: str) -> list[np.ndarray]:
    from renderer.cube_targets import read_cube_face
    from renderer.effect_renderer import EffectRenderer

    r = EffectRenderer(ctx, compile_document(loads(json.dumps(graph))).effect, size=(8, 8), base_dir=EXAMPLES)
    try:
        r.build()
        r.frame(0.0)
        return [read_cube_face(r.texture(name), i) for i in range(6)]
    finally:
        r.release()


@pytest.mark.gl
def test_each_face_of_a_rendered_cube_looks_along_its_axis_texel_by_texel(ctx):
    from renderer.cube_images import face_directions

    faces = _faces(ctx, probe_graph(), "probe")
    axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    for i, face in enumerate(faces):
        assert face.shape == (N, N, 4)
        assert np.all(face[..., 3] == 1.0), f"face {i} has texels nothing was drawn in"
        seen = face[..., :3] - np.array(EYE)
        seen /= np.linalg.norm(seen, axis=-1, keepdims=True)
        # every texel shows the wall in its own direction (within a hundredth of a degree)
        assert np.min((seen * face_directions(i, N)).sum(axis=-1)) > 0.99999, f"face {i} looks the wrong way"
        # the centre of face i lies on the box's wall along axis i, 5 units from the origin
        centre = face[N // 2 - 1:N // 2 + 1, N // 2 - 1:N // 2 + 1, :3].mean(axis=(0, 1))
        assert np.dot(centre, axes[i]) == pytest.approx(5.0, abs=1e-3)


@pytest.mark.gl
def test_the_sky_from_six_images_equals_the_sky_from_one_panorama(ctx):
    from renderer.cube_targets import cube_faces

    files = tuple(str(EXAMPLES / "assets" / f"sky_{n}.png") for n in ("px", "nx", "py", "ny", "pz", "nz"))
    six = cube_faces(TextureSpec("a", size=Size(64, 64), shape="cube", faces=files))
    panorama = str(EXAMPLES / "assets" / "sky_equirect.png")
    pano = cube_faces(TextureSpec("b", size=Size(64, 64), shape="cube", image=panorama))
    for i, (a, b) in enumerate(zip(six, pano)):
        assert a.shape == b.shape == (64, 64, 4)
        diff = np.abs(a.astype(int) - b.astype(int))[..., :3]
        # the panorama is coarser (256 x 128 for the whole sphere): edges of the discs and checks blur
        assert np.median(diff) <= 3, f"face {i}"
        assert (diff.max(axis=-1) > 40).mean() < 0.05, f"face {i}"


def test_a_cube_takes_six_faces_and_its_drawn_face_in_memory():
    spec = TextureSpec("c", format="r32f", size=Size(64, 64), shape="cube")
    assert texture_bytes(spec, (64, 64)) == 7 * 64 * 64 * 4


def test_a_2d_pass_cannot_write_a_cube():
    g = {"passgraph": 1, "nodes": {"p": {"type": "pass2d"},
                                   "o": {"type": "output", "params": {"code": "c = vec4(1.0);"}},
                                   "c": {"type": "cube", "params": {"keep": True}}},
         "links": [{"from": "p.outputs", "to": "o.pass"}, {"from": "o.target", "to": "c.write"}]}
    with pytest.raises(GraphFormatError, match="pass 'p' writes cube texture 'c': .* only a pass3d"):
        compile_document(loads(json.dumps(g)))


def test_a_cube_pass_with_a_depth_target_is_refused():
    g = probe_graph()
    g["nodes"]["d"] = {"type": "texture", "params": {"kind": "depth", "format": "depth24", "size": [N, N]}}
    g["links"].append({"from": "faces.depth", "to": "d.write"})
    with pytest.raises(GraphFormatError, match="private buffer"):
        compile_document(loads(json.dumps(g)))


def test_a_loaded_cube_cannot_be_written():
    g = probe_graph()
    g["nodes"]["probe"]["params"] = {"source": "equirect", "path": "assets/sky_equirect.png", "keep": True}
    doc = loads(json.dumps(g))
    doc.path = EXAMPLES / "probe.json"
    with pytest.raises(GraphFormatError, match="loaded from images: no pass may write it"):
        compile_document(doc)


def test_a_sampler_parameter_takes_only_the_texture_of_its_shape():
    g = probe_graph()
    g["nodes"]["flat"] = {"type": "texture", "params": {"size": [N, N]}}
    g["nodes"]["show"] = {"type": "pass2d"}
    look = "vec4 look(sampler2D t) { return texture(t, vec2(0.5)); }"
    g["nodes"]["look"] = {"type": "function", "params": {"code": look}}
    g["nodes"]["o2"] = {"type": "output"}
    g["nodes"]["screen"] = {"type": "screen"}
    g["links"] += [{"from": "probe.read", "to": "look.t"}, {"from": "look.result", "to": "o2.value"},
                   {"from": "show.outputs", "to": "o2.pass"}, {"from": "o2.target", "to": "flat.write"},
                   {"from": "flat.read", "to": "screen.image"}]
    with pytest.raises(PinTypeError, match="expects sampler2D, got texture 'probe', which is read as samplerCube"):
        compile_document(loads(json.dumps(g)))


@pytest.mark.parametrize("params, message", [
    ({"source": "faces", "faces": ["a.png"]}, "six image paths"),
    ({"source": "equirect"}, "needs path"),
    ({"source": "render", "path": "x.png"}, "path is read only with source 'equirect'"),
    ({"source": "faces", "faces": ["a.png"] * 6, "format": "r32f"}, "8-bit images"),
])
def test_bad_cube_parameters_are_named(params, message):
    from nodes.cube import Cube

    problems = Cube.check({**Cube.defaults(), **params})
    assert any(message in p for p in problems), problems


def test_validate_names_a_missing_face_image(tmp_path):
    from nodegraph.validation import file_problems

    g = probe_graph()
    faces = [f"sky_{n}.png" for n in ("px", "nx", "py", "ny", "pz", "nz")]
    g["nodes"]["env"] = {"type": "cube", "params": {"source": "faces", "faces": faces, "size": 8, "keep": True}}
    for name in faces[:5]:
        (tmp_path / name).write_bytes((EXAMPLES / "assets" / name).read_bytes())
    doc = loads(json.dumps(g))
    doc.path = tmp_path / "g.json"
    problems = [d.message for d in file_problems(compile_document(doc).effect)]
    assert len(problems) == 1 and problems[0].startswith("face -z path ") and "'env'" in problems[0], problems


def test_the_screen_cannot_show_a_cube():
    g = probe_graph()
    g["nodes"]["screen"] = {"type": "screen"}
    g["links"].append({"from": "probe.read", "to": "screen.image"})
    with pytest.raises(GraphFormatError, match="the screen shows cube texture 'probe'"):
        compile_document(loads(json.dumps(g)))


@pytest.mark.gl
def test_reading_a_cube_as_an_image_is_refused_with_the_way_to_read_a_face(ctx):
    from renderer.effect_renderer import EffectRenderer
    from renderer.errors import RenderError

    r = EffectRenderer(ctx, compile_document(loads(json.dumps(probe_graph()))).effect, size=(8, 8))
    try:
        r.build()
        r.frame(0.0)
        with pytest.raises(RenderError, match="is a cube texture: read one face"):
            r.read("probe")
    finally:
        r.release()
