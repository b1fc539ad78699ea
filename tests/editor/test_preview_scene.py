"""The preview's scene picker: a model file shown in the preview exactly as ``passgraph render --scene`` shows it.

The file is chosen through the dialog the View menu and the preview's
"model file..." button open; the preview's effect then has the built-in
ground and the fitted model in every scene and the viewer camera fitted to
it, its image matches the command line's render of the same file within
1/255, and the graph itself keeps its own models.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")

ROOT = Path(__file__).resolve().parents[2]


def write_figure(folder: Path) -> Path:
    """A small figure of two spheres (a body and a head) far from the origin, in units of its own, OBJ."""
    import trimesh

    body = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    body.apply_scale((1.3, 1.0, 1.0))
    head = trimesh.creation.icosphere(subdivisions=3, radius=0.6)
    head.apply_translation((1.1, 0.9, 0.0))
    mesh = trimesh.util.concatenate([body, head])
    mesh.apply_scale(40.0)
    mesh.apply_translation((300.0, -50.0, 20.0))
    path = folder / "figure.obj"
    mesh.export(path)
    return path


@pytest.fixture()
def previewing(editor):
    """The editor on the shadow-mapping example with a preview worker that renders."""
    from nodegraph.editor.preview import PreviewWorker
    from nodegraph.examples import example_path

    old = editor.worker
    worker = PreviewWorker(size=editor.preview.size, render=True)
    editor.worker = editor.preview.worker = worker
    assert editor.session.open_path(example_path("shadow_mapping"), remember=False)
    assert editor.wait_for_build(60)
    yield editor
    editor.preview.set_scene(None)
    worker.stop()
    editor.worker = editor.preview.worker = old


def _settled_frame(ed) -> np.ndarray:
    """Build, then step until a frame of that build has arrived; the preview image, RGB 0..1, top row first."""
    frames = ed.preview.frames
    ed.schedule_build(0.0)
    assert ed.wait_for_build(60)
    for _ in range(600):
        ed.step()
        if ed.preview.frames > frames and not ed.worker.busy:
            break
    assert ed.preview.frames > frames
    w, h = ed.preview.size
    return ed.preview.buffer.reshape(h, w, 4)[..., :3].copy()


def _choose_in_dialog(ed, path: Path, opener) -> None:
    opener()
    ed.step()
    assert ed.files.dialog is not None and dpg.get_item_label(ed.files.dialog) == "Preview scene file"
    ed.files.dialog_result({"file_path_name": str(path), "file_name": path.name,
                            "current_path": str(path.parent), "selections": {path.name: str(path)}})


def test_the_view_menu_opens_the_scene_picker_for_model_files(previewing):
    from nodegraph.editor.dialogs import MODEL_EXTENSIONS

    ed = previewing
    (item,) = [i for i in dpg.get_all_items()
               if dpg.get_item_type(i) == "mvAppItemType::mvMenuItem" and dpg.get_item_label(i) == "Preview scene file..."]
    dpg.get_item_callback(item)()
    ed.step()
    assert dpg.get_item_label(ed.files.dialog) == "Preview scene file"
    offered = [dpg.get_item_configuration(c).get("extension")
               for c in dpg.get_item_children(ed.files.dialog, 0) or []]
    assert set(MODEL_EXTENSIONS) <= set(offered)
    ed.files.close_dialog()


def test_a_scene_file_is_placed_and_framed_in_the_preview_as_render_scene_does(previewing, tmp_path):
    from PIL import Image

    from codegen.ir import CameraSpec
    from nodegraph import fileformat
    from nodegraph.compiler import compile_document
    from nodegraph.examples import example_path
    from nodegraph.scene_file import drop_models, show_scene_file

    ed = previewing
    models_before = [dict(m) for m in ed.doc.nodes["scene"].params["models"]]
    own = _settled_frame(ed)
    path = write_figure(tmp_path)
    _choose_in_dialog(ed, path, ed.preview.choose_scene)
    shown = _settled_frame(ed)
    assert ed.worker.scene_file == str(path)
    assert dpg.get_value(ed.preview.scene_text) == "scene: figure.obj (fitted)"

    # the scene the preview draws: the built-in ground, then the file, placed as render --scene places it
    effect = ed.worker.effect
    for scene in effect.scenes.values():
        ground, model = scene.models
        assert ground.source == "builtin:plane" and ground.scale == (12.0, 1.0, 12.0)
        assert Path(model.source) == path.resolve()
    w, h = ed.preview.size
    # what the command line does: the graph loaded, its models dropped, compiled, the file shown
    graph = fileformat.load(example_path("shadow_mapping"))
    drop_models(graph, str(path))
    expected = show_scene_file(compile_document(graph).effect, str(path), False, None, aspect=w / h)
    assert effect.scenes == expected.scenes
    viewer = effect.cameras["viewer"]
    assert viewer == expected.cameras["viewer"] and viewer != CameraSpec("viewer")
    # the figure, 100 units tall as written, scaled to the built-in objects' height, 1.6
    assert model.scale[0] == pytest.approx(1.6 / 100.0, rel=1e-3)

    # the image: the command line's render of the same file at the preview's size
    png = tmp_path / "cli.png"
    proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", "render", str(ROOT / "examples" / "shadow_mapping.json"),
                           "--scene", str(path), "--size", f"{w}x{h}", "-o", str(png)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with Image.open(png) as im:
        cli = np.asarray(im.convert("RGB"), np.float32) / 255.0
    assert np.abs(shown - cli).max() <= 1.0 / 255.0 + 1e-6
    # and not the graph's own scene: the figure covers a good part of the frame
    assert np.mean(np.abs(shown - own).max(axis=2) > 8 / 255) > 0.2

    # the graph keeps its own models; back to them, the preview shows them again
    assert ed.doc.nodes["scene"].params["models"] == models_before and not ed.stack.dirty
    ed.preview.set_scene(None)
    again = _settled_frame(ed)
    assert ed.worker.scene_file is None
    assert [m.source for s in ed.worker.effect.scenes.values() for m in s.models] == ["builtin:default"]
    assert np.abs(again - own).max() <= 1.0 / 255.0 + 1e-6


def test_a_scene_file_that_cannot_be_read_is_a_problem_and_the_graph_still_builds_after(previewing, tmp_path):
    ed = previewing
    broken = tmp_path / "broken.obj"
    broken.write_text("this is no model\n")
    _choose_in_dialog(ed, broken, ed.preview.choose_scene)
    assert ed.wait_for_build(60)
    messages = [d.message for d in ed.diagnostics if d.severity == "error"]
    assert messages and "broken.obj" in " ".join(messages), messages
    ed.preview.set_scene(None)
    assert ed.wait_for_build(60)
    assert [d for d in ed.diagnostics if d.severity == "error"] == []
