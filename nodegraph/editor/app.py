"""The passgraph editor: the window, its menus and shortcuts, and the edit requests.

:class:`Editor` puts the panels together (palette, canvas, inspector,
problems, GLSL, log, preview) and turns every request from them into a
command on the undo stack (``nodegraph.commands``), so every edit can be
undone and every view follows the document through its signals. Every
callback runs through :meth:`Editor.guard`: an exception is shown in the log
and the status bar, and the document stays as it was. :func:`run` is the
entry point of ``passgraph edit``.

The editor never writes graph JSON itself (``nodegraph.fileformat`` does)
and never compiles or renders on the UI thread (the preview worker does).
"""

from __future__ import annotations

import functools
import inspect
import time
import traceback
from pathlib import Path

import dearpygui.dearpygui as dpg

import nodes  # noqa: F401  (registers the node types)
from codegen.errors import Diagnostic, GraphFormatError, PassgraphError
from nodegraph import clipboard, fileformat
from nodegraph.checks import check_link
from nodegraph.commands import (
    AddLink,
    AddNode,
    Command,
    Macro,
    MoveNodes,
    RemoveLink,
    RenameNode,
    SetMeta,
    SetParam,
    UndoStack,
    remove_selection,
)
from nodegraph.document import Document, Link, Node
from nodegraph.editor.canvas import Canvas
from nodegraph.editor.files import FileDialogs, Recovery, RecentFiles, config_dir, graph_path_for_save
from nodegraph.editor.glsl_panel import GlslPanel
from nodegraph.editor.inspector import Inspector
from nodegraph.editor.layout import layered_layout
from nodegraph.editor.palette import Palette
from nodegraph.editor.preview import PreviewPanel, PreviewWorker
from nodegraph.editor.problems import ProblemsPanel
from nodegraph.editor.theme import TEXT, TEXT_DIM, TEXT_ERROR, TEXT_OK, TEXT_WARNING, Theme
from nodegraph.examples import example_path, examples_dir, list_examples
from nodegraph.expand import copy_document
from nodes.registry import get_type

PALETTE_W = 210
SIDE_W = 430
BOTTOM_H = 210
BUILD_DELAY = 0.3      # seconds of quiet after an edit before the graph is rebuilt
AUTOSAVE_EVERY = 20.0  # seconds between recovery copies while there are unsaved changes
TOAST_SECONDS = 6.0
NUDGE = 10             # grid pixels an arrow key moves the selected nodes (Shift: five times that)
LOG_LINES = 400

# Starting parameters for node types that are useless empty; ``{id}`` is the new node's id.
STARTERS = {
    "function": {"code": "vec3 {id}()\n{{\n    return vec3(1.0, 0.5, 0.2);\n}}"},
    "varying": {"type": "vec3", "vertex": "vec3 tout_{id}()\n{{\n    return position;\n}}"},
}

SHORTCUTS = (
    ("Ctrl+N", "new graph"), ("Ctrl+O", "open"), ("Ctrl+S", "save"), ("Ctrl+Shift+S", "save as"),
    ("Ctrl+Z", "undo"), ("Ctrl+Shift+Z / Ctrl+Y", "redo"), ("Ctrl+X / C / V", "cut, copy, paste"),
    ("Ctrl+D", "duplicate"), ("Ctrl+L", "arrange nodes in columns"), ("arrows (+Shift)", "nudge selected nodes"), ("Delete", "delete selected nodes and links"),
    ("Ctrl+drag a link end", "detach a link"), ("middle drag", "pan the canvas"),
)

# (key, Ctrl held, Shift held) -> (action name, Editor method, its arguments). Methods are
# named, not bound, so the table is made once for every editor.
KEY_BINDINGS: dict[tuple[int, bool, bool], tuple[str, str, tuple]] = {
    (dpg.mvKey_Delete, False, False): ("delete", "delete_selection", ()),
    (dpg.mvKey_Z, True, False): ("undo", "undo", ()),
    (dpg.mvKey_Z, True, True): ("redo", "redo", ()),
    (dpg.mvKey_Y, True, False): ("redo", "redo", ()),
    (dpg.mvKey_C, True, False): ("copy", "copy", ()),
    (dpg.mvKey_X, True, False): ("cut", "cut", ()),
    (dpg.mvKey_V, True, False): ("paste", "paste", ()),
    (dpg.mvKey_D, True, False): ("duplicate", "duplicate", ()),
    (dpg.mvKey_S, True, False): ("save", "save", ()),
    (dpg.mvKey_S, True, True): ("save as", "save_as", ()),
    (dpg.mvKey_O, True, False): ("open", "open_dialog", ()),
    (dpg.mvKey_N, True, False): ("new", "new_document", ()),
    (dpg.mvKey_L, True, False): ("arrange", "arrange", ()),
}
KEY_BINDINGS.update({
    (key, False, shift): ("nudge", "nudge", (dx * step, dy * step))
    for key, dx, dy in ((dpg.mvKey_Left, -1, 0), (dpg.mvKey_Right, 1, 0), (dpg.mvKey_Up, 0, -1), (dpg.mvKey_Down, 0, 1))
    for shift, step in ((False, NUDGE), (True, NUDGE * 5))
})


def starter_params(type_name: str, node_id: str) -> dict:
    """Parameters a freshly added node of ``type_name`` starts with."""
    return {k: v.format(id=node_id) for k, v in STARTERS.get(type_name, {}).items()}


def is_example(path) -> bool:
    """Whether ``path`` is one of the bundled example graphs."""
    try:
        return Path(path).resolve().parent == examples_dir().resolve()
    except OSError:
        return False


def owner_node(doc: Document, node_id: str | None) -> str | None:
    """The document node a diagnostic's node id belongs to.

    Diagnostics from a macro's expansion name inner nodes (``blur_h`` for
    the macro ``blur``); they belong to the macro node in the document.
    """
    if node_id is None or node_id in doc.nodes:
        return node_id
    best = None
    for nid in doc.nodes:
        if node_id.startswith(nid + "_") and (best is None or len(nid) > len(best)):
            best = nid
    return best


class Editor:
    """The editor window and everything it does.

    Build it inside a Dear PyGui context (``run`` does that); call
    :meth:`step` once per frame.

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
        self.config = Path(config) if config is not None else config_dir()
        self.recent = RecentFiles(self.config / "recent.json")
        self.recovery = Recovery(self.config)
        self.autosave_every = autosave_every
        self.build_delay = build_delay
        self.text_fields: set[int] = set()
        self.doc = Document()
        self.stack = UndoStack(self.doc)
        self.diagnostics: list[Diagnostic] = []
        self.build_serial = 0
        self.shown_serial = 0
        self.last_result = None
        self.quit_requested = False
        self.clipboard_data: dict | None = None
        self.example = False
        self.last_refusal: str | None = None
        self.errors_logged = 0
        self._build_due: float | None = 0.0
        self._autosave_due: float | None = None
        self._toast_until = 0.0
        self._last_sel: list[str] = []
        self._pending_place: tuple[str, tuple[float, float]] | None = None
        self._inspector_edit = False
        self._inspector_stale = False
        self._redraw_canvas = False
        self._inspector_problems: tuple = ()
        self._title = ""
        self._counts: tuple[int, int] | None = None
        self._log_items: list[int] = []

        self.theme = Theme()
        self.texture_registry = dpg.add_texture_registry()
        self.worker = worker if worker is not None else PreviewWorker(size=preview_size, render=preview)
        self.files = FileDialogs(self)
        self._build_ui()
        self._connect(self.doc)
        self.canvas.attach(self.doc)
        self.stack.changed.connect(self._on_stack_changed)
        self._on_stack_changed()
        if path is not None:
            self.open_path(path)
        self.log(f"passgraph editor ready; settings in {self.config}", "dim")
        if offer_recovery:
            self._offer_recovery()

    # ---- building the window --------------------------------------------------
    def _build_ui(self) -> None:
        with dpg.window(tag="passgraph_main", no_title_bar=True, no_move=True, no_resize=True,
                        no_scrollbar=True, no_scroll_with_mouse=True) as self.window:
            self._build_menu()
            with dpg.group(horizontal=True):
                self.palette = Palette(self, dpg.last_container(), width=PALETTE_W, height=-28)
                with dpg.child_window(width=-SIDE_W, height=-28, border=False) as self.centre:
                    with dpg.group(horizontal=True):
                        self.hint = dpg.add_text("", color=TEXT_DIM)
                    self.canvas = Canvas(self, self.centre, height=-BOTTOM_H)
                    with dpg.tab_bar() as self.bottom_tabs:
                        with dpg.tab(label="Problems") as self.problems_tab:
                            with dpg.child_window(height=-1, border=False) as pw:
                                self.problems = ProblemsPanel(self, pw)
                        with dpg.tab(label="GLSL") as self.glsl_tab:
                            self.glsl = GlslPanel(self, dpg.last_container())
                            for item in (self.glsl.vertex, self.glsl.fragment, self.glsl.log):
                                self.register_text_field(item)
                        with dpg.tab(label="Log") as self.log_tab:
                            self.log_window = dpg.add_child_window(height=-1, border=False)
                with dpg.child_window(width=-1, height=-28, border=False) as self.side:
                    self.preview = PreviewPanel(self, self.side, self.worker, width=SIDE_W - 16)
                    dpg.add_separator()
                    self.inspector = Inspector(self, self.side, height=-1)
            with dpg.group(horizontal=True):
                self.status = dpg.add_text("ready")
                dpg.add_spacer(width=30)
                self.counts = dpg.add_text("", color=TEXT_DIM)
        dpg.set_primary_window(self.window, True)
        # closing the window asks about unsaved changes (the viewport is made with disable_close)
        dpg.set_exit_callback(self.guard(self.request_quit))
        with dpg.handler_registry() as self.handlers:
            dpg.add_key_press_handler(callback=self.guard(self._on_key))
            dpg.add_mouse_release_handler(button=dpg.mvMouseButton_Left, callback=self.guard(self._on_mouse_release))
            dpg.add_mouse_wheel_handler(callback=self.guard(self._on_wheel))

    def _build_menu(self) -> None:
        g = self.guard
        with dpg.menu_bar():
            with dpg.menu(label="File"):
                dpg.add_menu_item(label="New", shortcut="Ctrl+N", callback=g(self.new_document))
                dpg.add_menu_item(label="Open...", shortcut="Ctrl+O", callback=g(self.open_dialog))
                with dpg.menu(label="Open example") as self.examples_menu:
                    pass
                with dpg.menu(label="Open recent") as self.recent_menu:
                    pass
                dpg.add_separator()
                dpg.add_menu_item(label="Save", shortcut="Ctrl+S", callback=g(self.save))
                dpg.add_menu_item(label="Save as...", shortcut="Ctrl+Shift+S", callback=g(self.save_as))
                dpg.add_separator()
                dpg.add_menu_item(label="Quit", callback=g(self.request_quit))
            with dpg.menu(label="Edit"):
                self.undo_item = dpg.add_menu_item(label="Undo", shortcut="Ctrl+Z", callback=g(self.undo))
                self.redo_item = dpg.add_menu_item(label="Redo", shortcut="Ctrl+Shift+Z", callback=g(self.redo))
                dpg.add_separator()
                dpg.add_menu_item(label="Cut", shortcut="Ctrl+X", callback=g(self.cut))
                dpg.add_menu_item(label="Copy", shortcut="Ctrl+C", callback=g(self.copy))
                dpg.add_menu_item(label="Paste", shortcut="Ctrl+V", callback=g(self.paste))
                dpg.add_menu_item(label="Duplicate", shortcut="Ctrl+D", callback=g(self.duplicate))
                dpg.add_menu_item(label="Delete", shortcut="Del", callback=g(self.delete_selection))
            with dpg.menu(label="View"):
                dpg.add_menu_item(label="Problems", callback=g(lambda: dpg.set_value(self.bottom_tabs, self.problems_tab)))
                dpg.add_menu_item(label="GLSL", callback=g(lambda: dpg.set_value(self.bottom_tabs, self.glsl_tab)))
                dpg.add_menu_item(label="Log", callback=g(lambda: dpg.set_value(self.bottom_tabs, self.log_tab)))
                dpg.add_separator()
                dpg.add_menu_item(label="Arrange nodes", shortcut="Ctrl+L", callback=g(self.arrange))
                dpg.add_menu_item(label="Rebuild now", callback=g(lambda: self.schedule_build(0.0)))
            with dpg.menu(label="Help"):
                for keys, what in SHORTCUTS:
                    dpg.add_menu_item(label=f"{keys:<24} {what}", enabled=False)
        self._fill_examples_menu()
        self._fill_recent_menu()

    def _fill_examples_menu(self) -> None:
        dpg.delete_item(self.examples_menu, children_only=True)
        names = list_examples()
        for name in names:
            dpg.add_menu_item(label=name.replace("_", " "), parent=self.examples_menu, user_data=name,
                              callback=self.guard(lambda s, a, u: self.open_example(u)))
        if not names:
            dpg.add_menu_item(label="(no examples found)", parent=self.examples_menu, enabled=False)

    def _fill_recent_menu(self) -> None:
        dpg.delete_item(self.recent_menu, children_only=True)
        items = self.recent.items()
        for p in items:
            dpg.add_menu_item(label=f"{p.name}   ({p.parent})", parent=self.recent_menu, user_data=str(p),
                              callback=self.guard(lambda s, a, u: self.open_path_asking(u)))
        if not items:
            dpg.add_menu_item(label="(none yet)", parent=self.recent_menu, enabled=False)

    # ---- robustness -------------------------------------------------------------
    def guard(self, fn):
        """Wrap a callback: an exception is logged and shown, never raised into Dear PyGui.

        Callbacks change the document only through commands, which are
        atomic, so after a failure the document is as it was.
        """
        # Dear PyGui passes (sender, app_data, user_data); give a callback what it takes
        # (worked out once here, not on every call)
        n = _arity(fn)

        @functools.wraps(fn)
        def wrapper(*args):
            try:
                return fn(*args[:n]) if n is not None else fn(*args)
            except PassgraphError as exc:
                self.refuse(exc.message)
            except Exception as exc:
                self.report_exception(exc)
            return None
        return wrapper

    def guard_view(self, slot):
        """Wrap a view's document slot: a failure is reported and the view redrawn next frame.

        The document's edit has already happened when its signal fires, so
        the edit stands (and can be undone); only the drawing is repaired.
        """
        @functools.wraps(slot)
        def wrapper(*args):
            try:
                return slot(*args)
            except Exception as exc:
                self.report_exception(exc)
                self._redraw_canvas = True
            return None
        return wrapper

    def report_exception(self, exc: BaseException) -> None:
        """Show an unexpected error in the log (with where it happened) and the status bar."""
        self.errors_logged += 1
        tb = traceback.format_exception(type(exc), exc, exc.__traceback__, limit=6)
        self.log(f"internal error: {type(exc).__name__}: {exc}", "error")
        for line in "".join(tb).rstrip().splitlines()[-8:]:
            self.log(f"    {line}", "dim")
        self.set_status(f"internal error: {type(exc).__name__}: {exc} (details in the Log tab)", "error")

    def log(self, message: str, level: str = "info") -> None:
        """Add a line to the Log tab."""
        color = {"error": TEXT_ERROR, "warning": TEXT_WARNING, "ok": TEXT_OK, "dim": TEXT_DIM}.get(level)
        kw = {"color": color} if color else {}
        stamp = time.strftime("%H:%M:%S")
        self._log_items.append(dpg.add_text(f"{stamp}  {message}", parent=self.log_window, **kw))
        while len(self._log_items) > LOG_LINES:
            dpg.delete_item(self._log_items.pop(0))

    def log_text(self) -> str:
        """Everything in the Log tab, one line each (for tests and bug reports)."""
        return "\n".join(dpg.get_value(i) for i in self._log_items)

    def set_status(self, message: str, level: str = "info", toast: bool = False) -> None:
        """Show ``message`` in the status bar (and above the canvas when ``toast``)."""
        color = {"error": TEXT_ERROR, "warning": TEXT_WARNING, "ok": TEXT_OK}.get(level, TEXT)
        dpg.set_value(self.status, message)
        dpg.configure_item(self.status, color=color)
        if toast:
            dpg.set_value(self.hint, message)
            dpg.configure_item(self.hint, color=color)
            self._toast_until = time.monotonic() + TOAST_SECONDS

    def refuse(self, reason: str) -> None:
        """Tell the user why an edit was not made (above the canvas, in the status bar and the log)."""
        self.last_refusal = reason
        self.log(f"refused: {reason}", "warning")
        self.set_status(f"refused: {reason}", "error", toast=True)

    # ---- text fields and shortcuts ------------------------------------------------
    def register_text_field(self, item: int) -> None:
        """Note a text field: shortcuts do nothing while it is being edited."""
        self.text_fields.add(item)
        if len(self.text_fields) > 400:
            self.text_fields = {i for i in self.text_fields if dpg.does_item_exist(i)}

    def text_field_active(self) -> bool:
        """True while the user is typing in any text field (shortcuts must not fire)."""
        for item in list(self.text_fields):
            if not dpg.does_item_exist(item):
                self.text_fields.discard(item)
            elif dpg.is_item_active(item):
                return True
        return False

    def _on_key(self, sender, key, user_data=None) -> None:
        self.shortcut(int(key), ctrl=_down(dpg.mvKey_LControl, dpg.mvKey_RControl),
                      shift=_down(dpg.mvKey_LShift, dpg.mvKey_RShift))

    def shortcut(self, key: int, ctrl: bool = False, shift: bool = False) -> str | None:
        """Run the action bound to a key press; return its name, or None when nothing ran.

        Nothing runs while a text field is being edited (the field's own
        Ctrl+Z, Ctrl+C and Delete apply there) or while a question is open.
        """
        if self.text_field_active() or self.files.asking:
            return None
        found = KEY_BINDINGS.get((key, ctrl, shift))
        if found is None:
            return None
        name, method, args = found
        getattr(self, method)(*args)
        return name

    # ---- the document -----------------------------------------------------------------
    def _connect(self, doc: Document) -> None:
        doc.changed.connect(self._on_doc_changed)
        doc.node_removed.connect(self._on_node_removed)
        doc.param_changed.connect(self._on_param_changed)

    def _disconnect(self, doc: Document) -> None:
        doc.changed.disconnect(self._on_doc_changed)
        doc.node_removed.disconnect(self._on_node_removed)
        doc.param_changed.disconnect(self._on_param_changed)

    def set_document(self, doc: Document, dirty: bool = False) -> None:
        """Show ``doc`` in place of the current one (no question asked: see :meth:`ensure_saved`)."""
        self._disconnect(self.doc)
        self.stack.changed.disconnect(self._on_stack_changed)
        self.doc = doc
        self.stack = UndoStack(doc)
        self.stack.changed.connect(self._on_stack_changed)
        self._connect(doc)
        self._pending_place = None
        self._last_sel = []
        self.diagnostics = []
        self.canvas.set_errors({})
        self.canvas.attach(doc)
        self.inspector.show(None)
        self.problems.set([])
        if dirty:
            self.stack.mark_dirty()
        self._on_stack_changed()
        self.schedule_build(0.0)
        self._autosave_due = None
        if not dirty:
            self.recovery.clear()

    def _on_doc_changed(self) -> None:
        self.schedule_build()
        if self._autosave_due is None:
            self._autosave_due = time.monotonic() + self.autosave_every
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
        if self._pending_place and self._pending_place[0] == node.id:
            self._pending_place = None

    def _on_stack_changed(self) -> None:
        u, r = self.stack.undo_label, self.stack.redo_label
        dpg.configure_item(self.undo_item, label=f"Undo {u}" if u else "Undo", enabled=u is not None)
        dpg.configure_item(self.redo_item, label=f"Redo {r}" if r else "Redo", enabled=r is not None)
        self._update_title()

    def title(self) -> str:
        """The window title: file name, an unsaved-changes mark, the program."""
        name = self.doc.path.name if self.doc.path else "untitled"
        if self.example:
            name += " (example)"
        mark = " *" if self.stack.dirty else ""
        return f"{name}{mark} - {self.doc.name} - passgraph"

    def _update_title(self) -> None:
        t = self.title()
        if t != self._title:
            self._title = t
            dpg.set_viewport_title(t)

    def execute(self, command: Command) -> Command | None:
        """Do a command through the undo stack; a refused one is reported, the document unchanged."""
        self.poll_moves()
        try:
            return self.stack.push(command)
        except PassgraphError as exc:
            self.refuse(exc.message)
            return None

    # ---- edit requests (from the panels and shortcuts) -------------------------------
    def add_node(self, type_name: str, pos=(0.0, 0.0), params: dict | None = None) -> str | None:
        """Add a node of ``type_name`` at grid position ``pos``; return its id."""
        get_type(type_name)  # refuse unknown types before making an id
        node_id = self.doc.unique_id(type_name)
        p = starter_params(type_name, node_id) if params is None else dict(params)
        cmd = self.execute(AddNode(Node(node_id, type_name, p, (round(pos[0]), round(pos[1])))))
        if cmd is None:
            return None
        self.set_status(f"added {type_name} '{node_id}'")
        return node_id

    def drop_type(self, type_name: str, screen_pos) -> str | None:
        """A palette item dropped at ``screen_pos``: add the node with its corner under the mouse."""
        grid = self.canvas.screen_to_grid(*screen_pos)
        if grid is not None:
            return self.add_node(type_name, grid)
        # nothing drawn yet to measure the panning with: place it after the next frame
        node_id = self.add_node(type_name, (0, 0))
        if node_id:
            self._pending_place = (node_id, tuple(screen_pos))
        return node_id

    def add_type_at_centre(self, type_name: str) -> str | None:
        """Add a node in the middle of the visible canvas (a palette double-click)."""
        cx, cy = self.canvas.view_centre()
        return self.drop_type(type_name, (cx - 70, cy - 40))

    def _place_pending(self) -> None:
        node_id, (sx, sy) = self._pending_place
        origin = self.canvas.node_screen_origin(node_id)
        if origin is None:
            return
        self._pending_place = None
        node = self.doc.nodes.get(node_id)
        if node is None:
            return
        pos = (round(node.pos[0] + sx - origin[0]), round(node.pos[1] + sy - origin[1]))
        top = self.stack.top
        if isinstance(top, AddNode) and top.node.id == node_id:
            # part of adding the node, not a separate step to undo
            top.node.pos = pos
            self.doc.move_node(node_id, pos)
        else:
            self.execute(MoveNodes.to(self.doc, {node_id: pos}))

    def request_link(self, link: Link) -> bool:
        """Link two pins, replacing the link into a one-link pin; refuse with the reason when they do not fit."""
        doc = self.doc
        replaced = []
        dst = doc.nodes.get(link.dst)
        if dst is not None:
            try:
                spec = get_type(dst.type).input_pin(dst.params, link.dst_pin)
            except PassgraphError:
                spec = None
            if spec is not None and not spec.multi:
                replaced = [k for k in doc.links_into(link.dst, link.dst_pin) if k != link]
        why = check_link(doc, link, ignore=replaced)
        if why is not None:
            self.refuse(why.message)
            return False
        cmds = [RemoveLink(k) for k in replaced] + [AddLink(link)]
        cmd = cmds[0] if len(cmds) == 1 else Macro(f"relink {link.dst_ref}", cmds)
        if self.execute(cmd) is None:
            return False
        self.set_status(f"linked {link}")
        return True

    def request_unlink(self, link: Link) -> None:
        """Remove a link as one undoable step (a Ctrl+drag off its input end)."""
        if link in self.doc.links:
            self.execute(RemoveLink(link))
            self.set_status(f"unlinked {link}")

    def set_param(self, node_id: str, key: str, value, from_inspector: bool = False) -> None:
        """Set (or with None reset) a parameter as one undoable step; typing bursts merge."""
        if node_id is None or node_id not in self.doc.nodes:
            return
        self._inspector_edit = from_inspector
        try:
            self.execute(SetParam.of(self.doc, node_id, key, value))
        finally:
            self._inspector_edit = False

    def set_meta(self, key: str, value) -> None:
        """Change the graph's name, description or a setting as one undoable step."""
        self._inspector_edit = True
        try:
            self.execute(SetMeta.of(self.doc, key, value))
        finally:
            self._inspector_edit = False

    def rename_node(self, old: str, new: str) -> bool:
        """Give a node a new id, keeping its links; False (and the reason shown) when refused."""
        if self.execute(RenameNode(old, new)) is None:
            self._inspector_stale = True
            return False
        self.focus_node(new)
        return True

    def selection(self) -> list[str]:
        """The selected nodes: the canvas's selection, else the node a problem pointed at."""
        sel = self.canvas.selected_nodes()
        if not sel and self.canvas.focus in self.doc.nodes:
            return [self.canvas.focus]
        return sel

    def delete_selection(self) -> None:
        """Delete the selected nodes and links as one undoable step."""
        nodes_ = self.selection()
        links = self.canvas.selected_links()
        if not nodes_ and not links:
            self.set_status("nothing selected to delete")
            return
        if self.execute(remove_selection(self.doc, nodes_, links)) is not None:
            self.canvas.clear_selection()
            self.canvas.set_focus(None)
            self.set_status(f"deleted {len(nodes_)} nodes, {len(links)} links")

    def copy(self) -> int:
        """Copy the selected nodes (and the links between them); return how many."""
        sel = self.selection()
        if not sel:
            self.set_status("nothing selected to copy")
            return 0
        self.poll_moves()
        self.clipboard_data = clipboard.copy_nodes(self.doc, sel)
        dpg.set_clipboard_text(clipboard.to_text(self.clipboard_data))
        self.set_status(f"copied {len(sel)} node{'s' * (len(sel) != 1)}")
        return len(sel)

    def cut(self) -> None:
        """Copy the selection, then delete it."""
        if self.copy():
            self.delete_selection()

    def paste(self) -> dict[str, str]:
        """Paste the clipboard under the mouse (or beside the originals); return old -> new ids."""
        data = None
        try:
            data = clipboard.from_text(dpg.get_clipboard_text() or "")
        except GraphFormatError:
            data = self.clipboard_data  # the system clipboard holds something else: use our own copy
        if not data or not data.get("nodes"):
            self.set_status("the clipboard holds no nodes")
            return {}
        at = None
        mx, my = dpg.get_mouse_pos(local=False)
        if self.canvas.contains_screen_point(mx, my):
            at = self.canvas.screen_to_grid(mx, my)
        cmd, ids = clipboard.paste_command(self.doc, data, at=at)
        if self.execute(cmd) is None:
            return {}
        self.set_status(f"pasted {len(ids)} node{'s' * (len(ids) != 1)}")
        return ids

    def duplicate(self) -> dict[str, str]:
        """Copy the selected nodes beside themselves, with the links between them; return old -> new ids."""
        sel = self.selection()
        if not sel:
            self.set_status("nothing selected to duplicate")
            return {}
        self.poll_moves()
        cmd, ids = clipboard.duplicate_command(self.doc, sel)
        if self.execute(cmd) is None:
            return {}
        self.set_status(f"duplicated {len(ids)} node{'s' * (len(ids) != 1)}")
        return ids

    def nudge(self, dx: float, dy: float) -> None:
        """Move the selected nodes by (dx, dy); a run of nudges is one undo step."""
        sel = self.selection()
        if not sel:
            return
        self.poll_moves()
        pos = {nid: (self.doc.nodes[nid].pos[0] + dx, self.doc.nodes[nid].pos[1] + dy) for nid in sel}
        self.execute(MoveNodes.to(self.doc, pos, mergeable=True))

    def arrange(self) -> None:
        """Lay all nodes out in columns along their links, as one undoable move."""
        self.poll_moves()
        sizes = self.canvas.drawn_sizes()
        current = {nid: n.pos for nid, n in self.doc.nodes.items()}
        # start at the visible top-left corner: the canvas cannot be panned from code
        x, y, _, _ = self.canvas.screen_rect()
        corner = self.canvas.screen_to_grid(x, y)
        origin = (corner[0] + 30, corner[1] + 30) if corner else (40, 40)
        pos = layered_layout(self.doc.nodes, self.doc.links, sizes, current, origin=origin)
        if self.execute(MoveNodes.to(self.doc, pos)) is not None:
            self.set_status(f"arranged {len(pos)} nodes")

    def undo(self) -> None:
        """Undo the last step (after recording a drag that is not recorded yet)."""
        self.poll_moves()
        cmd = self.stack.undo()
        self.set_status(f"undid {cmd.label}" if cmd else "nothing to undo")
        self._inspector_stale = True

    def redo(self) -> None:
        """Redo the last undone step."""
        cmd = self.stack.redo()
        self.set_status(f"redid {cmd.label}" if cmd else "nothing to redo")
        self._inspector_stale = True

    def poll_moves(self) -> None:
        """Record nodes dragged on the canvas as one Move step (there is no node-moved event)."""
        if self.canvas.doc is not self.doc:
            return
        moved = self.canvas.moved_nodes()
        if moved:
            try:
                self.stack.push(MoveNodes.to(self.doc, moved))
            except PassgraphError as exc:
                self.refuse(exc.message)

    def _on_mouse_release(self, sender, app_data=None, user_data=None) -> None:
        self.poll_moves()

    def _on_wheel(self, sender, app_data, user_data=None) -> None:
        self.preview.on_wheel(app_data)

    def focus_node(self, node_id: str) -> None:
        """Select ``node_id`` for the inspector and outline it (a problem was clicked)."""
        node_id = owner_node(self.doc, node_id)
        if node_id not in self.doc.nodes:
            return
        self.canvas.clear_selection()
        self.canvas.set_focus(node_id)
        self._last_sel = []
        self.inspector.show(node_id)
        self.set_status(f"'{node_id}' selected")

    def problems_for(self, node_id: str) -> list[Diagnostic]:
        """The diagnostics that belong to node ``node_id`` (inner nodes of a macro count for it)."""
        return [d for d in self.diagnostics if owner_node(self.doc, d.node) == node_id]

    # ---- files ------------------------------------------------------------------------
    def ensure_saved(self, then, what: str = "continue") -> None:
        """Run ``then`` now, or after asking whether to save unsaved changes first."""
        if not self.stack.dirty:
            then()
            return
        name = self.doc.path.name if self.doc.path else "the untitled graph"

        def save_then():
            if self.save():
                then()
        self.files.ask("Unsaved changes", f"{name} has unsaved changes. Save them before you {what}?",
                       {"Save": self.guard(save_then), "Discard": self.guard(then), "Cancel": lambda: None})

    def new_document(self) -> None:
        """Start an empty graph (asking about unsaved changes first)."""
        def then():
            self.set_document(Document())
            self.example = False
            self._update_title()
            self.set_status("new graph")
        self.ensure_saved(then, "start a new graph")

    def open_dialog(self) -> None:
        """Ask for a graph file and open it (asking about unsaved changes first)."""
        self.ensure_saved(lambda: self.files.choose_open(self.guard(self.open_path)), "open another graph")

    def open_path_asking(self, path) -> None:
        """Open ``path`` after asking about unsaved changes (the recent-files menu)."""
        self.ensure_saved(lambda: self.open_path(path), "open another graph")

    def open_example(self, name: str) -> None:
        """Open a bundled example; saving it asks for a new file."""
        path = example_path(name)
        self.ensure_saved(lambda: self.open_path(path, remember=False), "open the example")

    def open_path(self, path, remember: bool = True) -> bool:
        """Open a graph file now (unsaved changes are not asked about: see :meth:`open_path_asking`)."""
        try:
            doc = fileformat.load(path)
        except PassgraphError as exc:
            self.refuse(f"cannot open {path}: {exc.message}")
            return False
        except OSError as exc:
            self.refuse(f"cannot open {path}: {exc.strerror or exc}")
            return False
        self.set_document(doc)
        # Save must not overwrite a bundled example: it asks for a new file instead
        self.example = is_example(doc.path)
        self._update_title()
        if remember and not self.example:
            self.recent.add(doc.path)
            self._fill_recent_menu()
        self.log(f"opened {doc.path}", "ok")
        self.set_status(f"opened {doc.path.name}: {len(doc.nodes)} nodes, {len(doc.links)} links", "ok")
        return True

    def save(self) -> bool:
        """Save to the document's file (asks for one when it has none); True when written."""
        if self.doc.path is None or self.example:
            self.save_as()
            return False
        return self.save_to(self.doc.path)

    def save_as(self) -> None:
        """Ask for a file and save the graph there."""
        self.files.choose_save(self.guard(self.save_to))

    def save_to(self, path) -> bool:
        """Write the document to ``path`` (atomically) and make it the document's file."""
        self.poll_moves()
        target = graph_path_for_save(str(path))
        try:
            written = fileformat.save(self.doc, target)
        except PassgraphError as exc:
            self.refuse(f"cannot save: {exc.message}")
            return False
        except OSError as exc:
            self.refuse(f"cannot save {target}: {exc.strerror or exc}")
            return False
        self.example = False
        self.stack.mark_clean()
        self.recent.add(written)
        self._fill_recent_menu()
        self.recovery.clear()
        self._autosave_due = None
        self.log(f"saved {written}", "ok")
        self.set_status(f"saved {written.name}", "ok")
        self._update_title()
        return True

    def autosave(self) -> Path | None:
        """Write the recovery copy now (when there are unsaved changes)."""
        self._autosave_due = None
        if not self.stack.dirty:
            self.recovery.clear()
            return None
        try:
            return self.recovery.write(self.doc)
        except (PassgraphError, OSError) as exc:
            self.log(f"autosave failed: {exc}", "warning")
            return None

    def _offer_recovery(self) -> None:
        orphans = self.recovery.orphans()
        if not orphans:
            return
        copy_path = orphans[0]
        info = self.recovery.describe(copy_path)
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(info["time"]))
        source = info["source"] or "an untitled graph"

        def restore():
            try:
                doc = self.recovery.restore(copy_path)
            except PassgraphError as exc:
                self.refuse(f"the recovery copy is damaged: {exc.message}")
                return
            self.set_document(doc, dirty=True)
            self.recovery.discard(copy_path)
            self.autosave()
            self.log(f"restored unsaved work on {source} from {copy_path}", "ok")
            self.set_status("restored unsaved work: save it to keep it", "ok")

        self.files.ask("Restore unsaved work?",
                       f"passgraph did not close properly last time. Unsaved work on {source} "
                       f"(autosaved {when}) can be restored.",
                       {"Restore": self.guard(restore),
                        "Discard": self.guard(lambda: self.recovery.discard(copy_path)),
                        "Later": lambda: None})

    def request_quit(self) -> None:
        """Quit, asking first about unsaved changes."""
        self.ensure_saved(self._quit, "quit")

    def _quit(self) -> None:
        self.quit_requested = True

    def shutdown(self) -> None:
        """Stop the preview worker and remove the recovery copy (a clean exit)."""
        self.worker.stop()
        self.recovery.clear()
        self.canvas.detach()

    # ---- building and the frame loop -----------------------------------------------
    def schedule_build(self, delay: float | None = None) -> None:
        """Rebuild the graph after ``delay`` seconds (default: the debounce delay) without edits."""
        due = time.monotonic() + (self.build_delay if delay is None else delay)
        self._build_due = due

    def step(self, frames: int = 1) -> None:
        """Render ``frames`` frames, running callbacks and the editor's per-frame work after each."""
        for _ in range(frames):
            dpg.render_dearpygui_frame()
            self.canvas.after_frame()
            jobs = dpg.get_callback_queue()
            if jobs:
                dpg.run_callbacks(jobs)
            self.tick()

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
        if self._pending_place:
            self._place_pending()
        sel = self.canvas.selected_nodes()
        if sel != self._last_sel:
            self._last_sel = sel
            if sel:
                self.canvas.set_focus(None)
                self.inspector.show(sel[0] if len(sel) == 1 else None, count=len(sel))
            elif self.canvas.focus is None:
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
        if self._autosave_due is not None and now >= self._autosave_due:
            self.autosave()
        if self._toast_until and now > self._toast_until:
            self._toast_until = 0.0
            dpg.set_value(self.hint, "")
        counts = (len(self.doc.nodes), len(self.doc.links))
        if counts != self._counts:
            self._counts = counts
            dpg.set_value(self.counts, f"{counts[0]} nodes  {counts[1]} links")

    def _show_result(self, result) -> None:
        self.shown_serial = result.serial
        self.last_result = result
        self.diagnostics = list(result.diagnostics)
        self.problems.set(self.diagnostics)
        errors: dict[str, str] = {}
        for d in self.diagnostics:
            owner = owner_node(self.doc, d.node)
            if d.severity == "error" and owner is not None and owner not in errors:
                errors[owner] = d.message
        self.canvas.set_errors(errors)
        self.glsl.set(result.sources, result.log)
        n_err = sum(d.severity == "error" for d in self.diagnostics)
        if n_err:
            self.log(f"build {result.serial}: {n_err} error{'s' * (n_err != 1)}", "error")
        else:
            self.log(f"build {result.serial}: OK, {len(result.sources)} passes in {result.seconds * 1000:.0f} ms", "ok")
        shown = self.inspector.node_id
        problems = tuple(self.problems_for(shown)) if shown is not None else ()
        if problems != self._inspector_problems:
            self._inspector_problems = problems
            self._inspector_stale = True  # the inspector lists the node's problems

    def wait_for_build(self, timeout: float = 20.0) -> bool:
        """Step frames until the latest edit's build is shown (for tests and scripts)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.step()
            if self._build_due is None and self.shown_serial == self.build_serial:
                return True
            time.sleep(0.005)
        return False


def _arity(fn) -> int | None:
    """How many of (sender, app_data, user_data) a callback takes; None when it takes any number."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None
    n = 0
    for p in sig.parameters.values():
        if p.kind == p.VAR_POSITIONAL:
            return None
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD):
            n += 1
    return n


def _down(*keys) -> bool:
    return any(dpg.is_key_down(k) for k in keys)


def run(path=None) -> int:
    """Open the editor window (on ``path`` when given) and run it until it is closed.

    Returns
    -------
    int
        The exit status: 0.
    """
    dpg.create_context()
    dpg.configure_app(manual_callback_management=True)
    dpg.create_viewport(title="passgraph", width=1560, height=940, disable_close=True,
                        clear_color=(24, 26, 31, 255))
    editor = Editor(path)
    dpg.setup_dearpygui()
    dpg.show_viewport()
    try:
        while dpg.is_dearpygui_running() and not editor.quit_requested:
            editor.step()
    finally:
        editor.shutdown()
        dpg.destroy_context()
    return 0
