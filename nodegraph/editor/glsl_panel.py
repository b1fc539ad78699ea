"""The GLSL panel: the generated vertex and fragment shader of each pass, and the compile log.

It shows text it is given (``set``); generating and compiling happen
elsewhere (the preview worker), never here.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from nodegraph.editor.theme import TEXT_DIM


class GlslPanel:
    """A pass chooser, two read-only code views and the log of the last build."""

    def __init__(self, editor, parent):
        self.ed = editor
        self.sources: dict[str, tuple[str, str]] = {}
        with dpg.group(parent=parent, horizontal=True):
            dpg.add_text("pass")
            self.combo = dpg.add_combo([], width=220, callback=editor.guard(self._on_pass))
            self.info = dpg.add_text("no passes generated yet", color=TEXT_DIM)
        with dpg.tab_bar(parent=parent):
            with dpg.tab(label="fragment"):
                self.fragment = self._code_view()
            with dpg.tab(label="vertex"):
                self.vertex = self._code_view()
            with dpg.tab(label="compile log"):
                self.log = self._code_view()

    def _code_view(self) -> int:
        item = dpg.add_input_text(multiline=True, readonly=True, width=-1, height=-1, tab_input=True)
        dpg.bind_item_theme(item, self.ed.theme.code)
        if self.ed.theme.mono is not None:
            dpg.bind_item_font(item, self.ed.theme.mono)
        return item

    def set(self, sources: list, log: str) -> None:
        """Show ``sources`` (objects with ``name``, ``vertex``, ``fragment`` text) and the build ``log``."""
        new = {s.name: (s.vertex, s.fragment) for s in sources}
        if new != self.sources:
            current = dpg.get_value(self.combo)
            self.sources = new
            names = list(new)
            dpg.configure_item(self.combo, items=names)
            dpg.set_value(self.info, f"{len(names)} pass{'es' * (len(names) != 1)}" if names else "no passes generated")
            self.select(current if current in new else (names[0] if names else None))
        if dpg.get_value(self.log) != log:
            dpg.set_value(self.log, log)

    def select(self, name: str | None) -> None:
        """Show the shaders of the pass called ``name``."""
        vs, fs = self.sources.get(name, ("", "")) if name else ("", "")
        dpg.set_value(self.combo, name or "")
        dpg.set_value(self.vertex, vs)
        dpg.set_value(self.fragment, fs)

    def _on_pass(self, sender, app_data, user_data=None) -> None:
        self.select(app_data)
