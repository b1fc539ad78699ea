"""Node types own their code: a value node type defined here alone compiles, through its hooks.

``pulse`` (``sin(time * frequency)``, the frequency a uniform it declares)
and ``double_it`` (twice the value linked into it) are registered only for
the tests of this file (``registered_types.registered``), and taken out of
the registry again after each.
"""

from __future__ import annotations

import pytest

from codegen.errors import CodegenError, GraphFormatError
from codegen.ir import UniformSpec
from nodegraph.builder import Graph
from nodegraph.checks import check_document
from nodegraph.compiler import compile_document
from nodegraph.document import Node
from nodes.compose import compose_output, graph_symbols
from nodes.glsl_types import float_literal
from nodes.hooks import glsl_name
from nodes.registry import NodeType, ParamSpec, PinSpec, missing_hooks
from registered_types import registered


class Pulse(NodeType):
    """A value that swings with time; its frequency is a uniform the editor can change."""

    type_name = "pulse"
    category = "values"
    role = "value"
    doc = "sin(time * frequency)"
    params = (ParamSpec("name", "str", None), ParamSpec("frequency", "float", 1.0, minimum=0.0))
    output_pins = (PinSpec("value", "float", multi=True),)

    @classmethod
    def value_expression(cls, node, pin, ctx):
        if pin != "value":
            return None
        ctx.use_uniform(node.id)
        return f"sin(time * {glsl_name(node)})", "float"

    @classmethod
    def glsl_symbols(cls, node):
        return (glsl_name(node),)

    @classmethod
    def lower(cls, node, ctx):
        return UniformSpec(name=glsl_name(node), type="float", value=(float(ctx.params(node.id)["frequency"]),),
                           origin=node.id)


class DoubleIt(NodeType):
    """Twice the float linked into ``x``."""

    type_name = "double_it"
    category = "values"
    role = "value"
    input_pins = (PinSpec("x", "float", optional=False),)
    output_pins = (PinSpec("value", "float", multi=True),)

    @classmethod
    def value_inputs(cls, node, pin, ctx):
        return ("x",)

    @classmethod
    def value_expression(cls, node, pin, ctx):
        return f"({float_literal(2.0)} * {ctx.input(node.id, 'x', 'float')})", "float"


class Undeclared(NodeType):
    """A value that needs a uniform in the pass but gives no IR for it: no lower() hook."""

    type_name = "undeclared"
    category = "values"
    role = "value"
    output_pins = (PinSpec("value", "float", multi=True),)

    @classmethod
    def value_expression(cls, node, pin, ctx):
        ctx.use_uniform(node.id)
        return node.id, "float"


class Unfinished(NodeType):
    """A value type whose author has not written its value_expression yet."""

    type_name = "unfinished"
    category = "values"
    role = "value"
    output_pins = (PinSpec("value", "float", multi=True),)


def _post(name: str) -> Graph:
    """A 2D pass whose output's value is linked by the test, shown on the screen."""
    g = Graph(name)
    g.node("post", "pass2d")
    g.node("out", "output")
    g.node("color", "texture")
    g.node("screen", "screen")
    g.link("post.outputs", "out.pass")
    g.link("out.target", "color.write")
    g.link("color.read", "screen.image")
    return g


def _pulsing() -> Graph:
    g = _post("Pulse")
    g.node("wave", "pulse", name="wave_hz", frequency=3.0)
    g.node("twice", "double_it")
    g.node("tint", "function", code="vec4 tint(float t) { return vec4(t, 0.0, 0.0, 1.0); }")
    g.link("wave.value", "twice.x")
    g.link("twice.value", "tint.t")
    g.link("tint.result", "out.value")
    return g


def test_a_value_node_type_defined_in_one_file_compiles_into_the_generated_glsl(glslang):
    from codegen.glslang import check_pass

    with registered(Pulse, DoubleIt):
        result = _pulsing().compile()
        (post,) = result.effect.passes
        assert post.outputs[0].code == "color = tint((2.0 * sin(time * wave_hz)));"
        assert [(u.name, u.value, u.origin) for u in post.uniforms] == [("wave_hz", (3.0,), "wave")]
        fragment = result.sources[0].fragment.text
        assert "uniform float wave_hz;" in fragment
        assert "    color = tint((2.0 * sin(time * wave_hz)));" in fragment
        assert [d for d in check_pass(result.sources[0], result.target) if d.severity == "error"] == []


def test_a_new_value_node_declares_its_symbols_through_its_hook():
    with registered(Pulse, DoubleIt):
        assert graph_symbols(_pulsing().document) == {"wave_hz", "color", "tint"}


def test_a_value_reached_twice_through_a_new_node_is_computed_once_under_a_free_name():
    with registered(Pulse, DoubleIt):
        g = _post("Twice")
        g.node("shade", "function", code="float shade(vec2 uv) { return uv.x; }", defaults={"uv": "texcoord"})
        g.node("twice", "double_it")
        g.node("wave", "pulse", name="out_shade")  # the first choice of the temporary's name
        g.node("sum3", "function", code="float sum3(float a, float b, float c) { return a + b + c; }")
        g.link("shade.result", "twice.x")
        g.link("twice.value", "sum3.a")
        g.link("shade.result", "sum3.b")
        g.link("wave.value", "sum3.c")
        g.link("sum3.result", "out.value")
        comp = compose_output(g.document, "out", "color", "vec4")
        assert comp.code == ("float out_shade_2 = shade(texcoord);\n"
                             "color = vec4(sum3((2.0 * out_shade_2), out_shade_2, sin(time * out_shade)));")
        assert (comp.functions, comp.uniforms) == (["shade", "sum3"], ["wave"])


UNFINISHED = ("node type 'unfinished' (role 'value') has no value_expression() hook (what GLSL its value pins "
              "stand for), so its nodes cannot be compiled")


def test_a_value_type_without_its_hook_is_refused_by_the_checks_naming_node_and_type():
    with registered(Pulse, DoubleIt, Unfinished):
        doc = _pulsing().document
        doc.add_node(Node("half", "unfinished", {}))
        (problem,) = check_document(doc)
        assert (problem.node, problem.node_type, problem.message) == ("half", "unfinished", UNFINISHED)
        with pytest.raises(GraphFormatError) as info:
            compile_document(doc)
        assert [d.format() for d in info.value.diagnostics] == [f"node 'half' (unfinished): error: {UNFINISHED}"]
        assert missing_hooks(Unfinished) == ("a value_expression() hook (what GLSL its value pins stand for)",)
        assert missing_hooks(Pulse) == missing_hooks(DoubleIt) == ()


def test_the_builder_refuses_a_node_of_a_type_without_its_hook_where_it_is_added():
    with registered(Unfinished):
        g = _post("Unfinished")
        with pytest.raises(GraphFormatError) as info:
            g.node("half", "unfinished")
        assert info.value.diagnostics[0].message == UNFINISHED
        assert "half" not in g.document.nodes


def test_a_value_whose_type_gives_no_ir_for_what_it_uses_is_refused_naming_node_and_type():
    with registered(Undeclared):
        g = _post("Undeclared")
        g.node("k", "undeclared")
        g.node("tint", "function", code="vec4 tint(float t) { return vec4(t); }")
        g.link("k.value", "tint.t")
        g.link("tint.result", "out.value")
        with pytest.raises(CodegenError) as info:
            g.compile()
    assert [d.format() for d in info.value.diagnostics] == [
        "node 'k' (undeclared): error: node 'k' (undeclared) has no place in the pass IR: "
        "its type defines no lower() hook"]
