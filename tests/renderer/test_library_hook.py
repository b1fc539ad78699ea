"""renderer.library: the effect library's build/release hooks on one EffectRenderer.

Switching effects at run time rebuilds the renderer for the library's current
combination; programs are compiled by the build hook, only for passes whose
source is new, and live while the renderer draws them or a cached
combination holds them.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from renderer_helpers import render_once

from codegen.errors import RenderError, ShaderCompileError
from nodegraph.compiler import compile_file

pytestmark = pytest.mark.gl

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SIZE = (160, 120)


@pytest.fixture(scope="module")
def effects():
    return {name: compile_file(EXAMPLES / f"combine_{name}.json").effect for name in ("lighting", "shadow", "glow")}


@pytest.fixture()
def lib(ctx, effects):
    from renderer.library import LibraryRenderer

    lr = LibraryRenderer(ctx, size=SIZE, cache_size=5, base_dir=EXAMPLES)
    for name, effect in effects.items():
        lr.add(name, effect)
    yield lr
    lr.release()


def alone(ctx, effect) -> np.ndarray:
    return render_once(ctx, effect, size=SIZE, base_dir=EXAMPLES)


def shown(lr) -> np.ndarray:
    assert lr.frame(0.0) is True
    return lr.read()


def assert_same_image(a: np.ndarray, b: np.ndarray) -> None:
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16))[..., :3]
    assert diff.mean() < 0.25 and diff.max() <= 8, f"mean {diff.mean():.3f}, max {diff.max()}"


def test_adding_an_effect_compiles_its_programs_once(lib):
    assert lib.programs.misses == 1 + 2 + 5          # lit; shadow_pass, surface; glow's five passes
    assert len(lib.programs.pinned) == 8
    lib.add("lighting_again", lib.library.effect("lighting"))
    assert lib.last_compiled == [] and lib.programs.misses == 8


def test_activating_shadow_compiles_only_the_merged_pass_and_shows_shadow_mapping_alone(ctx, lib, effects):
    assert lib.activate("lighting")
    assert lib.last_compiled == []                   # compiled when it was added
    lighting = shown(lib)
    misses = lib.programs.misses
    assert lib.activate("shadow")
    assert [p.name for p in lib.current.passes] == ["shadow_pass", "lit+surface"]
    # shadow_pass generates the same text as in the shadow effect alone: reused
    assert lib.last_compiled == ["lit+surface"] and lib.programs.misses == misses + 1
    combined = shown(lib)
    assert_same_image(combined, alone(ctx, effects["shadow"]))
    # the shadow-mapping shadow() (priority 5) replaced the lighting's 1.0:
    # shadows appear, and they only ever darken
    darker = lighting[..., :3].astype(np.int16).sum(-1) - combined[..., :3].astype(np.int16).sum(-1)
    assert darker.min() >= -3
    assert 0.01 < (darker > 40).mean() < 0.2


def test_a_switch_recompiles_nothing_in_the_renderer(lib):
    lib.activate("lighting")
    lib.activate("shadow")
    lib.activate("glow")
    misses = lib.programs.misses
    assert lib.deactivate("glow") and lib.library.last_action.cache == "hit"
    assert lib.last_compiled == [] and lib.programs.misses == misses
    assert lib.deactivate("shadow") and lib.library.last_action.cache == "n/a"
    assert lib.programs.misses == misses
    assert [p.name for p in lib.current.passes] == ["lit"]


def test_deactivating_back_shows_each_earlier_state_again(ctx, lib, effects):
    lib.activate("lighting")
    lighting = shown(lib)
    lib.activate("shadow")
    two = shown(lib)
    lib.activate("glow")
    three = shown(lib)
    assert len(lib.current.passes) == 6
    # glow brightens the frame around the lamp only
    brighter = three[..., :3].astype(np.int16).sum(-1) - two[..., :3].astype(np.int16).sum(-1)
    assert brighter.min() >= -3
    assert 0.01 < (brighter > 30).mean() < 0.2
    lib.deactivate("glow")
    assert_same_image(shown(lib), two)
    lib.deactivate("shadow")
    assert_same_image(shown(lib), lighting)
    assert_same_image(lighting, alone(ctx, effects["lighting"]))


def test_every_effect_is_shown_under_the_library_renderers_name(lib):
    lib.activate("shadow")
    lib.activate("lighting")
    assert lib.current.name == "effect library"
    assert lib.library.current.name == "Spot shadow mapping+Spot lighting"
    assert lib.renderer.programs is lib.programs     # the renderer draws from the shared cache
    assert "of effect 'effect library'" in lib.library.current_built.sources[0].vertex.text


def test_programs_of_an_evicted_combination_go_once_nothing_draws_them(ctx, effects):
    from renderer.library import LibraryRenderer

    lr = LibraryRenderer(ctx, size=SIZE, cache_size=1, base_dir=EXAMPLES)
    try:
        lr.add("lighting", effects["lighting"])
        lr.add("shadow", effects["shadow"])
        lr.add("glow", effects["glow"])
        lr.activate("lighting")
        lr.activate("shadow")                        # cached: {lighting, shadow}
        merged_key = lr.library.current_built.keys[1]
        lr.activate("glow")                          # cached: {lighting, shadow, glow}; the pair is evicted
        assert lr.library.cached == (frozenset({"lighting", "shadow", "glow"}),)
        assert merged_key not in lr.programs.pinned
        assert merged_key not in lr.programs.programs  # neither pinned nor drawn: released
        lr.deactivate("glow")                        # the pair again: combined and compiled anew
        assert lr.library.last_action.cache == "miss" and lr.last_compiled == ["lit+surface"]
        assert lr.library.current_built.keys[1] == merged_key
    finally:
        lr.release()


def test_with_nothing_active_nothing_is_drawn_and_reading_says_why(lib):
    assert lib.frame() is False
    with pytest.raises(RenderError, match="no effect of the library is active: activate one first"):
        lib.read()
    lib.activate("shadow")
    lib.deactivate("shadow")
    assert lib.frame() is False and lib.current is None
    assert lib.activate("shadow") and lib.frame() is True


def test_activating_twice_or_an_unknown_effect_changes_nothing(lib):
    assert lib.activate("shadow") is True
    assert lib.activate("shadow") is False
    assert lib.activate("nope") is False
    assert lib.deactivate("lighting") is False
    assert lib.active_ids == ("shadow",)


def test_an_effect_whose_shader_does_not_compile_is_not_added(lib, effects):
    lighting = effects["lighting"]
    p = lighting.passes[0]
    bad_fn = replace(next(f for f in p.functions if f.name == "shadow"),
                     code="float shadow()\n{\n    return vec2(1.0);\n}")
    bad = replace(lighting, passes=(replace(p, functions=tuple(bad_fn if f.name == "shadow" else f
                                                             for f in p.functions)),))
    with pytest.raises(ShaderCompileError, match="pass 'lit': the fragment shader does not compile"):
        lib.add("bad", bad)
    assert "bad" not in lib.library
    assert lib.programs.pinned == frozenset(lib.programs.programs)


def test_a_failed_renderer_rebuild_leaves_library_and_screen_as_they_were(lib, monkeypatch):
    lib.activate("lighting")
    before = shown(lib)

    def failing(effect, log=None, sources=None):
        raise RenderError("out of texture memory")

    monkeypatch.setattr(lib.renderer, "update", failing)
    with pytest.raises(RenderError, match="out of texture memory"):
        lib.activate("shadow")
    assert lib.active_ids == ("lighting",)
    assert [p.name for p in lib.library.current.passes] == ["lit"]
    assert_same_image(shown(lib), before)


def test_show_draws_what_another_library_built_with_these_hooks(ctx, effects):
    from codegen.library import EffectLibrary
    from renderer.library import LibraryRenderer

    lr = LibraryRenderer(ctx, size=SIZE, base_dir=EXAMPLES)
    try:
        own = EffectLibrary(cache_size=2, build=lr.build, release=lr.release_built)
        own.add("lighting", effects["lighting"])
        own.add("shadow", effects["shadow"])
        own.activate("lighting")
        own.activate("shadow")
        lr.show(own.current_built)
        assert lr.frame(0.0) is True                 # its own (empty) library does not take over
        assert_same_image(lr.read(), alone(ctx, effects["shadow"]))
        lr.show(None)
        assert lr.frame(0.0) is False
    finally:
        lr.release()


def test_a_cached_switch_generates_no_glsl_in_the_renderer(lib, monkeypatch):
    import renderer.effect_renderer as effect_renderer_module

    lib.activate("lighting")
    lib.activate("shadow")
    lib.deactivate("shadow")                          # both combinations are built and cached now
    before = shown(lib)
    calls = []

    def counting(*args, **kwargs):
        calls.append(args[0].name)
        raise AssertionError("the renderer generated GLSL the build hook had made already")

    monkeypatch.setattr(effect_renderer_module, "generate_pass", counting)
    lines = []
    lib.log = lines.append
    assert lib.activate("shadow") and lib.library.last_action.cache == "hit"
    assert lib.deactivate("shadow")
    assert calls == []
    assert "pass 'lit': processing definitions ... given" in lines
    assert_same_image(shown(lib), before)
