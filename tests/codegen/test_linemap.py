"""Compiler logs of every vendor's format are parsed and mapped to nodes and lines of their code."""

from __future__ import annotations

from codegen.linemap import (
    LineOrigin,
    PassSource,
    ShaderSource,
    map_log,
    map_program_log,
    parse_log,
    parse_log_entries,
    split_program_log,
)

SOURCE = ShaderSource(
    stage="fragment",
    text="#version 330 core\nvec4 c;\nfloat f()\n{\n    return missing;\n}\nvoid main() {}\n",
    origins=(None, LineOrigin("c_node"), LineOrigin("fn", 1), LineOrigin("fn", 2), LineOrigin("fn", 3),
             LineOrigin("fn", 4), None),
)


def test_parse_mesa_log():
    log = "0:5(12): error: `missing' undeclared\n0:7(1): warning: unused thing\n"
    assert parse_log(log) == [(5, "`missing' undeclared"), (7, "unused thing")]
    entries = parse_log_entries(log)
    assert [(e.severity, e.column) for e in entries] == [("error", 12), ("warning", 1)]


def test_parse_mesa_preprocessor_error():
    assert parse_log("0:3(1): preprocessor error: syntax error, unexpected IDENTIFIER") == [
        (3, "syntax error, unexpected IDENTIFIER")]


def test_parse_nvidia_log():
    log = "0(5) : error C1008: undefined variable \"missing\"\n0(9) : warning C7050: \"x\" might be used"
    assert parse_log(log) == [(5, 'C1008: undefined variable "missing"'), (9, 'C7050: "x" might be used')]
    assert parse_log_entries(log)[1].severity == "warning"


def test_parse_amd_intel_log():
    log = "ERROR: 0:5: 'missing' : undeclared identifier\nWARNING: 0:2: extension not supported\n"
    assert parse_log(log) == [(5, "'missing' : undeclared identifier"), (2, "extension not supported")]


def test_parse_glslang_log_drops_summary_and_file_name():
    log = ("shader.frag\nERROR: 0:5: 'missing' : undeclared identifier \n"
           "ERROR: 0:5: '' : compilation terminated \nERROR: 2 compilation errors.  No code generated.\n\n")
    assert parse_log(log) == [(5, "'missing' : undeclared identifier")]


def test_parse_glslang_log_with_file_names():
    assert parse_log("ERROR: shader.frag:12: 'x' : undeclared identifier") == [(12, "'x' : undeclared identifier")]


def test_parse_log_keeps_errors_without_line_and_drops_repeats():
    log = "error: vertex shader output `x' declared as type `vec3'\nerror: vertex shader output `x' declared as type `vec3'"
    assert parse_log(log) == [(None, "vertex shader output `x' declared as type `vec3'")]


def test_map_log_points_at_node_and_line_of_its_code():
    (diag,) = map_log("0:5(12): error: `missing' undeclared", SOURCE)
    assert diag.node == "fn"
    assert diag.line == 3
    assert diag.severity == "error"
    assert diag.message == "fragment shader line 5, line 3 of its code: `missing' undeclared in `return missing;`"
    assert diag.format() == (
        "node 'fn' line 3: error: fragment shader line 5, line 3 of its code: `missing' undeclared in "
        "`return missing;`")


def test_map_log_for_a_declaration_names_the_node_without_line():
    (diag,) = map_log("ERROR: 0:2: 'vec4' : bad", SOURCE)
    assert (diag.node, diag.line) == ("c_node", None)
    assert "in `vec4 c;`" in diag.message


def test_map_log_for_generated_line_has_no_node():
    (diag,) = map_log("0:7(1): error: oops", SOURCE)
    assert diag.node is None
    assert diag.message == "fragment shader line 7 (generated code): oops in `void main() {}`"


def test_map_log_names_the_part_of_a_node_with_two_codes():
    src = ShaderSource("fragment", "#version 330 core\nx;\n", (None, LineOrigin("lpos", 2, "fragment")))
    (diag,) = map_log("0:2(1): error: bad", src)
    assert "line 2 of its fragment code" in diag.message


def test_shader_source_lookup_helpers():
    assert SOURCE.origin_of(3) == LineOrigin("fn", 1)
    assert SOURCE.origin_of(0) is None and SOURCE.origin_of(99) is None
    assert SOURCE.line_text(5) == "    return missing;"
    assert SOURCE.lines_of("fn") == [3, 4, 5, 6]


MODERNGL_COMPILE = "GLSL Compiler failed\n\nfragment_shader\n===============\n0:5(12): error: `missing' undeclared\n\n"
MODERNGL_LINK = ("GLSL Linker failed\n\nProgram\n=======\nerror: vertex shader output `vs_lp' declared as type "
                 "`vec3', but fragment shader input declared as type `vec4'\n\n")


def test_split_program_log_finds_the_stage():
    assert split_program_log(MODERNGL_COMPILE) == [("fragment", "0:5(12): error: `missing' undeclared\n\n")]


def test_map_program_log_compile_error_uses_the_stage_line_map():
    vertex = ShaderSource("vertex", "#version 330 core\n", (None,))
    (diag,) = map_program_log(MODERNGL_COMPILE, PassSource("p", vertex, SOURCE))
    assert (diag.node, diag.line) == ("fn", 3)


def test_map_program_log_link_error_names_the_declaring_node():
    vertex = ShaderSource("vertex", "#version 330 core\nout vec3 vs_lp;  // varying\n", (None, LineOrigin("lp")))
    fragment = ShaderSource("fragment", "#version 330 core\nin vec4 vs_lp;\n", (None, LineOrigin("lp")))
    (diag,) = map_program_log(MODERNGL_LINK, PassSource("surface", vertex, fragment))
    assert diag.node == "lp"
    assert diag.message.startswith("pass 'surface', linking: vertex shader output `vs_lp'")
