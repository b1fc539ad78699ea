"""Tests of codegen/combine.py: the merge conditions, the merge rules, merge_ranges
and combining whole effects (thesis 5.4)."""

from __future__ import annotations

import subprocess
from dataclasses import replace

import pytest

from codegen.combine import (
    CONDITIONS,
    MergeCheck,
    MergeLogEntry,
    can_merge,
    combine_effects,
    format_log,
    merge,
    merge_ranges,
)
from codegen.glsl import generate_effect
from codegen.ir import (
    Blend,
    CameraSpec,
    Clear,
    Effect,
    FunctionSpec,
    InputSpec,
    LightSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    Size,
    Stencil,
    TextureSpec,
    UniformSource,
    UniformSpec,
    VaryingSpec,
)

CAM = CameraSpec("cam")
SCENE = SceneSpec("scene", models=(ModelSpec("builtin:default"),))


def tex(name: str, **kw) -> TextureSpec:
    return TextureSpec(name, **kw)


def p3(tag: str, **kw) -> Pass:
    """A 3D surface pass with one of everything, all named after ``tag``."""
    fields = dict(
        name=f"p_{tag}", kind="3d", semantics="surface", camera=CAM, scene=SCENE, attributes=("normal",),
        inputs=(InputSpec(tex(f"in_{tag}")),),
        outputs=(OutputSpec(tex(f"out_{tag}"), code=f"out_{tag} = vec4(f_{tag}(), 1.0);"),),
        uniforms=(UniformSpec(f"u_{tag}", "float"),),
        varyings=(VaryingSpec(f"v_{tag}", "vec3", f"vec3 tout_v_{tag}() {{ return position; }}"),),
        functions=(FunctionSpec(f"f_{tag}", f"vec3 f_{tag}() {{ return vec3(u_{tag}); }}", "vec3"),),
    )
    fields.update(kw)
    return Pass(**fields)


def p2(tag: str, **kw) -> Pass:
    """A 2D post pass reading ``in_TAG`` and writing ``out_TAG``."""
    fields = dict(
        name=f"p_{tag}", kind="2d", semantics="post",
        state=RenderState(cull="none", depth_test=False, depth_write=False),
        inputs=(InputSpec(tex(f"in_{tag}")),),
        outputs=(OutputSpec(tex(f"out_{tag}"), code=f"out_{tag} = texture(in_{tag}, texcoord);"),),
    )
    fields.update(kw)
    return Pass(**fields)


def state(**kw) -> RenderState:
    return RenderState(**kw)


def out(name, code=None, **kw) -> OutputSpec:
    tex_kw = {k: kw.pop(k) for k in ("semantic", "format", "size", "samples") if k in kw}
    return OutputSpec(tex(name, **tex_kw), code or f"{name} = vec4(1.0);", **kw)


def test_base_pair_merges():
    check = can_merge(p3("a"), p3("b"))
    assert check == MergeCheck(True, "", "all conditions hold")
    assert bool(check) is True


# --------------------------------------------------------------------------
# every condition: a pair differing only in it is refused with its reason,
# and merges once it holds.

CASES = {
    # condition: (refused pair, accepted pair, the reason given for the refusal)
    "mergeable": (
        (p3("a"), p3("b", mergeable=False)),
        (p3("a"), p3("b")),
        "pass 'p_b' of effect B is marked not mergeable",
    ),
    "kind": (
        (p2("a", semantics="surface"), p3("b")),
        (p3("a"), p3("b")),
        "pass 'p_a' of effect A is a 2D pass and pass 'p_b' of effect B a 3D pass",
    ),
    "semantics": (
        (p3("a"), p3("b", semantics="pre")),
        (p3("a", semantics="pre"), p3("b", semantics="pre")),
        "pass 'p_a' of effect A is a surface pass and pass 'p_b' of effect B a pre pass",
    ),
    "1 viewport": (
        (p3("a"), p3("b", outputs=(out("out_b", size=Size(512, 512)),))),
        (p3("a", outputs=(out("out_a", size=Size(512, 512)),)), p3("b", outputs=(out("out_b", size=Size(512, 512)),))),
        "pass 'p_a' of effect A renders at the viewport size and pass 'p_b' of effect B at 512x512",
    ),
    "2 culling": (
        (p3("a", state=state(cull="back")), p3("b", state=state(cull="front"))),
        (p3("a", state=state(cull="back")), p3("b", state=state(cull="none"))),
        "pass 'p_a' of effect A culls back faces and pass 'p_b' of effect B culls front faces",
    ),
    "3 depth": (
        (p3("a"), p3("b", state=state(depth_write=False))),
        (p3("a", state=state(depth_write=False)), p3("b", state=state(depth_write=False))),
        "pass 'p_a' of effect A has depth test on and depth write on, "
        "pass 'p_b' of effect B depth test on and depth write off",
    ),
    "4 stencil": (
        (p3("a"), p3("b", state=state(stencil=Stencil()))),
        (p3("a"), p3("b")),
        "pass 'p_b' of effect B uses the stencil test",
    ),
    "5 scissor": (
        (p3("a"), p3("b", state=state(scissor=(0, 0, 8, 8)))),
        (p3("a", state=state(scissor=(0, 0, 8, 8))), p3("b", state=state(scissor=(0, 0, 8, 8)))),
        "pass 'p_a' of effect A uses no scissor and pass 'p_b' of effect B scissor (0, 0, 8, 8)",
    ),
    "6 multisampling": (
        (p3("a"), p3("b", state=state(samples=4))),
        (p3("a", state=state(samples=4)), p3("b", state=state(samples=4))),
        "pass 'p_a' of effect A renders without multisampling and pass 'p_b' of effect B with 4 samples",
    ),
    "7 uniforms": (
        (p3("a", uniforms=(UniformSpec("k", "float"),)), p3("b", uniforms=(UniformSpec("k", "vec2"),))),
        (p3("a", uniforms=(UniformSpec("k", "float"),)), p3("b", uniforms=(UniformSpec("k", "float"),))),
        "uniform 'k' is float in pass 'p_a' of effect A and vec2 in pass 'p_b' of effect B",
    ),
    "8 varyings": (
        (p3("a", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return normal; }"),)),
         p3("b", varyings=(VaryingSpec("w", "vec2", "vec3 tout_w() { return normal; }"),))),
        (p3("a", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return normal; }"),)),
         p3("b", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return normal; }"),))),
        "varying 'w' is vec3 in pass 'p_a' of effect A and vec2 in pass 'p_b' of effect B",
    ),
    "9 functions": (
        (p3("a", functions=(FunctionSpec("shade", "float shade() { return 1.0; }", "float"),)),
         p3("b", functions=(FunctionSpec("shade", "float shade() { return 0.5; }", "float"),))),
        (p3("a", functions=(FunctionSpec("shade", "float shade() { return 1.0; }", "float"),)),
         p3("b", functions=(FunctionSpec("shade", "float shade() { return 0.5; }", "float", priority=1),))),
        "function 'shade' is in the fragment shader of both pass 'p_a' of effect A and pass 'p_b' "
        "of effect B with the same priority 0",
    ),
    "10 inputs": (
        (p3("a"), p3("b", inputs=(InputSpec(tex("out_a")),))),
        (p3("a"), p3("b", inputs=(InputSpec(tex("in_a")),))),
        "pass 'p_b' of effect B reads texture 'out_a' that pass 'p_a' of effect A writes",
    ),
    "11 outputs": (
        (p3("a", outputs=(out("color", semantic="surface"),)),
         p3("b", outputs=(out("color_b", semantic="surface"),))),
        (p3("a", outputs=(out("color", semantic="surface"),)),
         p3("b", outputs=(out("color_b", semantic="surface", priority=2),))),
        "outputs 'color' of pass 'p_a' of effect A and 'color_b' of pass 'p_b' of effect B share "
        "semantic 'surface' but have the same priority 0",
    ),
    "12 camera": (
        (p3("a"), p3("b", camera=CameraSpec("view", position=(0.0, 2.0, 5.0)))),
        (p3("a"), p3("b", camera=CameraSpec("view"))),
        "pass 'p_a' of effect A draws through camera 'cam' and pass 'p_b' of effect B through camera "
        "'view', which differ in position (0, 1.5, 5) and (0, 2, 5)",
    ),
    "13 scene": (
        (p3("a"), p3("b", scene=SceneSpec("world", models=(ModelSpec("builtin:cube"),)))),
        (p3("a"), p3("b", scene=SceneSpec("world", models=(ModelSpec("builtin:default"),)))),
        "pass 'p_a' of effect A draws scene 'scene' and pass 'p_b' of effect B scene 'world', "
        "which differ in their models",
    ),
    "14 light space": (
        (p3("a", lights=2, attributes=()), p3("b", lights=2, attributes=(), space="view")),
        (p3("a", lights=2, attributes=(), space="view"), p3("b", lights=2, attributes=(), space="view")),
        "pass 'p_a' of effect A gives lights in world space and pass 'p_b' of effect B in view space",
    ),
    "15 depth buffer": (
        (p3("a", depth=tex("za", kind="depth", format="depth24", semantic="z")),
         p3("b", depth=tex("zb", kind="depth", format="depth24", semantic="shadow"))),
        (p3("a", depth=tex("za", kind="depth", format="depth24", semantic="z")),
         p3("b", depth=tex("zb", kind="depth", format="depth24"))),
        "depth buffers 'za' of pass 'p_a' of effect A and 'zb' of pass 'p_b' of effect B have "
        "semantics 'z' and 'shadow'",
    ),
    "16 geometry varyings": (
        (p3("a"), p3("b", space="view")),
        (p3("a", space="view"), p3("b", space="view")),
        "pass 'p_a' of effect A interpolates normal in world space and pass 'p_b' of effect B in view space",
    ),
    "names": (
        (p3("a"), p3("b", uniforms=(UniformSpec("f_a", "float"),))),
        (p3("a"), p3("b", uniforms=(UniformSpec("g_a", "float"),))),
        "'f_a' is a function in pass 'p_a' of effect A and a uniform in pass 'p_b' of effect B",
    ),
    "clear": (
        (p3("a"), p3("b", state=state(clear=Clear(color=(1.0, 0.0, 0.0, 1.0))))),
        (p3("a", state=state(clear=Clear(color=(1.0, 0.0, 0.0, 1.0)))),
         p3("b", state=state(clear=Clear(color=(1.0, 0.0, 0.0, 1.0))))),
        "pass 'p_a' of effect A clears colour to (0, 0, 0, 1) and pass 'p_b' of effect B clears colour to (1, 0, 0, 1)",
    ),
}


def test_every_condition_has_a_case():
    assert set(CASES) == set(CONDITIONS)


@pytest.mark.parametrize("condition", list(CASES))
def test_condition_refuses_with_its_reason(condition):
    (a, b), _, reason = CASES[condition]
    check = can_merge(a, b)
    assert check.ok is False
    assert check.condition == condition
    assert check.reason == reason


@pytest.mark.parametrize("condition", list(CASES))
def test_condition_holds_and_passes_merge(condition):
    _, (a, b), _ = CASES[condition]
    check = can_merge(a, b)
    assert check.ok, check.reason
    merged = merge(a, b)
    assert merged.name == f"{a.name}+{b.name}"


@pytest.mark.parametrize("refused,condition,reason", [
    ((p3("a", state=state(depth_func="less")), p3("b", state=state(depth_func="lequal"))), "3 depth",
     "pass 'p_a' of effect A tests depth with 'less' and pass 'p_b' of effect B with 'lequal'"),
    ((p3("a", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return normal; }"),)),
      p3("b", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return normal; }", flat=True),))), "8 varyings",
     "varying 'w' is smooth in pass 'p_a' of effect A and flat in pass 'p_b' of effect B"),
    ((p3("a", functions=(FunctionSpec("h", "float h() { return 1.0; }", "float", stage="both"),)),
      p3("b", functions=(FunctionSpec("h", "float h() { return 2.0; }", "float", stage="vertex"),))), "9 functions",
     "function 'h' is in the vertex shader of both pass 'p_a' of effect A and pass 'p_b' of effect B "
     "with the same priority 0"),
    ((p3("a", inputs=(InputSpec(tex("out_b")),)), p3("b")), "10 inputs",
     "pass 'p_a' of effect A reads texture 'out_b' that pass 'p_b' of effect B writes"),
    ((p3("a", inputs=(InputSpec(tex("t", format="rgba8")),)), p3("b", inputs=(InputSpec(tex("t", format="r32f")),))),
     "10 inputs", "texture 't' is read with channels 4 in pass 'p_a' of effect A and 1 in pass 'p_b' of effect B"),
    ((p3("a", inputs=(InputSpec(tex("t", semantic="ao")),)), p3("b", inputs=(InputSpec(tex("t")),))),
     "10 inputs", "texture 't' is read with semantic 'ao' in pass 'p_a' of effect A and '' in pass 'p_b' of effect B"),
    ((p3("a", inputs=(InputSpec(tex("t", kind="depth", format="depth24")),)),
      p3("b", inputs=(InputSpec(tex("t", format="r8")),))), "10 inputs",
     "texture 't' is read as a depth texture in pass 'p_a' of effect A and as a colour texture in pass 'p_b' of effect B"),
    ((p3("a", outputs=(out("c", semantic="surface"),)), p3("b", outputs=(out("d", semantic="surface", format="rgb8", priority=1),))),
     "11 outputs", "outputs 'c' of pass 'p_a' of effect A and 'd' of pass 'p_b' of effect B share semantic "
     "'surface' but have 4 and 3 channels"),
    ((p3("a", outputs=(out("c", semantic="surface"),)),
      p3("b", outputs=(out("d", semantic="surface", priority=1, color_mask=(True, True, True, False)),))),
     "11 outputs", "outputs 'c' of pass 'p_a' of effect A and 'd' of pass 'p_b' of effect B share semantic "
     "'surface' but have colour masks RGBA and RGB-"),
    ((p3("a", outputs=(out("c", semantic="surface", blend=Blend()),)),
      p3("b", outputs=(out("d", semantic="surface", priority=1),))),
     "11 outputs", "outputs 'c' of pass 'p_a' of effect A and 'd' of pass 'p_b' of effect B share semantic "
     "'surface' but the first blends"),
    ((p3("a", outputs=(out("c", semantic="glow"),)), p3("b", outputs=(out("c", semantic="surface"),))),
     "11 outputs", "texture 'c' is written with semantic 'glow' in pass 'p_a' of effect A and 'surface' in "
     "pass 'p_b' of effect B"),
    ((p3("a", outputs=(out("c"),)), p3("b", outputs=(out("c"),))),
     "11 outputs", "pass 'p_a' of effect A and pass 'p_b' of effect B both write texture 'c'"),
    ((p3("a", outputs=tuple(out(f"a{i}") for i in range(5))), p3("b", outputs=tuple(out(f"b{i}") for i in range(4)))),
     "11 outputs", "pass 'p_a' of effect A and pass 'p_b' of effect B together write 9 colour targets, "
     "more than the 8 a pass may have"),
    ((p3("a", depth=tex("za", kind="depth", format="depth24", samples=4)),
      p3("b", depth=tex("zb", kind="depth", format="depth24"))), "15 depth buffer",
     "depth buffers 'za' of pass 'p_a' of effect A and 'zb' of pass 'p_b' of effect B have 4 and 0 samples"),
    ((p3("a", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return normal; }"),)),
      p3("b", varyings=(VaryingSpec("w", "vec3", "vec3 tout_w() { return -normal; }"),))), "16 geometry varyings",
     "varying 'w' has a different vertex transform in pass 'p_a' of effect A and in pass 'p_b' of effect B"),
    ((p3("a"), p3("b", camera=None)), "12 camera",
     "pass 'p_a' of effect A draws through camera 'cam' and pass 'p_b' of effect B has no camera"),
    ((p3("a", scene=None), p3("b")), "13 scene",
     "pass 'p_b' of effect B draws scene 'scene' and pass 'p_a' of effect A has no scene"),
])
def test_condition_variants_name_what_differs(refused, condition, reason):
    check = can_merge(*refused)
    assert (check.ok, check.condition, check.reason) == (False, condition, reason)


def test_reason_names_the_effects_given():
    a = p3("a", uniforms=(UniformSpec("k", "float"),), name="blur")
    b = p3("b", uniforms=(UniformSpec("k", "float", array=4),), name="tone")
    check = can_merge(a, b, "glow", "Bloom effect")
    assert check.reason == "uniform 'k' is float in pass 'blur' of effect glow and float[4] in pass 'tone' of effect 'Bloom effect'"


def test_function_in_other_shader_merges_and_keeps_both():
    a = p3("a", functions=(FunctionSpec("h", "float h() { return 1.0; }", "float", stage="vertex"),))
    b = p3("b", functions=(FunctionSpec("h", "float h() { return 2.0; }", "float", stage="fragment"),))
    assert can_merge(a, b).ok
    m = merge(a, b)
    assert [(f.name, f.stage, f.code) for f in m.functions] == [
        ("h", "vertex", "float h() { return 1.0; }"), ("h", "fragment", "float h() { return 2.0; }")]


def test_identical_library_function_in_both_passes_is_kept_once():
    f = FunctionSpec("luma", "float luma(vec3 c) { return dot(c, vec3(0.3, 0.6, 0.1)); }", "float")
    a, b = p3("a", functions=(f,)), p3("b", functions=(replace(f, origin="other_node"),))
    assert can_merge(a, b).ok
    assert [g.name for g in merge(a, b).functions] == ["luma"]


def test_light_cameras_compare_the_definitions_of_their_lights():
    a = p3("a", semantics="pre", camera=CameraSpec("lc", mode="light", light="sun"))
    b = p3("b", semantics="pre", camera=CameraSpec("lc2", mode="light", light="key"))
    same = {"sun": LightSpec("sun", kind="spot")}, {"key": LightSpec("key", kind="spot")}
    assert can_merge(a, b, lights_a=same[0], lights_b=same[1]).ok
    other = {"sun": LightSpec("sun", kind="spot")}, {"key": LightSpec("key", kind="spot", position=(1.0, 2.0, 3.0))}
    check = can_merge(a, b, lights_a=other[0], lights_b=other[1])
    assert check.condition == "12 camera"
    assert check.reason.endswith("which differ in their lights 'sun' and 'key' (position (0, 5, 0) and (1, 2, 3))")
    # without the definitions, different light ids are different cameras
    assert can_merge(a, b).condition == "12 camera"


def test_2d_passes_with_and_without_camera_merge():
    a, b = p2("a", camera=CAM), p2("b")
    assert can_merge(a, b).ok
    assert merge(a, b).camera == CAM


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


def test_format_log_reads_well():
    log: list[MergeLogEntry] = []
    a = tok("blur_h", "float")
    merge_ranges([a], [tok("tone", "vec2"), tok("fx", "float")], log, "glow", "bloom")
    assert format_log(log) == (
        "kept apart 'blur_h' (glow) and 'tone' (bloom): 7 uniforms: uniform 'k' is float in pass "
        "'blur_h' of effect glow and vec2 in pass 'tone' of effect bloom\n"
        "merged 'blur_h' (glow) + 'fx' (bloom)")
    assert format_log([]) == "no passes were compared"


# --------------------------------------------------------------------------
# combine_effects


def shadow_effect() -> Effect:
    """Shadow mapping: a depth pre-pass from a spot light, then the lit surface."""
    sun = LightSpec("sun", kind="spot", position=(10.0, 10.0, 10.0))
    lcam = CameraSpec("light_cam", mode="light", light="sun", fov_deg=None)
    view = CameraSpec("view")
    scene = SceneSpec("scene", models=(ModelSpec("builtin:default"),), lights=("sun",))
    smap = TextureSpec("shadow_map", kind="depth", format="depth32f", size=Size(1024, 1024), semantic="shadow")
    shaded = TextureSpec("shaded", semantic="surface")
    passes = (
        Pass("shadow_pass", semantics="pre", state=state(cull="front"), camera=lcam, scene=scene, depth=smap),
        Pass("surface", camera=view, scene=scene, lights=1, attributes=("normal",),
             inputs=(InputSpec(smap),),
             uniforms=(UniformSpec("light_vp", "mat4", source=UniformSource("light_cam", "view_projection")),),
             outputs=(OutputSpec(shaded, "shaded = vec4(vec3(shadow()), 1.0);", priority=1),),
             functions=(FunctionSpec("shadow", "float shadow() { return texture(shadow_map, vec2(0.5)).r; }",
                                     "float", priority=5, origin="shadow_fn"),),
             after=("shadow_pass",)),
    )
    return Effect("shadow", passes, textures={"shadow_map": smap, "shaded": shaded}, screen="shaded",
                  cameras={"light_cam": lcam, "view": view}, lights={"sun": sun}, scenes={"scene": scene},
                  lifetimes={"shadow_map": (0, 1)})


def lighting_effect() -> Effect:
    """Lighting with a default shadow() at low priority and a shadow input by semantic."""
    sun = LightSpec("key", kind="spot", position=(10.0, 10.0, 10.0))
    view = CameraSpec("camera")
    scene = SceneSpec("world", models=(ModelSpec("builtin:default"),), lights=("key",))
    shadow_in = TextureSpec("shadow_tex", semantic="shadow")
    shaded = TextureSpec("shaded", semantic="surface")
    surface = Pass("lit", camera=view, scene=scene, lights=1, attributes=("normal",),
                   inputs=(InputSpec(shadow_in),),
                   outputs=(OutputSpec(shaded, "shaded = vec4(phong() * shadow(), 1.0);"),),
                   functions=(FunctionSpec("shadow", "float shadow() { return 1.0 + 0.0 * texture(shadow_tex, "
                                                     "vec2(0.0)).r; }", "float", priority=0, origin="default_fn"),
                              FunctionSpec("phong", "vec3 phong() { return normal; }", "vec3")))
    return Effect("lighting", (surface,), textures={"shadow_tex": shadow_in, "shaded": shaded}, screen="shaded",
                  cameras={"camera": view}, lights={"key": sun}, scenes={"world": scene})


def test_single_effect_is_returned_as_is():
    e = shadow_effect()
    combined, log = combine_effects([e])
    assert combined is e and log == []
    with pytest.raises(ValueError, match="at least one effect"):
        combine_effects([])


def test_lighting_with_shadow_mapping_takes_the_shadow_function_and_map():
    combined, log = combine_effects([lighting_effect(), shadow_effect()])
    assert format_log(log) == "merged 'lit' (lighting) + 'surface' (shadow)"
    assert [p.name for p in combined.passes] == ["shadow_pass", "lit+surface"]
    surface = combined.passes[1]
    assert [f.origin for f in surface.functions if f.name == "shadow"] == ["shadow_fn"]
    # the default's shadow input is the texture of the same semantic the pre-pass renders
    assert [i.texture.name for i in surface.inputs] == ["shadow_map"]
    assert [(o.texture.name, o.code) for o in surface.outputs] == [("shaded", "shaded = vec4(vec3(shadow()), 1.0);")]
    # equal cameras, lights and scenes of the two graphs are one
    assert surface.camera.id == "camera" and combined.passes[0].camera.light == "key"
    assert set(combined.lights) == {"key"} and set(combined.scenes) == {"world"}
    assert set(combined.cameras) == {"camera", "light_cam"}
    assert surface.uniforms[0].source == UniformSource("light_cam", "view_projection")
    assert combined.screen == "shaded"
    assert combined.lifetimes == {"shadow_map": (0, 1)}
    assert set(combined.textures) == {"shadow_map", "shaded"}
    assert surface.after == ("shadow_pass",)


def test_inputs_by_semantic_are_rewritten_in_the_code():
    lit = lighting_effect()
    lit = replace(lit, passes=(replace(lit.passes[0], mergeable=False),))
    combined, log = combine_effects([shadow_effect(), lit])
    assert [(e.condition, e.merged) for e in log] == [("mergeable", False)]
    lit_pass = combined.passes[2]
    assert lit_pass.name == "lit"
    assert [i.texture.name for i in lit_pass.inputs] == ["shadow_map"]
    shadow_fn = next(f for f in lit_pass.functions if f.name == "shadow")
    assert "texture(shadow_map, vec2(0.0))" in shadow_fn.code and "shadow_tex" not in shadow_fn.code
    assert combined.lifetimes["shadow_map"] == (0, 2)


def test_different_textures_of_one_name_are_renamed_with_their_code():
    def blur(name: str, k: str) -> Effect:
        tmp = TextureSpec("tmp")
        src = TextureSpec("photo", image="/data/photo.png")
        final = TextureSpec("final")
        passes = (
            Pass("h", kind="2d", semantics="post", state=state(cull="none", depth_test=False, depth_write=False),
                 inputs=(InputSpec(src),), uniforms=(UniformSpec("k", k),),
                 outputs=(OutputSpec(tmp, "tmp = texture(image, texcoord + tex_offset_hor);"),)),
            Pass("v", kind="2d", semantics="post", state=state(cull="none", depth_test=False, depth_write=False),
                 inputs=(InputSpec(tmp),), mergeable=False,
                 outputs=(OutputSpec(final, "final = texture(tmp, texcoord) + vec4(0.0).tmp.x;"),)),
        )
        return Effect(name, passes, textures={"tmp": tmp, "photo": src, "final": final}, screen="final")

    combined, log = combine_effects([blur("one", "float"), blur("two", "vec2")])
    assert [p.name for p in combined.passes] == ["h", "v", "h_2", "v_2"]
    assert log[0].condition == "7 uniforms"
    h2, v2 = combined.passes[2], combined.passes[3]
    # the image of one file is one texture; the render targets are not
    assert [i.texture.name for i in h2.inputs] == ["photo"]
    assert [o.texture.name for o in h2.outputs] == ["tmp_2"]
    assert h2.outputs[0].code == "tmp_2 = texture(image, texcoord + tex_offset_hor);"
    assert v2.outputs[0].code == "final_2 = texture(tmp_2, texcoord) + vec4(0.0).tmp.x;"
    assert combined.screen == "final_2"
    assert set(combined.textures) == {"photo", "tmp", "final", "tmp_2", "final_2"}
    assert combined.lifetimes == {"tmp": (0, 1), "final": (1, 1), "tmp_2": (2, 3)}


def test_readers_of_a_dropped_output_read_the_kept_one():
    view = CameraSpec("view")
    glow_scene = TextureSpec("scene", semantic="surface")
    mask = TextureSpec("mask")
    glow = Effect("glow", (
        Pass("render", camera=view, scene=SCENE,
             outputs=(OutputSpec(glow_scene, "scene = vec4(0.2);"), OutputSpec(mask, "mask = vec4(1.0);"))),
        Pass("composite", kind="2d", semantics="post", state=state(cull="none", depth_test=False, depth_write=False),
             inputs=(InputSpec(glow_scene), InputSpec(mask)),
             outputs=(OutputSpec(TextureSpec("final", semantic="surface"),
                                 "final = texture(scene, texcoord) + texture(mask, texcoord);"),)),
    ), screen="final", cameras={"view": view})
    lit = Effect("lit", (Pass("shade", camera=CameraSpec("eye"), scene=replace(SCENE, id="s2"),
                              outputs=(OutputSpec(TextureSpec("color", semantic="surface"), "color = vec4(1.0);",
                                                  priority=1),)),), screen="color")
    combined, log = combine_effects([lit, glow])
    assert format_log(log) == "merged 'shade' (lit) + 'render' (glow)"
    first, comp = combined.passes
    assert [o.texture.name for o in first.outputs] == ["color", "mask"]
    assert [i.texture.name for i in comp.inputs] == ["color", "mask"]
    assert comp.outputs[0].code == "final = texture(color, texcoord) + texture(mask, texcoord);"
    assert combined.screen == "final"
    assert "scene" not in combined.textures


def test_different_cameras_with_one_id_get_unique_ids():
    a = Effect("a", (p3("a", camera=CameraSpec("cam")),), cameras={"cam": CameraSpec("cam")})
    far = CameraSpec("cam", far=500.0)
    b = Effect("b", (p3("b", camera=far, uniforms=(UniformSpec("eye", "vec3", source=UniformSource("cam", "position")),)),),
               cameras={"cam": far})
    combined, log = combine_effects([a, b])
    assert log[0].condition == "12 camera"
    assert set(combined.cameras) == {"cam", "cam_2"}
    assert combined.cameras["cam_2"].far == 500.0
    assert combined.passes[1].camera.id == "cam_2"
    assert combined.passes[1].uniforms[0].source == UniformSource("cam_2", "position")


def test_each_effects_order_is_kept_across_semantics_groups():
    def effect(tag: str, classes: list[tuple[str, str]]) -> Effect:
        passes = []
        for k, (sem, cls) in enumerate(classes):
            passes.append(p2(f"{tag}{k}", name=f"{tag}{k}", semantics=sem, uniforms=(UniformSpec("k", cls),)))
        return Effect(tag, tuple(passes))

    a = effect("a", [("pre", "float"), ("surface", "float"), ("post", "vec2"), ("post", "float")])
    b = effect("b", [("pre", "vec2"), ("surface", "float"), ("post", "float"), ("post", "vec3")])
    combined, log = combine_effects([a, b])
    names = [p.name for p in combined.passes]
    assert names == ["a0", "b0", "a1+b1", "a2", "a3+b2", "b3"]
    for tag in "ab":
        positions = [i for i, n in enumerate(names) for part in n.split("+") if part.startswith(tag)]
        assert positions == sorted(positions)
    assert sum(e.merged for e in log) == 2


def test_three_effects_fold_in_order_with_labels():
    e = [Effect(n, (p2(n, name="blur", uniforms=(UniformSpec("k", "float"),),
                       inputs=(InputSpec(tex(f"in_{n}")),),
                       outputs=(OutputSpec(tex(f"out_{n}", semantic=f"s{n}"), f"out_{n} = vec4(1.0);"),)),))
         for n in ("x", "y", "z")]
    combined, log = combine_effects(e, name="all")
    assert combined.name == "all"
    assert [p.name for p in combined.passes] == ["blur+blur+blur"]
    assert format_log(log) == ("merged 'blur' (x) + 'blur' (y)\n"
                               "merged 'blur+blur' (x+y) + 'blur' (z)")


# --------------------------------------------------------------------------
# the combined effect still generates GLSL


def test_combined_effect_generates_glsl_that_glslang_accepts(glslang, tmp_path):
    combined, _ = combine_effects([lighting_effect(), shadow_effect()])
    sources = generate_effect(combined, "330")
    assert [s.name for s in sources] == ["shadow_pass", "lit+surface"]
    fragment = sources[1].fragment.text
    # one shadow(), the shadow-mapping one, reading the shared shadow map
    assert fragment.count("float shadow() {") == 1
    assert "return 1.0 + 0.0" not in fragment
    assert "texture(shadow_map, vec2(0.5))" in fragment and "shadow_tex" not in fragment
    for k, src in enumerate(sources):
        for stage, ext in (("vertex", "vert"), ("fragment", "frag")):
            path = tmp_path / f"pass{k}.{ext}"
            path.write_text(src.stage(stage).text)
            run = subprocess.run([glslang, path.name], cwd=tmp_path, capture_output=True, text=True)
            assert run.returncode == 0, f"{path.name}:\n{run.stdout}\n{src.stage(stage).text}"


def test_a_name_taken_by_an_attribute_of_the_other_pass_refuses():
    a = p3("a", attributes=("normal", "color"))
    b = p3("b", attributes=("normal",), inputs=(InputSpec(tex("color")),))
    check = can_merge(a, b)
    assert (check.condition, check.reason) == (
        "names", "'color' is a texture in pass 'p_b' of effect B and a standard attribute in pass 'p_a' of effect A")


def test_equal_lights_of_one_effect_stay_two_lights():
    one = LightSpec("l1")
    a = Effect("a", (p3("a"),), lights={"sun": LightSpec("sun", position=(9.0, 9.0, 9.0))})
    b = Effect("b", (p3("b", scene=SceneSpec("s", lights=("l1", "l2"))),), lights={"l1": one, "l2": replace(one, id="l2")})
    combined, _ = combine_effects([a, b])
    assert set(combined.lights) == {"sun", "l1", "l2"}
    assert [p.name for p in combined.passes] == ["p_a", "p_b"]
    assert combined.passes[1].scene.lights == ("l1", "l2")


def test_screen_is_the_effect_screen_written_last_in_either_order():
    lit = Effect("lit", (Pass("shade", camera=CAM, scene=SCENE,
                              outputs=(OutputSpec(TextureSpec("shaded", semantic="surface"), "shaded = vec4(1.0);"),)),),
                 screen="shaded")
    src = TextureSpec("scene_in", semantic="surface")
    aa = Effect("aa", (
        # its own scene (semantic 'surface' on an intermediate) is not what it shows
        Pass("aa_pass", kind="2d", semantics="post", state=state(cull="none", depth_test=False, depth_write=False),
             inputs=(InputSpec(src),),
             outputs=(OutputSpec(TextureSpec("antialiased"), "antialiased = texture(scene_in, texcoord);"),)),),
        screen="antialiased")
    for order in ([lit, aa], [aa, lit]):
        combined, _ = combine_effects(order)
        assert [p.name for p in combined.passes] == ["shade", "aa_pass"]
        assert combined.screen == "antialiased"
        # the post effect reads the other effect's image through the semantic
        assert combined.passes[1].outputs[0].code == "antialiased = texture(shaded, texcoord);"
