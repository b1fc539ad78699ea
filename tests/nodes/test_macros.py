"""The macro mechanism and the blur macro: expansion into primitives, on a copy of the document."""

from __future__ import annotations

import pytest

from codegen.errors import GraphFormatError
from nodegraph.document import Document, Link, Node
from nodegraph.expand import expand_macros
from nodes.macros import Blur, gaussian_weights
from nodes.registry import get_type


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
