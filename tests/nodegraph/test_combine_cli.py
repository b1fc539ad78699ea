"""``passgraph combine``: the merge log, the combined shaders and plan.json, the image, and bad input.

The combination examples (examples/combine_*.json) are the inputs: spot
lighting whose shadow() returns 1.0 at priority 0, shadow mapping whose
shadow() has priority 5, and lamp glow.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nodegraph import cli

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
LIGHTING = EXAMPLES / "combine_lighting.json"
SHADOW = EXAMPLES / "combine_shadow.json"
GLOW = EXAMPLES / "combine_glow.json"

LOG_TWO = [
    "merged 'lit' (Spot lighting) + 'surface' (Spot shadow mapping)",
    "priority: function 'shadow' of 'Spot shadow mapping' (priority 5) replaces the one of 'Spot lighting' "
    "(priority 0)",
]
LOG_THREE = [
    LOG_TWO[0],
    "merged 'lit+surface' (Spot lighting+Spot shadow mapping) + 'glow_mask' (Lamp glow)",
    LOG_TWO[1],
    "priority: output 'color_buffer' of 'Spot lighting' (priority 1) replaces output 'color_buffer' of "
    "'Lamp glow' (priority -1), both of semantic 'surface'",
]


def _run(capsys, *argv):
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return status, out, err


def test_combine_prints_the_merge_log_the_priorities_and_the_passes(capsys):
    status, out, err = _run(capsys, "combine", LIGHTING, SHADOW)
    assert (status, err) == (0, "")
    assert out.splitlines() == LOG_TWO + [
        f"{LIGHTING} + {SHADOW}: 2 effects, 3 passes combined into 2: shadow_pass, lit+surface"]


def test_three_effects_log_every_merge_in_order(capsys):
    status, out, _ = _run(capsys, "combine", LIGHTING, SHADOW, GLOW)
    assert status == 0
    lines = out.splitlines()
    assert lines[:4] == LOG_THREE
    assert lines[4] == (f"{LIGHTING} + {SHADOW} + {GLOW}: 3 effects, 8 passes combined into 6: shadow_pass, "
                        f"lit+surface+glow_mask, glow_small_pass, glow_blur_h, glow_blur_v, glow_add")


def test_a_priority_line_names_the_effect_whose_output_won(capsys):
    # the glow's stand-in colour (priority -1) gives way to the shadow effect's; the glow's own
    # glow_add writes the same texture at priority 0 but took no part in the merge
    status, out, _ = _run(capsys, "combine", GLOW, SHADOW)
    assert status == 0
    assert out.splitlines()[:2] == [
        "merged 'glow_mask' (Lamp glow) + 'surface' (Spot shadow mapping)",
        "priority: output 'color_buffer' of 'Spot shadow mapping' (priority 0) replaces output 'color_buffer' of "
        "'Lamp glow' (priority -1), both of semantic 'surface'"]


def test_passes_kept_apart_are_logged_with_the_failed_condition(capsys):
    status, out, err = _run(capsys, "combine", LIGHTING, EXAMPLES / "shadow_mapping.json")
    # two complete surface passes that did not merge: the later one replaces the lighting's image
    assert status == 1
    assert "error: effect 'Spot lighting' does not reach the screen" in err
    assert out.splitlines()[0] == (
        "kept apart 'lit' (Spot lighting) and 'surface' (Shadow mapping): 9 functions: function 'shadow' is in "
        "the fragment shader of both pass 'lit' of effect 'Spot lighting' and pass 'surface' of effect "
        "'Shadow mapping' with the same priority 0")


def test_output_folder_gets_the_shaders_and_plan_as_compile_writes_them(tmp_path, capsys):
    out_dir = tmp_path / "combined"
    status, out, _ = _run(capsys, "combine", LIGHTING, SHADOW, GLOW, "-o", out_dir)
    assert status == 0
    assert out.splitlines()[-1] == f"wrote 14 files to {out_dir}"     # 12 shaders, plan.json, scene_scene.bin
    plan = json.loads((out_dir / "plan.json").read_text())
    assert plan["format"] == 2 and sorted(plan["scenes"]) == ["scene"]
    assert plan["order"] == ["shadow_pass", "lit+surface+glow_mask", "glow_small_pass", "glow_blur_h",
                             "glow_blur_v", "glow_add"]
    assert plan["graph"] == "Spot lighting+Spot shadow mapping+Lamp glow"
    assert plan["screen"] == "color_buffer" and plan["glsl"] == "330"
    assert plan["combined_from"] == [str(LIGHTING), str(SHADOW), str(GLOW)]
    assert [(e["first"], e["second"], e["merged"]) for e in plan["merge_log"]] == [
        ("lit", "surface", True), ("lit+surface", "glow_mask", True)]
    merged = plan["passes"][1]
    assert [o["name"] for o in merged["outputs"]] == ["color_buffer", "glow_buffer"]
    assert [i["name"] for i in merged["inputs"]] == ["shadow_map"]
    assert {f["name"]: f["priority"] for f in merged["functions"]} == {"shadow": 5, "shading": 0}
    for name in plan["order"]:
        assert (out_dir / f"{name}.vert").read_text().startswith("#version 330 core")
    frag = (out_dir / "lit+surface+glow_mask.frag").read_text()
    assert "texture(shadow_map, lposition.xy + vec2(x, y) * texel)" in frag   # the priority-5 shadow()
    assert "return 1.0;" not in frag                                          # not the lighting's
    # the same files compile writes: the shadow pass is byte for byte the one of the shadow effect alone
    # apart from the effect named in its header comment
    single = tmp_path / "single"
    assert _run(capsys, "compile", SHADOW, "-o", single)[0] == 0
    strip = lambda text: [line for line in text.splitlines() if "of effect" not in line]  # noqa: E731
    assert strip((out_dir / "shadow_pass.vert").read_text()) == strip((single / "shadow_pass.vert").read_text())


def test_plan_merge_log_holds_the_priority_decisions(tmp_path, capsys):
    assert _run(capsys, "combine", LIGHTING, SHADOW, "-o", tmp_path)[0] == 0
    (entry,) = json.loads((tmp_path / "plan.json").read_text())["merge_log"]
    assert entry["replaced"] == [{
        "kind": "function", "key": "shadow",
        "winner": "shadow", "winner_effect": "Spot shadow mapping", "winner_priority": 5,
        "loser": "shadow", "loser_effect": "Spot lighting", "loser_priority": 0,
    }]


def test_glsl_option_sets_the_target_of_the_combination(tmp_path, capsys):
    status, _, _ = _run(capsys, "combine", LIGHTING, SHADOW, "-o", tmp_path, "--glsl", "300es")
    assert status == 0
    assert json.loads((tmp_path / "plan.json").read_text())["glsl"] == "300es"
    assert (tmp_path / "lit+surface.frag").read_text().startswith("#version 300 es")


def test_graphs_of_different_glsl_targets_need_the_glsl_option(tmp_path, capsys):
    data = json.loads(SHADOW.read_text())
    data["settings"]["glsl"] = "410"
    other = tmp_path / "shadow410.json"
    other.write_text(json.dumps(data))
    # beside it, so that both scenes find their models in the same folder and stay one scene
    lighting = tmp_path / LIGHTING.name
    lighting.write_text(LIGHTING.read_text())
    status, out, err = _run(capsys, "combine", lighting, other)
    assert (status, out) == (1, "")
    assert err == (f"{other}: error: its settings.glsl is 410 but {lighting}'s is 330; choose the target of "
                   f"the combination with --glsl\n")
    assert _run(capsys, "combine", lighting, other, "--glsl", "410")[0] == 0


def test_a_missing_file_is_named_and_nothing_is_printed(tmp_path, capsys):
    missing = tmp_path / "none.json"
    status, out, err = _run(capsys, "combine", LIGHTING, missing)
    assert (status, out) == (1, "")
    assert err == f"{missing}: error: No such file or directory\n"


@pytest.mark.parametrize("text, message", [
    ('{"passgraph": 7, "nodes": {}, "links": []}',
     "error: graph format 7 is newer than this passgraph understands (1); upgrade passgraph"),
    ("[1, 2", "error: malformed JSON at line 1, column 6"),
])
def test_a_file_that_is_no_graph_of_this_format_stops_the_command(tmp_path, capsys, text, message):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    status, out, err = _run(capsys, "combine", LIGHTING, bad)
    assert (status, out) == (1, "")
    assert err.startswith(f"{bad}: ") and message in err


def test_an_output_folder_that_is_a_file_is_an_error_naming_it(tmp_path, capsys):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    status, out, err = _run(capsys, "combine", LIGHTING, SHADOW, "-o", blocker)
    assert status == 1
    assert out.splitlines()[:2] == LOG_TWO      # the log comes first
    assert err.startswith(f"{blocker}: error: ")


def test_render_option_passes_the_combination_to_the_renderer(tmp_path, capsys, monkeypatch):
    import renderer

    calls = []

    def render_png(effect, path, size, frames, time, profile, base_dir, sources):
        calls.append((effect, Path(path), tuple(size), base_dir))
        # the combination's own sources, generated once by the command: the renderer generates nothing
        assert [s.name for s in sources] == [p.name for p in effect.passes]
        assert {s.target for s in sources} == {effect.glsl}
        Path(path).write_bytes(b"\x89PNG stand-in")
        return {"passes": [], "path": str(path)}

    monkeypatch.setattr(renderer, "render_png", render_png, raising=False)
    png = tmp_path / "sub" / "combined.png"
    status, out, _ = _run(capsys, "combine", LIGHTING, SHADOW, "--render", png, "--size", "64x48")
    assert status == 0 and out.endswith(f"wrote {png}\n")
    ((effect, path, size, base_dir),) = calls
    assert [p.name for p in effect.passes] == ["shadow_pass", "lit+surface"]
    assert (path, size, base_dir) == (png, (64, 48), EXAMPLES)
    assert png.is_file()


def test_render_errors_are_diagnostics_of_the_combination(capsys, monkeypatch, tmp_path):
    import renderer
    from renderer.errors import RenderError

    def failing(*args, **kwargs):
        raise RenderError("cannot create a headless EGL context")

    monkeypatch.setattr(renderer, "render_png", failing, raising=False)
    status, _, err = _run(capsys, "combine", LIGHTING, SHADOW, "--render", tmp_path / "x.png")
    assert status == 1
    assert err == f"{LIGHTING} + {SHADOW}: error: cannot create a headless EGL context\n"


@pytest.mark.gl
def test_render_writes_the_same_image_as_shadow_mapping_alone(tmp_path):
    from PIL import Image

    combined, single = tmp_path / "combined.png", tmp_path / "single.png"
    # In their own processes, as a user runs them: the renderer makes its own headless context.
    for argv in (["combine", str(LIGHTING), str(SHADOW), "--render", str(combined), "--size", "120x90"],
                 ["render", str(SHADOW), "-o", str(single), "--size", "120x90"]):
        proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", *argv], capture_output=True, text=True,
                              cwd=ROOT, timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert "Traceback" not in proc.stderr
    assert proc.stdout == f"wrote {single}\n"
    with Image.open(combined) as a, Image.open(single) as b:
        assert a.size == b.size == (120, 90)
        pa, pb = np.asarray(a.convert("RGB"), np.int16), np.asarray(b.convert("RGB"), np.int16)
    assert len(np.unique(pa.reshape(-1, 3), axis=0)) > 50     # a lit scene, not a cleared target
    diff = np.abs(pa - pb)
    assert diff.mean() < 0.25 and diff.max() <= 8


PCF, FXAA = EXAMPLES / "shadow_pcf.json", EXAMPLES / "fxaa.json"
COOK, OREN = EXAMPLES / "cook_torrance.json", EXAMPLES / "oren_nayar.json"


def test_two_lighting_models_are_refused_naming_both_and_the_condition(capsys):
    status, out, err = _run(capsys, "combine", COOK, OREN)
    assert status == 1
    line = next(x for x in err.splitlines() if "does not reach the screen" in x)
    assert line.startswith(f"{COOK} + {OREN}: error: effect Cook-Torrance does not reach the screen: texture "
                           "'scene_color' of its pass 'scene_pass' is replaced by pass 'scene_pass_2' of effect "
                           "Oren-Nayar before anything reads it; the two passes could not merge: 9 functions:")
    assert err.splitlines()[-1] == (f"{COOK} + {OREN}: the combination would lose an effect; "
                                    "--allow-partial keeps going")
    assert "combined into" not in out


def test_allow_partial_keeps_going_with_a_warning(capsys):
    status, out, err = _run(capsys, "combine", COOK, OREN, "--allow-partial")
    assert status == 0
    assert "warning: effect Cook-Torrance does not reach the screen" in err
    assert "culled 'scene_pass': nothing shown depends on it" in out
    assert out.splitlines()[-1] == f"{COOK} + {OREN}: 2 effects, 2 passes combined into 1: scene_pass_2"


def test_a_post_effects_stand_in_is_merged_or_culled_and_the_log_says_so(capsys):
    status, out, _ = _run(capsys, "combine", EXAMPLES / "toon.json", FXAA)
    assert status == 0
    assert "culled 'scene_pass': nothing shown depends on it" in out.splitlines()
    assert out.splitlines()[-1].endswith("2 effects, 4 passes combined into 3: toon_pass, outline_pass, fxaa_pass")


def test_render_with_several_graphs_combines_them_like_combine_render(tmp_path):
    from PIL import Image

    on_the_fly, combined = tmp_path / "render.png", tmp_path / "combine.png"
    for argv in (["render", str(PCF), str(FXAA), "-o", str(on_the_fly), "--size", "120x90"],
                 ["combine", str(PCF), str(FXAA), "--render", str(combined), "--size", "120x90"]):
        proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", *argv], capture_output=True, text=True,
                              cwd=ROOT, timeout=300)
        assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == f"wrote {combined}"
    with Image.open(on_the_fly) as a, Image.open(combined) as b:
        assert np.array_equal(np.asarray(a), np.asarray(b))


def test_render_with_several_graphs_refuses_a_lost_effect(capsys, tmp_path):
    status, _, err = _run(capsys, "render", COOK, OREN, "-o", tmp_path / "x.png")
    assert status == 1 and not (tmp_path / "x.png").exists()
    assert "error: effect Cook-Torrance does not reach the screen" in err


def test_a_partial_combination_written_out_keeps_its_diagnostics_in_the_plan(tmp_path, capsys):
    status, _, _ = _run(capsys, "combine", COOK, OREN, "--allow-partial", "-o", tmp_path)
    assert status == 0
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert plan["order"] == ["scene_pass_2"] and "scene_pass" in plan["culled"]
    assert len(plan["lost"]) == 1 and plan["lost"][0].startswith("effect Cook-Torrance does not reach the screen")
