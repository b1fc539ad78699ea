"""The Effects panel in the editor window: two effect files combined in the preview, a real click
on a checkbox switches one off (the image changes) and on again (a cache hit that compiles no GL
program, the same image), the up button reorders, a broken file shows its diagnostic. The graph
being edited is not changed."""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest

dpg = pytest.importorskip("dearpygui.dearpygui")


@pytest.fixture()
def effects(editor):
    from nodegraph.editor.preview import PreviewWorker

    old = editor.worker
    worker = PreviewWorker(size=editor.preview.size, render=True)
    editor.worker = editor.preview.worker = worker
    editor.step(2)               # the panel sees the new worker: an empty stack
    yield editor
    editor.effects.close()
    worker.stop()
    editor.worker = editor.preview.worker = old
    editor.step(2)


def _until(ed, cond, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ed.step()
        if cond():
            return True
        time.sleep(0.01)
    return False


def _answered(ed):
    assert _until(ed, lambda: not ed.effects.pending)
    ed.step(2)
    return ed.effects.view


def _image(ed, frames: int) -> np.ndarray:
    """The preview image after the latest change (``frames``: the preview's count before it)."""
    assert ed.wait_for_build() and _until(ed, lambda: ed.preview.frames > frames)
    ed.step(2)
    w, h = ed.preview.size
    return ed.preview.buffer.reshape(h, w, 4)[..., :3].copy()


def _checkbox_point(item):
    x, y = dpg.get_item_rect_min(item)
    _, h = dpg.get_item_rect_size(item)
    return (x + h / 2, y + h / 2)     # the box itself, left of the label


@pytest.mark.gui
@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")
def test_toggling_an_effect_in_the_stack_changes_the_preview_through_the_library_cache(effects, tmp_path):
    from nodegraph.examples import example_path
    from xinput import Driver, centre

    ed = effects
    panel = ed.effects
    n = ed.preview.frames
    assert ed.session.open_path(example_path("phong"), remember=False)
    graph = _image(ed, n)
    nodes = sorted(ed.doc.nodes)
    # View > Effects opens the panel
    view_menu = next(m for m in dpg.get_all_items()
                     if dpg.get_item_type(m) == "mvAppItemType::mvMenu" and dpg.get_item_label(m) == "View")
    entry = next(i for i in dpg.get_item_children(view_menu, 1) if dpg.get_item_label(i) == "Effects")
    dpg.get_item_callback(entry)()
    ed.step(2)
    assert panel.shown
    n = ed.preview.frames
    panel.add_example("combine_lighting")
    panel.add_example("combine_shadow")
    v = _answered(ed)
    assert [(e.effect_id, e.passes, e.enabled) for e in v.entries] == [
        ("combine_lighting", 1, True), ("combine_shadow", 2, True)]
    assert dpg.get_value(panel.summary) == "combined: 2 passes (3 passes for the 2 effects one after another)"
    assert "merged 'lit' (Spot lighting) + 'surface' (Spot shadow mapping)" in dpg.get_value(panel.log_text)
    assert dpg.get_value(panel.change_text).startswith("activate combine_shadow: cache miss")
    # the shadow effect's programs when it was added, then only the merged pass for the combination
    assert v.compiled[-3:] == ("shadow_pass", "surface", "lit+surface")
    combined = _image(ed, n)
    assert "effects stack: showing 'Spot lighting+Spot shadow mapping' (2 passes)" in ed.last_result.log
    assert np.abs(combined - graph).mean() > 0.01          # the preview shows the stack, not the graph

    d = Driver(ed)
    n = ed.preview.frames
    d.click(*_checkbox_point(panel.checkboxes["combine_shadow"]))
    v = _answered(ed)
    assert [e.enabled for e in v.entries] == [True, False]
    assert dpg.get_value(panel.checkboxes["combine_shadow"]) is False
    assert v.active_ids == ("combine_lighting",) and v.cache == "n/a" and v.compiled == ()
    assert dpg.get_value(panel.summary) == "combined: 1 pass (1 pass for the 1 effect one after another)"
    lit = _image(ed, n)
    # without the shadow effect the shadows go: the image only gets lighter
    lighter = lit.sum(-1) - combined.sum(-1)
    assert lighter.min() > -0.02 and (lighter > 0.1).mean() > 0.01

    n = ed.preview.frames
    d.click(*_checkbox_point(panel.checkboxes["combine_shadow"]))
    v = _answered(ed)
    assert v.entries[1].enabled and v.cache == "hit"
    assert dpg.get_value(panel.change_text).startswith("activate combine_shadow: cache hit")
    # the cached combination kept its programs: nothing is compiled
    assert v.compiled == () and dpg.get_value(panel.programs_text) == "GL programs compiled for it: none (all cached)"
    again = _image(ed, n)
    assert np.abs(again - combined).max() < 2 / 255

    # the up button on the second effect puts it first
    d.click(*centre(panel.buttons[("combine_shadow", "up")]))
    v = _answered(ed)
    assert [e.effect_id for e in v.entries] == ["combine_shadow", "combine_lighting"]
    assert v.active_ids == ("combine_shadow", "combine_lighting")
    assert dpg.get_item_label(panel.checkboxes["combine_shadow"]).startswith("1. combine_shadow.json")

    bad = tmp_path / "broken.json"
    bad.write_text('{"nodes": [', encoding="utf-8")
    panel.add_file(bad)
    v = _answered(ed)
    assert v.entries[-1].error.startswith("error: malformed JSON at line 1")
    texts = [dpg.get_value(t) for t in dpg.get_item_children(panel.list_group, 1)
             if dpg.get_item_type(t) == "mvAppItemType::mvText"]
    assert any(t.startswith("error: malformed JSON at line 1") for t in texts)
    assert v.active_ids == ("combine_shadow", "combine_lighting")

    from PIL import Image

    shot = tmp_path / "effects_panel.png"
    dpg.output_frame_buffer(str(shot))
    ed.step(3)
    with Image.open(shot) as im:     # the window as drawn, the panel included: not blank
        assert np.asarray(im.convert("L")).std() > 10

    d.click(*centre(panel.buttons[("broken", "remove")]))
    assert [e.effect_id for e in _answered(ed).entries] == ["combine_shadow", "combine_lighting"]

    # all off: the preview shows the graph again; the graph itself never changed
    n = ed.preview.frames
    for effect_id in ("combine_shadow", "combine_lighting"):
        panel.set_enabled(effect_id, False)
    assert not _answered(ed).on and dpg.get_value(panel.shows) == "the preview shows the graph"
    assert np.abs(_image(ed, n) - graph).max() < 2 / 255
    assert sorted(ed.doc.nodes) == nodes and not ed.actions.stack.dirty


@pytest.mark.gui
def test_a_lost_effect_is_shown_in_red_in_the_panel_and_listed_in_the_problems_tab(effects):
    from nodegraph.editor.problems import describe
    from nodegraph.editor.theme import TEXT_ERROR

    ed = effects
    panel = ed.effects
    panel.open()
    panel.add_example("cook_torrance")
    panel.add_example("oren_nayar")
    v = _answered(ed)
    assert v.on and len(v.lost) == 1
    text = dpg.get_value(panel.lost_text)
    assert text.startswith("lost: effect Cook-Torrance does not reach the screen: texture 'scene_color' of its "
                           "pass 'scene_pass' is replaced by pass 'scene_pass_2' of effect Oren-Nayar")
    assert tuple(dpg.get_item_configuration(panel.lost_text)["color"])[:3] == pytest.approx(
        [c / 255 for c in TEXT_ERROR[:3]], abs=0.01)
    assert dpg.get_value(panel.culled_text) == "culled (nothing on screen depends on them): scene_pass"
    # each effect's passes alone and in the combination: the lost one has none left
    counts = [dpg.get_value(panel.count_texts[i]) for i in ("cook_torrance", "oren_nayar")]
    assert counts == ["1 pass alone, 0 combined", "1 pass alone, 1 combined"]
    # the Problems tab lists it beside the graph's problems, and the log says it once
    rows = [describe(d) for d in ed.problems.diagnostics]
    assert any(r.startswith("effects stack: effect Cook-Torrance does not reach the screen") for r in rows)
    graph_errors = sum(d.severity == "error" for d in ed.diagnostics)     # the graph's own (an empty one here)
    assert dpg.get_value(ed.problems.summary).startswith(f"{graph_errors + 1} error")
    # the combination without the second lighting model loses nothing: the problem goes
    panel.set_enabled("oren_nayar", False)
    v = _answered(ed)
    assert v.lost == () and dpg.get_value(panel.lost_text) == ""
    assert not any(d.message.startswith("effects stack:") for d in ed.problems.diagnostics)
    # on again (a cache hit) it is back; all off, it goes
    panel.set_enabled("oren_nayar", True)
    assert _answered(ed).cache == "hit" and ed.stack_problems
    for effect_id in ("cook_torrance", "oren_nayar"):
        panel.set_enabled(effect_id, False)
    assert not _answered(ed).on and ed.stack_problems == [] and dpg.get_value(panel.lost_text) == ""
