"""The inspector: typed widgets for the parameters of the selected node.

One widget per :class:`nodes.registry.ParamSpec` kind: numbers, booleans,
enums, vectors, colours, sizes, file paths, JSON lists and objects, and a
multi-line GLSL field with tab input. With no node selected it shows the
graph's own fields (name, description, size, GLSL target).

Every change goes to the editor as a request (``set_param``, ``set_meta``,
``rename_node``), which makes an undoable command of it; the inspector never
writes to the document.
"""

from __future__ import annotations

import json
from pathlib import Path

import dearpygui.dearpygui as dpg

from codegen.errors import PassgraphError
from codegen.targets import DEFAULT_TARGET, target_names
from nodegraph.editor.theme import TEXT_DIM, TEXT_ERROR, TEXT_WARNING, category_color
from nodes.registry import ParamSpec, get_type

SIZE_MODES = ("viewport", "fixed", "scale")
_VEC_N = {"vec2": 2, "vec3": 3, "vec4": 4}


def size_mode(value) -> str:
    """``"viewport"``, ``"fixed"`` or ``"scale"`` for a ``size`` parameter value."""
    if isinstance(value, dict):
        return "scale"
    if isinstance(value, (list, tuple)):
        return "fixed"
    return "viewport"


def value_widget_kind(glsl_type) -> tuple[str, int]:
    """How to edit a ``value`` parameter of GLSL type ``glsl_type``: (kind, components)."""
    t = str(glsl_type or "")
    if t in ("float", "double"):
        return "float", 1
    if t in ("int", "uint"):
        return "int", 1
    if t == "bool":
        return "bool", 1
    if t in _VEC_N:
        return "vec", _VEC_N[t]
    if t in ("ivec2", "ivec3", "ivec4", "uvec2", "uvec3", "uvec4"):
        return "vec", int(t[-1])
    return "json", 0


def to_json_text(value) -> str:
    """``value`` as JSON text for a field: one line when short, indented when long."""
    return json.dumps(value, indent=None if not isinstance(value, (dict, list)) or len(json.dumps(value)) < 60 else 2)


class Inspector:
    """The right-hand panel that edits the selected node's parameters."""

    LABEL_W = 118

    def __init__(self, editor, parent, width: int = -1, height: int = -1):
        self.ed = editor
        self.node_id: str | None = None
        self.widgets: dict[str, int] = {}      # param key -> main widget
        self.errors: dict[str, int] = {}       # param key -> text item for a bad JSON value
        self.resets: dict[str, int] = {}       # param key -> its "back to the default" button
        self.showing = "graph"
        self._dirty = False
        self.window = dpg.add_child_window(parent=parent, width=width, height=height, border=False)
        self.show(None)

    # ---- which node ----------------------------------------------------------
    def show(self, node_id: str | None, count: int = 1) -> None:
        """Show ``node_id``'s parameters, the graph's fields (None), or a count of a multi-selection."""
        self.node_id = node_id
        self._dirty = False
        dpg.delete_item(self.window, children_only=True)
        self.widgets.clear()
        self.errors.clear()
        self.resets.clear()
        doc = self.ed.doc
        if count > 1:
            self.showing = "many"
            dpg.add_text(f"{count} nodes selected", parent=self.window)
            dpg.add_text("Delete, Ctrl+C, Ctrl+D and moves act on all of them.", parent=self.window,
                         color=TEXT_DIM, wrap=0)
            return
        if node_id is None or doc is None or node_id not in doc.nodes:
            self.node_id = None
            self.showing = "graph"
            self._build_graph_fields()
            return
        self.showing = "node"
        self._build_node_fields(doc.nodes[node_id])

    def refresh(self) -> None:
        """Rebuild for the same node, unless the user is typing in one of its fields (then later)."""
        if self.is_typing():
            self._dirty = True
            return
        self.show(self.node_id)

    def on_frame(self) -> None:
        """Per frame: do a rebuild that waited for the user to stop typing."""
        if self._dirty and not self.is_typing():
            self.show(self.node_id)

    def is_typing(self) -> bool:
        """Whether one of the inspector's fields is being edited."""
        return any(dpg.does_item_exist(w) and dpg.is_item_active(w) for w in self.widgets.values())

    # ---- the graph's fields --------------------------------------------------
    def _build_graph_fields(self) -> None:
        doc = self.ed.doc
        w = self.window
        dpg.add_text("Graph", parent=w)
        if doc is None:
            return
        self._row("name", lambda p: dpg.add_input_text(default_value=doc.name, width=-1, parent=p,
                                                       callback=self._meta_cb("name")), doc="the effect's name")
        self._row("description", lambda p: dpg.add_input_text(default_value=doc.description, width=-1, parent=p,
                                                              multiline=True, height=54,
                                                              callback=self._meta_cb("description")))
        size = list(doc.settings.get("size", [800, 600]))
        self._row("size", lambda p: dpg.add_input_intx(default_value=size + [0, 0], size=2, width=-1, parent=p,
                                                       callback=self._meta_cb("settings.size", lambda v: [max(1, int(v[0])), max(1, int(v[1]))])),
                  doc="the viewport size in pixels")
        glsl = str(doc.settings.get("glsl", DEFAULT_TARGET))
        self._row("glsl", lambda p: dpg.add_combo(target_names(), default_value=glsl, width=-1, parent=p,
                                                  callback=self._meta_cb("settings.glsl")),
                  doc="the GLSL version generated")
        dpg.add_spacer(height=6, parent=w)
        dpg.add_text(f"{len(doc.nodes)} nodes, {len(doc.links)} links", parent=w, color=TEXT_DIM)
        dpg.add_text("Select a node to edit its parameters.", parent=w, color=TEXT_DIM)

    def _meta_cb(self, key, convert=None):
        def cb(sender, app_data, user_data=None):
            self.ed.set_meta(key, convert(app_data) if convert else app_data)
        return self.ed.guard(cb)

    # ---- a node's fields ------------------------------------------------------
    def _build_node_fields(self, node) -> None:
        w = self.window
        try:
            cls = get_type(node.type, node=node.id)
        except PassgraphError as exc:
            dpg.add_text(f"{node.id}", parent=w)
            dpg.add_text(exc.message, parent=w, color=TEXT_ERROR, wrap=0)
            return
        with dpg.group(horizontal=True, parent=w):
            dpg.add_text(node.type, color=category_color(cls.category))
            dpg.add_text(f"({cls.category})", color=TEXT_DIM)
        self._row("id", lambda p: dpg.add_input_text(default_value=node.id, width=-1, parent=p, on_enter=True,
                                                     no_spaces=True, callback=self.ed.guard(self._on_rename)),
                  doc="the node's id (Enter to rename); also its default GLSL name", track=False)
        if cls.doc:
            dpg.add_text(cls.doc, parent=w, color=TEXT_DIM, wrap=0)
        dpg.add_separator(parent=w)
        resolved = cls.resolved_params(node.params)
        for spec in cls.params:
            self._param_row(node, spec, resolved)
        extra = sorted(set(node.params) - {p.name for p in cls.params})
        for key in extra:
            dpg.add_text(f"{key}: unknown parameter of {node.type}", parent=w, color=TEXT_ERROR, wrap=0)
            dpg.add_button(label=f"remove '{key}'", parent=w, user_data=key, callback=self.ed.guard(self._on_reset))
        problems = self.ed.problems_for(node.id)
        if problems:
            dpg.add_separator(parent=w)
            for d in problems[:8]:
                where = f"line {d.line}: " if d.line else ""
                dpg.add_text(f"{d.severity}: {where}{d.message}", parent=w, wrap=0,
                             color=TEXT_ERROR if d.severity == "error" else TEXT_WARNING)

    def _on_rename(self, sender, app_data, user_data=None) -> None:
        new = str(app_data).strip()
        if new and new != self.node_id:
            self.ed.rename_node(self.node_id, new)

    def _row(self, label: str, make, doc: str = "", is_set: bool = False, key: str | None = None,
             track: bool = True, below: bool = False) -> int:
        """A label and a widget side by side (or the widget below for code), with a reset button when set."""
        w = self.window
        if below:
            head = dpg.add_group(horizontal=True, parent=w)
            t = dpg.add_text(label, parent=head)
            if is_set and key:
                self._reset_button(key, head)
            parent = dpg.add_group(parent=w)
        else:
            parent = dpg.add_group(horizontal=True, parent=w)
            t = dpg.add_text(label, parent=parent)
            dpg.add_spacer(width=max(1, self.LABEL_W - 8 * len(label)), parent=parent)
            if is_set and key:
                self._reset_button(key, parent)
        if doc:
            with dpg.tooltip(t):
                dpg.add_text(doc, wrap=320)
        item = make(parent)
        if track and key:
            self.widgets[key] = item
        # every field counts, colour edits included (they hold number fields): keys typed there stay there
        self.ed.register_text_field(item)
        return item

    def _reset_button(self, key: str, parent: int) -> None:
        button = dpg.add_button(label="x", parent=parent, user_data=key, small=True,
                                callback=self.ed.guard(self._on_reset))
        self.resets[key] = button
        with dpg.tooltip(button):
            dpg.add_text("back to the default")

    def _on_reset(self, sender, app_data, user_data) -> None:
        # user_data is the parameter's key: a reset or a "remove" button
        self.ed.set_param(self.node_id, user_data, None)

    def _param_row(self, node, spec: ParamSpec, resolved: dict) -> None:
        key = spec.name
        value = resolved.get(key)
        is_set = key in node.params
        doc = spec.doc
        if value is None and spec.default is None:
            doc = (doc + "\n" if doc else "") + "unset: the node's automatic value"
        try:
            self._typed_row(spec, value, resolved, doc, is_set)
        except (TypeError, ValueError, OverflowError):
            # a value its widget cannot hold (a hand-edited file): edit it as JSON; the problems list says why
            self._json_row(key, value, doc, is_set)

    def _typed_row(self, spec: ParamSpec, value, resolved: dict, doc: str, is_set: bool) -> None:
        """The row for ``spec``'s kind; raises (before adding anything) when ``value`` does not fit it."""
        key, kind = spec.name, spec.kind
        if kind == "float":
            self._number_row(key, float(value or 0.0), doc, is_set, **_range(spec, float))
        elif kind == "int":
            self._number_row(key, int(value or 0), doc, is_set, **_range(spec, int))
        elif kind == "bool":
            self._bool_row(key, value, doc, is_set)
        elif kind == "enum":
            items = [str(c) for c in spec.choices]
            self._row(key, lambda p: dpg.add_combo(items, default_value=str(value), width=-1, parent=p,
                                                   callback=self._param_cb(key)), doc, is_set, key)
        elif kind in _VEC_N:
            n = _VEC_N[kind]
            self._vector_row(key, [float(v) for v in (value or [0.0] * n)][:n], n, doc, is_set)
        elif kind == "color":
            rgb = [float(v) for v in (value or [1.0, 1.0, 1.0])][:3]
            n = len(rgb)
            self._row(key, lambda p: dpg.add_color_edit([v * 255.0 for v in rgb] + [255.0], no_alpha=True,
                                                        width=-1, parent=p, display_type=dpg.mvColorEdit_float,
                                                        callback=self._param_cb(key, lambda v: [round(x / 255.0, 4) for x in v[:n]])),
                      doc, is_set, key)
        elif kind == "glsl":
            item = self._row(key, lambda p: dpg.add_input_text(default_value=str(value or ""), multiline=True,
                                                               tab_input=True, width=-1, height=200, parent=p,
                                                               callback=self._param_cb(key)), doc, is_set, key, below=True)
            dpg.bind_item_theme(item, self.ed.theme.code)
            if self.ed.theme.mono is not None:
                dpg.bind_item_font(item, self.ed.theme.mono)
        elif kind == "str":
            hint = "default: the node id" if key == "name" else ""
            self._row(key, lambda p: dpg.add_input_text(default_value="" if value is None else str(value), hint=hint,
                                                        width=-1, parent=p,
                                                        callback=self._param_cb(key, lambda v: None if (v == "" and spec.default is None) else v)),
                      doc, is_set, key)
        elif kind == "path":
            self._path_row(key, value, doc, is_set)
        elif kind == "size":
            self._size_row(key, value, doc, is_set)
        elif kind == "value":
            # a uniform's or constant's value: the widget follows the GLSL type parameter
            vk, n = value_widget_kind(resolved.get("type"))
            if vk == "float":
                self._number_row(key, float(_first(value)), doc, is_set)
            elif vk == "int":
                self._number_row(key, int(_first(value)), doc, is_set)
            elif vk == "bool":
                self._bool_row(key, _first(value), doc, is_set)
            elif vk == "vec":
                self._vector_row(key, _as_list(value, n), n, doc, is_set)
            else:
                self._json_row(key, value, doc, is_set)
        else:  # list, dict and anything newer: JSON text, checked before it is applied
            self._json_row(key, value, doc, is_set)

    def _number_row(self, key: str, value: float | int, doc: str, is_set: bool, **limits) -> None:
        """An int field for an int ``value``, else a float field; ``limits`` are Dear PyGui's min/max keywords."""
        if isinstance(value, int):
            self._row(key, lambda p: dpg.add_input_int(default_value=value, width=-1, parent=p,
                                                       callback=self._param_cb(key), **limits), doc, is_set, key)
        else:
            self._row(key, lambda p: dpg.add_input_float(default_value=value, width=-1, parent=p, step=0,
                                                         format="%.5g", callback=self._param_cb(key, _num), **limits),
                      doc, is_set, key)

    def _bool_row(self, key: str, value, doc: str, is_set: bool) -> None:
        self._row(key, lambda p: dpg.add_checkbox(default_value=bool(value), parent=p, callback=self._param_cb(key)),
                  doc, is_set, key)

    def _vector_row(self, key: str, values: list[float], n: int, doc: str, is_set: bool) -> None:
        self._row(key, lambda p: dpg.add_input_floatx(default_value=values + [0.0] * (4 - n), size=n, width=-1,
                                                      parent=p, format="%.4g",
                                                      callback=self._param_cb(key, lambda v: [_num(x) for x in v[:n]])),
                  doc, is_set, key)

    def _param_cb(self, key, convert=None):
        def cb(sender, app_data, user_data=None):
            self.ed.set_param(self.node_id, key, convert(app_data) if convert else app_data, from_inspector=True)
        return self.ed.guard(cb)

    def _json_row(self, key, value, doc, is_set) -> None:
        text = to_json_text(value)
        multi = "\n" in text or len(text) > 34

        def apply(sender, app_data, user_data=None):
            err = self.errors.get(key)
            try:
                parsed = json.loads(app_data)
            except ValueError as exc:
                if err:
                    dpg.set_value(err, f"not valid JSON yet: {exc.msg} (line {exc.lineno})")
                return
            if err:
                dpg.set_value(err, "")
            self.ed.set_param(self.node_id, key, parsed, from_inspector=True)

        self._row(key, lambda p: dpg.add_input_text(default_value=text, width=-1, parent=p, multiline=multi,
                                                    height=72 if multi else 0, tab_input=multi,
                                                    callback=self.ed.guard(apply)),
                  (doc + "\n" if doc else "") + "JSON", is_set, key, below=multi)
        self.errors[key] = dpg.add_text("", parent=self.window, color=TEXT_ERROR, wrap=0)

    def _path_row(self, key, value, doc, is_set) -> None:
        def make(p):
            item = dpg.add_input_text(default_value=str(value or ""), width=-40, parent=p, callback=self._param_cb(key))
            dpg.add_button(label="...", parent=p, user_data=key, callback=self.ed.guard(self._browse))
            return item
        self._row(key, make, doc, is_set, key)

    def _browse(self, sender, app_data, user_data=None) -> None:
        key = user_data
        node_id = self.node_id

        def chosen(path: str) -> None:
            self.ed.set_param(node_id, key, relative_to_graph(path, self.ed.doc.path))
        self.ed.files.choose_file(f"Choose {key}", chosen)

    def _size_row(self, key, value, doc, is_set) -> None:
        mode = size_mode(value)
        fixed = [int(v) for v in value] if mode == "fixed" else [512, 512]
        scale = float(value.get("scale", 0.5)) if mode == "scale" else 0.5

        def on_mode(sender, app_data, user_data=None):
            self.ed.set_param(self.node_id, key, {"viewport": "viewport", "fixed": list(fixed),
                                                  "scale": {"scale": scale}}[app_data])

        def make(p):
            item = dpg.add_combo(SIZE_MODES, default_value=mode, width=90, parent=p, callback=self.ed.guard(on_mode))
            if mode == "fixed":
                w = dpg.add_input_intx(default_value=fixed + [0, 0], size=2, width=-1, parent=p,
                                       callback=self._param_cb(key, lambda v: [max(1, int(v[0])), max(1, int(v[1]))]))
                self.ed.register_text_field(w)
                self.widgets[key + ".fixed"] = w
            elif mode == "scale":
                w = dpg.add_input_float(default_value=scale, width=-1, parent=p, step=0, format="%.3g",
                                        min_value=0.001, min_clamped=True,
                                        callback=self._param_cb(key, lambda v: {"scale": round(float(v), 6)}))
                self.ed.register_text_field(w)
                self.widgets[key + ".scale"] = w
            return item
        self._row(key, make, doc, is_set, key)


def relative_to_graph(path: str, graph_path) -> str:
    """``path`` relative to the graph file's folder when it lies inside it, else as given."""
    p = Path(path)
    if graph_path is None:
        return str(p)
    base = Path(graph_path).resolve().parent
    try:
        return p.resolve().relative_to(base).as_posix()
    except ValueError:
        return str(p)


def _range(spec: ParamSpec, conv) -> dict:
    kw = {}
    if spec.minimum is not None:
        kw.update(min_value=conv(spec.minimum), min_clamped=True)
    if spec.maximum is not None:
        kw.update(max_value=conv(spec.maximum), max_clamped=True)
    return kw


def _num(x: float):
    """A float as the plainest JSON number: 2.0 stays 2.0, 0.30000001 becomes 0.3."""
    return float(f"{x:.6g}")


def _first(value):
    if isinstance(value, (list, tuple)):
        return value[0] if value else 0
    return value if isinstance(value, (int, float)) else 0


def _as_list(value, n: int) -> list[float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)] * n
    if isinstance(value, (list, tuple)):
        vals = [float(v) if isinstance(v, (int, float)) else 0.0 for v in value][:n]
        return vals + [0.0] * (n - len(vals))
    return [0.0] * n
