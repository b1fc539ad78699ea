"""The inspector edits the per-object parameters: a scene's models list and a pass's model subset.

Both are JSON parameters (a list, an object): the inspector shows them as
JSON text, checks the text before applying it, and the document follows;
a value the graph refuses shows on the node with its model's index.
"""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


def _open(ed, name):
    from nodegraph.examples import example_path

    assert ed.session.open_path(example_path(name), remember=False)
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []


def _edit_text(ed, node_id, key, text):
    ed.focus_node(node_id)
    ed.step(2)
    w = ed.inspector.widgets[key]
    dpg.get_item_callback(w)(w, text, None)
    ed.step(2)
    return ed.doc.nodes[node_id].params[key]


def test_the_models_list_shows_and_takes_every_per_model_key(editor):
    ed = editor
    _open(ed, "light_boxes")
    ed.focus_node("scene")
    ed.step(2)
    shown = json.loads(dpg.get_value(ed.inspector.widgets["models"]))
    assert shown == ed.doc.nodes["scene"].params["models"]
    assert shown[1]["uniforms"]["object_color"] == [1.0, 0.25, 0.2]
    shown[1].update({"uniforms": {"object_color": [1.0, 1.0, 1.0], "unlit": 1.0}, "cull": "none",
                     "flip_normals": True, "material": {"diffuse": [0.5, 0.5, 0.5]}, "tags": ["light_box", "white"]})
    models = _edit_text(ed, "scene", "models", json.dumps(shown, indent=2))
    assert models[1]["uniforms"]["object_color"] == [1.0, 1.0, 1.0]
    assert (models[1]["cull"], models[1]["flip_normals"], models[1]["tags"]) == ("none", True, ["light_box", "white"])
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []


def test_a_bad_model_uniform_typed_in_the_inspector_is_shown_on_the_scene_node(editor):
    ed = editor
    _open(ed, "light_boxes")
    models = json.loads(json.dumps(ed.doc.nodes["scene"].params["models"]))
    models[2]["uniforms"] = {"object_color": 0.5}
    _edit_text(ed, "scene", "models", json.dumps(models))
    assert ed.wait_for_build()
    errors = [d for d in ed.diagnostics if d.severity == "error"]
    assert any(d.node == "scene" and "models[2].uniforms.object_color does not fit uniform 'object_color' (vec3)"
               in d.message for d in errors), errors


def test_a_passes_model_subset_is_edited_as_json_and_an_unknown_tag_is_shown_on_the_pass(editor):
    ed = editor
    _open(ed, "emissive_only")
    ed.focus_node("emissive_pass")
    ed.step(2)
    assert json.loads(dpg.get_value(ed.inspector.widgets["models"])) == {"tags": ["emissive"]}
    assert _edit_text(ed, "emissive_pass", "models", '{"names": ["bulb_warm"]}') == {"names": ["bulb_warm"]}
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []
    _edit_text(ed, "emissive_pass", "models", '{"tags": ["glowing"]}')
    assert ed.wait_for_build()
    errors = [d for d in ed.diagnostics if d.severity == "error"]
    assert any(d.node == "emissive_pass" and "selects tag 'glowing'" in d.message for d in errors), errors
