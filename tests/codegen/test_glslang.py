"""glslangValidator on one shader: whatever bytes the shader and the validator's log hold, problems come back
as diagnostics mapped to nodes, never as an exception."""

from __future__ import annotations

from codegen import glslang as validator
from codegen.linemap import LineOrigin, ShaderSource


def _fragment(body_line: str) -> ShaderSource:
    lines = ["#version 330 core", "out vec4 color;", "void main() {", body_line, "}"]
    origins = (None, None, None, LineOrigin("shade", 2), None)
    return ShaderSource("fragment", "\n".join(lines) + "\n", origins)


def test_a_non_ascii_character_in_code_is_a_diagnostic_of_its_node(glslang):
    # glslang quotes the offending bytes, cut inside the UTF-8 sequence of 'é': not decodable as UTF-8
    found = validator.check(_fragment("    float caf\u00e9 = 1.0; color = vec4(1.0);"), "330")
    errors = [d for d in found if d.severity == "error"]
    assert errors and errors[0].node == "shade" and errors[0].line == 2


def test_an_emoji_in_code_is_a_diagnostic_of_its_node(glslang):
    found = validator.check(_fragment("    color = vec4(1.0); \U0001F600"), "330")
    assert [d.node for d in found if d.severity == "error"][:1] == ["shade"]


def test_a_lone_surrogate_in_a_shader_is_written_as_a_replacement_and_reported(glslang):
    found = validator.check(_fragment("    color = vec4(1.0); \udc80"), "330")
    assert [d.node for d in found if d.severity == "error"][:1] == ["shade"]


def test_the_validators_output_is_decoded_whatever_its_bytes():
    assert validator._decoded(b"ERROR: 0:4: '\xc3' : unexpected token\r\n") == "ERROR: 0:4: '\ufffd' : unexpected token\n"


def test_a_clean_shader_has_no_problems(glslang):
    assert validator.check(_fragment("    color = vec4(1.0);"), "330") == []
