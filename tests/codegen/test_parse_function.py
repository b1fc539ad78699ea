"""parse_function reads one GLSL function's signature; identifiers finds the names a snippet uses."""

from __future__ import annotations

import re
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen import functions
from codegen.diagnostics import CodegenError
from codegen.functions import foreign_character, identifiers, parse_function, signature_line, strip_comments
from codegen.ir import Param


def test_simple_function_signature():
    f = parse_function("float shadow() { return 1.0; }", "shadow_fn")
    assert (f.name, f.return_type, f.params, f.origin) == ("shadow", "float", (), "shadow_fn")
    assert f.prototype == "float shadow();"
    assert f.code == "float shadow() { return 1.0; }"


def test_void_parameter_list_means_no_parameters():
    assert parse_function("vec3 f(void) { return vec3(0.0); }").params == ()


def test_comments_qualifiers_arrays_and_multiline_signature():
    code = """// tints a colour
    /* several
       lines */
    highp vec3
    tint(in vec3 c,            // the colour
         const float k /* factor */,
         float weights[5],
         inout float[2] acc,
         out mediump vec2 uv)
    {
        acc[0] += k;             // braces in comments do not count: }
        uv = vec2(0.0);
        return c * k * weights[0];
    }
    """
    f = parse_function(code, "tint_fn", stage="both", priority=3)
    assert f.name == "tint"
    assert f.return_type == "highp vec3"
    assert f.params == (
        Param("vec3", "c", "in"),
        Param("float", "k", "const"),
        Param("float[5]", "weights", ""),
        Param("float[2]", "acc", "inout"),
        Param("mediump vec2", "uv", "out"),
    )
    assert (f.stage, f.priority) == ("both", 3)
    assert f.prototype == (
        "highp vec3 tint(in vec3 c, const float k, float[5] weights, inout float[2] acc, out mediump vec2 uv);"
    )


def test_sampler_parameter_and_array_return_type():
    f = parse_function("float[3] taps(sampler2D img, vec2 uv) { return float[3](0.0, 1.0, 0.0); }")
    assert f.return_type == "float[3]"
    assert f.params == (Param("sampler2D", "img"), Param("vec2", "uv"))


def test_nested_braces_in_body():
    f = parse_function("int f(int n) { for (int i = 0; i < n; i++) { if (i > 2) { return i; } } return 0; }")
    assert f.name == "f"


def _error(code: str) -> CodegenError:
    with pytest.raises(CodegenError) as info:
        parse_function(code, "fn_node")
    diag = info.value.diagnostics[0]
    assert diag.node == "fn_node"
    return info.value


def test_empty_code_is_an_error():
    err = _error("   \n // only a comment\n")
    assert "the code is empty" in err.message


def test_two_functions_are_an_error_naming_the_second():
    err = _error("float a() { return 1.0; }\n\nfloat b() { return 2.0; }")
    assert "exactly one function" in err.message
    assert "'float b() { return 2.0; }'" in err.message
    assert err.diagnostics[0].line == 3


def test_prototype_without_body_is_an_error():
    err = _error("float a(vec2 uv);")
    assert "expected the function body" in err.message and "found ';'" in err.message


def test_unbalanced_braces_are_an_error():
    err = _error("float a() {\n  if (true) {\n    return 1.0;\n}\n")
    assert "no closing '}' (unbalanced braces)" in err.message


def test_statement_instead_of_function_is_an_error():
    err = _error("return texture(img, uv);")
    assert "expected a GLSL function" in err.message and "return texture(img, uv);" in err.message


def test_expression_is_not_a_function():
    err = _error("color = vec4(1.0);")
    assert "expected a GLSL function 'TYPE NAME(PARAMS) { ... }'" in err.message


def test_preprocessor_line_before_function_is_an_error():
    err = _error("#define K 2.0\nfloat a() { return K; }")
    assert "preprocessor line '#define K 2.0'" in err.message


def test_parameter_without_name_is_an_error():
    err = _error("float a(float, vec2 uv) { return 1.0; }")
    assert "parameter 1 ('float') has no name" in err.message


def test_duplicate_parameter_names_are_an_error():
    err = _error("float a(float x, vec2 x) { return 1.0; }")
    assert "two parameters are named 'x'" in err.message


def test_error_line_counts_lines_of_the_node_code():
    err = _error("// header\n\nfloat a()\n{\n    return 1.0;\n}\nfloat b;\n")
    assert err.diagnostics[0].line == 7


def test_signature_line_finds_the_name_line():
    assert signature_line("// a comment\n\nvec3\nshade()\n{ return vec3(1.0); }") == 4


def test_strip_comments_keeps_offsets_and_lines():
    code = "a = 1; // one\n/* two\nlines */ b = 2;"
    stripped = strip_comments(code)
    assert len(stripped) == len(code)
    assert stripped.count("\n") == 2
    assert "one" not in stripped and "two" not in stripped and "b = 2;" in stripped


def test_identifiers_skip_comments_members_and_literal_suffixes():
    used = identifiers("vec3 c = material.diffuse * time; // frame\nuint k = 1u + 0x1Fu; float e = 1e5;")
    assert {"vec3", "c", "material", "time", "uint", "k", "float", "e"} <= used
    assert "diffuse" not in used      # a member, not a use of a global
    assert "frame" not in used        # inside a comment
    assert "u" not in used and "x1Fu" not in used and "e5" not in used


def test_strip_comments_blanks_an_unclosed_block_comment_to_the_end():
    assert strip_comments("a; /* b\nc") == "a;     \n "
    assert strip_comments("a /*/ b */ c // d */") == "a          c        "


# Reading must stay linear in the size of the code: a quadratic step turns these
# inputs into minutes (about 55 s and 400 s before the reader was made linear).
# The bound is on this process's CPU time, so other work on the machine counts
# only through shared caches; a linear reader needs about a second at most, and
# the bound leaves room for a slow, busy machine.
_LINEAR_BOUND_S = 10.0


def _cpu_seconds(fn) -> tuple[float, object]:
    start = time.process_time()
    result = fn()
    return time.process_time() - start, result


def test_a_megabyte_of_line_comments_is_read_in_linear_time():
    code = "// a comment line, one of many, no code in it\n" * 22_000 + "float f() { return 1.0; }"
    assert len(code) > 1_000_000
    seconds, spec = _cpu_seconds(lambda: (parse_function(code, "big_fn"), identifiers(code)))
    assert spec[0].name == "f" and spec[1] == {"float", "f", "return"}
    assert seconds < _LINEAR_BOUND_S


def test_a_megabyte_of_block_comments_is_read_in_linear_time():
    code = "/* a block comment */\n" * 46_000 + "float f() { return 1.0; }"
    seconds, spec = _cpu_seconds(lambda: parse_function(code, "big_fn"))
    assert spec.name == "f"
    assert seconds < _LINEAR_BOUND_S


def test_a_hundred_thousand_parameters_are_read_in_linear_time():
    code = "float f(" + ", ".join(f"float p{i}" for i in range(100_000)) + ") { return p0; }"
    seconds, spec = _cpu_seconds(lambda: parse_function(code, "wide_fn"))
    assert len(spec.params) == 100_000
    assert spec.params[-1] == Param("float", "p99999")
    assert seconds < _LINEAR_BOUND_S


def test_a_duplicate_among_a_hundred_thousand_parameters_is_found_in_linear_time():
    names = [f"p{i}" for i in range(100_000)] + ["p7"]
    code = "float f(" + ", ".join(f"float {n}" for n in names) + ") { return p0; }"
    seconds, err = _cpu_seconds(lambda: _error(code))
    assert "two parameters are named 'p7'" in err.message
    assert seconds < _LINEAR_BOUND_S


def test_foreign_character_finds_the_first_non_ascii_character_and_its_line():
    assert foreign_character("float f()\n{\n\treturn 1.0; // ok\r\n}\f\v") is None
    assert foreign_character("// ok\n// caf\u00e9 \U0001F600\n") == (
        2, "character '\u00e9' (U+00E9) is not allowed in GLSL code: only ASCII, comments included")
    assert foreign_character("a\nb\nc\x00")[0] == 3


def test_foreign_character_names_an_unprintable_character_by_its_code_point_only():
    for ch, point in (("\x00", "U+0000"), ("\x7f", "U+007F"), ("\udc80", "U+DC80"), ("\u200b", "U+200B")):
        line, message = foreign_character(f"float f() {{ return 1.0; }}{ch}")
        assert message.startswith(f"character ({point}) is not allowed")
        assert ch not in message  # shown by its code point only: nothing invisible or unwritable



@pytest.mark.parametrize("chunk", [
    "vec3 c", "  float   k ", "vec3 in", "float const", "vec2 highp", "void x", "Foo_2 _b9",
    "in vec3 c", "const float k", "highp vec2 uv", "precise float p", "float w[5]", "float[5] w",
    "const x", "vec3", "2float x", "float 2x", "vec3 c d", "vec3 c, float k, void q",
])
def test_a_plain_parameter_reads_as_the_parameter_pattern_reads_it(chunk, monkeypatch):
    # 'TYPE NAME' is read by splitting it into words, every other form by _PARAM: both ways agree
    def read():
        try:
            return functions._parse_params(chunk, "function 'f'", "f_node", 1)
        except CodegenError as exc:
            return exc.message
    by_words = read()
    monkeypatch.setattr(functions, "_PLAIN_WORD", re.compile(r"(?!)"))  # matches nothing: all through _PARAM
    assert read() == by_words
    if chunk == "vec3 c":
        assert by_words == (Param("vec3", "c"),)


# ---- the one-match readings agree with the general ones ----------------------------------------

_SPACE = st.sampled_from([" ", "  ", "\n", "\t", " \n  ", "\r\n", "\u00a0"])
_WORD = st.sampled_from(["vec4", "float", "a", "b", "uv", "t", "in", "const", "void", "highp", "precise",
                         "return", "mat4", "sampler2D", "f", "tint_2", "_x", "2x", "main"])
_CHUNK = st.one_of(
    st.tuples(_SPACE, _WORD, _SPACE, _WORD, _SPACE).map("".join),          # 'TYPE NAME', or a mistake like it
    st.sampled_from(["in vec3 c", "const float k", "highp vec2 uv", "float w[5]", "float[2] w", "vec3",
                     "", " ", "void", "vec3 c d", "out vec4 o"]),
)
_PARAMS = st.lists(_CHUNK, max_size=5).map(",".join)
_BODY = st.sampled_from(["", "return a;", " return mix(a, b, t); ", "if (a) { b; }", "{ return a; }",
                         "return 1.0; } float g() {", "}", "return a; /* } */", "// x\n return b;"])


def _outcome(read):
    """What a reading gives: ("read", its result), or ("refused", the message, the node and line of each diagnostic)."""
    try:
        return "read", read()
    except CodegenError as exc:
        return "refused", exc.message, [(d.node, d.line) for d in exc.diagnostics]


@settings(max_examples=400, deadline=None)
@given(_PARAMS)
def test_a_list_of_plain_parameters_reads_as_one_by_one(text):
    plain = functions._plain_params(text)
    one_by_one = _outcome(lambda: functions._params_one_by_one(text, "function 'f'", "f_node", 3))
    if plain is not None:
        assert ("read", plain) == one_by_one
    elif one_by_one[0] == "read" and one_by_one[1]:
        # what the short way leaves to the long one: a qualifier or an array
        assert any(p.qualifier or "[" in p.type or " " in p.type for p in one_by_one[1])


@settings(max_examples=600, deadline=None)
@given(st.tuples(_SPACE, _WORD, _SPACE, _WORD, _SPACE, _PARAMS, _SPACE, _BODY,
                 st.sampled_from(["", " ", "\n\n", ";", " x", "/* end */", "// end"])),
       st.sampled_from(["", "fn_node"]))
def test_a_function_of_the_usual_shape_reads_as_the_general_reading_reads_it(parts, origin):
    lead, ret, gap, name, before, params, after, body, tail = parts
    code = f"{lead}{ret}{gap}{name}{before}({params}){after}{{{body}}}{tail}"
    text = functions.strip_comments(code)
    general = _outcome(lambda: functions._parse_general(code, text, origin, "both", 2))
    assert _outcome(lambda: functions._parse(code, origin, "both", 2)) == general


def test_the_usual_shape_takes_one_match_and_the_rest_the_general_way(monkeypatch):
    general = []
    real = functions._parse_general
    monkeypatch.setattr(functions, "_parse_general", lambda *a: general.append(a[0]) or real(*a))
    simple = functions._parse("vec4 mix1(vec4 a, vec4 b, float t) { return mix(a, b, t); }", "", "fragment", 0)
    assert simple.params == (Param("vec4", "a"), Param("vec4", "b"), Param("float", "t")) and general == []
    nested = "float f(float x) { if (x > 0.0) { return x; } return 0.0; }"
    assert functions._parse(nested, "", "fragment", 0).name == "f" and general == [nested]
