"""Tests of codegen/combine/merging.py and log.py: the merge rules, merge_ranges and the merge log (thesis 5.4)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from codegen.combine import MergeLogEntry, PriorityDecision, can_merge, format_log, merge, merge_ranges
from codegen.ir import FunctionSpec, InputSpec, Pass, UniformSpec

from combine_samples import CAM, out, p2, p3, state, tex

# --------------------------------------------------------------------------
# merge rules


def test_two_empty_passes_of_one_kind_and_semantics_always_merge():
    a = Pass("a", semantics="pre", state=state(cull="front"), camera=CAM)
    b = Pass("b", semantics="pre", state=state(cull="back", depth_write=False))
    check = can_merge(a, b)
    assert (check.ok, check.condition) == (True, "empty")
    assert merge(a, b).name == "a+b"
    assert can_merge(Pass("a", semantics="pre"), Pass("b", semantics="post")).condition == "semantics"
    assert can_merge(Pass("a", kind="2d"), Pass("b", kind="3d")).condition == "kind"


def test_higher_priority_function_replaces_the_default():
    default = FunctionSpec("shadow", "float shadow() { return 1.0; }", "float", priority=0, origin="light_fn")
    real = FunctionSpec("shadow", "float shadow() { return texture(smap, uv).r; }", "float", priority=3, origin="sm_fn")
    for first, second in ((default, real), (real, default)):
        m = merge(p3("a", functions=(first,)), p3("b", functions=(second,)))
        assert [f.origin for f in m.functions] == ["sm_fn"]


def test_both_stage_function_beaten_in_one_stage_keeps_the_other():
    wide = FunctionSpec("h", "float h() { return 1.0; }", "float", stage="both", priority=0, origin="wide")
    strong = FunctionSpec("h", "float h() { return 2.0; }", "float", stage="fragment", priority=1, origin="strong")
    m = merge(p3("a", functions=(wide,)), p3("b", functions=(strong,)))
    assert [(f.origin, f.stage) for f in m.functions] == [("wide", "vertex"), ("strong", "fragment")]


def test_outputs_with_one_semantic_unite_and_the_higher_priority_wins():
    a = p3("a", outputs=(out("color", "color = vec4(1.0);", semantic="surface", priority=0), out("mask")))
    b = p3("b", outputs=(out("lit", "lit = vec4(0.5);", semantic="surface", priority=2),))
    m = merge(a, b)
    assert [(o.texture.name, o.code) for o in m.outputs] == [("lit", "lit = vec4(0.5);"), ("mask", "mask = vec4(1.0);")]


def test_merge_unites_state_lights_materials_and_elements():
    a = p3("a", state=state(cull="back", early_depth=True), lights=2, materials=False,
           uniforms=(UniformSpec("k", "float", stage="vertex"),), attributes=("texcoord",), after=("x",))
    b = p3("b", state=state(cull="none", early_depth=False), lights=5, materials=True,
           uniforms=(UniformSpec("k", "float", stage="fragment", value=(2.0,)),), attributes=("normal",),
           after=("p_a", "y"), origin="node_b")
    m = merge(a, b)
    assert m.state.cull == "none"
    assert m.state.early_depth is False
    assert (m.lights, m.materials) == (5, True)
    assert [(u.name, u.stage, u.value) for u in m.uniforms] == [("k", "both", (2.0,))]
    assert m.attributes == ("normal", "texcoord")
    assert [i.texture.name for i in m.inputs] == ["in_a", "in_b"]
    assert [v.name for v in m.varyings] == ["v_a", "v_b"]
    assert m.after == ("x", "y")
    assert m.origin == "node_b"
    both_early = merge(p3("a", state=state(early_depth=True)), p3("b", state=state(early_depth=True)))
    assert both_early.state.early_depth is True


@pytest.mark.parametrize("second", ["back", "front", "both"])
def test_merged_pass_culls_nothing_when_the_first_pass_culls_nothing(second):
    # the first pass draws both sides of its triangles; culling in the merged
    # pass would take half of them away from it, whatever the second pass culls
    a, b = p3("a", state=state(cull="none")), p3("b", state=state(cull=second))
    assert can_merge(a, b).ok
    assert merge(a, b).state.cull == "none"
    assert merge(b, a).state.cull == "none"


def test_same_name_inputs_unite_their_stages():
    a = p3("a", inputs=(InputSpec(tex("noise"), stage="vertex"),))
    b = p3("b", inputs=(InputSpec(tex("noise"), stage="fragment"),))
    assert [(i.texture.name, i.stage) for i in merge(a, b).inputs] == [("noise", "both")]


@pytest.mark.parametrize("da,db,kept", [
    (dict(format="depth32f"), dict(format="depth24_stencil8"), "zb"),   # stencil preferred
    (dict(format="depth24_stencil8"), dict(format="depth32f"), "za"),
    (dict(format="depth16"), dict(format="depth32f"), "zb"),            # else more bits
    (dict(format="depth32f"), dict(format="depth24"), "za"),
    (dict(format="depth16", semantic="z"), dict(format="depth24_stencil8"), "za"),  # a semantic wins
])
def test_depth_buffer_choice(da, db, kept):
    a = p3("a", depth=tex("za", kind="depth", **da))
    b = p3("b", depth=tex("zb", kind="depth", **db))
    assert can_merge(a, b).ok
    assert merge(a, b).depth.name == kept


# --------------------------------------------------------------------------
# merge_ranges


def tok(name: str, cls: str) -> Pass:
    """A pass that merges only with passes of the same class (through uniform 'k')."""
    return p2(name, name=name, uniforms=(UniformSpec("k", cls),))


def test_merge_ranges_follows_the_thesis_procedure_and_keeps_each_order():
    seq_a = [tok("a1", "float"), tok("a2", "vec2"), tok("a3", "vec3")]
    seq_b = [tok("b1", "vec4"), tok("b2", "float"), tok("b3", "vec3"), tok("b4", "vec2")]
    log: list[MergeLogEntry] = []
    result = merge_ranges(seq_a, seq_b, log, "A", "B")
    # a1 merges with b2 and b1, skipped over, comes first; a2 searches from b3 on, is refused
    # by b3 and merges with b4; a3 finds nothing left and is kept.
    assert [p.name for p in result] == ["b1", "a1+b2", "b3", "a2+b4", "a3"]
    tried = [(e.first, e.second, e.merged) for e in log]
    assert tried == [("a1", "b1", False), ("a1", "b2", True), ("a2", "b3", False), ("a2", "b4", True)]
    assert log[0].condition == "7 uniforms"


def test_merge_ranges_appends_leftovers_and_keeps_unpartnered():
    seq_a = [tok("a1", "float"), tok("a2", "vec3")]
    seq_b = [tok("b1", "float"), tok("b2", "vec2"), tok("b3", "vec4")]
    result = merge_ranges(seq_a, seq_b)
    assert [p.name for p in result] == ["a1+b1", "a2", "b2", "b3"]


def test_merge_ranges_of_an_empty_sequence():
    seq = [tok("a1", "float"), tok("a2", "vec2")]
    assert [p.name for p in merge_ranges(seq, [])] == ["a1", "a2"]
    assert [p.name for p in merge_ranges([], seq)] == ["a1", "a2"]


def test_the_log_records_the_function_a_higher_priority_replaced():
    default = FunctionSpec("shadow", "float shadow() { return 1.0; }", "float", priority=0)
    real = FunctionSpec("shadow", "float shadow() { return texture(smap, uv).r; }", "float", priority=3)
    log: list[MergeLogEntry] = []
    merge_ranges([p3("a", functions=(default,))], [p3("b", functions=(real,))], log, "lighting", "shadow")
    (entry,) = log
    assert entry.replaced == (PriorityDecision("function", "shadow", "shadow", "shadow", 3, "shadow", "lighting", 0),)
    assert entry.replaced[0].format() == (
        "priority: function 'shadow' of 'shadow' (priority 3) replaces the one of 'lighting' (priority 0)")


def test_the_log_records_the_output_a_higher_priority_replaced():
    a = p3("a", outputs=(out("color", "color = vec4(1.0);", semantic="surface", priority=2),))
    b = p3("b", outputs=(out("lit", "lit = vec4(0.5);", semantic="surface", priority=0),))
    log: list[MergeLogEntry] = []
    merge_ranges([a], [b], log, "lit", "glow")
    assert log[0].replaced == (PriorityDecision("output", "surface", "color", "lit", 2, "lit", "glow", 0),)
    assert log[0].replaced[0].format() == (
        "priority: output 'color' of 'lit' (priority 2) replaces output 'lit' of 'glow' (priority 0), "
        "both of semantic 'surface'")


def test_a_function_beaten_in_both_shaders_is_one_decision_and_one_beaten_in_one_shader_too():
    wide = FunctionSpec("h", "float h() { return 1.0; }", "float", stage="both", priority=0)
    for strong_stage in ("both", "fragment"):
        strong = FunctionSpec("h", "float h() { return 2.0; }", "float", stage=strong_stage, priority=1)
        log: list[MergeLogEntry] = []
        merge_ranges([p3("a", functions=(wide,))], [p3("b", functions=(strong,))], log)
        assert log[0].replaced == (PriorityDecision("function", "h", "h", "B", 1, "h", "A", 0),)


def test_the_log_records_no_decision_where_the_code_or_the_priority_is_the_same():
    f = FunctionSpec("luma", "float luma(vec3 c) { return c.g; }", "float", priority=0)
    log: list[MergeLogEntry] = []
    # the same library function at another priority: the winner has the loser's code, nothing changed
    merge_ranges([p3("a", functions=(f,))], [p3("b", functions=(replace(f, priority=2),))], log)
    # the same function at the same priority: not decided by priority
    merge_ranges([p3("c", functions=(f,))], [p3("d", functions=(f,))], log)
    assert [(e.merged, e.replaced) for e in log] == [(True, ()), (True, ())]


def test_format_log_reads_well():
    log: list[MergeLogEntry] = []
    a = tok("blur_h", "float")
    merge_ranges([a], [tok("tone", "vec2"), tok("fx", "float")], log, "glow", "bloom")
    assert format_log(log) == (
        "kept apart 'blur_h' (glow) and 'tone' (bloom): 7 uniforms: uniform 'k' is float in pass "
        "'blur_h' of effect glow and vec2 in pass 'tone' of effect bloom\n"
        "merged 'blur_h' (glow) + 'fx' (bloom)")
    assert format_log([]) == "no passes were compared"
