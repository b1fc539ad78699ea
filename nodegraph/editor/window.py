"""The editor window's layout: the menu bar, the palette, canvas, bottom tabs, preview and inspector.

:func:`build_window` makes the main window's items for an
:class:`~nodegraph.editor.app.Editor` and sets the panels on it as
attributes (``ed.canvas``, ``ed.problems``, ``ed.preview`` ...), then the
windows that float above it (the frame inspector, the Effects panel) and
the frame loop. It only builds: what the panels do lives in their modules,
and the editor's per-frame work in ``app``.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from nodegraph.editor.canvas import Canvas
from nodegraph.editor.effects_panel import EffectsPanel
from nodegraph.editor.frame_inspector import FrameInspector
from nodegraph.editor.frame_loop import FrameLoop
from nodegraph.editor.glsl_panel import GlslPanel
from nodegraph.editor.inspector import Inspector
from nodegraph.editor.menus import MenuBar
from nodegraph.editor.messages import Messages
from nodegraph.editor.palette import Palette
from nodegraph.editor.preview_panel import PreviewPanel
from nodegraph.editor.problems import ProblemsPanel
from nodegraph.editor.theme import TEXT_DIM

PALETTE_W = 210
SIDE_W = 430
BOTTOM_H = 210


def build_window(ed) -> None:
    """Make the editor's window and panels, set them on ``ed`` and make its frame loop.

    Parameters
    ----------
    ed : Editor
        The editor, with its worker, theme, texture registry, guard and input already made.
    """
    with dpg.window(tag="passgraph_main", no_title_bar=True, no_move=True, no_resize=True,
                    no_scrollbar=True, no_scroll_with_mouse=True) as ed.window:
        ed.menus = MenuBar(ed)
        with dpg.group(horizontal=True):
            ed.palette = Palette(ed, dpg.last_container(), width=PALETTE_W, height=-28)
            with dpg.child_window(width=-SIDE_W, height=-28, border=False) as ed.centre:
                with dpg.group(horizontal=True):
                    ed.hint = dpg.add_text("", color=TEXT_DIM)
                ed.canvas = Canvas(ed, ed.centre, height=-BOTTOM_H)
                with dpg.tab_bar() as ed.bottom_tabs:
                    with dpg.tab(label="Problems") as ed.problems_tab:
                        with dpg.child_window(height=-1, border=False) as pw:
                            ed.problems = ProblemsPanel(ed, pw)
                    with dpg.tab(label="GLSL") as ed.glsl_tab:
                        ed.glsl = GlslPanel(ed, dpg.last_container())
                        for item in (ed.glsl.vertex, ed.glsl.fragment, ed.glsl.log):
                            ed.register_text_field(item)
                    with dpg.tab(label="Log") as ed.log_tab:
                        ed.log_window = dpg.add_child_window(height=-1, border=False)
            with dpg.child_window(width=-1, height=-28, border=False) as ed.side:
                ed.preview = PreviewPanel(ed, ed.side, ed.worker, width=SIDE_W - 16)
                dpg.add_separator()
                ed.inspector = Inspector(ed, ed.side, height=-1)
        with dpg.group(horizontal=True):
            ed.status = dpg.add_text("ready")
            dpg.add_spacer(width=30)
            ed.counts = dpg.add_text("", color=TEXT_DIM)
    ed.messages = Messages(ed.status, ed.hint, ed.log_window)
    ed.frame_inspector = FrameInspector(ed)
    ed.effects = EffectsPanel(ed)
    ed.loop = FrameLoop(ed)
    dpg.set_primary_window(ed.window, True)
    # closing the window asks about unsaved changes (the viewport is made with disable_close)
    dpg.set_exit_callback(ed.guard(ed.session.request_quit))
    with dpg.handler_registry() as ed.handlers:
        ed.input.install()
