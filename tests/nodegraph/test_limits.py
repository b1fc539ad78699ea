"""The limits of a graph: node count, code length, viewport and texture sizes, the memory budget; each refused
by the compile (and so by validate) with a message giving the limit, before the work it bounds."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from codegen.errors import GraphFormatError
from codegen.ir import Effect, OutputSpec, Pass, Size, TextureSpec
from nodegraph import fileformat, limits
from nodegraph.compiler import compile_document
from nodegraph.document import Document, Node
from nodegraph.fileformat import dumps, load, loads

ROOT = Path(__file__).resolve().parents[2]
SHADOW = ROOT / "examples" / "shadow_mapping.json"


def _shadow(**settings) -> Document:
    doc = load(SHADOW)
    doc.settings.update(settings)
    return doc


def _refusal(doc: Document) -> list[tuple[str | None, str]]:
    with pytest.raises(GraphFormatError) as info:
        compile_document(doc)
    return [(d.node, d.message) for d in info.value.diagnostics]


def test_the_limits_have_their_documented_values():
    assert (limits.MAX_NODES, limits.MAX_CODE_CHARS, limits.MAX_TEXTURE_SIZE, limits.DEFAULT_MEMORY_BUDGET_MB) == (
        200_000, 1_048_576, 16384, 2048)
    text = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    limits_section = text.split("## Limits", 1)[1].split("\n## ", 1)[0]
    for stated in ("200 000", "1 048 576", "16384", "2048"):
        assert stated in limits_section


# ---- node count and code length -------------------------------------------------

def test_a_graph_over_the_node_limit_is_refused_with_the_limit_before_any_other_check():
    doc = Document("many")
    for i in range(limits.MAX_NODES + 1):
        # an unknown type: had the graph checks run, each node would have its own error
        doc.nodes[f"n{i}"] = Node(f"n{i}", "no_such_type")
    assert _refusal(doc) == [(None, "the graph has 200001 nodes; a graph may have at most 200000")]


def test_code_over_the_length_limit_is_refused_naming_node_and_parameter():
    body = "float f() { return 1.0; }"
    fill = "// a comment line\n" * (limits.MAX_CODE_CHARS // 18 + 1)
    doc = Document("long")
    doc.nodes["f"] = Node("f", "function", {"code": fill + body})
    doc.nodes["o"] = Node("o", "output", {"code": fill})
    doc.nodes["ok"] = Node("ok", "function", {"code": fill[: limits.MAX_CODE_CHARS - len(body)] + body})
    found = [(d.node, d.node_type, d.message) for d in limits.document_problems(doc)]
    length = len(fill + body)
    assert found == [
        ("f", "function", f"parameter 'code' holds {length} characters of GLSL; code is limited to 1048576 "
                          f"characters (1 MiB) per parameter"),
        ("o", "output", f"parameter 'code' holds {len(fill)} characters of GLSL; code is limited to 1048576 "
                        f"characters (1 MiB) per parameter"),
    ]


# ---- viewport and texture sizes ----------------------------------------------------

def test_a_viewport_over_the_largest_texture_side_is_refused():
    assert _refusal(_shadow(size=[100000, 100000])) == [
        (None, "settings 'size' is [100000, 100000]: the viewport is at most 16384 pixels a side")]


def test_a_texture_scaled_past_the_largest_side_is_refused_on_its_node():
    doc = _shadow(size=[16384, 1024], memory_budget_mb=1 << 20)
    doc.nodes["shadow_map"].params["size"] = {"scale": 2}
    assert _refusal(doc) == [
        ("shadow_map", "texture 'shadow_map' would be 32768x2048 pixels at viewport 16384x1024; a texture is at "
                       "most 16384 pixels a side")]


def test_the_largest_viewport_within_the_budget_compiles():
    result = compile_document(_shadow(size=[16384, 8192]))
    assert result.effect.size == (16384, 8192)


# ---- the memory budget ----------------------------------------------------------------

def test_render_targets_over_the_memory_budget_are_refused_naming_the_largest():
    assert _refusal(_shadow(size=[16384, 16384])) == [
        (None, "the render targets need 2052.0 MiB at viewport 16384x16384, more than the memory budget of 2048 MiB "
               "(largest: the depth buffer of pass 'surface' 1024.0 MiB, 'color_buffer' 1024.0 MiB, "
               "'shadow_map' 4.0 MiB); lower the sizes or raise settings 'memory_budget_mb'")]


def test_the_memory_budget_setting_raises_the_budget():
    result = compile_document(_shadow(size=[16384, 16384], memory_budget_mb=2100))
    assert result.effect.size == (16384, 16384)
    assert "more than the memory budget of 1 MiB" in _refusal(_shadow(memory_budget_mb=1, size=[8000, 8000]))[0][1]


def test_effect_problems_weigh_the_viewport_asked_for():
    color = TextureSpec("color", format="rgba32f", origin="color")
    effect = Effect("e", passes=(Pass("p", kind="2d", outputs=(OutputSpec(color, ""),)),), size=(64, 64))
    assert limits.effect_problems(effect) == []
    (too_big,) = limits.effect_problems(effect, (8192, 8192), {"memory_budget_mb": 512})
    assert too_big.message.startswith("the render targets need 1024.0 MiB at viewport 8192x8192, more than the "
                                      "memory budget of 512 MiB (largest: 'color' 1024.0 MiB)")
    fixed = TextureSpec("fixed", size=Size(20000, 4), origin="fixed_node")
    effect = Effect("e", passes=(Pass("p", kind="2d", outputs=(OutputSpec(fixed, ""),)),))
    assert [(d.node, d.message) for d in limits.effect_problems(effect)] == [
        ("fixed_node", "texture 'fixed' would be 20000x4 pixels at viewport 800x600; a texture is at most 16384 "
                       "pixels a side")]


# ---- settings.memory_budget_mb in the file format ------------------------------------------

def test_memory_budget_mb_loads_saves_and_is_left_out_when_unset():
    doc = loads('{"passgraph": 1, "settings": {"memory_budget_mb": 4096}}')
    assert doc.settings == {"size": [800, 600], "glsl": "330", "memory_budget_mb": 4096}
    assert json.loads(dumps(doc))["settings"]["memory_budget_mb"] == 4096
    assert "memory_budget_mb" not in json.loads(dumps(loads('{"passgraph": 1}')))["settings"]
    assert limits.memory_budget_mb(doc.settings) == 4096 and limits.memory_budget_mb({}) == 2048


@pytest.mark.parametrize("value", [0, -5, 1.5, "2048", True, None])
def test_a_bad_memory_budget_is_refused_by_the_loader_and_the_schema(value):
    jsonschema = pytest.importorskip("jsonschema")
    text = json.dumps({"passgraph": 1, "settings": {"memory_budget_mb": value}})
    with pytest.raises(GraphFormatError) as info:
        loads(text)
    assert info.value.message == (f"settings 'memory_budget_mb' must be a whole number of MiB, at least 1, "
                                  f"got {json.dumps(value)}")
    assert list(jsonschema.Draft202012Validator(fileformat.schema()).iter_errors(json.loads(text))) != []


# ---- through the command line ---------------------------------------------------------------

def test_validate_refuses_the_viewport_of_100000_pixels_in_one_line(tmp_path):
    data = json.loads(SHADOW.read_text(encoding="utf-8"))
    data["settings"]["size"] = [100000, 100000]
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "nodegraph.cli", "validate", "--no-glslang", str(path)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 1
    assert proc.stderr.splitlines() == [
        f"{path}: error: settings 'size' is [100000, 100000]: the viewport is at most 16384 pixels a side"]
