"""The passgraph editor window: its panels, the frame loop and build scheduling.

:class:`Editor` is the window's shell. It puts the panels together
(palette, canvas, inspector, problems, GLSL, log, preview) and the menu bar;
each frame it runs the callbacks, keeps the inspector on the selection,
rebuilds the graph on the preview worker after each edit and shows the
result; ``frame_loop`` draws the frames, paced (``pacing``). What it does
lives beside it, one concept a module:

* ``actions``: every edit of the document (:class:`EditActions`); the window
  is its :class:`~nodegraph.editor.actions.Feedback`;
* ``session``: open, save, autosave, recovery, recent files
  (:class:`DocumentSession`); the window is its ``SessionWindow``;
* ``shortcuts`` (the keys), ``menus`` (the menu bar), ``placement`` (where
  dropped, pasted and arranged nodes go), ``dialogs`` (questions and file
  dialogs), ``messages`` (status bar, toasts, the Log tab);
* ``window`` (the panels' layout, made once) and ``build_results`` (a
  finished build shown in the panels, with the Effects stack's problems).

Every callback runs through :meth:`Editor.guard`: an exception is shown in
the log and the status bar, and the document stays as it was. :func:`run`
is the entry point of ``passgraph edit``.

The window never writes graph JSON itself (``nodegraph.fileformat`` does)
and never compiles or renders on the UI thread (the preview worker does).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import dearpygui.dearpygui as dpg

import nodes  # noqa: F401  (registers the node types)
from codegen.diagnostics import Diagnostic
from nodegraph.document import Document, Link, Node
from nodegraph.editor.actions import EditActions
from nodegraph.editor.build_results import show_problems, show_result, stack_diagnostics
from nodegraph.editor.canvas_input import CanvasInput
from nodegraph.editor.dialogs import FileDialogs
from nodegraph.editor.display import display_problem, screen_size, window_geometry
from nodegraph.editor.files import config_dir
from nodegraph.editor.guard import guarded, guarded_view
from nodegraph.editor.navigation import Navigator
from nodegraph.editor.picking import Picking
from nodegraph.editor.placement import Placement
from nodegraph.editor.preview import PreviewWorker
from nodegraph.editor.problems import owner_node
from nodegraph.editor.quick_add import LinkDrag, QuickAdd
from nodegraph.editor.session import AUTOSAVE_EVERY, DocumentSession
from nodegraph.editor.shortcuts import Shortcuts
from nodegraph.editor.theme import Theme
from nodegraph.editor.window import build_window
from nodegraph.expand import copy_document
from nodegraph.undo import UndoStack

BUILD_DELAY = 0.0      # seconds of quiet after an edit before the graph is rebuilt (the worker drops stale builds)


class Editor:
    """The editor window and its frame loop.

    Build it inside a Dear PyGui context (``run`` does that); call
    :meth:`step` once per frame. ``actions`` edits the document (``doc``,
    with its undo ``stack``), ``session`` keeps it on disk, ``shortcuts``
    runs the keys, ``placement`` puts new nodes under the mouse, ``files``
    asks the questions and ``messages`` tells the user. The panels call the
    window's own methods (``drop_type``, ``set_param``, ``refuse`` ...),
    which hand on to those.

    Parameters
    ----------
    path : str or Path, optional
        A graph file to open.
    config : Path, optional
        Folder for the recent list and recovery copies (default
        ``config_dir()``).
    preview : bool
        Render a live preview (False: compile only, no OpenGL).
    preview_size : (int, int)
        Size of the preview image.
    offer_recovery : bool
        Ask to restore a recovery copy left by a crashed editor.
    autosave_every : float
        Seconds between recovery copies while there are unsaved changes.
    build_delay : float
        Seconds of quiet after an edit before the graph is rebuilt.
    worker : PreviewWorker, optional
        The compile-and-render worker to use (default: a new one with
        ``preview`` and ``preview_size``).
    """

    def __init__(self, path=None, *, config: Path | None = None, preview: bool = True,
                 preview_size=(400, 300), offer_recovery: bool = True, autosave_every: float = AUTOSAVE_EVERY,
                 build_delay: float = BUILD_DELAY, worker: PreviewWorker | None = None):
        self.build_delay = build_delay
        self.diagnostics: list[Diagnostic] = []
        #: the Effects stack's diagnostics, listed in the Problems tab with the graph's while the stack is on
        self.stack_problems: list[Diagnostic] = []
        self.build_serial = 0
        self.shown_serial = 0
        self.last_result = None
        self._build_due: float | None = 0.0
        self._last_sel: list[str] = []
        self._inspector_edit = False
        self._inspector_stale = False
        self._redraw_canvas = False
        self._inspector_problems: tuple = ()
        self._title = ""
        self._counts: tuple[int, int] | None = None

        self.actions = EditActions(self)
        self.files = FileDialogs(self)
        self.session = DocumentSession(self, self.files, self.actions,
                                       Path(config) if config is not None else config_dir(), autosave_every)
        self.shortcuts = Shortcuts(self)
        self.input = CanvasInput(self)
        self.picking = Picking(self)
        self.placement = Placement(self)
        self.theme = Theme()
        self.texture_registry = dpg.add_texture_registry()
        self.worker = worker if worker is not None else PreviewWorker(size=preview_size, render=preview)
        self._build_ui()
        self.navigator = Navigator(self, self.theme.font_path, self.theme.font_size)
        self.quick_add = QuickAdd(self)
        self.link_drag = LinkDrag(self)
        self._connect(self.doc)
        self.canvas.attach(self.doc)
        self.stack.changed.connect(self._on_stack_changed)
        self._on_stack_changed()
        if path is not None:
            self.session.open_path(path)
        self.log(f"passgraph editor ready; settings in {self.session.config}", "dim")
        if offer_recovery:
            self.session.offer_recovery()

    @property
    def doc(self) -> Document:
        """The document being edited."""
        return self.actions.doc

    @property
    def stack(self) -> UndoStack:
        """The document's undo stack."""
        return self.actions.stack

    # ---- building the window --------------------------------------------------
    def _build_ui(self) -> None:
        build_window(self)

    def show_recent(self, paths: list[Path]) -> None:
        """List ``paths`` under File > Open recent."""
        self.menus.show_recent(paths)

    # ---- robustness and messages ---------------------------------------------------
    def guard(self, fn):
        """Wrap a callback: an exception is logged and shown, never raised into Dear PyGui."""
        return guarded(fn, self.refuse, self.report_exception)

    def guard_view(self, slot):
        """Wrap a view's document slot: a failure is reported and the view redrawn next frame."""
        return guarded_view(slot, self.report_exception, self._repair_canvas)

    def _repair_canvas(self) -> None:
        self._redraw_canvas = True

    def report_exception(self, exc: BaseException) -> None:
        """Show an unexpected error in the log (with where it happened) and the status bar."""
        self.messages.report_exception(exc)

    def log(self, message: str, level: str = "info") -> None:
        """Add a line to the Log tab."""
        self.messages.log(message, level)

    def set_status(self, message: str, level: str = "info", toast: bool = False) -> None:
        """Show ``message`` in the status bar (and above the canvas when ``toast``)."""
        self.messages.set_status(message, level, toast)

    def refuse(self, reason: str) -> None:
        """Tell the user why an edit was not made (above the canvas, in the status bar and the log)."""
        self.messages.refuse(reason)

    def register_text_field(self, item: int) -> None:
        """Note a text field: shortcuts do nothing while it is being edited."""
        self.shortcuts.register_text_field(item)

    # ---- the document and its views -----------------------------------------------------
    def _connect(self, doc: Document) -> None:
        doc.changed.connect(self._on_doc_changed)
        doc.node_removed.connect(self._on_node_removed)
        doc.param_changed.connect(self._on_param_changed)

    def _disconnect(self, doc: Document) -> None:
        doc.changed.disconnect(self._on_doc_changed)
        doc.node_removed.disconnect(self._on_node_removed)
        doc.param_changed.disconnect(self._on_param_changed)

    def set_document(self, doc: Document, dirty: bool = False) -> None:
        """Edit ``doc`` in place of the current one (no question asked), through the session."""
        self.session.replace(doc, dirty)

    def show_document(self, doc: Document, dirty: bool) -> None:
        """Show and edit ``doc`` from now on (the session calls this: see :meth:`set_document`)."""
        self._disconnect(self.doc)
        self.stack.changed.disconnect(self._on_stack_changed)
        self.actions.set_document(doc).changed.connect(self._on_stack_changed)
        self._connect(doc)
        self.placement.forget()
        self._last_sel = []
        self.diagnostics = []
        self.canvas.set_errors({})
        self.navigator.show_new_document()  # no pan or zoom carried over from the previous one
        self.canvas.attach(doc)
        self.inspector.show(None)
        show_problems(self)
        if dirty:
            self.stack.mark_dirty()
        self._on_stack_changed()
        self.schedule_build(0.0)

    def _on_doc_changed(self) -> None:
        self.schedule_build()
        self.session.edited()
        if self.inspector.showing == "graph" and not self._inspector_edit:
            # the graph's fields and its node and link counts (every edit of them ends in ``changed``)
            self._inspector_stale = True

    def _on_param_changed(self, node_id: str, key, old, new) -> None:
        # the inspector's own edits are already on screen; rebuilding would take the field away
        if node_id == self.inspector.node_id and not self._inspector_edit:
            self._inspector_stale = True

    def _on_node_removed(self, node: Node) -> None:
        if self.inspector.node_id == node.id:
            self.inspector.show(None)
        self.placement.forget(node.id)

    def _on_stack_changed(self) -> None:
        self.menus.show_undo(self.stack)
        self.show_title(self.session.title())

    def show_title(self, title: str) -> None:
        """Put ``title`` on the window (when it changed)."""
        if title != self._title:
            self._title = title
            dpg.set_viewport_title(title)

    # ---- what the edit actions ask of the window (their Feedback) --------------------------
    def selection(self) -> list[str]:
        """The selected nodes: the canvas's selection, else the nodes the editor picked (new ones, copies),
        else the node a problem pointed at."""
        sel = self.canvas.selected_nodes()
        if not sel and self.canvas.picked:
            return [n for n in self.doc.nodes if n in self.canvas.picked]
        if not sel and self.canvas.focus in self.doc.nodes:
            return [self.canvas.focus]
        return sel

    def selected_links(self) -> list[Link]:
        """The links selected on the canvas."""
        return self.canvas.selected_links()

    def clear_selection(self) -> None:
        """Select nothing on the canvas and outline no node."""
        self.canvas.clear_selection()
        self.canvas.set_focus(None)
        self.canvas.set_picked([])

    def moved_nodes(self) -> dict[str, tuple[float, float]]:
        """Nodes dragged on the canvas since the document last heard of their positions."""
        return self.canvas.moved_nodes() if self.canvas.doc is self.doc else {}

    def focus_node(self, node_id: str) -> None:
        """Select ``node_id`` for the inspector and outline it (a problem was clicked)."""
        if node_id not in self.doc.nodes:
            return
        self.canvas.clear_selection()
        self.canvas.set_picked([])
        self.canvas.set_focus(node_id)
        self._last_sel = []
        self.inspector.show(node_id)
        self.set_status(f"'{node_id}' selected")

    def refresh_fields(self) -> None:
        """Redraw the inspector's fields on the next frame."""
        self._inspector_stale = True

    def clipboard_text(self) -> str:
        """The system clipboard's text."""
        return dpg.get_clipboard_text()

    def set_clipboard_text(self, text: str) -> None:
        """Put ``text`` on the system clipboard."""
        dpg.set_clipboard_text(text)

    # ---- requests from the panels -----------------------------------------------------
    def drop_type(self, type_name: str, screen_pos) -> str | None:
        """A palette item dropped at ``screen_pos``: add the node with its corner under the mouse."""
        node_id = self.placement.drop(type_name, screen_pos)
        if node_id:
            self.select_new_node(node_id)
        return node_id

    def add_type_at_centre(self, type_name: str) -> str | None:
        """Add a node in the middle of the visible canvas (a palette double-click)."""
        node_id = self.placement.at_centre(type_name)
        if node_id:
            self.select_new_node(node_id)
        return node_id

    def request_link(self, link: Link) -> bool:
        """Link two pins (a drag on the canvas): see :meth:`EditActions.request_link`."""
        self.link_drag.on_link_made()
        return self.actions.request_link(link)

    def request_unlink(self, link: Link) -> None:
        """Remove a link (a Ctrl+drag off its input end) as one undoable step."""
        self.actions.request_unlink(link)

    def set_param(self, node_id: str, key: str, value, from_inspector: bool = False) -> None:
        """Set (or with None reset) a parameter as one undoable step; typing bursts merge.

        ``from_inspector``: the inspector made the edit and shows it already,
        so it is not redrawn (that would take the field being typed in away).
        """
        self._inspector_edit = from_inspector
        try:
            self.actions.set_param(node_id, key, value)
        finally:
            self._inspector_edit = False

    def set_meta(self, key: str, value) -> None:
        """Change the graph's name, description or a setting (from the inspector) as one undoable step."""
        self._inspector_edit = True
        try:
            self.actions.set_meta(key, value)
        finally:
            self._inspector_edit = False

    def rename_node(self, old: str, new: str) -> bool:
        """Give a node a new id, keeping its links; False (and the reason shown) when refused."""
        return self.actions.rename_node(old, new)

    def problems_for(self, node_id: str) -> list[Diagnostic]:
        """The diagnostics that belong to node ``node_id`` (inner nodes of a macro count for it)."""
        return [d for d in self.diagnostics if owner_node(self.doc, d) == node_id]

    def select_new_node(self, node_id: str) -> None:
        """Make a node just added the selection: outlined, in the inspector, what Delete deletes."""
        self.picking.pick([node_id])

    def pick(self, node_ids) -> None:
        """Make ``node_ids`` the selection (see ``nodegraph.editor.picking``)."""
        self.picking.pick(node_ids)

    def note_canvas_selection(self, sel: list[str]) -> None:
        """Take ``sel`` as the canvas's selection already seen (not a new choice to show)."""
        self._last_sel = list(sel)

    def shutdown(self) -> None:
        """Stop the preview worker and remove the recovery copy (a clean exit)."""
        self.worker.stop()
        self.session.close()
        self.canvas.detach()

    # ---- building and the frame loop -----------------------------------------------
    def schedule_build(self, delay: float | None = None) -> None:
        """Rebuild the graph after ``delay`` seconds (default: the debounce delay) without edits."""
        self._build_due = time.monotonic() + (self.build_delay if delay is None else delay)

    def step(self, frames: int = 1) -> None:
        """Render ``frames`` frames, running callbacks and the editor's per-frame work after each."""
        for _ in range(frames):
            self.loop.step()

    def run_loop(self, pacer=None, until=None) -> None:
        """Step frames, paced, until the window closes or ``until()`` is true (see ``frame_loop``)."""
        self.loop.run(pacer, until)

    @property
    def build_due(self) -> float | None:
        """When (``time.monotonic()``) the next build starts; None when none is scheduled."""
        return self._build_due

    def pending_work(self) -> bool:
        """Whether the next frame has per-frame work to do (a redraw, the inspector, a node to place)."""
        return self._redraw_canvas or self._inspector_stale or self.placement.pending is not None

    def tick(self) -> None:
        """The editor's per-frame work, kept small: big graphs need the frame time."""
        now = time.monotonic()
        if self._redraw_canvas:
            self._redraw_canvas = False
            errors = self.canvas.errors
            try:
                self.canvas.attach(self.doc)
                self.canvas.set_errors(errors)
            except Exception as exc:  # drawing fails again: report it once and keep the editor running
                self.report_exception(exc)
        self.placement.on_frame()
        self.navigator.on_frame()
        self.link_drag.on_frame()
        sel = self.canvas.selected_nodes()
        if sel != self._last_sel:
            self._last_sel = sel
            if sel:
                self.canvas.set_focus(None)
                self.canvas.set_picked([])
                self.inspector.show(sel[0] if len(sel) == 1 else None, count=len(sel))
                if len(sel) == 1:
                    self.frame_inspector.select(sel[0])
            elif self.canvas.focus is None and not self.canvas.picked:
                self.inspector.show(None)
        elif self._inspector_stale:
            self._inspector_stale = False
            self.inspector.refresh()
        self.inspector.on_frame()
        if self._build_due is not None and now >= self._build_due:
            self._build_due = None
            self.build_serial += 1
            self.worker.submit(copy_document(self.doc), self.build_serial)
        for result in self.worker.results():
            if result.serial == self.build_serial:
                self._show_result(result)
        self.preview.on_frame()
        self.frame_inspector.on_frame()
        self.effects.on_frame()
        self.session.autosave_if_due(now)
        self.messages.on_frame(now)
        self.input.after_frame()
        counts = (len(self.doc.nodes), len(self.doc.links))
        if counts != self._counts:
            self._counts = counts
            dpg.set_value(self.counts, f"{counts[0]} nodes  {counts[1]} links")

    def _show_result(self, result) -> None:
        show_result(self, result)

    def set_stack_problems(self, lines) -> None:
        """List the Effects stack's ``lost`` lines in the Problems tab beside the graph's problems (empty: none)."""
        found = stack_diagnostics(lines)
        if found != self.stack_problems:
            self.stack_problems = found
            show_problems(self)

    def wait_for_build(self, timeout: float = 20.0) -> bool:
        """Step frames until the latest edit's build is shown (for tests and scripts)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.step()
            if self._build_due is None and self.shown_serial == self.build_serial:
                return True
            time.sleep(0.005)
        return False


def run(path=None) -> int:
    """Open the editor window (on ``path`` when given) and run it until it is closed.

    Returns
    -------
    int
        The exit status: 0, or 1 when there is no display to open the window on.
    """
    problem = display_problem()
    if problem is not None:
        print(f"passgraph edit: error: {problem}; the editor needs an X display "
              f"(use `passgraph render` or `passgraph compile` without one)", file=sys.stderr)
        return 1
    dpg.create_context()
    dpg.configure_app(manual_callback_management=True)
    # fit the screen (a window taller than the screen hid the status bar), and let a
    # window manager's title bar keep the window's top on the screen
    x, y, w, h = window_geometry(screen_size(), margin=24)
    dpg.create_viewport(title="passgraph", width=w, height=h, x_pos=x, y_pos=y, disable_close=True,
                        clear_color=(24, 26, 31, 255))
    editor = Editor(path)
    dpg.setup_dearpygui()
    dpg.show_viewport()
    try:
        editor.run_loop()
    finally:
        editor.shutdown()
        dpg.destroy_context()
    return 0
