"""The frame inspector: click a texture or pass node (real input) to see its contents right after
its pass, step through the passes, read the texel under the mouse, and see pass order and GPU
time on the pass nodes and in the table. The views' pixel maths are checked without a window."""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest

from renderer.capture import Capture, linear_depth
from renderer.camera import perspective

dpg = pytest.importorskip("dearpygui.dearpygui")


# ---- the views, without a window ---------------------------------------------------
def _colour(values, fmt="rgba16f"):
    data = np.broadcast_to(np.float32(values), (4, 6, len(values))).copy()
    return Capture(0, "p", "t", fmt, False, data)


def test_colour_views_show_channels_and_exposure_scales_hdr_colour():
    from nodegraph.editor.texel_view import display_image, texel_text, views_for

    cap = _colour((0.25, 2.0, 0.5, 0.75))
    assert views_for(cap) == ("colour", "red", "green", "blue", "alpha") and cap.hdr
    img = display_image(cap, "colour")
    assert img.shape == (4, 6, 4) and np.allclose(img[0, 0], (0.25, 1.0, 0.5, 1.0))   # clamped, opaque
    assert np.allclose(display_image(cap, "colour", exposure=-1.0)[0, 0], (0.125, 1.0, 0.25, 1.0))
    assert np.allclose(display_image(cap, "green", exposure=-2.0)[0, 0], (0.5, 0.5, 0.5, 1.0))
    assert np.allclose(display_image(cap, "alpha")[0, 0], (0.75, 0.75, 0.75, 1.0))
    assert display_image(cap, "colour", size=(3, 2)).shape == (2, 3, 4)
    assert texel_text(cap, 0.0, 0.0) == "texel (0, 3) of 6x4: R 0.25 G 2 B 0.5 A 0.75"


def test_linear_depth_view_stretches_the_drawn_range_and_leaves_the_far_plane_white():
    from nodegraph.editor.texel_view import display_image, texel_text, views_for

    p = perspective(60.0, 1.0, 1.0, 31.0)
    # distances 5 and 20 written as window depth, and the far plane (nothing drawn)
    want = np.array([5.0, 20.0])
    z_ndc = (31.0 + 1.0 - 2.0 * 1.0 * 31.0 / want) / (31.0 - 1.0)
    d = np.array([(z_ndc[0] + 1) / 2, (z_ndc[1] + 1) / 2, 1.0], np.float32).reshape(1, 3, 1)
    cap = Capture(0, "shadow_pass", "shadow_map", "depth32f", True, d, p)
    assert views_for(cap) == ("depth (linear)", "depth (raw)")
    assert np.allclose(linear_depth(d[0, :2, 0], p), want, rtol=1e-4)
    grey = display_image(cap, "depth (linear)")[0, :, 0]
    assert np.allclose(grey, [0.0, 1.0, 1.0], atol=1e-5)
    assert np.allclose(display_image(cap, "depth (raw)")[0, :, 0], d[0, :, 0])
    assert texel_text(cap, 0.5, 0.5).endswith("distance 20")


# ---- the window ------------------------------------------------------------------------------
@pytest.fixture()
def rendering(editor):
    from nodegraph.editor.preview import PreviewWorker

    old = editor.worker
    worker = PreviewWorker(size=editor.preview.size, render=True)
    editor.worker = editor.preview.worker = worker
    yield editor
    editor.frame_inspector.close()
    editor.frame_inspector.closed_by_user = False
    worker.stop()
    editor.worker = editor.preview.worker = old


def _until(ed, cond, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ed.step()
        if cond():
            return True
        time.sleep(0.01)
    return False


@pytest.mark.gui
@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool is not installed")
def test_clicking_the_shadow_map_shows_its_depth_and_the_texel_under_the_mouse(rendering, tmp_path):
    from nodegraph.examples import example_path
    from xinput import Driver, centre, title_point

    ed = rendering
    fi = ed.frame_inspector
    assert ed.session.open_path(example_path("shadow_mapping"), remember=False)
    assert ed.wait_for_build() and _until(ed, lambda: ed.preview.frames > 0)
    assert _until(ed, lambda: fi.badges.texts.get("shadow_pass", "").endswith(" ms"))
    assert fi.badges.texts["shadow_pass"].startswith("pass 1 of 2 · ")
    assert fi.badges.texts["surface"].startswith("pass 2 of 2 · ")
    rows = dpg.get_item_children(fi.table, 1)
    assert [dpg.get_value(dpg.get_item_children(r, 1)[1]) for r in rows] == ["shadow_pass", "surface"]

    d = Driver(ed)
    d.click(*title_point(ed, "shadow_map"))
    assert ed.canvas.selected_nodes() == ["shadow_map"]
    assert fi.shown and _until(ed, lambda: fi.capture is not None and fi.capture.texture == "shadow_map")
    cap = fi.capture
    assert cap.depth and cap.pass_name == "shadow_pass" and cap.data.shape == (1024, 1024, 1)
    assert dpg.get_value(fi.title) == "'shadow_map' right after pass 1 'shadow_pass'"
    assert fi.view == "depth (linear)"
    shown = fi._buffer.reshape(448, 448, 4)[:448, :448, 0]
    assert 0.0 <= shown.min() < 0.5 and shown.max() == 1.0   # near objects dark, the far plane white

    # the texel under the mouse: the middle of the image is the middle of the map
    d.move(*centre(fi.image), frames=4)
    text = dpg.get_value(fi.pixel)
    assert text.startswith("texel (512, 511) of 1024x1024: depth ")
    depth = float(cap.data[512, 512, 0])
    assert f"depth {depth:.6f}" in text
    assert f"distance {float(linear_depth(np.array([depth]), cap.projection)[0]):.4g}" in text

    shot = tmp_path / "frame_inspector.png"
    dpg.output_frame_buffer(str(shot))
    ed.step(3)
    from PIL import Image

    with Image.open(shot) as im:    # the window as drawn, inspector included: not blank
        pixels = np.asarray(im.convert("L"))
    assert pixels.std() > 10

    # the scrubber: pass 2 writes the colour buffer
    fi.step_pass(1)
    assert _until(ed, lambda: fi.capture is not None and fi.capture.texture == "color_buffer")
    assert fi.capture.pass_index == 1 and fi.capture.data.shape == (300, 400, 4)
    assert fi.view == "colour"
    dpg.set_value(fi.view_combo, "alpha")
    fi._on_view()
    assert np.allclose(fi._buffer.reshape(448, 448, 4)[:336, :448, :3], 1.0)   # an opaque image


@pytest.mark.gui
def test_a_pass_node_shows_what_it_wrote_and_the_capture_follows_edits(rendering):
    from nodegraph.examples import example_path

    ed = rendering
    fi = ed.frame_inspector
    assert ed.session.open_path(example_path("shadow_mapping"), remember=False)
    assert ed.wait_for_build() and _until(ed, lambda: ed.preview.frames > 0)
    assert fi.select("surface")
    assert _until(ed, lambda: fi.capture is not None and fi.capture.texture == "color_buffer")
    before = fi.capture.data.copy()
    code = ed.doc.nodes["shading_fn"].params["code"]
    line = "return (0.1 * color) + (shadow() * dp * lights[0].intensity * color);"
    assert line in code
    ed.set_param("shading_fn", "code", code.replace(line, "return vec3(1.0, 0.0, 0.0) + 0.0 * (color + shadow() * dp);"))
    assert ed.wait_for_build()
    assert _until(ed, lambda: fi.capture is not None and not np.array_equal(fi.capture.data, before))
    red = np.all(np.abs(fi.capture.data[..., :3] - (1.0, 0.0, 0.0)) < 1 / 255, axis=-1)
    assert red.mean() > 0.3            # every surface the viewer sees is now plain red
    assert not fi.select("light")      # neither a texture nor a pass: the window keeps what it shows
    assert fi.capture.texture == "color_buffer"


def test_the_passes_a_macro_makes_belong_to_its_node_and_its_badge_spans_them():
    from nodegraph.compiler import compile_document
    from nodegraph.editor.frame_probe import pass_list
    from nodegraph.editor.pass_badges import badge_text
    from nodegraph.examples import example_path
    from nodegraph.fileformat import load

    compiled = compile_document(load(example_path("bloom")))
    passes = pass_list(compiled.effect, compiled.document_node)
    owners = [p.origin for p in passes]
    assert owners[0] == "surface" and owners[-1] == "tonemap"
    bloom = [p.index for p in passes if p.origin == "bloom"]
    assert bloom == list(range(1, len(passes) - 1)) and len(bloom) > 3
    assert passes[0].writes == ("hdr_buffer",) and passes[0].kinds == ("color",)
    assert badge_text(bloom, len(passes), 12.345) == f"passes 2-{len(passes) - 1} of {len(passes)} · 12.35 ms"
    assert badge_text([0], len(passes), None) == f"pass 1 of {len(passes)}"
