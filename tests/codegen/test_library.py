"""Tests of codegen/library.py: activation and deactivation by the thesis's six
steps, the bounded cache of combinations, and the thesis's measurement scenario
(10 effects of 5 passes, seeded random mergeability)."""

from __future__ import annotations

import random
import subprocess
from dataclasses import replace

import pytest

from codegen.glsl import generate_effect
from codegen.ir import (
    SEMANTICS,
    CameraSpec,
    Effect,
    FunctionSpec,
    InputSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)
from codegen.library import EffectLibrary, LibraryStats

# --------------------------------------------------------------------------
# the scenario: each pass carries a token (semantics, class, outputs); two
# passes merge exactly when semantics and class agree and the outputs fit in
# 8 targets. Everything else about the passes is compatible by construction.

CLASSES = ("float", "vec2", "vec3")  # the type of the shared uniform 'k'


def scenario(n: int = 10, passes: int = 5, seed: int = 2014):
    """``n`` effects of ``passes`` passes (1-2 inputs, 1-2 outputs, 2 varyings,
    2 uniforms, 2 functions each) and the token of every pass."""
    rng = random.Random(seed)
    effects, tokens = [], []
    for e in range(n):
        plan = sorted((rng.choice(SEMANTICS) for _ in range(passes)), key=SEMANTICS.index)
        prev_outputs: list[TextureSpec] = []
        ps, toks = [], []
        for j, sem in enumerate(plan):
            cls = rng.choices(CLASSES, weights=(7, 2, 1))[0]
            n_in, n_out = rng.randint(1, 2), rng.randint(1, 2)
            images = [TextureSpec(f"e{e}_img{m}", image=f"/images/e{e}_{m}.png") for m in range(2)]
            reads = (prev_outputs + images)[:n_in]
            outs = [TextureSpec(f"e{e}p{j}o{m}") for m in range(n_out)]
            tag = f"e{e}p{j}"
            funcs = tuple(FunctionSpec(f"{tag}f{m}", f"float {tag}f{m}() {{ return dot(k, k) + {tag}u; }}", "float")
                          for m in range(2))
            vary = tuple(VaryingSpec(f"{tag}v{m}", "vec3", f"vec3 tout_{tag}v{m}() {{ return vec3({m}.0); }}")
                         for m in range(2))
            code = [f"{o.name} = vec4({tag}f0() + {tag}f1() + {tag}v1.y + texture({reads[0].name}, vec2(0.5)).r);"
                    for o in outs]
            three_d = sem != "post"
            ps.append(Pass(
                name=f"p{j}", kind="3d" if three_d else "2d", semantics=sem,
                state=RenderState() if three_d else RenderState(cull="none", depth_test=False, depth_write=False),
                camera=CameraSpec(f"cam{e}") if three_d else None,
                scene=SceneSpec(f"scene{e}", models=(ModelSpec("builtin:default"),)) if three_d else None,
                attributes=("normal",) if three_d else (),
                inputs=tuple(InputSpec(t) for t in reads),
                outputs=tuple(OutputSpec(t, c) for t, c in zip(outs, code)),
                uniforms=(UniformSpec("k", cls), UniformSpec(f"{tag}u", "float")),
                varyings=vary, functions=funcs, origin=f"{tag}_node"))
            toks.append((sem, cls, n_out))
            prev_outputs = outs
        effects.append(Effect(f"fx{e}", tuple(ps), screen=prev_outputs[0].name))
        tokens.append(toks)
    return effects, tokens


def ref_combine(token_lists):
    """The combined tokens and the number of pass merges, folding in order."""
    acc, merges = list(token_lists[0]), 0
    for other in token_lists[1:]:
        out = []
        for sem in SEMANTICS:
            ga = [t for t in acc if t[0] == sem]
            gb = [t for t in other if t[0] == sem]
            begin = 0
            for t in ga:
                for k in range(begin, len(gb)):
                    u = gb[k]
                    if t[1] == u[1] and t[2] + u[2] <= 8:
                        out += gb[begin:k] + [(sem, t[1], t[2] + u[2])]
                        begin, merges = k + 1, merges + 1
                        break
                else:
                    out.append(t)
            out += gb[begin:]
        acc = out
    return acc, merges


def ref_actions(tokens, cache_size, actions):
    """(cache, merged effects, merged passes, active effects, active passes) per action,
    from a plain LRU list of id sets."""
    cache: list[frozenset] = []   # least recently used first
    order: dict[frozenset, list[int]] = {}
    active: list[int] = []
    rows = []
    for kind, i in actions:
        if kind == "activate":
            active.append(i)
        else:
            active.remove(i)
        wanted = frozenset(active)
        hit, se, sp = "n/a", 0, 0
        if len(active) >= 2:
            if wanted in cache:
                hit = "hit"
                cache.remove(wanted)
                cache.append(wanted)
            else:
                subsets = [s for s in cache if s < wanted]
                base = max(subsets, key=len) if subsets else None
                if base is None:
                    hit, base_order = "miss", [active[0]]
                else:
                    hit, base_order = "partial", order[base]
                    cache.remove(base)
                    cache.append(base)
                rest = [x for x in active if x not in base_order]
                full = base_order + rest
                se = len(rest)
                sp = ref_combine([tokens[x] for x in full])[1] - ref_combine([tokens[x] for x in base_order])[1]
                if cache_size:
                    cache.append(wanted)
                    order[wanted] = full
                    while len(cache) > cache_size:
                        cache.pop(0)
        n_passes = len(ref_combine([tokens[x] for x in (order.get(wanted) or active)])[0]) if active else 0
        rows.append((hit, se, sp, len(active), n_passes))
    return rows


ACTIONS = [("activate", i) for i in range(10)] + [("deactivate", i) for i in reversed(range(10))]


@pytest.fixture(scope="module")
def effects_and_tokens():
    return scenario()


def test_scenario_mixes_mergeable_and_unmergeable_passes(effects_and_tokens):
    _, tokens = effects_and_tokens
    merged, merges = ref_combine(tokens)
    assert 0 < merges < 45
    assert len(merged) == 50 - merges
    assert {t[1] for ts in tokens for t in ts} == set(CLASSES)


@pytest.mark.parametrize("cache_size,expected_cache", [
    # worked out by hand: with room for 5 combinations, {0..5}..{0..9} survive the
    # activations, so deactivating 9, 8, 7, 6 hits and then 5, 4, 3, 2 miss.
    (5, ["n/a", "miss"] + ["partial"] * 8 + ["hit"] * 4 + ["miss"] * 4 + ["n/a", "n/a"]),
    (0, ["n/a"] + ["miss"] * 9 + ["miss"] * 8 + ["n/a", "n/a"]),
])
def test_thesis_scenario_activate_in_order_deactivate_in_reverse(effects_and_tokens, cache_size, expected_cache):
    effects, tokens = effects_and_tokens
    lib = EffectLibrary(cache_size=cache_size)
    for i, e in enumerate(effects):
        lib.add(i, e)
    for kind, i in ACTIONS:
        assert getattr(lib, kind)(i) is True
        current = lib.current
        assert (len(current.passes) if current is not None else 0) == lib.last_action.active_passes
    expected = ref_actions(tokens, cache_size, ACTIONS)
    got = [(a.cache, a.merged_effects, a.merged_passes, a.active_effects, a.active_passes) for a in lib.history]
    assert [row[0] for row in expected] == expected_cache
    assert got == expected
    assert lib.stats == LibraryStats(hits=expected_cache.count("hit"), partial_hits=expected_cache.count("partial"),
                                     misses=expected_cache.count("miss"))
    assert lib.current is None
    assert len(lib.cached) == min(cache_size, 9)


def test_scenario_combination_generates_glsl_that_glslang_accepts(effects_and_tokens, glslang, tmp_path):
    effects, tokens = effects_and_tokens
    lib = EffectLibrary()
    for i, e in enumerate(effects):
        lib.add(i, e)
        lib.activate(i)
    combined = lib.current
    assert len(combined.passes) == len(ref_combine(tokens)[0])
    sources = generate_effect(combined, "330")
    files = []
    for k, src in enumerate(sources):
        for stage, ext in (("vertex", "vert"), ("fragment", "frag")):
            path = tmp_path / f"p{k}.{ext}"
            path.write_text(src.stage(stage).text)
            files.append(path)
    # glslangValidator takes several files in one run and checks each
    run = subprocess.run([glslang, *[f.name for f in files]], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-3000:]


# --------------------------------------------------------------------------
# the six steps, one by one


def small(n: int = 4):
    effects, _ = scenario(n=n, seed=7)
    return effects


def lib_with(n: int = 4, **kw) -> EffectLibrary:
    lib = EffectLibrary(**kw)
    for i, e in enumerate(small(n)):
        lib.add(f"e{i}", e)
    return lib


def test_step1_missing_or_unchanged_does_nothing():
    lib = lib_with()
    assert lib.activate("nope") is False
    assert lib.deactivate("e0") is False
    assert lib.activate("e0") is True
    assert lib.activate("e0") is False
    assert [a.action for a in lib.history] == ["activate"]


def test_step2_single_effect_is_used_as_it_is():
    lib = lib_with()
    lib.activate("e1")
    assert lib.current is lib.effect("e1")
    assert lib.last_action.cache == "n/a"
    lib.activate("e2")
    lib.deactivate("e2")
    assert lib.current is lib.effect("e1")
    assert lib.last_log == []
    lib.deactivate("e1")
    assert lib.current is None and lib.active_ids == ()


def test_full_hit_reuses_the_cached_combination():
    lib = lib_with()
    for i in ("e0", "e1", "e2"):
        lib.activate(i)
    third = lib.current
    lib.deactivate("e2")
    two = lib.current
    lib.activate("e2")
    assert lib.last_action.cache == "hit"
    assert lib.current is third
    lib.deactivate("e2")
    assert lib.current is two


def test_best_match_is_the_largest_cached_subset():
    lib = lib_with()
    for i in ("e0", "e1", "e2", "e3"):
        lib.activate(i)
    # {e0,e1}, {e0,e1,e2} and all four are cached; remove e1 -> no cached subset of {e0,e2,e3}
    lib.deactivate("e1")
    assert (lib.last_action.cache, lib.last_action.merged_effects) == ("miss", 2)
    lib.deactivate("e3")   # {e0,e2}: no subset of it is cached
    assert lib.last_action.cache == "miss"
    # {e0,e2,e1} is the cached {e0,e1,e2} in another order, which combines
    # differently (post effects apply in order): the cached prefix {e0,e2} is used
    lib.activate("e1")
    assert (lib.last_action.cache, lib.last_action.merged_effects) == ("partial", 1)
    lib.activate("e3")
    assert (lib.last_action.cache, lib.last_action.merged_effects) == ("partial", 1)
    lib.deactivate("e0")   # {e1,e2,e3}: nothing cached is a subset
    assert lib.last_action.cache == "miss"
    lib.deactivate("e1")   # {e2,e3}: none again; then {e2,e3} is cached
    lib.activate("e0")     # {e2,e3,e0}: the largest cached subset is {e2,e3}
    assert (lib.last_action.cache, lib.last_action.merged_effects) == ("partial", 1)


def test_partial_hit_log_holds_every_step_of_the_combination():
    lib = lib_with()
    lib.activate("e0")
    lib.activate("e1")
    first = lib.last_log
    lib.activate("e2")
    log = lib.last_log
    assert log[:len(first)] == first
    assert len(log) > len(first)
    assert {e.second_effect for e in log[len(first):]} == {"fx2"}


def test_cache_is_bounded_least_recently_used_first():
    lib = lib_with(cache_size=2)
    for i in ("e0", "e1", "e2", "e3"):
        lib.activate(i)
    assert lib.cached == (frozenset({"e0", "e1", "e2"}), frozenset({"e0", "e1", "e2", "e3"}))
    lib.deactivate("e3")   # hit: {e0,e1,e2} becomes the most recent
    assert lib.cached == (frozenset({"e0", "e1", "e2", "e3"}), frozenset({"e0", "e1", "e2"}))


def test_cache_size_zero_stores_nothing():
    lib = lib_with(cache_size=0)
    for i in ("e0", "e1", "e2"):
        lib.activate(i)
    assert lib.cached == ()
    lib.deactivate("e2")
    assert lib.last_action.cache == "miss"
    with pytest.raises(ValueError, match="cache_size must be 0 or more"):
        EffectLibrary(cache_size=-1)


def test_build_hook_runs_once_per_combination_and_release_on_eviction():
    built, released = [], []

    def build(effect):
        built.append(effect.name)
        return f"built {effect.name}"

    lib = lib_with(cache_size=1, build=build, release=released.append)
    assert built == ["fx0", "fx1", "fx2", "fx3"]          # each effect, when added
    lib.activate("e0")
    assert lib.current_built == "built fx0"
    lib.activate("e1")
    assert built[-1] == "fx0+fx1" and lib.current_built == "built fx0+fx1"
    lib.activate("e2")                                    # evicts {e0,e1} once it is not current
    assert released == ["built fx0+fx1"]
    n = len(built)
    lib.deactivate("e2")                                  # {e0,e1} was evicted: built again
    assert len(built) == n + 1
    lib.activate("e2")
    lib.deactivate("e2")
    lib.activate("e2")                                    # cache of one: {e0,e1,e2} rebuilt each time it was evicted
    assert lib.current_built == f"built {lib.current.name}"


def test_remove_deactivates_and_forgets_cached_combinations():
    lib = lib_with()
    for i in ("e0", "e1", "e2"):
        lib.activate(i)
    assert lib.remove("e1") is True
    assert lib.active_ids == ("e0", "e2")
    assert all("e1" not in key for key in lib.cached)
    assert lib.remove("e1") is False
    assert "e1" not in lib and len(lib) == 3


def test_adding_under_an_active_id_rebuilds_the_current_combination():
    lib = lib_with()
    lib.activate("e0")
    lib.activate("e1")
    replacement = small(6)[5]
    lib.add("e1", replacement)
    assert lib.last_action.action == "replace"
    assert "fx5" in lib.current.name
    assert all(key != frozenset({"e0", "e1"}) or lib.combinations()[key] is lib.current for key in lib.cached)


def test_a_failing_build_leaves_the_library_as_it_was():
    from codegen.diagnostics import CodegenError

    def build(effect):
        if "+" in effect.name and "fx2" in effect.name:
            raise CodegenError(f"cannot build '{effect.name}'")
        return effect.name

    lib = lib_with(build=build)
    lib.activate("e0")
    lib.activate("e1")
    before = (lib.active_ids, lib.current, lib.stats.misses, lib.stats.partial_hits, lib.cached)
    with pytest.raises(CodegenError, match="cannot build 'fx0\\+fx1\\+fx2'"):
        lib.activate("e2")
    assert (lib.active_ids, lib.current, lib.stats.misses, lib.stats.partial_hits, lib.cached) == before
    lib.activate("e3")
    with pytest.raises(CodegenError):
        lib.activate("e2")
    lib.deactivate("e3")
    assert lib.active_ids == ("e0", "e1")
    fresh = EffectLibrary(build=build)
    with pytest.raises(CodegenError, match="cannot build 'fx2\\+y'"):
        fresh.add("x", replace(small(1)[0], name="fx2+y"))
    assert "x" not in fresh and len(fresh) == 0


# ---------------------------------------------------------------- the user surface: order, losses, counts


def _catalogue_like():
    """A shadow effect, a second shadow effect and a post effect, as the catalogue's convention builds them."""
    from combine_samples import CAM, SCENE, p2

    surf = TextureSpec("scene_color", semantic="surface", format="rgba16f")

    def scene_pass(fn: str) -> Pass:
        f = FunctionSpec("shadow", f"float shadow() {{ return {fn}; }}", "float", priority=10)
        return Pass("scene_pass", kind="3d", semantics="surface", camera=CAM, scene=SCENE,
                    outputs=(OutputSpec(surf, "scene_color = vec4(shadow());"),), functions=(f,))

    out = TextureSpec("fx_out")
    post = p2("fx", inputs=(InputSpec(surf),), outputs=(OutputSpec(out, "fx_out = texture(scene_color, texcoord);"),))
    stand_in = replace(scene_pass("1.0"), functions=(replace(scene_pass("1.0").functions[0], priority=0),))
    return {
        "pcf": Effect("PCF", (scene_pass("0.5"),), screen="scene_color"),
        "vsm": Effect("VSM", (scene_pass("0.25"),), screen="scene_color"),
        "fxaa": Effect("FXAA", (stand_in, post), screen="fx_out"),
    }


def test_move_changes_the_order_of_combining_and_is_not_a_cache_hit():
    lib = EffectLibrary(cache_size=5, cull=True)
    for k, e in _catalogue_like().items():
        lib.add(k, e)
    lib.activate("pcf"), lib.activate("fxaa")
    assert [p.name for p in lib.current.passes] == ["scene_pass+scene_pass", "p_fx"]
    assert lib.current.screen == "fx_out" and lib.lost == ()
    assert lib.move("fxaa", 0) is True and lib.active_ids == ("fxaa", "pcf")
    assert lib.last_action.action == "move" and lib.last_action.cache == "miss"
    assert lib.move("fxaa", 0) is False
    # FXAA first: its pass still runs after the merged surface pass, and reads it
    assert [p.name for p in lib.current.passes] == ["scene_pass+scene_pass", "p_fx"]


def test_pass_counts_give_each_effect_alone_and_in_the_combination():
    lib = EffectLibrary(cache_size=5, cull=True)
    for k, e in _catalogue_like().items():
        lib.add(k, e)
    lib.activate("pcf"), lib.activate("fxaa")
    # the merged surface pass counts for both; FXAA's post pass for FXAA only
    assert lib.pass_counts() == {"pcf": (1, 1), "fxaa": (2, 2)}


def test_two_shadow_effects_at_one_priority_are_reported_lost_by_the_library():
    lib = EffectLibrary(cache_size=5, cull=True)
    for k, e in _catalogue_like().items():
        lib.add(k, e)
    lib.activate("pcf"), lib.activate("vsm")
    assert len(lib.lost) == 1
    assert lib.lost[0].startswith("effect PCF does not reach the screen: texture 'scene_color' of its pass "
                                  "'scene_pass' is replaced by pass 'scene_pass_2' of effect VSM")
    assert "9 functions: function 'shadow'" in lib.lost[0]
    lib.deactivate("vsm")
    assert lib.lost == ()
