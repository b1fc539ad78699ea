"""Files in the editor: save and reopen, Save As, the unsaved mark and question, recent files,
examples, autosave and recovery after a crash."""

from __future__ import annotations

import json
import shutil

import pytest

from nodegraph import fileformat
from nodegraph.document import Link

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


def build_graph(ed):
    ed.actions.add_node("texture", (20, 40))
    ed.actions.add_node("screen", (320, 40))
    ed.actions.add_node("function", (20, 240))
    ed.set_param("tex", "format", "rgba16f")
    ed.set_param("tex", "size", {"scale": 0.5})
    ed.request_link(Link.parse("tex.read", "screen.image"))
    ed.step()


def test_save_then_reopen_gives_the_same_document(editor, tmp_path):
    ed = editor
    build_graph(ed)
    original = ed.doc.snapshot()
    assert ed.session.title().startswith("untitled *")
    assert ed.session.save_to(tmp_path / "g.json")
    assert ed.session.title().startswith("g.json - ")
    assert fileformat.load(tmp_path / "g.json").snapshot() == original
    ed.session.new_document()
    assert ed.doc.nodes == {}
    assert ed.session.open_path(tmp_path / "g.json")
    assert ed.doc.snapshot() == original
    assert set(ed.canvas.node_items) == {"tex", "screen", "function"}
    assert Link.parse("tex.read", "screen.image") in ed.canvas.link_items


def test_unsaved_mark_follows_edits_saves_and_undo(editor, tmp_path):
    ed = editor
    ed.actions.add_node("texture", (0, 0))
    ed.session.save_to(tmp_path / "a.json")
    assert "*" not in ed.session.title()
    ed.set_param("tex", "format", "r32f")
    assert ed.session.title().startswith("a.json *")
    assert dpg.get_viewport_title() == ed.session.title()
    ed.actions.undo()
    assert "*" not in ed.session.title()


def test_save_without_a_file_asks_for_one_and_adds_json(editor, tmp_path):
    ed = editor
    ed.actions.add_node("screen", (30, 60))
    assert ed.shortcuts.press(dpg.mvKey_S, ctrl=True) == "save"
    assert ed.files.dialog is not None and dpg.does_item_exist(ed.files.dialog)
    dialog = ed.files.dialog
    # what Dear PyGui's file dialog hands to its callback
    ed.files.dialog_result({"file_path_name": str(tmp_path / "chosen.*"), "file_name": "chosen.*",
                            "current_path": str(tmp_path), "selections": {}})
    assert not dpg.does_item_exist(dialog)
    saved = tmp_path / "chosen.json"
    assert saved.is_file()
    assert json.loads(saved.read_text())["nodes"] == {"screen": {"pos": [30, 60], "type": "screen"}}
    assert ed.doc.path == saved.resolve() and not ed.stack.dirty


def test_unsaved_changes_are_asked_about_before_they_are_discarded(editor, tmp_path):
    ed = editor
    build_graph(ed)
    snap = ed.doc.snapshot()
    ed.session.new_document()
    assert ed.files.asking == "Unsaved changes"
    ed.files.answer("Cancel")
    assert ed.doc.snapshot() == snap
    ed.shortcuts.press(dpg.mvKey_N, ctrl=True)
    assert ed.files.asking == "Unsaved changes"
    # no shortcut acts while the question is open
    assert ed.shortcuts.press(dpg.mvKey_Z, ctrl=True) is None
    ed.files.answer("Discard")
    assert ed.doc.nodes == {} and not ed.stack.dirty
    build_graph(ed)
    ed.session.save_to(tmp_path / "kept.json")
    ed.set_param("tex", "format", "r8")
    ed.session.request_quit()
    ed.files.answer("Save")
    assert ed.session.quit_requested
    assert fileformat.load(tmp_path / "kept.json").nodes["tex"].params["format"] == "r8"


def test_recent_files_are_remembered_in_the_config_folder(editor, tmp_path, monkeypatch):
    from nodegraph.editor.files import RecentFiles, config_dir

    ed = editor
    ed.actions.add_node("screen", (0, 0))
    ed.session.save_to(tmp_path / "one.json")
    ed.session.save_to(tmp_path / "two.json")
    data = json.loads((ed.session.config / "recent.json").read_text())
    assert data["files"][:2] == [str((tmp_path / "two.json").resolve()), str((tmp_path / "one.json").resolve())]
    labels = [dpg.get_item_label(i) for i in dpg.get_item_children(ed.menus.recent_menu, 1)]
    assert labels[0].startswith("two.json")
    assert RecentFiles(ed.session.config / "recent.json").items()[0].name == "two.json"
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "xdg"))
    assert config_dir() == tmp_path / "xdg" / "passgraph"


def test_open_example_and_save_does_not_overwrite_it(editor):
    from nodegraph.examples import example_path

    ed = editor
    ed.session.open_example("shadow_mapping")
    assert "shadow_fn" in ed.doc.nodes and "(example)" in ed.session.title()
    text = example_path("shadow_mapping").read_text()
    ed.set_param("light", "cutoff_deg", 25.0)
    ed.session.save()
    assert ed.files.dialog is not None  # it asks where to save instead
    ed.files.dialog_result({})          # cancelled
    assert example_path("shadow_mapping").read_text() == text


def test_broken_file_is_refused_and_the_document_kept(editor, tmp_path):
    ed = editor
    ed.actions.add_node("screen", (0, 0))
    bad = tmp_path / "bad.json"
    bad.write_text('{"passgraph": 1, "nodes": {"a": {"type": "screen"}, "a": {"type": "screen"}}}')
    assert not ed.session.open_path(bad)
    assert "duplicate" in ed.messages.last_refusal
    assert set(ed.doc.nodes) == {"screen"}


def test_autosave_writes_a_recovery_copy_and_a_crash_is_offered_for_restore(editor):
    from nodegraph.editor.files import Recovery

    ed = editor
    build_graph(ed)
    snap = ed.doc.snapshot()
    copy_path = ed.session.autosave()
    assert copy_path is not None and copy_path.is_file()
    assert fileformat.loads(copy_path.read_text()).snapshot() == snap
    # an editor that died: its copy carries a process id that no longer runs
    dead = ed.session.config / "recovery-999999999.json"
    shutil.copy(copy_path, dead)
    shutil.copy(copy_path.with_name(copy_path.stem + ".meta.json"), ed.session.config / "recovery-999999999.meta.json")
    ed.session.recovery.clear()
    assert Recovery(ed.session.config).orphans() == [dead]
    ed.session.new_document()
    ed.files.answer("Discard")
    ed.session.offer_recovery()
    assert ed.files.asking == "Restore unsaved work?"
    ed.files.answer("Restore")
    assert ed.doc.snapshot() == snap
    assert ed.stack.dirty and "*" in ed.session.title()
    assert not dead.exists()  # taken over by this editor's own copy
    assert ed.session.recovery.path.is_file()


def test_saving_removes_the_recovery_copy(editor, tmp_path):
    ed = editor
    build_graph(ed)
    path = ed.session.autosave()
    assert path.is_file()
    ed.session.save_to(tmp_path / "g.json")
    assert not path.exists()


def test_autosave_runs_on_its_own_while_there_are_unsaved_changes(editor):
    import time

    ed = editor
    ed.session.autosave_every = 0.05
    try:
        ed.actions.add_node("screen", (5, 5))
        time.sleep(0.1)
        ed.step(2)
        assert ed.session.recovery.path.is_file()
        assert "screen" in fileformat.loads(ed.session.recovery.path.read_text()).nodes
    finally:
        ed.session.autosave_every = 20.0


def test_open_dialog_opens_the_chosen_file_and_remembers_it(editor, tmp_path):
    from nodegraph.document import Document, Node

    doc = Document("other")
    doc.add_node(Node("screen", "screen", {}, (70, 80)))
    fileformat.save(doc, tmp_path / "other.json")
    ed = editor
    assert ed.shortcuts.press(dpg.mvKey_O, ctrl=True) == "open"
    assert ed.files.dialog is not None
    ed.files.dialog_result({"file_path_name": str(tmp_path / "other.json"), "file_name": "other.json",
                            "current_path": str(tmp_path), "selections": {"other.json": str(tmp_path / "other.json")}})
    assert ed.doc.name == "other" and ed.doc.nodes["screen"].pos == (70.0, 80.0)
    assert ed.session.recent.items()[0] == (tmp_path / "other.json").resolve()
    assert ed.session.title() == "other.json - passgraph"  # the name says no more than the file


def test_a_recovery_copy_that_is_not_utf8_is_refused_and_kept(editor):
    ed = editor
    dead = ed.session.config / "recovery-999999998.json"
    ed.session.config.mkdir(parents=True, exist_ok=True)
    dead.write_bytes(b'{"passgraph": 1, "name": "caf\xe9"}')
    before = ed.doc.snapshot()
    ed.session.offer_recovery()
    assert ed.files.asking == "Restore unsaved work?"
    ed.files.answer("Restore")
    assert "the recovery copy is damaged: not a graph file: byte " in ed.messages.log_text()
    assert ed.doc.snapshot() == before
    assert dead.is_file()   # nothing lost: the copy stays for the user to look at
    dead.unlink()
