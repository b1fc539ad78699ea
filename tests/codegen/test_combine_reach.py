"""Tests of what reaches the screen once combined: post chaining, the order check,
the same-output rule, culling and lost-effect diagnostics (codegen/combine)."""

from __future__ import annotations

from dataclasses import replace

from codegen.combine import can_merge, combine_effects, cull, losses, reaching
from codegen.combine.effects import combine_into
from codegen.ir import Blend, Clear, Effect, FunctionSpec, InputSpec, OutputSpec, Pass

from combine_samples import CAM, SCENE, p2, state, tex

SURF = tex("scene_color", semantic="surface", format="rgba16f")


def surface_pass(name="scene_pass", code="scene_color = vec4(shade(), 1.0);", priority=0, functions=()) -> Pass:
    return Pass(name, kind="3d", semantics="surface", camera=CAM, scene=SCENE, attributes=("normal",),
                outputs=(OutputSpec(SURF, code, priority=priority),), functions=functions)


def post_effect(name: str, tag: str) -> Effect:
    """A post effect: the shared surface pass as its stand-in, then one 2D pass reading 'surface'."""
    out = tex(f"{tag}_out")
    post = p2(tag, inputs=(InputSpec(SURF),), outputs=(OutputSpec(out, f"{tag}_out = texture(scene_color, texcoord);"),))
    return Effect(name, (surface_pass(), post), textures={"scene_color": SURF, out.name: out}, screen=out.name)


def surface_effect(name: str, fn: str, priority: int = 10) -> Effect:
    f = FunctionSpec(fn, f"float {fn}() {{ return 0.5; }}", "float", priority=priority)
    return Effect(name, (surface_pass(functions=(f,)),), textures={"scene_color": SURF}, screen="scene_color")


def test_a_later_post_effect_reads_what_the_earlier_post_effect_shows():
    combined, _ = combine_effects([post_effect("bloom", "b"), post_effect("fxaa", "f")])
    # the two stand-ins are the same pass: one surface pass, then bloom, then fxaa reading bloom's result
    assert [p.name for p in combined.passes] == ["scene_pass+scene_pass", "p_b", "p_f"]
    assert [i.texture.name for i in combined.passes[2].inputs] == ["b_out"]
    assert "texture(b_out, texcoord)" in combined.passes[2].outputs[0].code
    assert combined.screen == "f_out" and combined.lost == ()


def test_a_post_effects_stand_in_that_does_not_merge_is_culled():
    other_scene = replace(SCENE, id="lamps", models=SCENE.models * 2)
    fx = post_effect("fxaa", "f")
    fx = replace(fx, passes=(replace(fx.passes[0], scene=other_scene), fx.passes[1]))
    combined, log = combine_effects([surface_effect("shadow", "shadow"), fx])
    assert [p.name for p in combined.passes] == ["scene_pass", "p_f"]
    assert combined.culled == ("scene_pass_2",)
    assert any(e.condition == "13 scene" for e in log)


def test_the_same_output_in_both_passes_merges_and_is_kept_once():
    a, b = surface_pass(functions=(FunctionSpec("shadow", "float shadow() { return 0.5; }", "float", priority=10),)), \
        surface_pass(functions=(FunctionSpec("occlusion", "float occlusion() { return 0.5; }", "float", priority=10),))
    assert can_merge(a, b, "shadow", "ssao").ok
    other = surface_pass(code="scene_color = vec4(1.0);")
    check = can_merge(a, other, "shadow", "phong")
    assert (check.ok, check.condition) == (False, "11 outputs")
    assert "same priority 0" in check.reason
    combined, _ = combine_effects([Effect("shadow", (a,), screen="scene_color"), Effect("ssao", (b,), screen="scene_color")])
    merged = combined.passes[0]
    assert len(merged.outputs) == 1 and {f.name for f in merged.functions} == {"shadow", "occlusion"}


def test_a_pass_never_merges_ahead_of_the_pass_that_writes_what_it_reads():
    # A: x -> y (two post passes); B reads y: B's pass may not merge with x, which runs before y is written
    ra, yy = tex("ra"), tex("yy", semantic="surface")
    x = p2("x", inputs=(InputSpec(ra),), outputs=(OutputSpec(tex("mid"), "mid = texture(ra, texcoord);"),))
    y = p2("y", inputs=(InputSpec(tex("mid")),), outputs=(OutputSpec(yy, "yy = texture(mid, texcoord);"),),
           state=state(cull="none", depth_test=False, depth_write=False, scissor=(0, 0, 4, 4)))
    # B reads the 'surface' image: chained, that is A's screen yy
    src = tex("src", semantic="surface")
    reader = p2("r", inputs=(InputSpec(src),), outputs=(OutputSpec(tex("rr"), "rr = texture(src, texcoord);"),))
    combined, log = combine_effects([Effect("A", (x, y), screen="yy"), Effect("B", (reader,), screen="rr")])
    assert [p.name for p in combined.passes] == ["p_x", "p_y", "p_r"]
    order = [e for e in log if e.condition == "order"]
    assert order and order[0].first == "p_x"
    assert "reads texture 'yy', which pass 'p_y' of effect A writes after pass 'p_x'" in order[0].reason


def test_two_lighting_models_at_one_priority_are_reported_lost_with_the_reason():
    a = surface_effect("Cook-Torrance", "brdf", priority=0)
    b = replace(surface_effect("Oren-Nayar", "brdf", priority=0), passes=(
        replace(surface_effect("x", "brdf", 0).passes[0],
                functions=(FunctionSpec("brdf", "float brdf() { return 0.25; }", "float"),)),))
    combined, _ = combine_effects([a, b])
    assert len(combined.lost) == 1
    line = combined.lost[0]
    assert line.startswith("effect Cook-Torrance does not reach the screen: texture 'scene_color' of its pass "
                           "'scene_pass' is replaced by pass 'scene_pass_2' of effect Oren-Nayar")
    assert "could not merge: 9 functions: function 'brdf'" in line and "same priority 0" in line
    # the lost pass is culled, so the frame is Oren-Nayar's alone
    assert [p.name for p in combined.passes] == ["scene_pass_2"]


def test_losses_name_nothing_when_every_effect_reaches_the_screen():
    shadow, fx = surface_effect("shadow", "shadow"), post_effect("fxaa", "f")
    c = combine_into(shadow, None, [fx])
    assert losses(c.effect, c.members, ["shadow", "fxaa"]) == []
    assert c.members["scene_pass+scene_pass"] == ("shadow", "fxaa")


def test_reaching_follows_blending_and_uncleared_targets_back_to_the_earlier_writer():
    img = tex("img")
    first = p2("a", outputs=(OutputSpec(img, "img = vec4(1.0);"),), inputs=())
    overwrite = p2("b", outputs=(OutputSpec(img, "img = vec4(0.5);"),), inputs=())
    add = p2("c", outputs=(OutputSpec(img, "img = vec4(0.5);", blend=Blend()),), inputs=())
    keep = p2("d", outputs=(OutputSpec(img, "img = vec4(0.5);"),), inputs=(),
              state=state(cull="none", depth_test=False, depth_write=False, clear=Clear(color=None)))
    assert reaching([first, overwrite], "img") == [False, True]
    assert reaching([first, add], "img") == [True, True]
    assert reaching([first, keep], "img") == [True, True]


def test_cull_keeps_an_effect_whose_passes_all_count_and_one_without_a_screen():
    fx = post_effect("fxaa", "f")
    assert cull(fx) == (fx, ())
    assert cull(replace(fx, screen=None))[1] == ()


def test_a_post_pass_reading_images_of_two_viewer_cameras_is_reported():
    from codegen.ir import CameraSpec

    other = CameraSpec("viewer", position=(3.0, 2.0, 6.0))
    shadow = surface_effect("Shadow mapping", "shadow")
    shadow = replace(shadow, passes=(replace(shadow.passes[0], camera=other, name="surface"),))
    depth = tex("scene_depth", kind="depth", format="depth32f", semantic="depth")
    dof = post_effect("Depth of field", "d")
    stand_in = replace(dof.passes[0], scene=replace(SCENE, id="own", models=SCENE.models * 2), depth=depth)
    post = replace(dof.passes[1], inputs=dof.passes[1].inputs + (InputSpec(depth),))
    dof = replace(dof, passes=(stand_in, post))
    combined, _ = combine_effects([shadow, dof])
    assert combined.lost == (
        "effect 'Depth of field' mixes two views: its pass 'p_d' reads images drawn through camera 'viewer' "
        "(pass 'surface' of effect 'Shadow mapping'), camera 'cam' (pass 'scene_pass' of effect 'Depth of field'); "
        "effects that combine must draw through one camera",)
