"""Tests of codegen/combine/effects.py: combining whole effects (thesis 5.4)."""

from __future__ import annotations

import subprocess
from dataclasses import replace

import pytest

from codegen.combine import combine_effects, format_log
from codegen.glsl import generate_effect
from codegen.ir import (
    CameraSpec,
    Effect,
    FunctionSpec,
    InputSpec,
    LightSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    SceneSpec,
    Size,
    TextureSpec,
    UniformSource,
    UniformSpec,
)

from combine_samples import CAM, SCENE, p2, p3, state, tex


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
    combined, log = combine_effects([shadow_effect(), lit], cull=False)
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

    combined, log = combine_effects([blur("one", "float"), blur("two", "vec2")], cull=False)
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


def test_the_log_names_the_effect_each_winner_came_from_inside_a_merged_pass():
    def effect(name: str, priority: int) -> Effect:
        shade = p2(name, name="shade", uniforms=(UniformSpec("k", "float"),),
                   outputs=(OutputSpec(tex(f"color_{name}", semantic="surface"), f"color_{name} = vec4({priority});",
                                       priority=priority),))
        return Effect(name, (shade,), screen=f"color_{name}")

    _, log = combine_effects([effect("x", 0), effect("y", 2), effect("z", -1)])
    assert [(e.first_effect, e.second_effect) for e in log] == [("x", "y"), ("x+y", "z")]
    assert [[d.format() for d in e.replaced] for e in log] == [
        ["priority: output 'color_y' of 'y' (priority 2) replaces output 'color_x' of 'x' (priority 0), "
         "both of semantic 'surface'"],
        # the winner is y's output, not the merged pass's 'x+y'
        ["priority: output 'color_y' of 'y' (priority 2) replaces output 'color_z' of 'z' (priority -1), "
         "both of semantic 'surface'"],
    ]


def test_the_log_records_the_shadow_function_that_replaced_the_default():
    _, log = combine_effects([lighting_effect(), shadow_effect()])
    assert [d.format() for e in log for d in e.replaced] == [
        "priority: function 'shadow' of 'shadow' (priority 5) replaces the one of 'lighting' (priority 0)",
        "priority: output 'shaded' of 'shadow' (priority 1) replaces output 'shaded' of 'lighting' (priority 0), "
        "both of semantic 'surface'",
    ]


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
