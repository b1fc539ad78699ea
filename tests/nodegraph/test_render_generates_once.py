"""Rendering generates each pass's GLSL once: the renderer draws the sources the command hands it.

``passgraph render``, ``passgraph combine --render`` and a graph whose
target OpenGL cannot compile (``vulkan``, drawn from GLSL 450) are run in a
process of their own, as a user runs them, with the generator's one entry
point for a pass (``codegen.glsl._generate``) counting its calls: every pass
is generated once, for the target that is drawn.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gl

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SHADOW = EXAMPLES / "shadow_mapping.json"

_COUNTING = """
import json, sys
import codegen.glsl as glsl
from nodegraph import cli

made = []
generate = glsl._generate

def counting(p, target, effect_name):
    made.append([p.name, target.name])
    return generate(p, target, effect_name)

glsl._generate = counting
status = cli.main(json.loads(sys.argv[1]))
print(json.dumps({"status": status, "made": made}))
"""


def generations(*argv) -> Counter:
    """Run ``passgraph ARGV`` counting generations: (pass name, target) -> how many times it was generated."""
    proc = subprocess.run([sys.executable, "-c", _COUNTING, json.dumps([str(a) for a in argv])],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["status"] == 0, proc.stderr
    return Counter((name, target) for name, target in result["made"])


def _image(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def test_render_generates_every_pass_once(tmp_path):
    made = generations("render", SHADOW, "--size", "64x48", "-o", tmp_path / "shadow.png")
    assert made == Counter({("shadow_pass", "330"): 1, ("surface", "330"): 1})
    assert (tmp_path / "shadow.png").is_file()


def test_a_vulkan_graph_is_generated_once_for_the_target_drawn_and_looks_the_same(tmp_path):
    graph = json.loads(SHADOW.read_text())
    graph["settings"]["glsl"] = "vulkan"
    vulkan = tmp_path / "shadow_vulkan.json"
    vulkan.write_text(json.dumps(graph))
    made = generations("render", vulkan, "--size", "64x48", "-o", tmp_path / "vulkan.png")
    # drawn from GLSL 450 (the vulkan record's drawn_as), generated once and never for vulkan
    assert made == Counter({("shadow_pass", "450"): 1, ("surface", "450"): 1})
    generations("render", SHADOW, "--size", "64x48", "-o", tmp_path / "opengl.png")
    np.testing.assert_array_equal(_image(tmp_path / "vulkan.png"), _image(tmp_path / "opengl.png"))


def test_combine_render_generates_the_combination_once_and_shares_it_with_the_files_written(tmp_path):
    lighting, shadow = EXAMPLES / "combine_lighting.json", EXAMPLES / "combine_shadow.json"
    made = generations("combine", lighting, shadow, "-o", tmp_path / "out", "--render", tmp_path / "c.png",
                       "--size", "64x48")
    # each graph's own compile, then the two passes of the combination once, for the files and the image
    inputs = generations("compile", lighting) + generations("compile", shadow)
    assert made - inputs == Counter({("shadow_pass", "330"): 1, ("lit+surface", "330"): 1})
    assert sum(made.values()) == sum(inputs.values()) + 2
    assert (tmp_path / "c.png").is_file() and (tmp_path / "out" / "plan.json").is_file()


def test_combine_render_for_vulkan_writes_vulkan_and_draws_450_each_generated_once(tmp_path):
    lighting, shadow = EXAMPLES / "combine_lighting.json", EXAMPLES / "combine_shadow.json"
    made = generations("combine", lighting, shadow, "--glsl", "vulkan", "-o", tmp_path / "out",
                       "--render", tmp_path / "c.png", "--size", "64x48")
    inputs = generations("compile", lighting, "--glsl", "vulkan") + generations("compile", shadow, "--glsl", "vulkan")
    # the files hold the Vulkan GLSL, the image is drawn from GLSL 450: each generated once
    assert made - inputs == Counter({("shadow_pass", "vulkan"): 1, ("lit+surface", "vulkan"): 1,
                                     ("shadow_pass", "450"): 1, ("lit+surface", "450"): 1})
    assert sum(made.values()) == sum(inputs.values()) + 4
