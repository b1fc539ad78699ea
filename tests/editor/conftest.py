"""Fixtures for the editor tests: one Dear PyGui window with an Editor for the whole session.

Callbacks run on the test's thread (manual callback management), so a test
drives the editor frame by frame with ``editor.step()``. Dear PyGui is
imported by these fixtures only: the tests of the edit actions, the session
and the files run without it.

One context serves every test: creating a second Dear PyGui context in a
process crashed now and then here (a window-focus event reaching GLFW's
callback before the new ImGui backend is set up), so the fixture resets the
editor between tests instead of rebuilding it.
"""

from __future__ import annotations

import subprocess

import pytest

VIEWPORT = (1400, 900)
TITLE_PREFIX = "passgraph"


@pytest.fixture(scope="session")
def gui_editor(xvfb, tmp_path_factory):
    """The session's editor window (no live preview: tests that need one swap a worker in)."""
    dpg = pytest.importorskip("dearpygui.dearpygui")
    from nodegraph.editor.app import Editor

    # the pointer outside the window while it opens: no stray enter/focus events
    subprocess.run(["xdotool", "mousemove", str(VIEWPORT[0] + 150), str(VIEWPORT[1] + 80)], check=False)
    dpg.create_context()
    dpg.configure_app(manual_callback_management=True)
    dpg.create_viewport(title=TITLE_PREFIX, width=VIEWPORT[0], height=VIEWPORT[1], x_pos=0, y_pos=0,
                        disable_close=True)
    ed = Editor(None, config=tmp_path_factory.mktemp("config"), preview=False, offer_recovery=False,
                build_delay=0.0)
    dpg.setup_dearpygui()
    dpg.show_viewport()
    ed.step(3)
    yield ed
    ed.shutdown()
    dpg.destroy_context()


@pytest.fixture()
def editor(gui_editor, tmp_path):
    """The editor on a fresh, untitled document, with this test's own settings folder."""
    import dearpygui.dearpygui as dpg

    from nodegraph.document import Document
    from nodegraph.editor.files import Recovery, RecentFiles

    ed = gui_editor
    ed.session.config = tmp_path / "config"
    ed.session.recent = RecentFiles(ed.session.config / "recent.json")
    ed.session.recovery = Recovery(ed.session.config)
    ed.show_recent(ed.session.recent.items())
    if ed.files.asking:
        ed.files.answer("Cancel")
    ed.files.close_dialog()
    ed.set_document(Document())
    ed.session.example = False
    ed.actions.clipboard_data = None
    ed.messages.last_refusal = None
    ed.session.quit_requested = False
    dpg.set_clipboard_text("")
    ed.palette._on_search(ed.palette.search, "")
    dpg.set_value(ed.palette.search, "")
    ed.canvas.clear_selection()
    ed.step(2)
    yield ed
    ed.canvas.clear_selection()
