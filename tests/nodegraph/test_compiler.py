"""The compile driver: the whole road from document to GLSL, and errors that name nodes and types."""

from __future__ import annotations

from pathlib import Path

import pytest

from codegen.errors import CodegenError, GraphCycleError, GraphFormatError, PinTypeError
from nodegraph.compiler import CompileResult, compile_document, compile_file
from nodegraph.document import Document, Link, Node

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def build(nodes: dict, links: list[tuple[str, str]]) -> Document:
    doc = Document("t")
    for nid, (typ, params) in nodes.items():
        doc.add_node(Node(nid, typ, params))
    for a, b in links:
        doc.add_link(Link.parse(a, b))
    return doc


POST_NODES = {
    "post": ("pass2d", {}),
    "out": ("output", {"code": "result = vec4(texcoord, 0.0, 1.0);"}),
    "result": ("texture", {}),
    "screen": ("screen", {}),
}
POST_LINKS = [("post.outputs", "out.pass"), ("out.target", "result.write"), ("result.read", "screen.image")]


def test_compile_file_gives_ir_sources_schedule_and_the_expanded_document():
    result = compile_file(EXAMPLES / "blur.json")
    assert isinstance(result, CompileResult)
    assert [s.name for s in result.sources] == ["surface", "blur_h", "blur_v"]
    assert [p.name for p in result.effect.passes] == result.schedule.passes
    assert "blur_h_fn" in result.document.nodes and result.document.nodes["blur"].type == "texture"
    assert result.target == "330"
    assert result.diagnostics == []


def test_the_target_defaults_to_the_document_setting():
    doc = build(POST_NODES, POST_LINKS)
    doc.settings["glsl"] = "410"
    result = compile_document(doc)
    assert result.target == "410"
    assert result.sources[0].fragment.text.startswith("#version 410 core")
    assert compile_document(doc, "300es").sources[0].vertex.text.startswith("#version 300 es")


def test_a_culled_pass_is_reported_as_a_warning_naming_it():
    doc = build({**POST_NODES, "idle": ("pass2d", {}), "io": ("output", {"code": "spare = vec4(0.0);"}),
                 "spare": ("texture", {})},
                [*POST_LINKS, ("idle.outputs", "io.pass"), ("io.target", "spare.write")])
    result = compile_document(doc)
    assert [s.name for s in result.sources] == ["post"]
    (warning,) = [d for d in result.diagnostics if d.node == "idle"]
    assert (warning.severity, warning.node, warning.node_type) == ("warning", "idle", "pass2d")
    assert warning.message == "pass 'idle' is culled: nothing shown or kept depends on it"


def test_a_wrongly_typed_link_is_refused_before_compiling():
    doc = build({**POST_NODES, "c": ("constant", {"type": "vec3", "value": [0, 0, 0]}),
                 "f": ("function", {"code": "vec4 f(vec2 uv) { return vec4(uv, 0.0, 1.0); }"})},
                [*POST_LINKS, ("c.value", "f.uv")])
    with pytest.raises(GraphFormatError) as info:
        compile_document(doc)
    (d,) = info.value.diagnostics
    assert "pin 'uv' of node 'f' expects vec2, got vec3 from 'c.value'" in d.message


def test_composition_errors_carry_the_node_type():
    doc = build({**POST_NODES, "f": ("function", {"code": "vec4 f(vec2 uv) { return vec4(uv, 0.0, 1.0); }"})},
                [*POST_LINKS, ("f.result", "out.value")])
    doc.nodes["out"].params = {}
    with pytest.raises(GraphFormatError) as info:
        compile_document(doc)
    (d,) = info.value.diagnostics
    assert (d.node, d.node_type, d.pin) == ("f", "function", "uv")
    assert d.format() == ("node 'f' (function): error: pin 'uv' of node 'f' (vec2 parameter of f()) "
                          "is not linked and has no default")


def test_a_depth_texture_as_colour_output_is_a_pin_type_error():
    doc = build(POST_NODES, POST_LINKS)
    doc.nodes["result"].params = {"kind": "depth", "format": "depth24"}
    with pytest.raises(PinTypeError) as info:
        compile_document(doc)
    assert info.value.diagnostics[0].node_type == "output"


def test_a_cycle_between_passes_is_reported_with_the_cycle():
    doc = build({
        "a": ("pass2d", {}), "ao": ("output", {"code": "ta = texture(tb, texcoord);"}), "ta": ("texture", {}),
        "b": ("pass2d", {}), "bo": ("output", {"code": "tb = texture(ta, texcoord);"}), "tb": ("texture", {}),
        "screen": ("screen", {}),
    }, [("a.outputs", "ao.pass"), ("ao.target", "ta.write"), ("tb.read", "a.textures"),
        ("b.outputs", "bo.pass"), ("bo.target", "tb.write"), ("ta.read", "b.textures"), ("ta.read", "screen.image")])
    with pytest.raises(GraphCycleError) as info:
        compile_document(doc)
    assert info.value.cycle == ["a", "ta", "b", "tb"]
    assert info.value.diagnostics[0].node_type == "pass2d"


def test_a_glsl_name_collision_is_a_codegen_error_naming_the_node():
    doc = build({**POST_NODES, "m": ("function", {"code": "vec4 normalize(vec4 v) { return v; }"})},
                [*POST_LINKS, ("m.result", "post.functions")])
    with pytest.raises(CodegenError) as info:
        compile_document(doc)
    assert any(d.node == "m" and d.node_type == "function" for d in info.value.diagnostics)


def test_compiling_does_not_change_the_document():
    doc = build({**POST_NODES, "soft": ("blur", {})}, [*POST_LINKS[:2], ("result.read", "soft.image"),
                                                        ("soft.read", "screen.image")])
    before = doc.snapshot()
    result = compile_document(doc)
    assert doc.snapshot() == before
    assert [s.name for s in result.sources] == ["post", "soft_h", "soft_v"]
