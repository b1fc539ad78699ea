"""The renderer binds every program by the generator's binding table and renders the sources it is given.

Texture units, block bindings and vertex input locations are the table's,
not the renderer's choice: a table with other numbers (for a target that
does not write them) draws the same picture bound by those numbers. Given sources are drawn without
generating again, on the command line's path too; a Vulkan effect is drawn
from the GLSL of the target its record names.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from effect_builders import make_effect, pass2d, tex
from ir_samples import shadow_effect

from codegen.bindings import Bindings
from codegen.glsl import generate_effect, generate_pass
from codegen.ir import InputSpec, OutputSpec
from codegen.linemap import PassSource
from renderer.effect_renderer import EffectRenderer
from renderer.errors import RenderError

pytestmark = pytest.mark.gl


def two_inputs():
    """Two 2D passes writing distinct colours, and a third that reads both (a left, b right)."""
    a, b, shown = tex("a"), tex("b"), tex("shown")
    return make_effect([
        pass2d("pa", (OutputSpec(a, "a = vec4(1.0, 0.0, 0.0, 1.0);"),)),
        pass2d("pb", (OutputSpec(b, "b = vec4(0.0, 0.0, 1.0, 1.0);"),)),
        pass2d("mix", (OutputSpec(shown, "shown = texcoord.x < 0.5 ? texture(a, texcoord) : texture(b, texcoord);"),),
               inputs=(InputSpec(a), InputSpec(b))),
    ], "shown")


def draw(ctx, effect, sources=None, log=None):
    r = EffectRenderer(ctx, effect)
    try:
        r.build(log, sources=sources)
        r.frame(0.0)
        units = {rt.spec.name: {name: rt.program[name].value for name in rt.source.bindings.samplers
                                if name in rt.program} for rt in r._passes}
        blocks = {rt.spec.name: {name: rt.program[name].binding for name in rt.source.bindings.blocks
                                 if name in rt.program} for rt in r._passes}
        return r.read(), units, blocks
    finally:
        r.release()


def test_samplers_and_blocks_get_the_numbers_of_the_table(ctx):
    effect = shadow_effect()
    sources = generate_effect(effect)
    _, units, blocks = draw(ctx, effect, sources)
    for source in sources:
        b = source.bindings
        assert units[source.name] == {n: u for n, u in b.samplers.items() if n in units[source.name]}
        assert blocks[source.name] == {n: k for n, k in b.blocks.items() if n in blocks[source.name]}
    assert units["surface_pass"]["shadow_map"] == 0 and blocks["surface_pass"] == {"LightBlock": 0,
                                                                                  "MaterialBlock": 1}


def test_a_table_with_other_numbers_binds_by_them_and_draws_the_same(ctx):
    effect = two_inputs()
    sources = generate_effect(effect)
    image, units, _ = draw(ctx, effect, sources)
    assert units["mix"] == {"a": 0, "b": 1}
    assert (image[0, 0, :3].tolist(), image[0, -1, :3].tolist()) == ([255, 0, 0], [0, 0, 255])
    # 330 does not write the units into the GLSL, so another table is just as valid
    swapped = dataclasses.replace(sources[2].bindings, samplers={"a": 3, "b": 1})
    again, units, _ = draw(ctx, effect, [*sources[:2], dataclasses.replace(sources[2], bindings=swapped)])
    assert units["mix"] == {"a": 3, "b": 1}
    np.testing.assert_array_equal(again, image)


def test_a_source_without_a_table_is_refused_naming_the_texture(ctx):
    effect = two_inputs()
    sources = generate_effect(effect)
    bare = PassSource(sources[2].name, sources[2].vertex, sources[2].fragment)
    assert bare.bindings == Bindings()
    with pytest.raises(RenderError, match="pass 'mix': its source gives no texture unit to 'a'"):
        draw(ctx, effect, [*sources[:2], bare])


def test_a_vulkan_effect_is_drawn_from_its_opengl_stand_in_and_looks_the_same(ctx):
    reference, _, _ = draw(ctx, shadow_effect("330"))
    effect = shadow_effect("vulkan")
    log = []
    image, units, blocks = draw(ctx, effect, generate_effect(effect), log.append)
    np.testing.assert_array_equal(image, reference)
    assert "pass 'surface_pass': processing definitions ... OK" in log   # generated for 450, not given
    # drawn by the 450 table: OpenGL numbers, no PassUniforms
    assert units["surface_pass"]["shadow_map"] == 0 and "PassUniforms" not in blocks["surface_pass"]


@pytest.mark.parametrize("target", ["420", "450"])
def test_targets_that_write_bindings_and_locations_draw_the_same(ctx, target):
    reference, _, _ = draw(ctx, shadow_effect("330"))
    image, _, _ = draw(ctx, shadow_effect(target), generate_effect(shadow_effect(target)))
    np.testing.assert_array_equal(image, reference)


def test_render_png_draws_the_sources_it_is_given_without_generating(tmp_path, monkeypatch):
    import renderer.effect_renderer as effect_renderer_module
    from renderer.headless import render_png

    effect = two_inputs()
    sources = [generate_pass(p, effect.glsl, effect.name) for p in effect.passes]

    def refuse(*args, **kwargs):
        raise AssertionError("generate_pass called although the sources were given")

    monkeypatch.setattr(effect_renderer_module, "generate_pass", refuse)
    render_png(effect, tmp_path / "mix.png", size=(4, 4), sources=sources)
    assert (tmp_path / "mix.png").is_file()


def test_a_vulkan_effect_given_the_sources_of_its_stand_in_draws_them_without_generating(ctx, monkeypatch):
    import renderer.effect_renderer as effect_renderer_module
    from codegen.targets import drawn_target

    reference, _, _ = draw(ctx, shadow_effect("330"))
    effect = shadow_effect("vulkan")
    sources = generate_effect(effect, target=drawn_target("vulkan"))
    assert {s.target for s in sources} == {"450"}

    def refuse(*args, **kwargs):
        raise AssertionError("generate_pass called although the sources of the target drawn were given")

    monkeypatch.setattr(effect_renderer_module, "generate_pass", refuse)
    log = []
    image, _, _ = draw(ctx, effect, sources, log.append)
    np.testing.assert_array_equal(image, reference)
    assert "pass 'surface_pass': processing definitions ... given" in log


def _input_locations(r) -> dict:
    """Per pass: where the linked program reads each vertex input, asked of OpenGL itself."""
    from renderer import gl as G

    gl = G.GL.get()
    return {rt.spec.name: {name: gl.attribute_location(rt.program.glo, name) for name in rt.source.bindings.attributes
                           if name in rt.program} for rt in r._passes}


@pytest.mark.parametrize("target", ["330", "300es", "450"])
def test_vertex_inputs_are_read_at_the_locations_of_the_table(ctx, target):
    effect = shadow_effect(target)
    sources = generate_effect(effect)
    r = EffectRenderer(ctx, effect)
    try:
        r.build(sources=sources)
        r.frame(0.0)
        locations = _input_locations(r)
    finally:
        r.release()
    # texcoord is at 3 (2 is tangent's) although the pass reads no tangent: a driver choosing would put it at 2
    assert locations["surface_pass"] == {"position": 0, "normal": 1, "texcoord": 3}
    assert locations["shadow_pass"] == {"position": 0}


def test_a_table_with_other_input_locations_binds_by_them_and_draws_the_same(ctx):
    effect = shadow_effect("330")
    sources = generate_effect(effect)
    image, _, _ = draw(ctx, effect, sources)
    moved = {"position": 4, "normal": 0, "texcoord": 2}
    i = [s.name for s in sources].index("surface_pass")
    table = dataclasses.replace(sources[i].bindings, attributes=moved)
    changed = [*sources[:i], dataclasses.replace(sources[i], bindings=table), *sources[i + 1:]]
    r = EffectRenderer(ctx, effect)
    try:
        r.build(sources=changed)
        r.frame(0.0)
        again = r.read()
        assert _input_locations(r)["surface_pass"] == moved
    finally:
        r.release()
    np.testing.assert_array_equal(again, image)


def test_a_source_whose_table_has_no_location_for_an_input_is_refused_naming_it(ctx):
    effect = shadow_effect("330")
    sources = generate_effect(effect)
    i = [s.name for s in sources].index("surface_pass")
    table = dataclasses.replace(sources[i].bindings, attributes={"position": 0, "normal": 1})
    changed = [*sources[:i], dataclasses.replace(sources[i], bindings=table), *sources[i + 1:]]
    with pytest.raises(RenderError, match="pass 'surface_pass': its source gives no location to vertex input "
                                          "'texcoord'"):
        draw(ctx, effect, changed)
