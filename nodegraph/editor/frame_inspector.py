"""The frame inspector: the contents of any texture or pass of the frame, pass by pass, and pass times.

Selecting a texture node or a pass node opens a window with what that
texture holds (or what that pass wrote) as it is right after the pass that
writes it, whatever later passes do to the memory. A scrubber steps through
the frame in pass order; a texture list picks among what the pass writes;
views show the colour (with an exposure slider for HDR targets), one
channel, or a depth target's depth linearised with its camera's near and
far planes; the texel under the mouse is read out in the texture's own
values. Below, a table of the passes in frame order with their GPU times,
which the pass nodes on the canvas show too (``pass_badges``).

The captures are made by the preview worker on its own OpenGL context
(``frame_probe``, ``renderer.capture``); this window only asks, takes the
answers and draws them (``texel_view``). Its texture is registered only
while the window is open: Dear PyGui uploads every registered texture every
frame.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg
import numpy as np

from nodegraph.editor.pass_badges import PassBadges
from nodegraph.editor.texel_view import display_image, fit, texel_text, views_for
from nodegraph.editor.theme import TEXT_DIM, TEXT_ERROR

BOX = 448            # the image area, pixels square


class FrameInspector:
    """The frame inspector window of one editor (see the module notes)."""

    def __init__(self, editor):
        self.ed = editor
        self.passes: list = []               # frame_probe.PassInfo of the last build
        self.node_id: str | None = None      # the node whose contents are shown
        self.pass_index: int | None = None
        self.texture_name: str | None = None
        self.view: str | None = None
        self.capture = None
        self.closed_by_user = False
        self.changed = False                 # the last on_frame showed something new
        self._asked = 0
        self._texture: int | None = None
        self._buffer = np.zeros(BOX * BOX * 4, np.float32)
        self._shown_size = (BOX, BOX)
        self._pixel = ""
        self.badges = PassBadges(editor.canvas)
        with dpg.window(label="Frame inspector", show=False, width=BOX + 32, height=BOX + 330, pos=(640, 70),
                        on_close=editor.guard(self._on_close)) as self.window:
            self.title = dpg.add_text("select a texture or a pass node")
            with dpg.group(horizontal=True):
                dpg.add_button(label="<", callback=editor.guard(lambda *a: self.step_pass(-1)))
                self.scrub = dpg.add_slider_int(label="pass", min_value=1, max_value=1, default_value=1, width=200,
                                                callback=editor.guard(self._on_scrub))
                dpg.add_button(label=">", callback=editor.guard(lambda *a: self.step_pass(1)))
                self.pass_label = dpg.add_text("", color=TEXT_DIM)
            with dpg.group(horizontal=True):
                self.texture_combo = dpg.add_combo([], label="texture", width=170,
                                                   callback=editor.guard(self._on_texture))
                self.view_combo = dpg.add_combo([], label="view", width=130, callback=editor.guard(self._on_view))
            self.exposure = dpg.add_slider_float(label="exposure (stops)", min_value=-10.0, max_value=10.0,
                                                 default_value=0.0, width=250, callback=editor.guard(self._on_view))
            self.image_group = dpg.add_group()
            self.pixel = dpg.add_text("", color=TEXT_DIM)
            self.status = dpg.add_text("", color=TEXT_ERROR)
            dpg.add_separator()
            dpg.add_text("passes in frame order (GPU ms: the last build's first frame)", color=TEXT_DIM)
            self.table = dpg.add_table(header_row=True, borders_innerH=True, row_background=True, height=150,
                                       scrollY=True)
            for label in ("#", "pass", "node", "GPU ms"):
                dpg.add_table_column(label=label, parent=self.table)

    # ---- what is shown -----------------------------------------------------------
    @property
    def shown(self) -> bool:
        """Whether the window is open."""
        return bool(dpg.is_item_shown(self.window))

    def open(self) -> None:
        """Open the window (the View menu; selecting a texture or pass node opens it too)."""
        self.closed_by_user = False
        if self._texture is None:
            self._texture = dpg.add_raw_texture(BOX, BOX, self._buffer, format=dpg.mvFormat_Float_rgba,
                                                parent=self.ed.texture_registry)
            self.image = dpg.add_image(self._texture, parent=self.image_group, width=BOX, height=BOX)
        dpg.show_item(self.window)
        self._ask()

    def close(self) -> None:
        """Close the window and stop capturing."""
        dpg.hide_item(self.window)
        self.ed.worker.inspect(None)
        if self._texture is not None:
            dpg.delete_item(self.image)
            dpg.delete_item(self._texture)
            self._texture = None

    def _on_close(self, *args) -> None:
        self.closed_by_user = True
        self.close()

    def passes_of(self, node_id: str) -> list:
        """The passes of the last build that node ``node_id`` made (a macro makes several)."""
        return [p for p in self.passes if p.origin == node_id]

    def select(self, node_id: str | None) -> bool:
        """Show node ``node_id``'s contents if it is a texture or a pass of the frame; True if it is."""
        target = self._target(node_id) if node_id is not None else None
        if target is None:
            return False
        self.node_id = node_id
        self.pass_index, self.texture_name = target
        if not self.closed_by_user:
            self.open()
        return True

    def _target(self, node_id: str) -> tuple[int, str | None] | None:
        made = [p for p in self.passes_of(node_id) if p.writes]
        if made:
            return made[-1].index, made[-1].writes[0]
        written = [p for p in self.passes if node_id in p.writes]
        if written:   # a texture: as the last pass that writes it leaves it
            return written[-1].index, node_id
        return None

    def step_pass(self, delta: int) -> None:
        """Show the previous (-1) or next (+1) pass's outputs."""
        if self.passes:
            current = self.pass_index if self.pass_index is not None else -1
            self.show_pass(max(0, min(len(self.passes) - 1, current + delta)))

    def show_pass(self, index: int, texture: str | None = None) -> None:
        """Show what pass ``index`` wrote, right after it (``texture`` among them, else its first)."""
        info = self.passes[index]
        self.pass_index = index
        self.texture_name = texture if texture in info.writes else (info.writes[0] if info.writes else None)
        self.node_id = None
        self._ask()

    def _ask(self) -> None:
        if not self.shown:
            return
        self._sync_controls()
        if self.pass_index is None or self.texture_name is None:
            self.ed.worker.inspect(None)
            return
        self._asked = self.ed.worker.inspect(self.pass_index, (self.texture_name,))

    def _sync_controls(self) -> None:
        n = max(1, len(self.passes))
        dpg.configure_item(self.scrub, max_value=n)
        if self.pass_index is None or self.pass_index >= len(self.passes):
            dpg.set_value(self.title, "select a texture or a pass node" if self.passes else "no passes built yet")
            dpg.set_value(self.pass_label, "")
            return
        info = self.passes[self.pass_index]
        dpg.set_value(self.scrub, self.pass_index + 1)
        dpg.set_value(self.pass_label, f"of {n}: {info.name}")
        dpg.configure_item(self.texture_combo, items=list(info.writes))
        dpg.set_value(self.texture_combo, self.texture_name or "")
        if self.texture_name is None:
            dpg.set_value(self.title, f"pass {self.pass_index + 1} '{info.name}' writes no texture to show")
        else:
            dpg.set_value(self.title, f"'{self.texture_name}' right after pass {self.pass_index + 1} '{info.name}'")

    # ---- callbacks -----------------------------------------------------------------
    def _on_scrub(self, sender, value, user_data=None) -> None:
        if self.passes:
            self.show_pass(max(0, min(len(self.passes) - 1, int(value) - 1)), self.texture_name)

    def _on_texture(self, sender, value, user_data=None) -> None:
        self.texture_name = value
        self._ask()

    def _on_view(self, sender=None, value=None, user_data=None) -> None:
        self.view = dpg.get_value(self.view_combo) or None
        self._draw()

    # ---- per frame and per build ----------------------------------------------
    def on_result(self, result) -> None:
        """A build was shown: its passes (the node of a pass may now be another index), on the nodes too."""
        self.passes = list(result.passes)
        self.badges.show(self.passes)
        if self.node_id is not None:
            target = self._target(self.node_id)
            if target is not None:
                self.pass_index, self.texture_name = target
        if self.pass_index is not None and self.pass_index >= len(self.passes):
            self.pass_index = None
        self._ask()

    def on_frame(self) -> None:
        """Take new captures and times from the worker; read the texel under the mouse."""
        self.changed = False
        probe = self.ed.worker.probe if hasattr(self.ed.worker, "probe") else None
        if probe is None:
            return
        timings = probe.take_timings()
        if timings is not None:
            self._show_timings(timings)
            self.changed = True
        answer = probe.take()
        if answer is not None and answer.serial == self._asked:
            dpg.set_value(self.status, answer.error or "")
            self.capture = answer.captures[0] if answer.captures else None
            self._draw()
            self.changed = True
        if self.capture is not None and self._texture is not None and dpg.is_item_hovered(self.image):
            mx, my = dpg.get_mouse_pos(local=False)
            x0, y0 = dpg.get_item_rect_min(self.image)
            w, h = self._shown_size
            text = texel_text(self.capture, (mx - x0) / w, (my - y0) / h)
            if text != self._pixel:
                self._pixel = text
                dpg.set_value(self.pixel, text)

    def _draw(self) -> None:
        cap = self.capture
        if cap is None or self._texture is None:
            return
        views = views_for(cap)
        dpg.configure_item(self.view_combo, items=list(views))
        if self.view not in views:
            self.view = views[0]
        dpg.set_value(self.view_combo, self.view)
        h, w = cap.data.shape[:2]
        dw, dh = fit(w, h, BOX)
        img = display_image(cap, self.view, float(dpg.get_value(self.exposure)), (dw, dh))
        buf = self._buffer.reshape(BOX, BOX, 4)
        buf[:dh, :dw] = img
        self._shown_size = (dw, dh)
        dpg.configure_item(self.image, width=dw, height=dh, uv_max=(dw / BOX, dh / BOX))
        kind = "depth" if cap.depth else ("HDR" if cap.hdr else "colour")
        dpg.set_value(self.pixel, f"{w}x{h} {cap.format} ({kind}); hover the image for texel values")
        self._pixel = ""

    def _show_timings(self, timings) -> None:
        dpg.delete_item(self.table, children_only=True, slot=1)
        for i, t in enumerate(timings):
            with dpg.table_row(parent=self.table):
                dpg.add_text(str(i + 1))
                dpg.add_text(t.name)
                dpg.add_text(t.origin)
                dpg.add_text("n/a" if t.gpu_ms is None else f"{t.gpu_ms:.2f}")
        self.badges.show(self.passes, timings)
