"""The palette: every registered node type by category, with a search box.

Each entry is a button with a drag payload (drop it on the canvas to add the
node under the mouse) and a double-click handler (adds the node at the centre
of the view). The palette only asks the editor to add nodes; it never touches
the document.
"""

from __future__ import annotations

import time

import dearpygui.dearpygui as dpg

from nodegraph.editor.canvas import PAYLOAD_TYPE
from nodegraph.editor.theme import TEXT_DIM, category_color
from nodes.registry import all_types

DOUBLE_CLICK_S = 0.45  # at most this long between the two clicks of a double-click (Dear ImGui's own: 0.3 s)

# Categories in the order a user builds an effect; unknown ones follow alphabetically.
CATEGORY_ORDER = ("passes", "textures", "values", "outputs", "scene", "effects", "groups")


def grouped_types() -> dict[str, list]:
    """Registered node types grouped by category, in palette order."""
    groups: dict[str, list] = {}
    for cls in all_types().values():
        groups.setdefault(cls.category, []).append(cls)
    order = [c for c in CATEGORY_ORDER if c in groups] + sorted(c for c in groups if c not in CATEGORY_ORDER)
    return {c: sorted(groups[c], key=lambda t: t.type_name) for c in order}


def matches(cls, query: str) -> bool:
    """Whether a node type matches a search.

    Every word must appear in the type's name, category, description,
    aliases, parameter names or enum choices (so "depth" finds ``texture``
    by its ``depth`` kind).
    """
    params = " ".join(f"{p.name} {' '.join(map(str, p.choices))}" for p in cls.params)
    hay = f"{cls.type_name} {cls.category} {cls.doc} {' '.join(cls.aliases)} {params}".lower()
    return all(word in hay for word in query.lower().split())


class Palette:
    """The list of node types on the left of the window."""

    def __init__(self, editor, parent, width: int = 210, height: int = -1):
        self.ed = editor
        self.buttons: dict[str, int] = {}
        self.headers: dict[str, int] = {}
        self._types: dict[str, list] = {}
        with dpg.child_window(parent=parent, width=width, height=height, border=False) as self.window:
            dpg.add_text("Nodes")
            self.search = dpg.add_input_text(hint="search  (e.g. blur, depth)", width=-1,
                                             callback=editor.guard(self._on_search))
            editor.register_text_field(self.search)
            dpg.add_spacer(height=2)
            self.body = dpg.add_group()
            dpg.add_spacer(height=6)
            dpg.add_text("drag onto the canvas,\nor double-click to add", color=TEXT_DIM)
        # Dear PyGui's double-click handler never fires on these buttons (they are drag sources),
        # so two clicks on one entry in quick succession are timed here
        self._last_click: tuple[int, float, int] | None = None
        with dpg.item_handler_registry() as self.handlers:
            dpg.add_item_clicked_handler(button=dpg.mvMouseButton_Left, callback=editor.guard(self._on_click))
        self.refresh()

    def refresh(self) -> None:
        """Rebuild the entries from the registry (node types may register late)."""
        dpg.delete_item(self.body, children_only=True)
        self.buttons.clear()
        self.headers.clear()
        self._types = grouped_types()
        for category, types in self._types.items():
            header = dpg.add_collapsing_header(label=f"{category}  ({len(types)})", parent=self.body,
                                               default_open=True)
            self.headers[category] = header
            for cls in types:
                b = dpg.add_button(label=f"  {cls.type_name}", parent=header, width=-1, user_data=cls.type_name)
                dpg.bind_item_theme(b, self.ed.theme.category_button(category))
                with dpg.drag_payload(parent=b, payload_type=PAYLOAD_TYPE, drag_data=cls.type_name):
                    dpg.add_text(f"+ {cls.type_name}", color=category_color(category))
                if cls.doc:
                    with dpg.tooltip(b):
                        dpg.add_text(cls.doc, wrap=320)
                dpg.bind_item_handler_registry(b, self.handlers)
                self.buttons[cls.type_name] = b
        self._apply_filter(dpg.get_value(self.search) or "")

    def _on_search(self, sender, app_data, user_data=None) -> None:
        self._apply_filter(app_data or "")

    def _apply_filter(self, query: str) -> None:
        for category, types in self._types.items():
            shown = 0
            for cls in types:
                ok = matches(cls, query)
                dpg.configure_item(self.buttons[cls.type_name], show=ok)
                shown += ok
            dpg.configure_item(self.headers[category], show=shown > 0)

    def visible_types(self) -> list[str]:
        """Type names currently shown (after the search filter)."""
        return [t for t, b in self.buttons.items()
                if dpg.get_item_configuration(b)["show"]
                and dpg.get_item_configuration(dpg.get_item_parent(b))["show"]]

    def _on_click(self, sender, app_data, user_data=None) -> None:
        item = app_data[1] if isinstance(app_data, (list, tuple)) else app_data
        now, frame = time.monotonic(), dpg.get_frame_count()
        last, self._last_click = self._last_click, (item, now, frame)
        # quick in seconds, or in frames when the frames themselves are slow (a busy machine)
        if last is not None and last[0] == item and (now - last[1] <= DOUBLE_CLICK_S or frame - last[2] <= 3):
            self._last_click = None
            self._on_double_click(sender, app_data)

    def _on_double_click(self, sender, app_data, user_data=None) -> None:
        item = app_data[1] if isinstance(app_data, (list, tuple)) else app_data
        type_name = dpg.get_item_user_data(item)
        if type_name:
            self.ed.add_type_at_centre(type_name)
