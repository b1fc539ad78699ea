"""Dialogs of the editor window: open and save file dialogs, and modal questions.

:class:`FileDialogs` is Dear PyGui's side of what ``nodegraph.editor.session``
asks (unsaved changes, where to save, restore a crashed editor's work) and of
the inspector's file choosers. Every answer arrives through a callback, run
through the editor's guard. This module never reads or writes a file.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import dearpygui.dearpygui as dpg

#: The model files the preview's scene picker offers (what renderer.model_files reads).
MODEL_EXTENSIONS = (".obj", ".gltf", ".glb", ".ply", ".stl", ".off")


class FileDialogs:
    """Open/save dialogs and modal questions, in Dear PyGui.

    Every answer arrives through a callback; the methods return at once.
    Tests call :meth:`dialog_result` with the dictionary Dear PyGui would
    pass (``file_path_name``, ``file_name``, ``current_path``, ``selections``)
    and :meth:`answer` with a button's label.

    Parameters
    ----------
    editor : Editor
        The window: its ``guard`` runs the answers, its ``doc`` and
        ``session.example`` decide where the dialogs start.
    """

    def __init__(self, editor):
        self.ed = editor
        self._on_chosen: Callable[[str], None] | None = None
        self.dialog = None
        self.question = None
        self._answers: dict[str, Callable[[], None]] = {}

    # ---- file dialogs -------------------------------------------------------
    def _open_dialog(self, title: str, on_chosen: Callable[[str], None], extensions=(".json",),
                     default_name: str = "", folder: str | None = None) -> None:
        if self.dialog is not None and dpg.does_item_exist(self.dialog):
            dpg.delete_item(self.dialog)
        self._on_chosen = on_chosen
        kw = {}
        if folder:
            kw["default_path"] = folder
        if default_name:
            kw["default_filename"] = default_name
        with dpg.file_dialog(label=title, width=720, height=460, modal=True, show=True,
                             directory_selector=False, callback=self.ed.guard(self._dialog_cb),
                             cancel_callback=self.ed.guard(self._dialog_cancel), **kw) as self.dialog:
            for ext in extensions:
                dpg.add_file_extension(ext, color=(120, 200, 255, 255))
            dpg.add_file_extension(".*")

    def _dialog_cb(self, sender, app_data, user_data=None) -> None:
        self.dialog_result(app_data)

    def _dialog_cancel(self, sender, app_data, user_data=None) -> None:
        self.close_dialog()

    def close_dialog(self) -> None:
        """Take the file dialog away (it is modal: left open it would block the window)."""
        self._on_chosen = None
        if self.dialog is not None and dpg.does_item_exist(self.dialog):
            dpg.delete_item(self.dialog)
        self.dialog = None

    def dialog_result(self, app_data: dict) -> None:
        """Act on a file dialog's answer (the dictionary Dear PyGui passes); empty means cancelled."""
        on_chosen = self._on_chosen
        self.close_dialog()
        path = (app_data or {}).get("file_path_name") or ""
        selections = (app_data or {}).get("selections") or {}
        if selections and not path:
            path = next(iter(selections.values()))
        if on_chosen is not None and path:
            self.ed.guard(on_chosen)(path)

    def choose_open(self, on_chosen: Callable[[str], None]) -> None:
        """Ask for a graph file to open; ``on_chosen(path)`` runs with the answer."""
        folder = str(self.ed.doc.path.parent) if self.ed.doc and self.ed.doc.path else os.getcwd()
        self._open_dialog("Open graph", on_chosen, folder=folder)

    def choose_save(self, on_chosen: Callable[[str], None]) -> None:
        """Ask where to save the graph; ``on_chosen(path)`` runs with the answer."""
        doc = self.ed.doc
        # a copy of a bundled example goes to the working folder, not among the examples
        folder = str(doc.path.parent) if doc and doc.path and not self.ed.session.example else os.getcwd()
        name = doc.path.stem if doc and doc.path else _file_stem(doc.name if doc else "graph")
        self._open_dialog("Save graph as", on_chosen, default_name=name, folder=folder)

    def choose_file(self, title: str, on_chosen: Callable[[str], None]) -> None:
        """Ask for an image or model file for a path parameter."""
        doc = self.ed.doc
        folder = str(doc.path.parent) if doc and doc.path else os.getcwd()
        self._open_dialog(title, on_chosen, extensions=(".png", ".jpg", ".obj", ".glb", ".gltf", ".ply", ".stl"),
                          folder=folder)

    def choose_model(self, title: str, on_chosen: Callable[[str], None]) -> None:
        """Ask for a model file (OBJ, glTF/GLB, PLY, STL, OFF), starting in the graph's folder."""
        doc = self.ed.doc
        folder = str(doc.path.parent) if doc and doc.path and not self.ed.session.example else os.getcwd()
        self._open_dialog(title, on_chosen, extensions=MODEL_EXTENSIONS, folder=folder)

    # ---- questions ------------------------------------------------------------
    def ask(self, title: str, text: str, answers: dict[str, Callable[[], None]]) -> None:
        """A modal question; each answer label runs its callable when clicked."""
        if self.question is not None and dpg.does_item_exist(self.question):
            dpg.delete_item(self.question)
        self._answers = dict(answers)
        vw, vh = dpg.get_viewport_client_width(), dpg.get_viewport_client_height()
        # no close button: a question closed without an answer would block the shortcuts
        with dpg.window(label=title, modal=True, no_collapse=True, no_resize=True, no_close=True, width=460,
                        pos=(max(0, vw // 2 - 230), max(0, vh // 2 - 90))) as self.question:
            dpg.add_text(text, wrap=440)
            dpg.add_spacer(height=8)
            with dpg.group(horizontal=True):
                for label in answers:
                    dpg.add_button(label=label, width=130, user_data=label, callback=self.ed.guard(self._answer_cb))

    def _answer_cb(self, sender, app_data, user_data=None) -> None:
        self.answer(user_data)

    def answer(self, label: str) -> None:
        """Give the answer ``label`` to the open question (what clicking its button does)."""
        action = self._answers.pop(label, None)
        self._answers = {}
        if self.question is not None and dpg.does_item_exist(self.question):
            dpg.delete_item(self.question)
        self.question = None
        if action is not None:
            self.ed.guard(action)()

    @property
    def asking(self) -> str | None:
        """The title of the open question, or None."""
        q = self.question
        if q is not None and dpg.does_item_exist(q) and dpg.is_item_shown(q):
            return dpg.get_item_label(q)
        return None


def _file_stem(name: str) -> str:
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in name.strip().lower()).strip("_")
    return stem or "graph"
