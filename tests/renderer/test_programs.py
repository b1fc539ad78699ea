"""Program cache and compile log: cache hits on unchanged source, errors mapped to the node and its line."""

from __future__ import annotations

import dataclasses

import pytest

from codegen.diagnostics import ShaderCompileError
from codegen.glsl import generate_pass
from codegen.ir import FunctionSpec, OutputSpec, Pass, RenderState, TextureSpec, VaryingSpec
from codegen.linemap import LineOrigin, PassSource, ShaderSource
from renderer.programs import ProgramCache, source_key

pytestmark = pytest.mark.gl

OUT = TextureSpec("result", format="rgba8")

GOOD_FN = """\
vec4 tint()
{
    return vec4(0.25, 0.5, 0.75, 1.0);
}"""

BAD_FN = """\
vec4 tint()
{
    float k = 2.0;
    return vec4(undeclared_thing * k);
}"""


def _pass(code=GOOD_FN, name="tint_pass", varyings=()):
    return Pass(name, kind="2d", state=RenderState(cull="none", depth_test=False, depth_write=False),
                outputs=(OutputSpec(OUT, "result = tint();", origin="out"),),
                functions=(FunctionSpec("tint", code, "vec4", origin="tint_fn"),),
                varyings=varyings, origin=name)


def test_unchanged_source_is_a_cache_hit(ctx):
    cache = ProgramCache(ctx)
    lines = []
    try:
        a, key_a = cache.get(generate_pass(_pass()), lines.append)
        b, key_b = cache.get(generate_pass(_pass()), lines.append)
        assert a is b and key_a == key_b
        assert (cache.hits, cache.misses) == (1, 1)
        assert lines == [
            "pass 'tint_pass': compiling vertex shader ... OK",
            "pass 'tint_pass': compiling fragment shader ... OK",
            "pass 'tint_pass': linking program ... OK",
            "pass 'tint_pass': compiling vertex shader ... cached",
            "pass 'tint_pass': compiling fragment shader ... cached",
            "pass 'tint_pass': linking program ... cached",
        ]
        changed = generate_pass(_pass(GOOD_FN.replace("0.25", "0.5")))
        c, key_c = cache.get(changed)
        assert c is not a and key_c != key_a and cache.misses == 2
        cache.retain({key_c})
        assert list(cache.programs) == [key_c]
    finally:
        cache.release()


def test_source_key_depends_on_both_stages():
    assert source_key("a", "b") != source_key("b", "a")
    assert source_key("a", "b") == source_key("a", "b")


def test_fragment_error_names_node_and_line_of_its_code(ctx):
    cache = ProgramCache(ctx)
    lines = []
    with pytest.raises(ShaderCompileError) as info:
        cache.get(generate_pass(_pass(BAD_FN)), lines.append, node="tint_pass")
    err = info.value
    d = err.diagnostics[0]
    assert d.node == "tint_fn"
    assert d.line == 4                                   # the line inside the function node's code
    assert "undeclared_thing" in d.message
    assert "return vec4(undeclared_thing * k);" in d.message   # the offending source line
    assert "node 'tint_fn', line 4" in err.message
    assert lines[0] == "pass 'tint_pass': compiling vertex shader ... OK"
    assert lines[1] == "pass 'tint_pass': compiling fragment shader ... FAILED"
    assert "undeclared_thing" in lines[2] and lines[2].startswith("    ")
    assert lines[-1] == "pass 'tint_pass': linking program ... skipped"
    assert cache.programs == {}
    cache.release()


def test_vertex_error_still_reports_the_fragment_stage(ctx):
    bad_varying = VaryingSpec("v", "vec4", "vec4 tout_v()\n{\n    return vec4(nope);\n}", origin="v_node")
    p = dataclasses.replace(_pass(), varyings=(bad_varying,))
    lines = []
    with pytest.raises(ShaderCompileError) as info:
        ProgramCache(ctx).get(generate_pass(p), lines.append)
    assert lines[0] == "pass 'tint_pass': compiling vertex shader ... FAILED"
    assert "pass 'tint_pass': compiling fragment shader ... OK" in lines
    assert info.value.diagnostics[0].node == "v_node"
    assert info.value.diagnostics[0].line == 3


def test_link_error_is_reported_as_the_linking_phase(ctx):
    vs = "#version 330 core\nout vec3 vs_shade;\nvoid main() { vs_shade = vec3(1.0); gl_Position = vec4(0.0); }\n"
    fs = "#version 330 core\nin vec4 vs_shade;\nout vec4 c;\nvoid main() { c = vs_shade; }\n"
    origin = LineOrigin("shade_varying")
    source = PassSource("linky",
                        ShaderSource("vertex", vs, (None, origin, None, None)),
                        ShaderSource("fragment", fs, (None, origin, None, None, None)))
    lines = []
    with pytest.raises(ShaderCompileError, match="pass 'linky': the program does not link") as info:
        ProgramCache(ctx).get(source, lines.append, node="linky_node")
    assert lines[:2] == ["pass 'linky': compiling vertex shader ... OK",
                         "pass 'linky': compiling fragment shader ... OK"]
    assert lines[2] == "pass 'linky': linking program ... FAILED"
    assert info.value.diagnostics[0].node in ("shade_varying", "linky_node")
