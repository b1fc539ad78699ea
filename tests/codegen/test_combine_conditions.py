"""Tests of codegen/combine/conditions.py: each merge condition refuses with its reason, then holds (thesis 5.4)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from codegen.combine import CONDITIONS, MergeCheck, can_merge, merge
from codegen.ir import (
    Blend,
    CameraSpec,
    Clear,
    FunctionSpec,
    InputSpec,
    LightSpec,
    ModelSpec,
    OutputSpec,
    SceneSpec,
    Size,
    Stencil,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)

from combine_samples import CAM, out, p2, p3, state, tex


def _cube_out(name: str) -> OutputSpec:
    return OutputSpec(TextureSpec(name, shape="cube", size=Size(64, 64)), f"{name} = vec4(1.0);")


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
    "cube": (
        (p3("a"), p3("b", outputs=(_cube_out("out_b"),))),
        (p3("a", outputs=(_cube_out("out_a"),)), p3("b", outputs=(_cube_out("out_b"),))),
        "pass 'p_b' of effect B draws the six faces of a cube texture and pass 'p_a' of effect A draws 2D targets",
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
    ((p3("a", models=(0,)), p3("b")), "13 scene",
     "pass 'p_a' of effect A draws its models [0] and pass 'p_b' of effect B all its models"),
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


def test_a_name_taken_by_an_attribute_of_the_other_pass_refuses():
    a = p3("a", attributes=("normal", "color"))
    b = p3("b", attributes=("normal",), inputs=(InputSpec(tex("color")),))
    check = can_merge(a, b)
    assert (check.condition, check.reason) == (
        "names", "'color' is a texture in pass 'p_b' of effect B and a standard attribute in pass 'p_a' of effect A")


def test_passes_drawing_the_same_model_subset_merge_into_a_pass_drawing_it():
    merged = merge(p3("a", models=(0, 2)), p3("b", models=(0, 2)))
    assert merged.models == (0, 2)
