"""The inspector edits the parameters of sampler state, data textures and the repeat node.

Each example is opened in the real editor window; the node is focused and
the inspector's own widget for each new parameter is driven through its
callback, as a user's edit is, and the document follows.
"""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


def _open(ed, name):
    from nodegraph.examples import example_path

    assert ed.session.open_path(example_path(name), remember=False)
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []


def _edit(ed, node_id, key, value):
    ed.focus_node(node_id)
    w = ed.inspector.widgets[key]
    dpg.get_item_callback(w)(w, value, None)
    ed.step(2)
    return ed.doc.nodes[node_id].params[key]


def test_the_shadow_maps_compare_wrap_and_border_colour_are_edited_in_the_inspector(editor):
    ed = editor
    _open(ed, "shadow_hw_pcf")
    ed.focus_node("shadow_map")
    ed.step(2)
    for key in ("compare", "wrap", "border_color", "min_filter", "anisotropy"):
        assert key in ed.inspector.widgets, key
    assert dpg.get_value(ed.inspector.widgets["compare"]) == "lequal"
    assert _edit(ed, "shadow_map", "compare", "gequal") == "gequal"
    assert _edit(ed, "shadow_map", "border_color", [0.0, 0.0, 0.0, 1.0]) == [0.0, 0.0, 0.0, 1.0]
    assert _edit(ed, "shadow_map", "anisotropy", 4.0) == 4.0


def test_a_data_textures_source_seed_and_distribution_are_edited_in_the_inspector(editor):
    ed = editor
    _open(ed, "ssao_data")
    assert _edit(ed, "rotation", "seed", 9) == 9
    assert _edit(ed, "rotation", "distribution", "uniform") == "uniform"
    assert _edit(ed, "kernel", "samples", 16) == 16
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []


def test_the_repeat_nodes_iterations_are_edited_in_the_inspector_and_a_bad_code_is_shown_on_it(editor):
    ed = editor
    _open(ed, "bloom_repeat")
    assert _edit(ed, "ping_pong", "iterations", 4) == 4
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []
    _edit(ed, "ping_pong", "code", "vec4 f(vec2 uv) { return vec4(uv, 0.0, 1.0); }")
    assert ed.wait_for_build()
    errors = [d for d in ed.diagnostics if d.severity == "error"]
    assert errors and any("sampler2D src" in d.message and d.node == "ping_pong" for d in errors), errors
