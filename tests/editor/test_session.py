"""The document session without a window: open, save, the unsaved question, autosave and recovery.

The window and its dialogs are stand-ins that record what the session asks
and tells; a test answers a question by calling the answer's callable. No
Dear PyGui is imported here (the same flows through the real window are in
test_editor_files.py).
"""

from __future__ import annotations

import json
import shutil

import pytest

from nodegraph import fileformat
from nodegraph.document import Document, Node
from nodegraph.editor.actions import EditActions
from nodegraph.editor.files import Recovery
from nodegraph.editor.session import DocumentSession, graph_path_for_save
from nodegraph.examples import example_path
from nodes.errors import GraphFormatError

from fakes import FakeDialogs, FakeSessionWindow


@pytest.fixture()
def setup(tmp_path):
    win = FakeSessionWindow()
    actions = win.actions = EditActions(win)
    dialogs = FakeDialogs()
    session = DocumentSession(win, dialogs, actions, tmp_path / "config", autosave_every=20.0)
    return session, actions, win, dialogs


def test_save_to_writes_the_file_marks_it_saved_and_remembers_it(setup, tmp_path):
    session, actions, win, _ = setup
    actions.add_node("screen", (30, 60))
    assert session.title() == "untitled * - passgraph"
    win.moved = {"screen": (35.0, 65.0)}  # a drag not recorded yet is saved too
    assert session.save_to(tmp_path / "g")
    saved = tmp_path / "g.json"
    assert json.loads(saved.read_text())["nodes"] == {"screen": {"pos": [35, 65], "type": "screen"}}
    assert not actions.stack.dirty and win.titles[-1] == "g.json - passgraph"
    assert win.recent == [saved.resolve()] and (f"saved {saved}", "ok") in win.logged
    assert json.loads((tmp_path / "config" / "recent.json").read_text())["files"] == [str(saved.resolve())]


def test_save_without_a_file_or_of_an_example_asks_where(setup, tmp_path):
    session, actions, _, dialogs = setup
    assert not session.save()
    assert dialogs.chooser[0] == "save"
    assert session.open_path(example_path("blur"))
    assert session.example and "(example)" in session.title()
    text = example_path("blur").read_text()
    dialogs.chooser = None
    assert not session.save()
    assert dialogs.chooser[0] == "save" and example_path("blur").read_text() == text
    dialogs.chooser[1](str(tmp_path / "mine.json"))
    assert not session.example and actions.doc.path == (tmp_path / "mine.json").resolve()


def test_unsaved_changes_are_asked_about_and_each_answer_does_what_it_says(setup, tmp_path):
    session, actions, win, dialogs = setup
    session.new_document()  # nothing unsaved: no question
    assert dialogs.question is None and win.statuses[-1] == "new graph"
    actions.add_node("screen")
    session.new_document()
    title, text, answers = dialogs.question
    assert title == "Unsaved changes" and list(answers) == ["Save", "Discard", "Cancel"]
    assert text == "the untitled graph has unsaved changes. Save them before you start a new graph?"
    dialogs.answer("Cancel")
    assert "screen" in actions.doc.nodes
    session.request_quit()
    dialogs.answer("Discard")
    assert session.quit_requested
    session.quit_requested = False
    session.save_to(tmp_path / "kept.json")
    actions.set_param("screen", "name", "out")
    session.new_document()
    dialogs.answer("Save")  # saves, then starts the new graph
    assert fileformat.load(tmp_path / "kept.json").nodes["screen"].params["name"] == "out"
    assert actions.doc.nodes == {} and not actions.stack.dirty


def test_a_broken_file_is_refused_and_the_document_kept(setup, tmp_path):
    session, actions, win, _ = setup
    actions.add_node("screen")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert not session.open_path(bad)
    assert win.refusals[-1].startswith(f"cannot open {bad}: ")
    assert not session.open_path(tmp_path / "missing.json")
    assert "No such file" in win.refusals[-1]
    assert set(actions.doc.nodes) == {"screen"} and win.shown == []


def test_autosave_comes_due_after_an_edit_and_saving_removes_the_copy(setup, tmp_path):
    session, actions, _, _ = setup
    actions.add_node("screen")
    session.edited()
    due = session.autosave_due
    session.edited()  # a later edit does not put it off
    assert session.autosave_due == due
    session.autosave_if_due(due - 1.0)
    assert not session.recovery.path.exists()
    session.autosave_if_due(due)
    assert "screen" in fileformat.load(session.recovery.path).nodes and session.autosave_due is None
    session.save_to(tmp_path / "g.json")
    assert not session.recovery.path.exists()
    assert session.autosave() is None  # nothing unsaved: no copy


def test_a_crashed_editors_copy_is_offered_and_restored_as_unsaved_work(setup, tmp_path):
    session, actions, win, dialogs = setup
    doc = Document("lost work")
    doc.add_node(Node("screen", "screen", {}, (1, 2)))
    doc.path = tmp_path / "lost.json"
    dead = Recovery(tmp_path / "config", pid=999999999)
    dead.write(doc)
    session.offer_recovery()
    title, text, answers = dialogs.question
    assert title == "Restore unsaved work?" and list(answers) == ["Restore", "Discard", "Later"]
    assert f"Unsaved work on {tmp_path / 'lost.json'}" in text
    dialogs.answer("Restore")
    assert actions.doc.snapshot() == doc.snapshot() and actions.doc.path == tmp_path / "lost.json"
    assert actions.stack.dirty and win.shown[-1][1] is True
    assert not dead.path.exists() and session.recovery.path.is_file()  # taken over as this editor's copy
    shutil.copy(session.recovery.path, dead.path)
    session.offer_recovery()
    dialogs.answer("Discard")
    assert not dead.path.exists()


def test_a_save_as_answer_that_is_a_folder_is_refused(tmp_path):
    assert graph_path_for_save(str(tmp_path / "g")) == tmp_path / "g.json"
    assert graph_path_for_save(str(tmp_path / "g.*")) == tmp_path / "g.json"
    assert graph_path_for_save(str(tmp_path / "g.graph")) == tmp_path / "g.graph"
    with pytest.raises(GraphFormatError, match="is a folder"):
        graph_path_for_save(str(tmp_path))
