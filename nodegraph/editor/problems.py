"""The problems panel: the current graph's diagnostics, one a row (wrapped), and the node each belongs to.

Clicking a problem asks the editor to select the node it names
(:func:`owner_node`: a macro's inner nodes belong to the macro). The panel
only shows what it is given (``set``); it neither checks nor compiles.
"""

from __future__ import annotations

import dearpygui.dearpygui as dpg

from codegen.diagnostics import Diagnostic
from nodegraph.document import Document
from nodegraph.editor.theme import TEXT_DIM, TEXT_ERROR, TEXT_OK, TEXT_WARNING

MAX_ROWS = 300  # a graph with thousands of problems still draws fast; the count says the rest


def owner_node(doc: Document, d: Diagnostic) -> str | None:
    """The document node diagnostic ``d`` belongs to, or None when it belongs to none.

    Its ``owner`` when the document has it (the compiler fills it in: a
    macro's inner node belongs to the macro, whatever the inner node's id),
    else the node it names when that node is in the document.
    """
    for node_id in (d.owner, d.node):
        if node_id is not None and node_id in doc.nodes:
            return node_id
    return None


def describe(d: Diagnostic) -> str:
    """A problem as the panel shows it: ``node 'ID' (TYPE) line N: MESSAGE``."""
    text = d.format()
    prefix = f"{d.severity}: "
    return text.replace(prefix, "", 1) if text.startswith(prefix) else text.replace(f" {prefix}", " ", 1)


class ProblemsPanel:
    """A list of diagnostics; each row selects its node when clicked."""

    def __init__(self, editor, parent):
        self.ed = editor
        self.diagnostics: list[Diagnostic] = []
        self.rows: list[int] = []
        self.summary = dpg.add_text("no problems", parent=parent, color=TEXT_OK)
        self.body = dpg.add_group(parent=parent)
        self._row_index: dict[int, int] = {}
        # rows are wrapped text (a long message must not run off the panel's edge); a click on one
        # comes through this handler, with the row's item in app_data
        with dpg.item_handler_registry() as self.click_handler:
            dpg.add_item_clicked_handler(button=dpg.mvMouseButton_Left, callback=editor.guard(self._on_click))

    def set(self, diagnostics: list[Diagnostic]) -> None:
        """Show ``diagnostics`` (errors first, then warnings, each in the order given)."""
        ordered = sorted(diagnostics, key=lambda d: d.severity != "error")
        if ordered == self.diagnostics:
            return
        self.diagnostics = ordered
        dpg.delete_item(self.body, children_only=True)
        self.rows.clear()
        self._row_index.clear()
        errors = sum(d.severity == "error" for d in ordered)
        warnings = len(ordered) - errors
        if not ordered:
            dpg.set_value(self.summary, "no problems")
            dpg.configure_item(self.summary, color=TEXT_OK)
            return
        dpg.set_value(self.summary, f"{errors} error{'s' * (errors != 1)}, {warnings} warning{'s' * (warnings != 1)}"
                                    + ("  (click one to select its node)" if any(d.node for d in ordered) else ""))
        dpg.configure_item(self.summary, color=TEXT_ERROR if errors else TEXT_WARNING)
        for i, d in enumerate(ordered[:MAX_ROWS]):
            with dpg.group(horizontal=True, parent=self.body):
                dpg.add_text("error  " if d.severity == "error" else "warning",
                             color=TEXT_ERROR if d.severity == "error" else TEXT_WARNING)
                row = dpg.add_text(describe(d), wrap=0)
            dpg.bind_item_handler_registry(row, self.click_handler)
            self._row_index[row] = i
            self.rows.append(row)
        if len(ordered) > MAX_ROWS:
            dpg.add_text(f"... and {len(ordered) - MAX_ROWS} more", parent=self.body, color=TEXT_DIM)

    def click(self, index: int) -> None:
        """What clicking row ``index`` does: select the problem's node."""
        owner = owner_node(self.ed.doc, self.diagnostics[index])
        if owner is not None:
            self.ed.focus_node(owner)

    def _on_click(self, sender, app_data, user_data=None) -> None:
        index = self._row_index.get(app_data[1]) if isinstance(app_data, (list, tuple)) else None
        if index is not None:
            self.click(index)
