"""plan.json's cube entries: a cube texture's shape and faces, a cube pass's six face cameras.

Each face camera's view matrix must turn its face's direction into the view's
-z and its up vector into +y, from the pass camera's position, so an engine
drawing the six faces from the plan alone renders what the renderer does
(docs/plan_driver.py does, tests/nodegraph/test_plan.py compares the images).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nodegraph.compiler import compile_document
from nodegraph.fileformat import load
from nodegraph.plan import build_plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _plan(doc):
    result = compile_document(doc)
    return build_plan(result.effect, result.sources, directory=EXAMPLES).data


def test_a_rendered_cube_and_its_pass_are_recorded_with_six_face_cameras():
    doc = load(EXAMPLES / "shadow_point.json")
    plan = _plan(doc)
    tex = plan["textures"]["shadow_cube"]
    assert tex["shape"] == "cube" and tex["pixels"] == [256, 256]
    assert tex["cube"] == {"source": "render", "files": [], "faces": ["+x", "-x", "+y", "-y", "+z", "-z"],
                           "gl_target": "GL_TEXTURE_CUBE_MAP", "face_pixels": [256, 256]}
    shadow, surface = plan["passes"]
    assert surface["cube_faces"] is None
    faces = shadow["cube_faces"]
    assert [f["gl_face"] for f in faces] == [f"GL_TEXTURE_CUBE_MAP_{s}_{a}" for a in "XYZ"
                                             for s in ("POSITIVE", "NEGATIVE")]
    light = doc.nodes["light"].params["position"]
    for f in faces:
        view = np.array(f["view"])
        assert f["eye"] == light and f["fov_deg"] == 90.0 and f["aspect"] == 1.0
        assert np.allclose(view @ [*light, 1.0], [0, 0, 0, 1])             # the eye is the light
        assert np.allclose(view[:3, :3] @ f["forward"], [0, 0, -1])        # looking along the face's axis
        assert np.allclose(view[:3, :3] @ f["up"], [0, 1, 0])
        assert np.allclose(np.array(f["view_projection"]), np.array(f["projection_matrix"]) @ view)


def test_a_cube_of_six_images_lists_them_relative_to_the_plan():
    plan = _plan(load(EXAMPLES / "env_reflection.json"))
    tex = plan["textures"]["sky_cube"]
    assert tex["cube"]["source"] == "faces" and tex["image"] is None
    assert tex["cube"]["files"] == [f"assets/sky_{n}.png" for n in ("px", "nx", "py", "ny", "pz", "nz")]
    assert all(p["cube_faces"] is None for p in plan["passes"])
    assert plan["passes"][1]["inputs"][0]["shape"] == "cube"


def test_a_panorama_cube_names_its_one_file():
    doc = load(EXAMPLES / "env_reflection.json")
    doc.nodes["sky_cube"].params.pop("faces")
    doc.nodes["sky_cube"].params.update(source="equirect", path="assets/sky_equirect.png")
    plan = _plan(doc)
    assert plan["textures"]["sky_cube"]["cube"]["files"] == ["assets/sky_equirect.png"]
    assert plan["textures"]["sky_cube"]["pixels"] == [128, 128]
