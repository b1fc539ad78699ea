"""Every editing operation of the editor, through its callbacks, and its undo and redo.

The callbacks are called the way Dear PyGui calls them (sender, app_data,
user_data), in a real window on Xvfb; frames are rendered between steps.
"""

from __future__ import annotations

import pytest

from codegen.diagnostics import Diagnostic
from nodegraph.document import Link, Node

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")


def add(ed, node_id, type_name, pos=(0, 0), params=None):
    """Put a node into the document the way a paste would (one undo step)."""
    from nodegraph.commands import AddNode

    ed.actions.execute(AddNode(Node(node_id, type_name, params or {}, pos)))
    ed.step()
    return node_id


def pin(ed, node_id, side, name):
    from nodegraph.editor.canvas import PinRef

    return ed.canvas.pin_items[PinRef(node_id, side, name)]


def test_palette_double_click_adds_a_node_at_the_view_centre_and_undo_removes_it(editor):
    ed = editor
    button = ed.palette.buttons["texture"]
    ed.palette._on_double_click(ed.palette.handlers, (0, button))
    assert list(ed.doc.nodes) == ["tex"]
    ed.step(3)  # the first node is placed once it has been drawn
    x, y, w, h = ed.canvas.screen_rect()
    rx, ry = dpg.get_item_rect_min(ed.canvas.node_items["tex"])
    assert abs(rx - (x + w / 2 - 70)) <= 1 and abs(ry - (y + h / 2 - 40)) <= 1
    assert len(ed.stack) == 1  # placing it is part of adding it
    ed.shortcuts.press(dpg.mvKey_Z, ctrl=True)
    assert ed.doc.nodes == {} and ed.canvas.node_items == {}
    ed.shortcuts.press(dpg.mvKey_Y, ctrl=True)
    ed.step()
    assert "tex" in ed.canvas.node_items
    assert tuple(dpg.get_item_pos(ed.canvas.node_items["tex"])) == tuple(round(v) for v in ed.doc.nodes["tex"].pos)


def test_drop_puts_the_node_corner_under_the_mouse(editor):
    ed = editor
    add(ed, "ref", "screen", (100, 100))
    ed.step(2)
    x, y, w, h = ed.canvas.screen_rect()
    target = (x + 300, y + 200)
    node_id = ed.drop_type("light", target)
    ed.step(2)
    rx, ry = dpg.get_item_rect_min(ed.canvas.node_items[node_id])
    assert (abs(rx - target[0]), abs(ry - target[1])) <= (1, 1)


def test_palette_search_filters_types(editor):
    ed = editor
    ed.palette._on_search(ed.palette.search, "depth")
    shown = ed.palette.visible_types()
    assert "texture" in shown and "screen" not in shown
    ed.palette._on_search(ed.palette.search, "")
    assert set(ed.palette.visible_types()) == set(ed.palette.buttons)


def test_link_callback_links_pins_and_undo_redo_follow(editor):
    ed = editor
    add(ed, "tex", "texture", (0, 0))
    add(ed, "screen", "screen", (300, 0))
    ed.canvas._on_link(ed.canvas.editor, (pin(ed, "tex", "out", "read"), pin(ed, "screen", "in", "image")))
    link = Link.parse("tex.read", "screen.image")
    assert ed.doc.links == [link] and link in ed.canvas.link_items
    ed.actions.undo()
    assert ed.doc.links == [] and ed.canvas.link_items == {}
    ed.actions.redo()
    assert link in ed.canvas.link_items


def test_link_dragged_from_the_input_side_is_the_same_link(editor):
    ed = editor
    add(ed, "tex", "texture")
    add(ed, "screen", "screen", (300, 0))
    ed.canvas._on_link(ed.canvas.editor, (pin(ed, "screen", "in", "image"), pin(ed, "tex", "out", "read")))
    assert ed.doc.links == [Link.parse("tex.read", "screen.image")]


def test_link_of_unfitting_pins_is_refused_with_a_visible_reason(editor):
    ed = editor
    add(ed, "light", "light")
    add(ed, "screen", "screen", (300, 0))
    ed.canvas._on_link(ed.canvas.editor, (pin(ed, "light", "out", "position"), pin(ed, "screen", "in", "image")))
    assert ed.doc.links == []
    assert ed.canvas.link_items == {}
    assert "image" in ed.messages.last_refusal and "vec3" in ed.messages.last_refusal
    assert dpg.get_value(ed.hint).startswith("refused:")
    assert "refused" in ed.messages.log_text()
    assert len(ed.stack) == 2  # the two nodes; no link step


def test_second_link_into_a_one_link_pin_replaces_the_first_in_one_step(editor):
    ed = editor
    add(ed, "a", "texture")
    add(ed, "b", "texture", (0, 200))
    add(ed, "screen", "screen", (300, 0))
    ed.canvas._on_link(ed.canvas.editor, (pin(ed, "a", "out", "read"), pin(ed, "screen", "in", "image")))
    ed.canvas._on_link(ed.canvas.editor, (pin(ed, "b", "out", "read"), pin(ed, "screen", "in", "image")))
    assert ed.doc.links == [Link.parse("b.read", "screen.image")]
    ed.actions.undo()
    assert ed.doc.links == [Link.parse("a.read", "screen.image")]


def test_delink_callback_removes_the_link_and_undo_puts_it_back(editor):
    ed = editor
    add(ed, "tex", "texture")
    add(ed, "screen", "screen", (300, 0))
    ed.request_link(Link.parse("tex.read", "screen.image"))
    item = ed.canvas.link_items[Link.parse("tex.read", "screen.image")]
    ed.canvas._on_delink(ed.canvas.editor, item)
    assert ed.doc.links == [] and not dpg.does_item_exist(item)
    ed.actions.undo()
    assert ed.doc.links == [Link.parse("tex.read", "screen.image")]


def test_delete_key_deletes_the_selection_with_its_links_and_undo_restores(editor, monkeypatch):
    ed = editor
    add(ed, "tex", "texture")
    add(ed, "screen", "screen", (300, 0))
    add(ed, "light", "light", (0, 300))
    ed.request_link(Link.parse("tex.read", "screen.image"))
    before = ed.doc.snapshot()
    # a multi-selection as Dear PyGui reports it (box select needs a real mouse: see test_real_input)
    monkeypatch.setattr(ed.canvas, "selected_nodes", lambda: ["tex", "light"])
    assert ed.shortcuts.press(dpg.mvKey_Delete) == "delete"
    assert set(ed.doc.nodes) == {"screen"} and ed.doc.links == []
    assert set(ed.canvas.node_items) == {"screen"}
    ed.actions.undo()
    assert ed.doc.snapshot() == before
    assert set(ed.canvas.node_items) == {"tex", "screen", "light"}
    assert Link.parse("tex.read", "screen.image") in ed.canvas.link_items


def test_delete_menu_acts_on_the_node_a_problem_selected(editor):
    ed = editor
    add(ed, "tex", "texture")
    ed.focus_node("tex")
    assert ed.inspector.node_id == "tex"
    ed.actions.delete_selection()
    assert ed.doc.nodes == {}
    assert ed.inspector.showing == "graph"


def test_drag_is_recorded_as_a_move_on_mouse_release(editor):
    ed = editor
    add(ed, "tex", "texture", (10, 20))
    add(ed, "screen", "screen", (300, 20))
    item = ed.canvas.node_items["tex"]
    dpg.set_item_pos(item, [110, 70])          # what a drag leaves behind
    dpg.set_item_pos(ed.canvas.node_items["screen"], [400, 20])
    ed.input.on_left_release(ed.handlers, 0)
    assert ed.doc.nodes["tex"].pos == (110.0, 70.0)
    assert ed.stack.undo_label == "move 2 nodes"
    ed.actions.undo()
    assert ed.doc.nodes["tex"].pos == (10.0, 20.0)
    assert tuple(dpg.get_item_pos(item)) == (10, 20)
    ed.actions.redo()
    assert tuple(dpg.get_item_pos(item)) == (110, 70)


def test_inspector_edits_params_with_typed_widgets_and_undo_updates_them(editor):
    ed = editor
    add(ed, "tex", "texture")
    ed.focus_node("tex")
    ins = ed.inspector
    fmt = ins.widgets["format"]
    assert dpg.get_item_type(fmt).endswith("mvCombo")
    dpg.get_item_callback(fmt)(fmt, "rgba16f", None)
    assert ed.doc.nodes["tex"].params["format"] == "rgba16f"
    assert dpg.get_item_type(ins.widgets["mipmaps"]).endswith("mvCheckbox")
    samples = ins.widgets["samples"]
    assert dpg.get_item_type(samples).endswith("mvInputInt")
    dpg.get_item_callback(samples)(samples, 4, None)
    assert ed.doc.nodes["tex"].params["samples"] == 4
    ed.actions.undo()
    ed.step(2)
    assert "samples" not in ed.doc.nodes["tex"].params
    assert dpg.get_value(ed.inspector.widgets["samples"]) == 0
    ed.actions.undo()
    ed.step(2)
    assert dpg.get_value(ed.inspector.widgets["format"]) == "rgba8"


def test_inspector_widgets_cover_vectors_colours_sizes_and_glsl(editor):
    ed = editor
    add(ed, "light", "light")
    ed.focus_node("light")
    w = ed.inspector.widgets
    assert dpg.get_item_type(w["position"]).endswith("mvInputFloatMulti")
    dpg.get_item_callback(w["position"])(w["position"], [1.0, 2.5, 3.0, 0.0], None)
    assert ed.doc.nodes["light"].params["position"] == [1.0, 2.5, 3.0]
    assert dpg.get_item_type(w["intensity"]).endswith("mvColorEdit")
    dpg.get_item_callback(w["intensity"])(w["intensity"], [255.0, 127.5, 0.0, 255.0], None)
    assert ed.doc.nodes["light"].params["intensity"] == [1.0, 0.5, 0.0]
    add(ed, "fn", "function")
    ed.focus_node("fn")
    code = ed.inspector.widgets["code"]
    cfg = dpg.get_item_configuration(code)
    assert cfg["multiline"] and cfg["tab_input"]
    add(ed, "tex", "texture")
    ed.focus_node("tex")
    size = ed.inspector.widgets["size"]
    dpg.get_item_callback(size)(size, "scale", None)
    assert ed.doc.nodes["tex"].params["size"] == {"scale": 0.5}
    ed.step(2)
    scale = ed.inspector.widgets["size.scale"]
    dpg.get_item_callback(scale)(scale, 0.25, None)
    assert ed.doc.nodes["tex"].params["size"] == {"scale": 0.25}


def test_typing_in_a_code_field_is_one_undo_step(editor):
    ed = editor
    ed.actions.add_node("function", (0, 0))
    ed.focus_node("function")
    code = ed.inspector.widgets["code"]
    start = ed.doc.nodes["function"].params["code"]
    assert start.startswith("vec3 function()")  # a new function node starts with working code
    cb = dpg.get_item_callback(code)
    for i in range(1, 8):
        cb(code, start + "\n" + "/" * i, None)
    assert len(ed.stack) == 2  # adding the node, then the typing
    ed.actions.undo()
    assert ed.doc.nodes["function"].params["code"] == start


def test_rename_in_the_inspector_keeps_links(editor):
    ed = editor
    add(ed, "tex", "texture")
    add(ed, "screen", "screen", (300, 0))
    ed.request_link(Link.parse("tex.read", "screen.image"))
    ed.focus_node("tex")
    ed.inspector._on_rename(None, "color")
    assert set(ed.doc.nodes) == {"color", "screen"}
    assert Link.parse("color.read", "screen.image") in ed.canvas.link_items
    ed.actions.undo()
    assert Link.parse("tex.read", "screen.image") in ed.canvas.link_items


def test_copy_paste_cut_and_duplicate_with_shortcuts(editor, monkeypatch):
    ed = editor
    add(ed, "tex", "texture", (0, 0), {"format": "r32f"})
    add(ed, "screen", "screen", (300, 0))
    ed.request_link(Link.parse("tex.read", "screen.image"))
    monkeypatch.setattr(ed.canvas, "selected_nodes", lambda: ["tex", "screen"])
    assert ed.shortcuts.press(dpg.mvKey_C, ctrl=True) == "copy"
    ed.shortcuts.press(dpg.mvKey_V, ctrl=True)
    assert set(ed.doc.nodes) == {"tex", "screen", "tex_2", "screen_2"}
    assert Link.parse("tex_2.read", "screen_2.image") in ed.doc.links
    assert ed.doc.nodes["tex_2"].params == {"format": "r32f"}
    ed.actions.undo()
    assert set(ed.doc.nodes) == {"tex", "screen"}
    ed.shortcuts.press(dpg.mvKey_D, ctrl=True)
    assert set(ed.doc.nodes) == {"tex", "screen", "tex_2", "screen_2"}
    assert ed.doc.nodes["tex_2"].pos == (40.0, 40.0)
    ed.actions.undo()
    ed.shortcuts.press(dpg.mvKey_X, ctrl=True)
    assert ed.doc.nodes == {}
    monkeypatch.setattr(ed.canvas, "selected_nodes", lambda: [])
    ed.shortcuts.press(dpg.mvKey_V, ctrl=True)
    assert set(ed.doc.nodes) == {"tex", "screen"}  # the ids are free again
    for _ in range(2):
        ed.actions.undo()
    assert set(ed.doc.nodes) == {"tex", "screen"} and ed.doc.links == [Link.parse("tex.read", "screen.image")]


def test_shortcuts_do_nothing_while_a_text_field_is_edited(editor, monkeypatch):
    ed = editor
    add(ed, "tex", "texture")
    ed.focus_node("tex")
    # is_item_active is what Dear PyGui reports for the field being typed in
    active = ed.inspector.widgets["semantic"]
    monkeypatch.setattr(dpg, "is_item_active", lambda item: item == active)
    assert ed.shortcuts.text_field_active()
    assert ed.shortcuts.press(dpg.mvKey_Delete) is None
    assert ed.shortcuts.press(dpg.mvKey_Z, ctrl=True) is None
    assert "tex" in ed.doc.nodes and len(ed.stack) == 1


def test_an_exception_in_a_callback_is_logged_and_the_document_is_unchanged(editor, monkeypatch):
    from nodegraph import clipboard
    from nodegraph.commands import AddNode, Command, Macro

    ed = editor
    add(ed, "tex", "texture")
    before = ed.doc.snapshot()

    class Broken(Command):
        def do(self, doc):
            raise RuntimeError("boom in a command")

    ed.guard(lambda: ed.actions.execute(Macro("two", [AddNode(Node("screen", "screen")), Broken()])))()
    assert "internal error: RuntimeError: boom in a command" in ed.messages.log_text()
    assert "internal error" in dpg.get_value(ed.status)
    assert ed.doc.snapshot() == before and len(ed.stack) == 1

    def broken_paste(*args, **kw):
        raise KeyError("boom in paste")

    monkeypatch.setattr(ed.canvas, "selected_nodes", lambda: ["tex"])
    ed.actions.copy()
    monkeypatch.setattr(clipboard, "paste_command", broken_paste)
    ed.guard(ed.shortcuts.on_key)(ed.handlers, dpg.mvKey_V)  # as the key handler calls it (no Ctrl held: nothing)
    ed.guard(lambda: ed.placement.paste())()
    assert "KeyError" in ed.messages.log_text()
    assert ed.doc.snapshot() == before
    ed.step(2)  # and the editor keeps running


def test_a_failing_view_is_redrawn_and_the_edit_stands(editor, monkeypatch):
    ed = editor
    real = ed.canvas._build_node
    calls = []

    def fail_once(node, before=0):
        if not calls:
            calls.append(node.id)
            raise RuntimeError("boom while drawing")
        return real(node, before)

    monkeypatch.setattr(ed.canvas, "_build_node", fail_once)
    ed.guard(lambda: ed.actions.add_node("texture", (0, 0)))()
    assert "boom while drawing" in ed.messages.log_text()
    assert "tex" in ed.doc.nodes and len(ed.stack) == 1
    ed.step(2)
    assert "tex" in ed.canvas.node_items  # redrawn from the document
    ed.actions.undo()
    assert ed.doc.nodes == {} and ed.canvas.node_items == {}


def test_a_view_that_keeps_failing_is_reported_and_the_editor_keeps_running(editor, monkeypatch):
    ed = editor

    def always_fail(node, before=0):
        raise RuntimeError("boom every time")

    monkeypatch.setattr(ed.canvas, "_build_node", always_fail)
    ed.guard(lambda: ed.actions.add_node("texture", (0, 0)))()
    reported = ed.messages.errors_logged
    ed.step(3)  # the redraw from the document fails as well: reported once, not raised out of the frame
    assert ed.messages.errors_logged == reported + 1
    assert "tex" in ed.doc.nodes and len(ed.stack) == 1


def test_problem_click_selects_its_node(editor):
    from codegen.diagnostics import Diagnostic

    ed = editor
    add(ed, "tex", "texture")
    add(ed, "screen", "screen", (300, 0))
    ed.problems.set([Diagnostic("required input pin 'image' (texture) is not linked", node="screen")])
    ed.problems.click(0)
    assert ed.inspector.node_id == "screen"
    assert ed.canvas.focus == "screen"
    assert ed.selection() == ["screen"]


def test_json_fields_apply_only_valid_json_and_say_why_not(editor):
    ed = editor
    add(ed, "p", "pass3d")
    ed.focus_node("p")
    attrs = ed.inspector.widgets["attributes"]
    cb = dpg.get_item_callback(attrs)
    cb(attrs, '["normal", "texcoord"', None)
    assert "attributes" not in ed.doc.nodes["p"].params
    assert dpg.get_value(ed.inspector.errors["attributes"]).startswith("not valid JSON yet")
    cb(attrs, '["normal", "texcoord"]', None)
    assert ed.doc.nodes["p"].params["attributes"] == ["normal", "texcoord"]
    assert dpg.get_value(ed.inspector.errors["attributes"]) == ""


def test_path_and_value_widgets_follow_their_kinds(editor):
    ed = editor
    add(ed, "img", "image")
    ed.focus_node("img")
    path = ed.inspector.widgets["path"]
    assert dpg.get_item_type(path).endswith("mvInputText")
    dpg.get_item_callback(path)(path, "textures/wood.png", None)
    assert ed.doc.nodes["img"].params["path"] == "textures/wood.png"
    add(ed, "u", "uniform", params={"type": "vec3"})
    ed.focus_node("u")
    value = ed.inspector.widgets["value"]
    assert dpg.get_item_type(value).endswith("mvInputFloatMulti")
    dpg.get_item_callback(value)(value, [0.1, 0.2, 0.3, 0.0], None)
    assert ed.doc.nodes["u"].params["value"] == [0.1, 0.2, 0.3]


def test_values_that_do_not_fit_their_widget_are_shown_as_json_to_fix(editor):
    ed = editor
    add(ed, "tex", "texture", params={"samples": "four", "size": ["a", 2]})
    add(ed, "light", "light", params={"position": [1, "x"]})
    for node_id, keys in (("tex", ("samples", "size")), ("light", ("position",))):
        ed.focus_node(node_id)
        ed.step()
        assert ed.inspector.node_id == node_id
        for key in keys:
            w = ed.inspector.widgets[key]
            assert dpg.get_item_type(w).endswith("mvInputText"), key
        dpg.get_item_callback(ed.inspector.widgets[keys[0]])(ed.inspector.widgets[keys[0]], "2", None)
    assert ed.doc.nodes["tex"].params["samples"] == 2
    assert ed.doc.nodes["light"].params["position"] == 2  # what was typed: the problems list will say why not


def test_reset_button_returns_a_param_to_its_default(editor):
    ed = editor
    add(ed, "tex", "texture", params={"format": "r32f"})
    ed.focus_node("tex")
    assert set(ed.inspector.resets) == {"format"}  # only a parameter that is set has one
    button = ed.inspector.resets["format"]
    dpg.get_item_callback(button)(button, None, dpg.get_item_user_data(button))
    assert "format" not in ed.doc.nodes["tex"].params
    ed.step(2)
    assert ed.inspector.resets == {} and dpg.get_value(ed.inspector.widgets["format"]) == "rgba8"
    ed.shortcuts.press(dpg.mvKey_Z, ctrl=True, shift=False)
    assert ed.doc.nodes["tex"].params["format"] == "r32f"
    ed.shortcuts.press(dpg.mvKey_Z, ctrl=True, shift=True)  # Ctrl+Shift+Z redoes
    assert "format" not in ed.doc.nodes["tex"].params


def test_arrange_lays_nodes_out_in_link_order_as_one_step(editor):
    ed = editor
    add(ed, "screen", "screen", (0, 0))
    add(ed, "tex", "texture", (0, 0))
    ed.request_link(Link.parse("tex.read", "screen.image"))
    ed.step(2)
    ed.shortcuts.press(dpg.mvKey_L, ctrl=True)
    tx, ty = ed.doc.nodes["tex"].pos
    sx, sy = ed.doc.nodes["screen"].pos
    width = dpg.get_item_rect_size(ed.canvas.node_items["tex"])[0]
    assert sx >= tx + width and sy == ty
    ed.actions.undo()
    assert ed.doc.nodes["tex"].pos == (0.0, 0.0) and ed.doc.nodes["screen"].pos == (0.0, 0.0)


def test_arrow_keys_nudge_the_selection_and_a_run_of_nudges_is_one_step(editor, monkeypatch):
    ed = editor
    add(ed, "tex", "texture", (100, 100))
    add(ed, "screen", "screen", (300, 100))
    monkeypatch.setattr(ed.canvas, "selected_nodes", lambda: ["tex", "screen"])
    for _ in range(3):
        assert ed.shortcuts.press(dpg.mvKey_Right) == "nudge"
    ed.shortcuts.press(dpg.mvKey_Down, shift=True)
    assert ed.doc.nodes["tex"].pos == (130.0, 150.0) and ed.doc.nodes["screen"].pos == (330.0, 150.0)
    ed.step()
    assert tuple(dpg.get_item_pos(ed.canvas.node_items["tex"])) == (130, 150)
    ed.actions.undo()
    assert ed.doc.nodes["tex"].pos == (100.0, 100.0)


def test_a_problem_of_a_macros_inner_node_selects_the_macro_by_its_recorded_owner(editor):
    from nodegraph.editor.problems import owner_node

    ed = editor
    add(ed, "blur", "blur")
    add(ed, "blur_h", "texture")  # shares the macro's id prefix: a guess by prefix would pick either
    inner = Diagnostic("bad radius", node="blur_h_fn", owner="blur")
    unknown = Diagnostic("stale", node="blur_v_fn")  # no owner: nothing in the document claims it
    assert owner_node(ed.doc, inner) == "blur"
    assert owner_node(ed.doc, unknown) is None
    assert owner_node(ed.doc, Diagnostic("own", node="blur_h")) == "blur_h"
    ed.problems.set([inner, unknown])
    ed.problems.click(0)
    assert ed.inspector.node_id == "blur"
    ed.diagnostics = [inner, unknown]
    assert ed.problems_for("blur") == [inner] and ed.problems_for("blur_h") == []
