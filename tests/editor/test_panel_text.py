"""Text in the panels stays readable: the log follows its last line, problem rows wrap at the
panel's edge, an error inside a node keeps the node's width, and a GLSL mistake in a function that
two passes share is one problem naming both passes."""

from __future__ import annotations

import time

import pytest

from codegen.diagnostics import Diagnostic
from nodegraph.document import Link, Node

pytestmark = pytest.mark.gui

dpg = pytest.importorskip("dearpygui.dearpygui")

LONG = ("pin 'uv' of node 'blur_h' expects vec2, got vec3 from 'noise.result'; link a vec2 such as "
        "texcoord, or change the function's parameter; " * 4).strip()


def test_the_log_follows_its_last_line_unless_scrolled_up(editor):
    ed = editor
    dpg.set_value(ed.bottom_tabs, ed.log_tab)
    for i in range(80):
        ed.log(f"line {i}")
    ed.step(3)
    bottom = dpg.get_y_scroll_max(ed.log_window)
    assert bottom > 0 and dpg.get_y_scroll(ed.log_window) == pytest.approx(bottom)
    ed.log("one more")
    ed.step(3)
    assert dpg.get_y_scroll_max(ed.log_window) > bottom
    assert dpg.get_y_scroll(ed.log_window) == pytest.approx(dpg.get_y_scroll_max(ed.log_window))
    # scrolled up to read: a new line does not pull the view away
    dpg.set_y_scroll(ed.log_window, 10.0)
    ed.step(2)
    ed.log("while reading")
    ed.step(3)
    assert dpg.get_y_scroll(ed.log_window) == pytest.approx(10.0)
    dpg.set_value(ed.bottom_tabs, ed.problems_tab)


def test_a_long_problem_wraps_inside_the_panel_and_still_selects_its_node(editor):
    ed = editor
    ed.actions.add_node("uniform", (40, 40))
    node_id = next(iter(ed.doc.nodes))
    dpg.set_value(ed.bottom_tabs, ed.problems_tab)
    assert ed.wait_for_build()     # the build's own problems come first; then the panel shows only this
    ed.problems.set([Diagnostic(LONG, node=node_id)])
    ed.step(3)
    (row,) = ed.problems.rows
    cx, _, cw, _ = ed.canvas.screen_rect()      # the canvas spans the centre column, as the tabs do
    panel_right = cx + cw
    x, _ = dpg.get_item_rect_min(row)
    w, h = dpg.get_item_rect_size(row)
    line_h = dpg.get_item_rect_size(ed.problems.summary)[1]
    assert x + w <= panel_right + 8, "the row runs past the panel's edge"  # (not thousands of pixels)
    assert h >= 2.5 * line_h, f"the long message should take several lines: {w}x{h} at {x}, {dpg.get_value(row)[:80]}"
    assert "blur_h" in dpg.get_value(row)
    ed.canvas.clear_selection()
    ed.problems.click(0)
    assert ed.inspector.node_id == node_id


def test_an_error_in_a_node_wraps_at_the_nodes_width_with_the_whole_text_in_a_tooltip(editor):
    ed = editor
    ed.actions.add_node("function", (40, 40))
    node_id = next(iter(ed.doc.nodes))
    ed.step(3)
    item = ed.canvas.node_items[node_id]
    width = dpg.get_item_rect_size(item)[0]
    ed.canvas.set_errors({node_id: LONG})
    ed.step(3)
    text = ed.canvas.error_items[node_id]
    assert dpg.get_item_rect_size(item)[0] <= max(width, 40 * ed.canvas.CHAR_W + 24)
    assert 2 <= dpg.get_value(text).count("\n") + 1 <= 3 and dpg.get_value(text).endswith("…")
    tooltip = [c for c in dpg.get_item_children(dpg.get_item_parent(text), 1) if dpg.get_item_type(c).endswith("Tooltip")]
    assert tooltip and dpg.get_value(dpg.get_item_children(tooltip[0], 1)[0]) == " ".join(LONG.split())
    ed.canvas.set_errors({})


def test_one_glsl_mistake_in_a_function_two_passes_share_is_one_problem_naming_both(editor):
    from nodegraph.editor.preview import PreviewWorker
    from nodegraph.examples import example_path

    ed = editor
    old = ed.worker
    worker = PreviewWorker(size=ed.preview.size, render=True)
    ed.worker = ed.preview.worker = worker
    try:
        assert ed.session.open_path(example_path("shadow_mapping"), remember=False)
        assert ed.wait_for_build()
        ed.actions.add_node("function", (40, 600))
        helper = [n for n in ed.doc.nodes if ed.doc.nodes[n].type == "function" and n not in ("shadow_fn", "shading_fn")][0]
        ed.set_param(helper, "code", "float helper(float x)\n{\n    return x * undefined_q;\n}")
        for dst in ("shadow_pass.functions", "surface.functions"):
            assert ed.request_link(Link.parse(f"{helper}.result", dst))
        assert ed.wait_for_build()
        end = time.monotonic() + 20
        while time.monotonic() < end and not ed.problems.diagnostics:
            ed.step()
        mine = [d for d in ed.problems.diagnostics if d.node == helper]
        assert mine, [d.format() for d in ed.problems.diagnostics]
        undeclared = [d for d in mine if "undefined_q" in d.message and "undeclared" in d.message]
        assert len(undeclared) == 1, [d.message for d in mine]
        assert undeclared[0].message.endswith("(in passes shadow_pass, surface)")
        assert len(ed.problems.rows) == len(ed.problems.diagnostics)
    finally:
        worker.stop()
        ed.worker = ed.preview.worker = old
