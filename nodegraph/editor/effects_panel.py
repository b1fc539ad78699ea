"""The Effects panel: a stack of effect files switched on and off at run time, shown in the preview.

A window (View > Effects) listing the effect files of an
:class:`~nodegraph.editor.effect_stack.EffectStack`, top first, each with an
on/off checkbox, up and down buttons, a remove button and its passes alone
and in the combination shown; a file that did not compile shows its
diagnostics instead. Below: the combination's pass count against the
effects' sum, the passes culled (nothing on screen depends on them), in red
the effects that no longer reach the screen (the library's ``lost``
diagnostics: the effect, its pass and the pass that overwrote it; they also
go to the Problems tab while the stack is on), what the effect library did
for the last change (cache hit, partial or miss, per action) and the merge
log of the combination.

The stack itself lives on the preview worker's thread (``stack_host``),
where the effect library builds its GL programs: this window sends each
click as a command (``PreviewWorker.stack_command``) and draws the
``StackView`` that comes back, a frame or so later. While at least one
effect is on, the preview draws the library's current combination instead
of the graph; the graph being edited is not changed. All the logic is in
``effect_stack``; this module only draws it and forwards clicks.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from nodegraph.editor.effect_stack import StackView
from nodegraph.editor.theme import TEXT_DIM, TEXT_ERROR, TEXT_OK
from nodegraph.examples import example_path, list_examples

WIDTH = 720


def _passes(n: int) -> str:
    return f"{n} pass" if n == 1 else f"{n} passes"


def _counts(e, on: bool) -> str:
    """An entry's passes alone and, when it is on, in the combination shown."""
    if not (on and e.enabled):
        return _passes(e.passes)
    return f"{_passes(e.passes)} alone, {e.in_combination} combined"


class EffectsPanel:
    """The Effects window of one editor (see the module notes)."""

    def __init__(self, editor):
        self.ed = editor
        self.view = StackView()      # the stack as the worker last reported it
        self.sent = 0                # the serial of the last command sent
        self._worker = editor.worker
        self.checkboxes: dict[str, int] = {}      # effect id -> its checkbox, for tests and real clicks
        self.buttons: dict[tuple[str, str], int] = {}   # (effect id, "up" / "down" / "remove") -> button
        self.count_texts: dict[str, int] = {}     # effect id -> the text with its pass counts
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
            self.culled_text = dpg.add_text("", color=TEXT_DIM, wrap=WIDTH - 24)
            self.lost_text = dpg.add_text("", color=TEXT_ERROR, wrap=WIDTH - 24)
            self.shows = dpg.add_text("", color=TEXT_DIM)
            dpg.add_text("last change", color=TEXT_DIM)
            self.change_text = dpg.add_text("", wrap=WIDTH - 24)
            self.programs_text = dpg.add_text("", color=TEXT_DIM, wrap=WIDTH - 24)
            dpg.add_text("merge log", color=TEXT_DIM)
            self.log_text = dpg.add_text("", wrap=WIDTH - 24)
        self._reported: set[str] = set()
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
        self._send("add_file", str(path))

    def set_enabled(self, effect_id: str, on: bool) -> None:
        """Switch an effect of the stack on or off (what its checkbox does)."""
        self._send("set_enabled", effect_id, bool(on))

    def move(self, effect_id: str, step: int) -> None:
        """Move an effect up (-1) or down (+1) the stack."""
        self._send("move", effect_id, int(step))

    def remove(self, effect_id: str) -> None:
        """Take an effect out of the stack."""
        self._send("remove", effect_id)

    def _on_checkbox(self, sender, app_data, user_data) -> None:
        self.set_enabled(user_data, bool(app_data))

    def _send(self, name: str, *args) -> None:
        worker = self.ed.worker
        if worker is None or not hasattr(worker, "stack_command"):
            self.ed.log("effects: this preview cannot combine effects", "error")
            return
        self.sent = worker.stack_command(name, *args)
        dpg.set_value(self.shows, "working ...")

    @property
    def pending(self) -> bool:
        """Whether a command sent has not been answered yet."""
        return self.view.serial < self.sent

    def on_frame(self) -> None:
        """Per frame: draw the stack again when the worker reports a change."""
        worker = self.ed.worker
        if worker is not self._worker:
            # a new worker has a new, empty stack
            self._worker, self.view, self.sent, self._reported = worker, StackView(), 0, set()
            self.ed.set_stack_problems(())
            self.refresh()
        view = worker.stack_view() if hasattr(worker, "stack_view") else None
        if view is None:
            return
        was_on, lost_before, self.view = self.view.on, self.view.lost, view
        for e in view.entries:
            if e.error and e.effect_id not in self._reported:
                self._reported.add(e.effect_id)
                self.ed.log(f"effects: {e.label} did not compile", "error")
        if view.render_error:
            self.ed.log(f"effects: {view.render_error}", "error")
        for line in view.lost:
            if line not in lost_before:   # logged once, when it appears
                self.ed.log(f"effects: {line}", "error")
        # the Problems tab lists what the frame is missing while the combination is shown
        self.ed.set_stack_problems(view.lost if view.on else ())
        if view.on != was_on:
            # the graph's build tells the frame inspector which passes the preview draws now
            self.ed.schedule_build(0.0)
        self.refresh()

    # ---- drawing ---------------------------------------------------------------------
    def refresh(self) -> None:
        """Draw the stack, the pass counts, the last change and the merge log again."""
        v, g = self.view, self.ed.guard
        dpg.delete_item(self.list_group, children_only=True)
        self.checkboxes.clear()
        self.buttons.clear()
        self.count_texts.clear()
        if not v.entries:
            dpg.add_text("(no effects: add a file or an example)", parent=self.list_group, color=TEXT_DIM)
        for i, e in enumerate(v.entries):
            compiled = not e.error
            with dpg.group(horizontal=True, parent=self.list_group):
                # the buttons first: they stay in view whatever the length of the file name
                for key, label, fn in (("up", "up", lambda s_, a, u: self.move(u, -1)),
                                       ("down", "down", lambda s_, a, u: self.move(u, 1)),
                                       ("remove", "remove", lambda s_, a, u: self.remove(u))):
                    self.buttons[(e.effect_id, key)] = dpg.add_button(label=label, small=True, user_data=e.effect_id,
                                                                      callback=g(fn))
                self.checkboxes[e.effect_id] = dpg.add_checkbox(
                    label=f"{i + 1}. {e.label}", default_value=e.enabled, enabled=compiled,
                    user_data=e.effect_id, callback=g(self._on_checkbox))
                self.count_texts[e.effect_id] = dpg.add_text(_counts(e, v.on) if compiled else "not compiled",
                             color=(TEXT_ERROR if e.enabled and v.on and not e.in_combination else TEXT_DIM)
                             if compiled else TEXT_ERROR)
            if e.error:
                dpg.add_text(e.error, parent=self.list_group, color=TEXT_ERROR, wrap=WIDTH - 40, indent=24)
        if v.on:
            n = len(v.active_ids)
            dpg.set_value(self.summary, f"combined: {_passes(v.combined_passes)} ({_passes(v.summed_passes)} "
                                        f"for the {n} effect{'s' * (n != 1)} one after another)")
            dpg.set_value(self.shows, f"the preview shows '{v.current_name}'")
        else:
            dpg.set_value(self.summary, "combined: nothing is on")
            dpg.set_value(self.shows, "the preview shows the graph")
        culled = f"culled (nothing on screen depends on them): {', '.join(v.culled)}" if v.on and v.culled else ""
        lost = "\n".join(f"lost: {line}" for line in v.lost) if v.on else ""
        for item, text in ((self.culled_text, culled), (self.lost_text, lost)):
            # hidden when empty: an empty text still takes a line
            dpg.set_value(item, text)
            dpg.configure_item(item, show=bool(text))
        if v.render_error:
            dpg.set_value(self.shows, f"cannot show the combination: {v.render_error}")
        dpg.set_value(self.change_text, "\n".join(v.change) or "-")
        if v.compiled is None:
            dpg.set_value(self.programs_text, "")
        else:
            dpg.set_value(self.programs_text, "GL programs compiled for it: "
                                              + (", ".join(v.compiled) if v.compiled else "none (all cached)"))
        dpg.set_value(self.log_text, "\n".join(v.merge_log) or "(nothing combined)")
