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


# ---- names the compiler makes up never collide -----------------------------------------------------


def _uniform_lines(text: str) -> list[str]:
    return [line.split("//")[0].strip() for line in text.splitlines() if line.startswith("uniform ")]


def _valued(extra_nodes: dict, extra_links: list[tuple[str, str]]) -> Document:
    """The 2D pass of POST_NODES with its output's value linked instead of code."""
    return build({**POST_NODES, "out": ("output", {}), **extra_nodes}, [*POST_LINKS, *extra_links])


def _checked(result) -> None:
    from codegen.glslang import check_pass

    for source in result.sources:
        problems = [d for d in check_pass(source, result.target) if d.severity == "error"]
        assert problems == [], problems


def test_a_camera_called_camera_linked_by_position_gets_a_uniform_apart_from_the_built_in(glslang):
    # The built-in camera_position is used too (a default expression), so both must be declared.
    doc = _valued({"camera": ("camera", {"position": [1, 2, 3]}),
                   "f": ("function", {"code": "vec3 f(vec3 eye, vec3 here) { return eye - here; }",
                                      "defaults": {"here": "camera_position"}})},
                  [("camera.camera", "post.camera"), ("camera.position", "f.eye"), ("f.result", "out.value")])
    result = compile_document(doc)
    (u,) = result.effect.passes[0].uniforms
    assert (u.name, u.source.node, u.source.pin) == ("camera_position_2", "camera", "position")
    frag = result.sources[0].fragment.text
    assert _uniform_lines(frag) == ["uniform vec3 camera_position;", "uniform vec3 camera_position_2;"]
    assert "result = vec4(f(camera_position_2, camera_position), 1.0);" in frag
    assert [d for d in result.diagnostics if d.severity == "error"] == []
    _checked(result)


def test_implicit_uniforms_of_two_pins_with_one_first_choice_stay_two_uniforms(glslang):
    # cam.view_projection and cam_view.projection both suggest cam_view_projection
    doc = _valued({"cam": ("camera", {"position": [0, 0, 5]}), "cam_view": ("camera", {"position": [5, 0, 0]}),
                   "f": ("function", {"code": "vec4 f(mat4 a, mat4 b) { return a * b * vec4(0.0, 0.0, 0.0, 1.0); }"})},
                  [("cam.view_projection", "f.a"), ("cam_view.projection", "f.b"), ("f.result", "out.value")])
    result = compile_document(doc)
    sources = {u.name: (u.source.node, u.source.pin) for u in result.effect.passes[0].uniforms}
    assert sources == {"cam_view_projection": ("cam", "view_projection"),
                       "cam_view_projection_2": ("cam_view", "projection")}
    assert "result = f(cam_view_projection, cam_view_projection_2);" in result.sources[0].fragment.text
    _checked(result)


def test_light_pins_get_names_apart_from_user_uniforms_and_glsl_reserved_forms(glslang):
    doc = _valued({"sun": ("light", {"kind": "directional", "direction": [0, -1, 0]}),
                   "gl": ("light", {"position": [1, 1, 1]}), "lamp_": ("light", {"position": [2, 2, 2]}),
                   "mine": ("uniform", {"type": "vec3", "name": "sun_direction", "value": [1, 0, 0]}),
                   "f": ("function", {"code": "vec4 f(vec3 a, vec3 b, vec3 c, vec3 d) "
                                              "{ return vec4(a + b + c + d, 1.0); }"})},
                  [("sun.direction", "f.a"), ("mine.value", "f.b"), ("gl.position", "f.c"),
                   ("lamp_.position", "f.d"), ("f.result", "out.value")])
    result = compile_document(doc)
    sources = {u.name: (u.source.node, u.source.pin) if u.source else u.origin
               for u in result.effect.passes[0].uniforms}
    assert sources == {"sun_direction_2": ("sun", "direction"), "sun_direction": "mine",
                       "u_gl_position": ("gl", "position"), "lamp_position": ("lamp_", "position")}
    assert ("result = f(sun_direction_2, sun_direction, u_gl_position, lamp_position);"
            in result.sources[0].fragment.text)
    _checked(result)


def test_a_temporary_named_like_the_output_texture_does_not_hide_it(glslang):
    # output 'out' with function 'g' used twice suggests the temporary out_g, the texture's name
    doc = _valued({"result": ("texture", {"name": "out_g"}),
                   "g": ("function", {"code": "vec4 g() { return vec4(0.25); }"}),
                   "f": ("function", {"code": "vec4 f(vec4 a, vec4 b) { return a + b; }"})},
                  [("g.result", "f.a"), ("g.result", "f.b"), ("f.result", "out.value")])
    result = compile_document(doc)
    code = result.effect.passes[0].outputs[0].code
    assert code == "vec4 out_g_2 = g();\nout_g = f(out_g_2, out_g_2);"
    _checked(result)


def test_after_expanding_macros_only_what_the_expansion_touched_is_checked_again(monkeypatch):
    import nodegraph.compiler as compiler

    asked = []
    real = compiler.check_document
    monkeypatch.setattr(compiler, "check_document",
                        lambda doc, only=None: asked.append(None if only is None else set(only)) or real(doc, only))
    doc = build({**POST_NODES, "soft": ("blur", {})}, [*POST_LINKS[:2], ("result.read", "soft.image"),
                                                        ("soft.read", "screen.image")])
    result = compile_document(doc)
    made = set(result.document.nodes) - set(doc.nodes)
    assert result.document.nodes["soft"].type == "texture"  # the macro's id lives on as its result
    assert asked[0] is None                                   # the user's document, whole
    # the inner nodes, the new 'soft', and 'result', whose link now leads into the first inner pass
    assert made and asked[1] == made | {"soft", "result"}
    assert len(asked) == 2


def test_the_compiler_validates_each_pass_once(monkeypatch):
    import codegen.validate as validate

    calls = []
    real = validate.validate_pass
    monkeypatch.setattr(validate, "validate_pass", lambda p: calls.append(p.name) or real(p))
    result = compile_file(EXAMPLES / "blur.json")
    assert calls == [s.name for s in result.sources] == ["surface", "blur_h", "blur_v"]


def test_an_implicit_uniform_is_declared_even_when_a_node_id_equals_its_name(glslang):
    # uniform node 'cam_position' is named 'tint'; the implicit uniform of cam.position is 'cam_position'
    doc = _valued({"cam": ("camera", {}),
                   "cam_position": ("uniform", {"name": "tint", "type": "vec3", "value": [1, 0, 0]}),
                   "f": ("function", {"code": "vec4 f(vec3 a, vec3 b) { return vec4(a + b, 1.0); }"})},
                  [("cam.position", "f.a"), ("cam_position.value", "f.b"), ("f.result", "out.value")])
    result = compile_document(doc)
    assert [(u.name, u.origin) for u in result.effect.passes[0].uniforms] == [("tint", "cam_position"),
                                                                              ("cam_position", "cam")]
    assert _uniform_lines(result.sources[0].fragment.text) == ["uniform vec3 tint;", "uniform vec3 cam_position;"]
    _checked(result)


# ---- which node of the document a node belongs to -------------------------------------------------


def test_the_result_says_which_document_node_each_node_belongs_to():
    result = compile_file(EXAMPLES / "blur.json")
    inner = {"blur", "blur_h", "blur_h_fn", "blur_h_out", "blur_tmp", "blur_v", "blur_v_fn", "blur_v_out"}
    assert result.origins == dict.fromkeys(inner, "blur")
    assert [result.document_node(n) for n in ("blur_v_fn", "blur", "surface", "nowhere")] == [
        "blur", "blur", "surface", None]
    # every IR element's origin is answered, the inner passes' by their macro
    assert {p.name: result.document_node(p.origin) for p in result.effect.passes} == {
        "surface": "surface", "blur_h": "blur", "blur_v": "blur"}


def test_warnings_on_inner_nodes_are_owned_by_their_macro():
    doc = build({**POST_NODES, "soft": ("blur", {})}, [*POST_LINKS, ("result.read", "soft.image")])
    result = compile_document(doc)
    culled = [(d.node, d.owner) for d in result.diagnostics if "is culled" in d.message]
    assert culled == [("soft_h", "soft"), ("soft_v", "soft")]


def test_errors_on_inner_nodes_name_them_and_are_owned_by_their_macro():
    # 'z_post' reads the blur of what it writes itself; the cycle is printed from the first pass by id
    doc = build({"z_post": ("pass2d", {}), "out": ("output", {"code": "result = texture(soft, texcoord);"}),
                 "result": ("texture", {}), "screen": ("screen", {}), "soft": ("blur", {})},
                [("z_post.outputs", "out.pass"), ("out.target", "result.write"), ("result.read", "screen.image"),
                 ("result.read", "soft.image"), ("soft.read", "z_post.textures")])
    with pytest.raises(GraphCycleError) as info:
        compile_document(doc)
    (problem,) = info.value.diagnostics
    assert problem.format() == ("node 'soft_h' (pass2d): error: cycle: soft_h -> soft_tmp -> soft_v -> soft -> z_post "
                                "-> result -> soft_h")
    assert problem.owner == "soft"
