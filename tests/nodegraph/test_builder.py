"""The Python builder: make a graph, add nodes, link, save, compile; mistakes raise where they are made."""

from __future__ import annotations

import json

import pytest

from codegen.errors import GraphFormatError, PinTypeError
from nodegraph.builder import Graph
from nodegraph.fileformat import load

SHADE = "vec4 shade(vec2 uv, vec3 tint) { return vec4(uv * tint.xy, tint.z, 1.0); }"


def _gradient() -> Graph:
    g = Graph("Gradient", "a 2D pass on the screen", size=(320, 200))
    post = g.node("post", "pass2d")
    shade = g.node("shade", "function", code=SHADE, defaults={"uv": "texcoord"})
    tint = g.node("tint", "constant", type="vec3", value=(1.0, 0.5, 0.25))
    out = g.node("out", "output")
    final = g.node("final", "texture", format="rgba8")
    g.node("screen", "screen")
    g.link(post["outputs"], out["pass"])
    g.link(tint["value"], shade["tint"])
    g.link(shade["result"], "out.value")
    g.link(out["target"], final["write"])
    g.link("final.read", "screen.image")
    return g


def test_the_builder_makes_a_document_with_only_the_given_params():
    g = _gradient()
    doc = g.document
    assert list(doc.nodes) == ["post", "shade", "tint", "out", "final", "screen"]
    assert doc.nodes["tint"].params == {"type": "vec3", "value": [1.0, 0.5, 0.25]}  # tuples become lists
    assert doc.nodes["post"].params == {}
    assert doc.settings["size"] == [320, 200]
    assert [str(k) for k in doc.links][0] == "post.outputs -> out.pass"


def test_save_then_load_gives_the_same_document(tmp_path):
    g = _gradient()
    path = g.save(tmp_path / "gradient.json")
    assert path == (tmp_path / "gradient.json").resolve() == g.document.path
    assert load(path) == g.document
    assert Graph.load(path).dumps() == path.read_text(encoding="utf-8")


def test_nodes_without_a_position_are_laid_out_in_columns_along_the_links():
    g = _gradient()
    g.node("note", "constant", pos=(5, 7))
    nodes = json.loads(g.dumps())["nodes"]
    assert nodes["note"]["pos"] == [5, 7]
    x = {nid: n["pos"][0] for nid, n in nodes.items()}
    assert x["post"] < x["out"] < x["final"] < x["screen"]
    assert x["tint"] < x["shade"] < x["out"]
    assert len({tuple(n["pos"]) for n in nodes.values()}) == len(nodes)  # no two nodes on one spot


def test_compile_gives_glsl_for_each_pass():
    result = _gradient().compile()
    assert [s.name for s in result.sources] == ["post"]
    frag = result.sources[0].fragment.text
    assert frag.startswith("#version 330 core\n")
    assert "vec4 shade(vec2 uv, vec3 tint)" in frag
    assert _gradient().compile("450").sources[0].vertex.text.startswith("#version 450 core\n")


def test_schedule_and_check_of_the_built_graph():
    g = _gradient()
    assert g.check() == []
    assert g.schedule().passes == ["post"]


def test_unknown_types_and_parameters_raise_at_once_and_add_nothing():
    g = _gradient()
    with pytest.raises(GraphFormatError, match=r"node 'p' \(pas2d\): error: unknown node type 'pas2d'; did you mean pass2d"):
        g.node("p", "pas2d")
    with pytest.raises(GraphFormatError, match="unknown parameter 'colour'"):
        g.node("t", "texture", colour="red")
    with pytest.raises(GraphFormatError, match="parameter 'samples' expects a whole number from 0 to 16, got 40"):
        g.node("p", "pass2d", samples=40)
    with pytest.raises(GraphFormatError, match="duplicate node id 'post'"):
        g.node("post", "pass2d")
    assert not {"p", "t"} & set(g.document.nodes)


def test_bad_links_raise_pin_type_or_format_errors():
    g = _gradient()
    g.node("uv2", "constant", type="vec2", value=[0, 0])
    with pytest.raises(PinTypeError, match="pin 'tint' of node 'shade' expects vec3, got vec2 from 'uv2.value'"):
        g.document.remove_link(g.document.links[1])
        g.link("uv2.value", "shade.tint")
    with pytest.raises(GraphFormatError, match="has no input pin 'texture'"):
        g.link("final.read", "post.texture")
    with pytest.raises(GraphFormatError, match="takes one link and already has one from 'shade.result'"):
        g.link("tint.value", "out.value")
    with pytest.raises(GraphFormatError, match="is not of the form 'node.pin'"):
        g.link("final", "post.textures")


def test_set_changes_checked_parameters_and_none_returns_to_the_default():
    g = _gradient()
    g.set("final", format="rgba16f", size={"scale": 0.5})
    assert g.document.nodes["final"].params == {"format": "rgba16f", "size": {"scale": 0.5}}
    g.set("final", format=None)
    assert g.document.nodes["final"].params == {"size": {"scale": 0.5}}
    with pytest.raises(GraphFormatError, match="parameter 'format' expects one of"):
        g.set("final", format="rgb9")
    assert g.document.nodes["final"].params == {"size": {"scale": 0.5}}


def test_node_refs_give_pin_references_and_remove_drops_links():
    g = _gradient()
    ref = g.node("extra", "texture")
    assert (ref["read"], ref.pin("write"), str(ref), ref.type) == ("extra.read", "extra.write", "extra", "texture")
    g.link("out.target", ref["write"])
    g.remove(ref)
    assert "extra" not in g.document.nodes and all("extra" not in str(k) for k in g.document.links)


def test_an_unknown_glsl_target_is_refused():
    with pytest.raises(GraphFormatError, match="GLSL target must be one of 330, 410, 420, 450, 300es, vulkan"):
        Graph("x", glsl="460")


def test_the_module_example_runs():
    import doctest

    import nodegraph.builder

    result = doctest.testmod(nodegraph.builder)
    assert (result.failed, result.attempted) == (0, 13)


def test_the_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    code = readme.split("## Python API", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert load(tmp_path / "gradient.json").nodes["tint"].params == {"type": "vec3", "value": [1.0, 0.5, 0.25]}
    assert "vec4 shade(vec2 uv, vec3 tint)" in capsys.readouterr().out
