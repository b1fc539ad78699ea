"""The form every name has, and the names GLSL and the generator keep for themselves."""

from __future__ import annotations

import re

import pytest

from codegen.names import IDENTIFIER_PATTERN, glsl_owner, is_identifier, project_owner


@pytest.mark.parametrize("name", ["a", "_", "blur_h", "Tex2", "_x9"])
def test_identifiers(name):
    assert is_identifier(name)


@pytest.mark.parametrize("name", ["", "2x", "a-b", "a.b", "a b", "é", "x\n", None, 3, ["a"]])
def test_not_identifiers(name):
    assert not is_identifier(name)


def test_the_pattern_is_the_one_every_layer_and_the_schema_match():
    assert re.fullmatch(IDENTIFIER_PATTERN, "node_1") and not re.fullmatch(IDENTIFIER_PATTERN, "1node")


def test_owners_of_taken_names():
    assert glsl_owner("filter") == "a word GLSL reserves for future use"
    assert glsl_owner("gl_Position") == "reserved by GLSL (names starting with 'gl_')"
    assert glsl_owner("shade") is None
    assert project_owner("mvp_matrix") == "built-in uniform" and project_owner("shade") is None
