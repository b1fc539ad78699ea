"""The macro mechanism and the blur macro: expansion into primitives, on a copy of the document."""

from __future__ import annotations

import pytest

from nodegraph.document import Document, Link, Node
from nodegraph.expand import expand_document, expand_macros
from nodes.errors import GraphFormatError
from nodes.macros import Blur, Expansion, MacroType, gaussian_weights
from nodes.registry import ParamSpec, PinSpec, get_type
from registered_types import registered


def test_gaussian_weights_sum_to_one_and_fall_off():
    w = gaussian_weights(4, 2.0)
    assert abs(w[0] + 2 * sum(w[1:]) - 1.0) < 1e-12
    assert all(a > b for a, b in zip(w[:-1], w[1:], strict=True))


def test_blur_both_expands_into_two_passes_and_an_intermediate_texture():
    nodes, links, input_map, output_map = Blur.expand("glow", Blur.resolved_params({"radius": 2}))
    assert {n: spec["type"] for n, spec in nodes.items()} == {
        "glow_h": "pass2d", "glow_h_fn": "function", "glow_h_out": "output", "glow_tmp": "texture",
        "glow_v": "pass2d", "glow_v_fn": "function", "glow_v_out": "output", "glow": "texture",
    }
    assert ("glow_tmp.read", "glow_v_fn.src") in links
    assert ("glow_h_out.target", "glow_tmp.write") in links
    assert input_map == {"image": ["glow_h_fn.src"]}
    assert output_map == {"read": "glow.read"}
    code = nodes["glow_h_fn"]["params"]["code"]
    assert code.startswith("vec4 glow_blur_h(sampler2D src, vec2 uv)")
    assert "tex_offset_hor" in code and code.count("texture(src") == 5
    assert "tex_offset_vert" in nodes["glow_v_fn"]["params"]["code"]


def test_blur_one_direction_makes_one_pass_writing_the_result():
    nodes, links, input_map, _ = Blur.expand("b", Blur.resolved_params({"direction": "vertical", "format": "r16f"}))
    assert sorted(nodes) == ["b", "b_v", "b_v_fn", "b_v_out"]
    assert input_map == {"image": ["b_v_fn.src"]}
    assert nodes["b_v_fn"]["params"]["code"].startswith("float b_blur_v(sampler2D src, vec2 uv)")
    assert nodes["b"]["params"]["format"] == "r16f"


def test_blur_iterations_expand_into_one_repeat_node_keeping_the_id():
    exp = Blur.expand("soft", Blur.resolved_params({"radius": 2, "iterations": 3, "format": "rgba16f"}))
    assert list(exp.nodes) == ["soft"] and exp.links == []
    repeat = exp.nodes["soft"]
    assert repeat["type"] == "repeat" and repeat["params"]["iterations"] == 6
    assert (repeat["params"]["format"], repeat["params"]["size"]) == ("rgba16f", "viewport")
    code = repeat["params"]["code"]
    assert code.startswith("vec4 soft_blur(sampler2D src, vec2 uv, int iteration)")
    assert "vec2 texel = (iteration % 2 == 0) ? tex_offset_hor : tex_offset_vert;" in code
    # the taps and weights of one blur's passes
    one = Blur.expand("soft", Blur.resolved_params({"radius": 2}))
    assert code.split("vec2 texel")[1].split("\n", 1)[1] == \
        one.nodes["soft_h_fn"]["params"]["code"].split("vec2 texel")[1].split("\n", 1)[1]
    assert exp.input_map == {"image": ["soft.image"]} and exp.output_map == {"read": "soft.read"}
    doc = make_doc()
    doc.nodes["soft"].params["iterations"] = 3
    expanded = expand_document(doc)
    passes = [n.id for n in expanded.document.nodes.values() if n.type == "pass2d"]
    assert sorted(passes) == [f"soft_run{i}" for i in range(6)]
    assert expanded.document.nodes["soft"].type == "texture"      # the last run writes the blur's id
    assert set(expanded.origins.values()) == {"soft"}


def test_blur_iterations_in_one_direction_need_no_iteration_index():
    exp = Blur.expand("b", Blur.resolved_params({"direction": "horizontal", "iterations": 5, "format": "r8"}))
    assert exp.nodes["b"]["params"]["iterations"] == 5
    code = exp.nodes["b"]["params"]["code"]
    assert code.startswith("float b_blur(sampler2D src, vec2 uv)\n") and "vec2 texel = tex_offset_hor;" in code


def test_blur_check_refuses_a_depth_format():
    problems = Blur.check(Blur.resolved_params({"format": "depth32f"}))
    assert problems == ["format must be a colour format, got 'depth32f'"]


def make_doc() -> Document:
    doc = Document("blurred")
    for n in (Node("src", "texture"), Node("soft", "blur", {"radius": 3}), Node("screen", "screen")):
        doc.add_node(n)
    doc.add_link(Link.parse("src.read", "soft.image"))
    doc.add_link(Link.parse("soft.read", "screen.image"))
    return doc


def test_expand_macros_rewires_outer_links_and_leaves_the_original_alone():
    doc = make_doc()
    before = doc.snapshot()
    out = expand_macros(doc)
    assert doc.snapshot() == before
    assert out.nodes["soft"].type == "texture"
    assert all(get_type(n.type).role != "macro" for n in out.nodes.values())
    refs = {str(k) for k in out.links}
    assert "src.read -> soft_h_fn.src" in refs
    assert "soft.read -> screen.image" in refs
    assert "soft_tmp.read -> soft_v_fn.src" in refs


def test_chained_macros_expand_fully():
    doc = make_doc()
    doc.add_node(Node("softer", "blur", {"radius": 1}))
    doc.remove_link(Link.parse("soft.read", "screen.image"))
    doc.add_link(Link.parse("soft.read", "softer.image"))
    doc.add_link(Link.parse("softer.read", "screen.image"))
    out = expand_macros(doc)
    refs = {str(k) for k in out.links}
    assert "soft.read -> softer_h_fn.src" in refs
    assert "softer.read -> screen.image" in refs


def test_an_expansion_colliding_with_an_existing_id_is_an_error():
    doc = make_doc()
    doc.add_node(Node("soft_tmp", "texture"))
    with pytest.raises(GraphFormatError) as info:
        expand_macros(doc)
    assert "creates node 'soft_tmp', but the graph already has a node with that id" in str(info.value)
    assert info.value.diagnostics[0].node == "soft"
    assert info.value.diagnostics[0].node_type == "blur"


def test_expand_macros_runs_the_generic_param_checks_on_a_macro_node():
    # 'direction' is checked only by its ParamSpec's choices, never by Blur.check
    doc = make_doc()
    doc.set_param("soft", "direction", "diagonal")
    with pytest.raises(GraphFormatError) as info:
        expand_macros(doc)
    assert str(info.value) == ("node 'soft' (blur): parameter 'direction' expects one of "
                               '"both", "horizontal", "vertical", got "diagonal"')
    assert info.value.diagnostics[0].node == "soft"
    assert info.value.diagnostics[0].node_type == "blur"


# ---- which macro each node came from ------------------------------------------------------------


def test_expansion_records_the_macro_node_each_node_it_makes_stands_for():
    expanded = expand_document(make_doc())
    made = {"soft", "soft_h", "soft_h_fn", "soft_h_out", "soft_tmp", "soft_v", "soft_v_fn", "soft_v_out"}
    assert expanded.origins == dict.fromkeys(made, "soft")   # 'soft' lives on as the blurred texture
    assert set(expanded.document.nodes) == made | {"src", "screen"}
    assert expanded.document_ids == {"src", "soft", "screen"}
    assert [expanded.document_node(n) for n in ("soft_v_fn", "soft", "src", "nowhere", None)] == [
        "soft", "soft", "src", None, None]


class Wrapped(MacroType):
    """A macro whose inner ids share nothing with its own: one blur macro called 'inner'."""

    type_name = "wrapped_blur"
    category = "effects"
    params = (ParamSpec("radius", "int", 2, doc="no limits here: the inner blur checks its own"),)
    input_pins = (PinSpec("image", "texture", optional=False),)
    output_pins = (PinSpec("read", "texture", multi=True),)

    @classmethod
    def expand(cls, node_id, params):
        exp = Expansion()
        exp.nodes["inner"] = {"type": "blur", "params": {"radius": params["radius"]}}
        exp.input_map["image"] = ["inner.image"]
        exp.output_map["read"] = "inner.read"
        return exp


def _wrapped_doc(radius: int) -> Document:
    doc = Document("wrapped")
    for n in (Node("src", "texture"), Node("soft", "wrapped_blur", {"radius": radius}), Node("screen", "screen")):
        doc.add_node(n)
    doc.add_link(Link.parse("src.read", "soft.image"))
    doc.add_link(Link.parse("soft.read", "screen.image"))
    return doc


def test_nodes_of_a_macro_made_by_a_macro_belong_to_the_outer_one_whatever_their_ids():
    with registered(Wrapped):
        expanded = expand_document(_wrapped_doc(2))
    assert "soft" not in expanded.document.nodes
    assert expanded.origins == dict.fromkeys(
        ("inner", "inner_h", "inner_h_fn", "inner_h_out", "inner_tmp", "inner_v", "inner_v_fn", "inner_v_out"), "soft")
    assert expanded.document_node("inner_v_fn") == "soft"


def test_a_problem_of_a_macro_made_by_a_macro_names_it_and_is_owned_by_the_outer_one():
    with registered(Wrapped), pytest.raises(GraphFormatError) as info:
        expand_macros(_wrapped_doc(40))
    (problem,) = info.value.diagnostics
    assert str(info.value) == "node 'inner' (blur): parameter 'radius' expects a whole number from 1 to 32, got 40"
    assert (problem.node, problem.node_type, problem.owner) == ("inner", "blur", "soft")
