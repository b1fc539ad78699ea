"""Tests of codegen/rename.py: renaming identifiers in GLSL by whole words."""

from __future__ import annotations

import pytest

from codegen.rename import Renaming


def test_only_whole_identifiers_are_renamed_and_members_keep_their_names():
    r = Renaming({"tmp": "tmp_2"})
    assert r.apply("tmp = texture(tmp, uv) + vec4(0.0).tmp.x + tmpx + x_tmp;") == (
        "tmp_2 = texture(tmp_2, uv) + vec4(0.0).tmp.x + tmpx + x_tmp;")


def test_a_name_that_begins_another_renames_each_to_its_own():
    r = Renaming({"col": "a", "color": "b"})
    assert r.apply("color + col + colour") == "b + a + colour"


def test_code_naming_none_of_the_names_is_returned_as_it_is():
    r = Renaming({"shadow_tex": "shadow_map"})
    code = "float shadow() { return 1.0; }"
    assert r.finds(code) is False and r.apply(code) is code
    assert r.finds("") is False and r.apply("") == ""
    assert r.finds("texture(shadow_tex, uv)") is True


def test_a_renaming_needs_a_name():
    with pytest.raises(ValueError, match="at least one name"):
        Renaming({})
