"""The effect stack behind the Effects panel, without a window: effect files compiled, switched on
and off through the effect library (its cache says hit or miss), kept in the stack's order, and a
broken file listed with its diagnostic."""

from __future__ import annotations

from pathlib import Path

import pytest

from codegen.diagnostics import Diagnostic, PassgraphError
from codegen.library import HIT, MISS, NONE, PARTIAL
from nodegraph.editor.effect_stack import EffectStack
from nodegraph.examples import example_path


@pytest.fixture()
def stack():
    s = EffectStack(cache_size=4)
    s.add_file(example_path("combine_lighting"))
    s.add_file(example_path("combine_shadow"))
    return s


def test_two_effects_are_combined_with_their_pass_counts_and_merge_log(stack):
    light, shadow = stack.entries
    assert (light.effect_id, light.passes, shadow.effect_id, shadow.passes) == (
        "combine_lighting", 1, "combine_shadow", 2)
    assert stack.library.active_ids == ("combine_lighting", "combine_shadow")
    assert [p.name for p in stack.current.passes] == ["shadow_pass", "lit+surface"]
    assert (stack.combined_passes, stack.summed_passes) == (2, 3)
    assert stack.merge_log() == ["merged 'lit' (Spot lighting) + 'surface' (Spot shadow mapping)"]
    assert stack.last_change.cache == MISS
    assert stack.describe_change()[0].startswith("activate combine_shadow: cache miss, 2 on, 2 passes, 1 merged")
    assert stack.base_dir == Path(example_path("combine_lighting")).parent


def test_switching_off_and_on_again_is_a_cache_hit_and_keeps_the_stack_order(stack):
    off = stack.set_enabled("combine_shadow", False)
    assert off.cache == NONE and [p.name for p in stack.current.passes] == ["lit"]
    assert stack.set_enabled("combine_shadow", True).cache == HIT
    # the top one off and on: the library activates in the stack's order again, from the cache
    stack.set_enabled("combine_lighting", False)
    assert stack.library.active_ids == ("combine_shadow",)
    change = stack.set_enabled("combine_lighting", True)
    assert stack.library.active_ids == ("combine_lighting", "combine_shadow")
    assert change.cache == HIT and [a.effect_id for a in change.actions][-1] == "combine_shadow"
    assert stack.set_enabled("combine_lighting", True).actions == []     # already on: nothing


def test_moving_is_one_library_move_and_keeps_the_combinations_cached_in_the_old_order(stack):
    stack.add_file(example_path("fxaa"))
    assert [e.effect_id for e in stack.entries] == ["combine_lighting", "combine_shadow", "fxaa"]
    change = stack.move("fxaa", -1)
    assert [e.effect_id for e in stack.entries] == ["combine_lighting", "fxaa", "combine_shadow"]
    assert stack.library.active_ids == ("combine_lighting", "fxaa", "combine_shadow")
    # one move in the library; the same three effects in another order are combined anew
    assert [(a.action, a.effect_id, a.cache) for a in change.actions] == [("move", "fxaa", MISS)]
    assert stack.describe_change()[0].startswith("move fxaa: cache miss, 3 on")
    # the cache was kept: the pair cached before the move is a hit when fxaa goes off
    assert stack.set_enabled("fxaa", False).cache == HIT
    assert stack.move("combine_lighting", -1).actions == []   # already at the top
    # an entry that is off moves in the stack only
    assert stack.move("fxaa", 1).actions == [] and stack.entries[-1].effect_id == "fxaa"
    assert stack.library.active_ids == ("combine_lighting", "combine_shadow")
    stack.remove("fxaa")
    assert stack.library.active_ids == ("combine_lighting", "combine_shadow") and "fxaa" not in stack.library


def test_a_refused_move_leaves_the_stack_and_the_library_in_the_old_order():
    def build(effect):
        if effect.name.startswith("FXAA+"):
            raise PassgraphError([Diagnostic("refused in this order")])
        return effect.name

    from codegen.library import EffectLibrary

    s = EffectStack(EffectLibrary(build=build))
    s.add_file(example_path("combine_lighting"))
    s.add_file(example_path("fxaa"))
    change = s.move("fxaa", -1)
    assert "refused in this order" in change.error
    assert [e.effect_id for e in s.entries] == ["combine_lighting", "fxaa"]
    assert s.library.active_ids == ("combine_lighting", "fxaa")


def test_a_lost_effect_is_named_with_its_pass_and_the_pass_that_overwrote_it():
    s = EffectStack()
    s.add_file(example_path("cook_torrance"))
    s.add_file(example_path("oren_nayar"))
    v = s.view()
    assert len(v.lost) == 1 and v.lost == s.library.lost
    assert v.lost[0].startswith("effect Cook-Torrance does not reach the screen: texture 'scene_color' of its "
                                "pass 'scene_pass' is replaced by pass 'scene_pass_2' of effect Oren-Nayar")
    # culled (nothing shown depends on it), so the lost effect has no pass in the combination
    assert v.culled == ("scene_pass",) and v.combined_passes == 1
    assert [(e.effect_id, e.passes, e.in_combination) for e in v.entries] == [
        ("cook_torrance", 1, 0), ("oren_nayar", 1, 1)]
    s.set_enabled("oren_nayar", False)
    assert s.view().lost == () and s.view().entries[0].in_combination == 1


def test_pass_counts_in_the_combination_count_a_merged_pass_for_both_effects(stack):
    v = stack.view()
    assert [(e.passes, e.in_combination) for e in v.entries] == [(1, 1), (2, 2)]
    assert v.lost == () and v.culled == ()
    assert {k: c for k, c in stack.library.pass_counts().items()} == {
        "combine_lighting": (1, 1), "combine_shadow": (2, 2)}


def test_a_broken_file_is_listed_with_its_diagnostic_and_the_rest_keeps_working(stack, tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{"nodes": [', encoding="utf-8")
    entry = stack.add_file(bad)
    assert entry.effect is None and not entry.enabled and entry.passes == 0
    assert entry.error.startswith("error: malformed JSON at line 1") and entry.label == "broken.json"
    missing = stack.add_file(tmp_path / "missing.json")
    assert missing.error
    assert stack.set_enabled("broken", True).actions == []
    assert stack.library.active_ids == ("combine_lighting", "combine_shadow")
    assert stack.set_enabled("combine_shadow", False).cache == NONE



def test_a_refused_combination_leaves_the_effect_off_with_the_message():
    def build(effect):
        if "+" in effect.name:
            raise PassgraphError([Diagnostic("these two cannot combine: rule X")])
        return effect.name

    from codegen.library import EffectLibrary

    s = EffectStack(EffectLibrary(build=build))
    s.add_file(example_path("combine_lighting"))
    s.add_file(example_path("combine_shadow"))
    assert not s.entry("combine_shadow").enabled
    assert "rule X" in s.last_change.error and s.library.active_ids == ("combine_lighting",)
    assert s.describe_change()[-1].startswith("refused: ")


def test_shadow_mapping_and_fxaa_show_each_pass_count_and_the_combined_one():
    s = EffectStack()
    s.add_file(example_path("shadow_mapping"))
    s.add_file(example_path("fxaa"))
    counts = {e.effect_id: e.passes for e in s.entries}
    assert counts == {"shadow_mapping": len(s.library.effect("shadow_mapping").passes),
                      "fxaa": len(s.library.effect("fxaa").passes)}
    assert s.summed_passes == sum(counts.values())
    assert 0 < s.combined_passes <= s.summed_passes
    assert s.combined_passes == len(s.current.passes)
    assert len(s.merge_log()) == len(s.library.last_log) > 0


def test_the_host_without_opengl_combines_and_reports_a_view():
    from nodegraph.editor.stack_host import StackHost

    host = StackHost(None)
    view = host.run([("add_file", (str(example_path("combine_lighting")),)),
                     ("add_file", (str(example_path("combine_shadow")),)),
                     ("set_enabled", ("no_such_effect", False))], serial=3)
    assert view.serial == 3 and view.compiled is None and host.drawn is None
    assert view.active_ids == ("combine_lighting", "combine_shadow") and view.combined_passes == 2
    assert view.entries[1].label == "combine_shadow.json (Spot shadow mapping)"
    with pytest.raises(ValueError, match="unknown effect stack command 'delete_everything'"):
        host.run([("delete_everything", ())], serial=4)


def test_the_preview_worker_runs_stack_commands_on_its_thread_and_hands_back_a_view():
    import time

    from nodegraph.editor.preview import PreviewWorker

    w = PreviewWorker(size=(8, 6), render=False)
    try:
        w.stack_command("add_file", str(example_path("combine_lighting")))
        last = w.stack_command("add_file", str(example_path("combine_shadow")))
        views = []
        end = time.monotonic() + 20
        while time.monotonic() < end and not (views and views[-1].serial == last):
            view = w.stack_view()
            if view is not None:
                views.append(view)
            time.sleep(0.01)
        assert views and views[-1].serial == last == 2
        assert views[-1].active_ids == ("combine_lighting", "combine_shadow") and views[-1].compiled is None
        assert w.stack_view() is None          # taken
        w.stack_command("no_such_command")
        end = time.monotonic() + 20
        while (view := w.stack_view()) is None and time.monotonic() < end:
            time.sleep(0.01)
        assert view.render_error == "unknown effect stack command 'no_such_command'"
        assert view.active_ids == ("combine_lighting", "combine_shadow")
    finally:
        w.stop()
