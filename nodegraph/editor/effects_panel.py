"""The Effects panel: a stack of effect files switched on and off at run time, shown in the preview.

A window (View > Effects) listing the effect files of an
:class:`~nodegraph.editor.effect_stack.EffectStack`, top first, each with an
on/off checkbox, up and down buttons, a remove button and its pass count; a
file that did not compile shows its diagnostics instead. Below: the
combination's pass count against the effects' sum, what the effect library
did for the last change (cache hit, partial or miss, per action) and the
merge log of the combination.

While at least one effect is on, the preview renders the library's current
combination instead of the graph (``PreviewWorker.set_combination``); the
graph being edited is not changed. All the logic is in ``effect_stack``;
this module only draws it and forwards clicks.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from nodegraph.editor.effect_stack import EffectStack
from nodegraph.editor.theme import TEXT_DIM, TEXT_ERROR, TEXT_OK
from nodegraph.examples import example_path, list_examples

WIDTH = 640


def _passes(n: int) -> str:
    return f"{n} pass" if n == 1 else f"{n} passes"


class EffectsPanel:
    """The Effects window of one editor (see the module notes)."""

    def __init__(self, editor, stack: EffectStack | None = None):
        self.ed = editor
        self.stack = stack if stack is not None else EffectStack()
        self.checkboxes: dict[str, int] = {}      # effect id -> its checkbox, for tests and real clicks
        self.buttons: dict[tuple[str, str], int] = {}   # (effect id, "up" / "down" / "remove") -> button
        g = editor.guard
        with dpg.window(label="Effects", show=False, width=WIDTH, height=560, pos=(250, 60),
                        on_close=g(self._on_close)) as self.window:
            dpg.add_text("Effect files combined through the effect library; the preview shows the "
                         "combination while one is on. The graph is not changed.", wrap=WIDTH - 24, color=TEXT_DIM)
            with dpg.group(horizontal=True):
                dpg.add_button(label="Add file...", callback=g(lambda *a: self.choose_file()))
                names = list_examples()
                self.example_combo = dpg.add_combo(names, default_value=names[0] if names else "", width=180)
                dpg.add_button(label="Add example", callback=g(lambda *a: self.add_example(
                    dpg.get_value(self.example_combo))))
            dpg.add_separator()
            self.list_group = dpg.add_group()
            dpg.add_separator()
            self.summary = dpg.add_text("", color=TEXT_OK)
            self.shows = dpg.add_text("", color=TEXT_DIM)
            dpg.add_text("last change", color=TEXT_DIM)
            self.change_text = dpg.add_text("", wrap=WIDTH - 24)
            dpg.add_text("merge log", color=TEXT_DIM)
            self.log_text = dpg.add_text("", wrap=WIDTH - 24)
        self.refresh()

    # ---- window ----------------------------------------------------------------------
    @property
    def shown(self) -> bool:
        """Whether the window is open."""
        return bool(dpg.is_item_shown(self.window))

    def open(self) -> None:
        """Show the window (View > Effects)."""
        dpg.configure_item(self.window, show=True)
        dpg.focus_item(self.window)

    def close(self) -> None:
        """Hide the window; the stack stays, and so does what the preview shows."""
        dpg.configure_item(self.window, show=False)

    def _on_close(self, *args) -> None:
        self.close()

    # ---- user actions ------------------------------------------------------------------
    def choose_file(self) -> None:
        """Ask for an effect (graph) file to add to the stack."""
        self.ed.files._open_dialog("Add effect file", self.add_file)

    def add_example(self, name: str) -> None:
        """Add the bundled example ``name`` to the bottom of the stack."""
        if name:
            self.add_file(example_path(name))

    def add_file(self, path) -> None:
        """Compile ``path`` and add it to the bottom of the stack, switched on when it compiled."""
        entry = self.stack.add_file(path)
        if entry.error:
            self.ed.log(f"effects: {entry.path.name} did not compile", "error")
        else:
            self.ed.log(f"effects: added {entry.label}, {entry.passes} passes")
        self._changed()

    def set_enabled(self, effect_id: str, on: bool) -> None:
        """Switch an effect of the stack on or off (what its checkbox does)."""
        change = self.stack.set_enabled(effect_id, on)
        if change.error:
            self.ed.log(f"effects: {effect_id} refused: {change.error}", "error")
        self._changed()

    def move(self, effect_id: str, step: int) -> None:
        """Move an effect up (-1) or down (+1) the stack."""
        self.stack.move(effect_id, step)
        self._changed()

    def remove(self, effect_id: str) -> None:
        """Take an effect out of the stack."""
        self.stack.remove(effect_id)
        self._changed()

    def _on_checkbox(self, sender, app_data, user_data) -> None:
        self.set_enabled(user_data, bool(app_data))

    def _changed(self) -> None:
        worker = self.ed.worker
        if worker is not None and hasattr(worker, "set_combination"):
            worker.set_combination(self.stack.current, self.stack.base_dir)
        self.ed.schedule_build(0.0)
        self.refresh()

    # ---- drawing ---------------------------------------------------------------------
    def refresh(self) -> None:
        """Draw the stack, the pass counts, the last change and the merge log again."""
        s, g = self.stack, self.ed.guard
        dpg.delete_item(self.list_group, children_only=True)
        self.checkboxes.clear()
        self.buttons.clear()
        if not s.entries:
            dpg.add_text("(no effects: add a file or an example)", parent=self.list_group, color=TEXT_DIM)
        for i, e in enumerate(s.entries):
            with dpg.group(horizontal=True, parent=self.list_group):
                # the buttons first: they stay in view whatever the length of the file name
                for key, label, fn in (("up", "up", lambda s_, a, u: self.move(u, -1)),
                                       ("down", "down", lambda s_, a, u: self.move(u, 1)),
                                       ("remove", "remove", lambda s_, a, u: self.remove(u))):
                    self.buttons[(e.effect_id, key)] = dpg.add_button(label=label, small=True, user_data=e.effect_id,
                                                                      callback=g(fn))
                self.checkboxes[e.effect_id] = dpg.add_checkbox(
                    label=f"{i + 1}. {e.label}", default_value=e.enabled, enabled=e.effect is not None,
                    user_data=e.effect_id, callback=g(self._on_checkbox))
                dpg.add_text(_passes(e.passes) if e.effect is not None else "not compiled",
                             color=TEXT_DIM if e.effect is not None else TEXT_ERROR)
            if e.error:
                dpg.add_text(e.error, parent=self.list_group, color=TEXT_ERROR, wrap=WIDTH - 40, indent=24)
        if s.on:
            n = len(s.wanted())
            dpg.set_value(self.summary, f"combined: {_passes(s.combined_passes)} ({_passes(s.summed_passes)} "
                                        f"for the {n} effect{'s' * (n != 1)} one after another)")
            dpg.set_value(self.shows, f"the preview shows '{s.current.name}'")
        else:
            dpg.set_value(self.summary, "combined: nothing is on")
            dpg.set_value(self.shows, "the preview shows the graph")
        dpg.set_value(self.change_text, "\n".join(s.describe_change()) or "-")
        dpg.set_value(self.log_text, "\n".join(s.merge_log()) or "(nothing combined)")
