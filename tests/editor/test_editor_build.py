"""Building the graph from the editor: red nodes and problems for broken GLSL, the GLSL panel,
the live preview, and a screenshot that is not blank."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


@pytest.fixture()
def shadow(editor):
    ed = editor
    assert ed.session.open_path(ed_example("shadow_mapping"), remember=False)
    assert ed.wait_for_build()
    assert [d for d in ed.diagnostics if d.severity == "error"] == []
    return ed


def ed_example(name):
    from nodegraph.examples import example_path

    return example_path(name)


@pytest.fixture()
def rendering(editor):
    """The editor with a preview worker that renders (headless EGL on its own thread)."""
    from nodegraph.editor.preview import PreviewWorker

    old = editor.worker
    worker = PreviewWorker(size=editor.preview.size, render=True)
    editor.worker = editor.preview.worker = worker
    yield editor
    worker.stop()
    editor.worker = editor.preview.worker = old


def code_widget_edit(ed, node_id, code):
    ed.focus_node(node_id)
    w = ed.inspector.widgets["code"]
    dpg.get_item_callback(w)(w, code, None)


def is_red(ed, node_id):
    from nodegraph.editor.canvas import node_pins

    category = node_pins(ed.doc.nodes[node_id])[2]
    return dpg.get_item_theme(ed.canvas.node_items[node_id]) == ed.theme.node(category, "error")


def test_broken_function_signature_turns_the_node_red_and_fixing_it_clears_it(shadow):
    ed = shadow
    good = ed.doc.nodes["shadow_fn"].params["code"]
    code_widget_edit(ed, "shadow_fn", "float shadow( {\n    return 1.0;\n}")
    assert ed.wait_for_build()
    assert is_red(ed, "shadow_fn")
    messages = [d.message for d in ed.problems.diagnostics]
    assert any("no closing ')'" in m for m in messages)
    assert any("no closing ')'" in dpg.get_value(r) for r in ed.problems.rows)
    assert "no closing ')'" in " ".join(dpg.get_value(ed.canvas.error_items["shadow_fn"]).split())
    ed.problems.click(0)
    assert ed.inspector.node_id == "shadow_fn"
    code_widget_edit(ed, "shadow_fn", good)
    assert ed.wait_for_build()
    assert not is_red(ed, "shadow_fn")
    assert ed.problems.diagnostics == [] and "shadow_fn" not in ed.canvas.error_items


def test_glsl_panel_shows_each_pass_and_the_log(shadow):
    ed = shadow
    assert ed.glsl.sources.keys() == {"shadow_pass", "surface"}
    ed.glsl.select("surface")
    frag = dpg.get_value(ed.glsl.fragment)
    assert frag.startswith("#version 330 core") and "shadow()" in frag
    assert dpg.get_value(ed.glsl.vertex).startswith("#version 330 core")
    assert "generating GLSL ... OK (2 passes)" in dpg.get_value(ed.glsl.log)


@pytest.mark.gl
def test_broken_glsl_body_is_reported_by_the_driver_on_its_node_and_line(rendering):
    ed = rendering
    assert ed.session.open_path(ed_example("shadow_mapping"), remember=False)
    assert ed.wait_for_build(60)
    for _ in range(200):  # the first frame arrives after the build result
        ed.step()
        if ed.preview.frames:
            break
    assert ed.preview.frames >= 1
    img = ed.preview.buffer.reshape(ed.preview.size[1], ed.preview.size[0], 4)
    assert img[..., :3].std() > 0.05  # a lit scene, not a cleared target
    good = SHADOW.format(bias="0.0")
    code_widget_edit(ed, "shadow_fn", good)
    assert ed.wait_for_build(60)
    # line 3 of the node's own code is the broken one
    code_widget_edit(ed, "shadow_fn", good.replace("return", "return undefined_bias +", 1))
    assert ed.wait_for_build(60)
    assert is_red(ed, "shadow_fn")
    mine = ed.problems_for("shadow_fn")
    assert mine and mine[0].line == 3 and "undefined_bias" in mine[0].message
    assert "compiling fragment shader ... FAILED" in dpg.get_value(ed.glsl.log)
    code_widget_edit(ed, "shadow_fn", good)
    assert ed.wait_for_build(60)
    assert not is_red(ed, "shadow_fn") and ed.problems_for("shadow_fn") == []
    assert "building programs ... OK" in dpg.get_value(ed.glsl.log)
    # a real edit of the shadow bias: only the pass that calls shadow() is recompiled,
    # and the preview shows the change
    for _ in range(200):
        ed.step()
        if not ed.worker.busy:
            break
    ed.step(5)
    before = img.copy()
    frames = ed.preview.frames
    code_widget_edit(ed, "shadow_fn", SHADOW.format(bias="0.3"))
    assert ed.wait_for_build(60)
    assert "building programs ... OK (recompiled: surface)" in dpg.get_value(ed.glsl.log)
    for _ in range(200):
        ed.step()
        if ed.preview.frames > frames:
            break
    assert np.abs(img - before).max() > 0.1


SHADOW = """float shadow()
{{
    return (texture(shadow_map, lposition.xy).r < lposition.z - {bias}) ? 0.0 : 1.0;
}}"""


def test_screenshot_of_the_editor_is_not_blank(shadow, tmp_path):
    from PIL import Image

    ed = shadow
    path = tmp_path / "editor.png"
    dpg.output_frame_buffer(str(path))
    ed.step(3)
    img = np.asarray(Image.open(path).convert("RGB"), dtype=np.float32)
    assert img.shape[:2] == (900, 1400)
    assert img.std() > 20.0
    # node title bars in their category colours are on screen
    colours = {tuple(c) for c in img.reshape(-1, 3)[::97].astype(int)}
    assert len(colours) > 50


@pytest.mark.gl
def test_dragging_on_the_preview_orbits_the_camera(rendering):
    import shutil

    from xinput import Driver, centre

    if shutil.which("xdotool") is None:
        pytest.skip("xdotool is not installed")
    ed = rendering
    assert ed.session.open_path(ed_example("shadow_mapping"), remember=False)
    assert ed.wait_for_build(60)
    for _ in range(300):
        ed.step()
        if ed.preview.frames and not ed.worker.busy:
            break
    ed.step(20)
    before = ed.preview.buffer.copy()
    frames = ed.preview.frames
    x, y = centre(ed.preview.image)
    Driver(ed).drag((x, y), (x + 80, y + 10))
    for _ in range(300):
        ed.step()
        if ed.preview.frames > frames and not ed.worker.busy:
            break
    ed.step(10)
    assert ed.preview.frames > frames
    assert np.abs(ed.preview.buffer - before).max() > 0.2
    assert ed.worker.frame_ms is not None and f"frame {ed.worker.frame_ms:.1f} ms" in dpg.get_value(ed.preview.status)
