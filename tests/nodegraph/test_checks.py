"""Document checks against the node registry: types, parameters, pins, link types, link counts."""

from __future__ import annotations

from pathlib import Path

import pytest

from nodegraph.checks import check_document, check_link, check_params, link_error
from nodegraph.document import Document, Link, Node
from nodegraph.fileformat import load, loads
from nodes.errors import GraphFormatError, PinTypeError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.json"))

LIB = "vec4 lib(vec2 uv) { return vec4(uv, 0.0, 1.0); }"
SHADE = "vec4 shade(vec2 uv, sampler2D src, vec3 tint) { return texture(src, uv) * vec4(tint, 1.0); }"


def _post() -> Document:
    """A valid little graph: a texture filtered by a 2D pass onto the screen."""
    doc = Document("post")
    for nid, type_, params in [
        ("src", "image", {"path": "a.png"}),
        ("blur", "pass2d", {}),
        ("shade", "function", {"code": SHADE}),
        ("tint", "constant", {"type": "vec3", "value": [1, 0.5, 0.25]}),
        ("out", "output", {}),
        ("final", "texture", {}),
        ("screen", "screen", {}),
    ]:
        doc.add_node(Node(nid, type_, params))
    for a, b in [("src.read", "blur.textures"), ("src.read", "shade.src"), ("tint.value", "shade.tint"),
                 ("blur.outputs", "out.pass"), ("shade.result", "out.value"), ("out.target", "final.write"),
                 ("final.read", "screen.image")]:
        doc.add_link(Link.parse(a, b))
    return doc


def _messages(doc):
    return [(d.node, d.message) for d in check_document(doc)]


def test_a_good_graph_has_no_problems():
    assert check_document(_post()) == []


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_examples_have_no_problems(path):
    assert [d.format() for d in check_document(load(path)) if d.severity == "error"] == []


# ---- node types and parameters ------------------------------------------

def test_unknown_node_type_lists_close_matches():
    doc = _post()
    doc.add_node(Node("p", "pas3d"))
    (d,) = check_document(doc)
    assert (d.node, d.node_type, d.message) == ("p", "pas3d", "unknown node type 'pas3d'; did you mean pass3d, pass2d?")


def test_unknown_node_type_without_close_match_lists_known_types():
    (d,) = check_params(Node("p", "zzzzzz"))
    assert d.message.startswith("unknown node type 'zzzzzz' (known types: ")
    assert "pass3d" in d.message and "texture" in d.message


def test_unknown_parameter_names_it_and_lists_the_known_ones():
    (d,) = check_params(Node("blur", "pass2d", {"sematics": "post"}))
    assert d.node == "blur" and d.node_type == "pass2d"
    assert d.message == ("unknown parameter 'sematics'; did you mean 'semantics'? "
                         "(parameters of pass2d: semantics, scissor, samples, lights, space, clear, mergeable)")
    assert d.format("g.json").startswith("g.json: node 'blur' (pass2d): error: unknown parameter 'sematics'")


def test_parameters_of_the_wrong_kind_range_or_enum():
    found = [d.message for d in check_params(Node("p", "pass3d", {
        "samples": 99, "lights": "two", "cull": "frnt", "depth_test": 1, "attributes": "normal"}))]
    assert found == [
        "parameter 'samples' expects a whole number from 0 to 16, got 99",
        "parameter 'lights' expects a whole number from 0 to 256, got \"two\"",
        "parameter 'cull' expects one of \"none\", \"back\", \"front\", \"both\", got \"frnt\"; did you mean \"front\"?",
        "parameter 'depth_test' expects true or false, got 1",
        "parameter 'attributes' expects a list, got \"normal\"",
    ]


def test_type_specific_checks_run_once_the_kinds_are_right():
    (d,) = check_params(Node("cam", "camera", {"near": 10, "far": 1}))
    assert d.message == "near and far must satisfy 0 < near < far, got near 10 and far 1"


# ---- links ----------------------------------------------------------------

def test_link_to_a_missing_pin_lists_the_pins_there_are():
    doc = _post()
    doc.links.append(Link.parse("src.read", "blur.texture"))
    (d,) = check_document(doc)
    assert (d.node, d.node_type, d.pin) == ("blur", "pass2d", "texture")
    assert d.message == ("node 'blur' (pass2d) has no input pin 'texture'; "
                         "its input pins are: scene, camera, textures, uniforms, functions, after")


def test_link_from_a_missing_output_pin():
    doc = _post()
    doc.links.append(Link.parse("src.pixels", "blur.textures"))
    (d,) = check_document(doc)
    assert d.message == "node 'src' (image) has no output pin 'pixels'; its output pins are: read"


def test_link_from_an_input_pin_or_into_an_output_pin():
    doc = _post()
    doc.links.append(Link.parse("blur.textures", "screen.image"))
    doc.links.append(Link.parse("src.read", "final.read"))
    assert _messages(doc) == [
        ("blur", "link blur.textures -> screen.image starts at 'blur.textures', an input pin: a link goes from "
                 "an output pin to an input pin (output pins of 'blur' (pass2d): outputs, done)"),
        ("final", "link src.read -> final.read ends at 'final.read', an output pin: a link goes into an input pin "
                  "(input pins of 'final' (texture): write)"),
    ]


def test_link_between_pins_of_types_that_do_not_fit_names_both_pins_and_types():
    doc = _post()
    doc.add_node(Node("c2", "constant", {"type": "vec2", "value": [0, 0]}))
    doc.links.remove(Link.parse("tint.value", "shade.tint"))
    doc.links.append(Link.parse("c2.value", "shade.tint"))
    (d,) = check_document(doc)
    assert (d.node, d.pin) == ("shade", "tint")
    assert d.message == "pin 'tint' of node 'shade' expects vec3, got vec2 from 'c2.value'"


@pytest.mark.parametrize("type_, value", [("float", 1.0), ("vec3", [1, 1, 1])])
def test_implicit_conversions_float_to_vec_and_vec3_to_vec4(type_, value):
    doc = _post()
    doc.add_node(Node("c", "constant", {"type": type_, "value": value}))
    doc.add_node(Node("f4", "function", {"code": "vec4 f4(vec4 v) { return v; }"}))
    assert check_link(doc, Link.parse("c.value", "f4.v")) is None


def test_vec4_does_not_narrow_to_vec3():
    doc = _post()
    doc.add_node(Node("c", "constant", {"type": "vec4", "value": [1, 1, 1, 1]}))
    d = check_link(doc, Link.parse("c.value", "shade.tint"))
    assert d.message == "pin 'tint' of node 'shade' expects vec3, got vec4 from 'c.value'"


def test_pass_uniforms_and_functions_pins_take_nodes_of_that_type_only():
    doc = _post()
    doc.add_node(Node("u", "uniform", {"type": "float"}))
    doc.add_node(Node("lib", "function", {"code": LIB}))
    assert check_link(doc, Link.parse("u.value", "blur.uniforms")) is None
    assert check_link(doc, Link.parse("lib.result", "blur.functions")) is None
    d = check_link(doc, Link.parse("tint.value", "blur.uniforms"))
    assert d.message == "pin 'uniforms' of node 'blur' expects a uniform node, got a vec3 pin of a constant node " \
                        "from 'tint.value'"


def test_a_texture_feeds_a_sampler2D_parameter_but_not_a_vector():
    doc = _post()
    assert check_link(doc, Link.parse("final.read", "blur.textures")) is None  # texture into a textures pin
    d = check_link(doc, Link.parse("src.read", "shade.uv"))
    assert d.message == "pin 'uv' of node 'shade' expects vec2, got texture from 'src.read'"


def test_more_than_one_link_into_a_single_pin():
    doc = _post()
    doc.add_node(Node("tint2", "constant", {"type": "vec3", "value": [0, 0, 0]}))
    doc.links.append(Link.parse("tint2.value", "shade.tint"))
    (d,) = check_document(doc)
    assert (d.node, d.pin) == ("shade", "tint")
    assert d.message == "pin 'tint' takes one link, but has 2: from 'tint.value', 'tint2.value'"


def test_required_pins_left_unlinked():
    doc = _post()
    doc.add_node(Node("p3", "pass3d"))
    doc.add_node(Node("o3", "output"))
    assert _messages(doc) == [
        ("p3", "required input pin 'scene' (scene) is not linked"),
        ("p3", "required input pin 'camera' (camera) is not linked"),
        ("o3", "required input pin 'pass' (output) is not linked"),
    ]


def test_check_link_refuses_a_second_link_into_a_single_pin_with_the_reason():
    doc = _post()
    doc.add_node(Node("tint2", "constant", {"type": "vec3", "value": [0, 0, 0]}))
    d = check_link(doc, Link.parse("tint2.value", "shade.tint"))
    assert d.message == "pin 'tint' of node 'shade' takes one link and already has one from 'tint.value'"
    assert (d.node, d.node_type, d.pin) == ("shade", "function", "tint")


def test_check_link_judges_a_replacement_as_if_the_ignored_link_were_gone():
    doc = _post()
    doc.add_node(Node("tint2", "constant", {"type": "vec3", "value": [0, 0, 0]}))
    old = Link.parse("tint.value", "shade.tint")
    assert check_link(doc, Link.parse("tint2.value", "shade.tint"), ignore=[old]) is None
    assert old in doc.links  # judged without touching the document
    assert check_link(doc, old, ignore=[old]) is None  # re-adding the very link it replaces
    assert check_link(doc, old).message == "link tint.value -> shade.tint is already there"


def test_check_link_refuses_duplicates_self_links_and_missing_nodes():
    doc = _post()
    assert check_link(doc, Link.parse("src.read", "blur.textures")).message == \
        "link src.read -> blur.textures is already there"
    assert check_link(doc, Link.parse("blur.done", "blur.after")).message == \
        "link blur.done -> blur.after joins node 'blur' to itself"
    assert check_link(doc, Link.parse("nope.read", "blur.textures")).message == \
        "link nope.read -> blur.textures names missing node 'nope'"


def test_check_link_accepts_a_good_link():
    doc = _post()
    doc.add_node(Node("first", "pass2d"))
    assert check_link(doc, Link.parse("first.done", "blur.after")) is None


def test_link_error_gives_pin_type_errors_for_types_and_format_errors_otherwise():
    doc = _post()
    doc.add_node(Node("c2", "constant", {"type": "vec2", "value": [0, 0]}))
    doc.links.remove(Link.parse("tint.value", "shade.tint"))
    typed = link_error(doc, Link.parse("c2.value", "shade.tint"))
    assert isinstance(typed, PinTypeError)
    assert typed.diagnostics[0].pin == "tint"
    other = link_error(doc, Link.parse("c2.value", "shade.nothing"))
    assert type(other) is GraphFormatError
    assert link_error(doc, Link.parse("tint.value", "shade.tint")) is None


def test_diagnostics_point_at_node_type_and_pin_in_document_order():
    doc = _post()
    doc.add_node(Node("bad", "output", {"blend": "yes"}))
    doc.links.append(Link.parse("blur.outputs", "bad.pass"))
    doc.links.append(Link.parse("src.read", "bad.value"))
    found = check_document(doc)
    assert [(d.node, d.node_type, d.pin) for d in found] == [("bad", "output", None), ("bad", "output", "value")]
    assert found[0].message == "parameter 'blend' expects an object, got \"yes\""
    assert found[1].message == "pin 'value' of node 'bad' expects a GLSL value, got texture from 'src.read'"


def test_check_link_refuses_a_node_of_unknown_type():
    doc = _post()
    doc.add_node(Node("mystery", "pas2d"))
    d = check_link(doc, Link.parse("mystery.done", "blur.after"))
    assert (d.node, d.message) == ("mystery", "unknown node type 'pas2d'; did you mean pass2d, pass3d?")


@pytest.mark.parametrize("node_type, key, value, expected", [
    ("function", "code", ["vec4 f() { return vec4(1.0); }"], 'parameter \'code\' expects a string of GLSL, got ["vec4 f() { return vec4(1.0); }"]'),
    ("uniform", "type", ["vec3"], 'parameter \'type\' expects a string, got ["vec3"]'),
    ("constant", "type", {"t": 1}, 'parameter \'type\' expects a string, got {"t": 1}'),
])
def test_a_parameter_of_the_wrong_json_shape_is_reported_not_raised(node_type, key, value, expected):
    # the pins of these types are read from the parameter, so a list or object there must not break the checks
    doc = _post()
    doc.add_node(Node("odd", node_type, {key: value}))
    found = [d for d in check_document(doc) if d.node == "odd"]
    assert [d.message for d in found] == [expected]


def test_checking_some_nodes_gives_exactly_the_problems_about_them_and_their_links():
    doc = _post()
    doc.nodes["shade"].params["stage"] = "geometry"            # a bad parameter of 'shade'
    doc.nodes["tint"].params["value"] = [1, 2]                 # and one of 'tint'
    doc.add_node(Node("grey", "constant", {"type": "vec4", "value": [0.5, 0.5, 0.5, 1]}))
    doc.add_link(Link.parse("grey.value", "shade.uv"))         # vec4 into vec2: reported on 'shade'
    doc.add_node(Node("other", "pass2d", {}))
    doc.add_link(Link.parse("other.outputs", "out.pass"))      # a second link into out.pass
    whole = check_document(doc)
    assert [(d.node, d.pin) for d in whole] == [("shade", None), ("tint", None), ("shade", "uv"), ("out", "pass")]

    about_grey = check_document(doc, only={"grey"})
    assert [(d.node, d.pin) for d in about_grey] == [("shade", "uv")]   # its link, reported on the other end
    about_out = check_document(doc, only=["out"])
    assert [(d.node, d.pin) for d in about_out] == [("out", "pass")]
    about_tint_and_shade = check_document(doc, only={"tint", "shade"})
    assert about_tint_and_shade == [d for d in whole if d.node in ("tint", "shade")]
    assert check_document(doc, only=set(doc.nodes)) == whole


# ---- numbers no float can hold, and paths no file can have -------------------
# A document built in code (past the edits, which refuse these) still gets
# diagnostics, never an OverflowError or a ValueError.

HUGE = 10**400


def test_scene_light_and_camera_numbers_too_large_for_a_float_are_diagnosed():
    doc = Document("t")
    doc.nodes["s"] = Node("s", "scene", {"models": [{"source": "builtin:cube", "translate": [HUGE, 0, 0], "scale": HUGE}]})
    doc.nodes["l"] = Node("l", "light", {"exponent": HUGE})
    doc.nodes["c"] = Node("c", "camera", {"near": HUGE})
    found: dict[str, list[str]] = {}
    for d in check_document(doc):
        found.setdefault(d.node, []).append(d.message)
    translate, scale = found["s"]
    assert translate.startswith("models[0].translate must be [x, y, z], got [1000")
    assert scale.startswith("models[0].scale must be a number or [x, y, z], got 1000")
    assert found["l"] == ["parameter 'exponent' expects a number >= 0.0, got a 401-digit number, which is larger "
                          "than any number a graph can hold (about 1.8e308)"]
    assert found["c"][0].startswith("parameter 'near' expects a number >= 0.0, got a 401-digit number")


def test_a_path_holding_a_nul_character_raises_nothing_in_the_checks():
    # the path checks of the lowering diagnose it, once (tests/nodegraph/test_graph_paths.py)
    doc = Document("t")
    doc.add_node(Node("img", "image", {"path": "tex\0.png"}))
    doc.add_node(Node("s", "scene", {"models": [{"source": "model\0.obj"}]}))
    assert [d.message for d in check_document(doc) if d.node in ("img", "s") and "NUL" in d.message] == []


def test_a_diagnostic_quoting_a_line_break_or_a_surrogate_still_prints_on_one_line():
    # found by fuzzing: a node type's message quoted a model key holding a newline
    doc = loads('{"passgraph": 1, "nodes": {"scene": {"type": "scene", '
                     '"params": {"models": [{"source": "builtin:cube", "line\\nbreak\\u2028": 1}]}}}}')
    (diag,) = [d for d in check_document(doc) if d.node == "scene"]
    assert diag.format("g.json") == ("g.json: node 'scene' (scene): error: models[0] has unknown key "
                                     "'line\\nbreak\\u2028' (expected source, translate, rotate_deg, scale, "
                                     "name, tags, uniforms, material, cull, flip_normals)")
