"""The GLSL target records: one per target, in order, looked up by name, and the docs' table says the same."""

from __future__ import annotations

import re
from dataclasses import FrozenInstanceError
from pathlib import Path

import pytest

from codegen.errors import CodegenError
from codegen.targets import DEFAULT_TARGET, TARGETS, GlslTarget, get_target, target_names

DOCS = Path(__file__).resolve().parents[2] / "docs" / "generated-glsl.md"


def test_the_targets_in_order_with_their_first_lines():
    assert target_names() == ("330", "410", "420", "450", "300es")
    assert [t.version_line for t in TARGETS] == [
        "#version 330 core", "#version 410 core", "#version 420 core", "#version 450 core", "#version 300 es"]
    assert [t.name for t in TARGETS if t.es] == ["300es"]
    assert get_target("300es").header_lines == (
        "#version 300 es", "precision highp float;", "precision highp int;", "precision highp sampler2D;")
    assert all(t.precision_lines == () for t in TARGETS if not t.es)
    assert DEFAULT_TARGET in target_names()


def test_lookup_returns_the_record_and_refuses_an_unknown_name_listing_the_known_ones():
    assert get_target("410") is TARGETS[1]
    for bad in ("460", 330, ["330"]):
        with pytest.raises(CodegenError) as info:
            get_target(bad)
        assert info.value.message.endswith("': expected one of 330, 410, 420, 450, 300es")
    with pytest.raises(CodegenError, match=r"^unknown GLSL target '460'"):
        get_target("460")


def test_a_target_record_is_frozen():
    with pytest.raises(FrozenInstanceError):
        TARGETS[0].version_line = "#version 460 core"  # type: ignore[misc]
    assert GlslTarget("x", "#version 100").header_lines == ("#version 100",)


def test_the_docs_table_of_targets_lists_every_target_with_its_lines():
    text = DOCS.read_text(encoding="utf-8")
    section = text.split("## Targets", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    assert len(rows) == len(TARGETS)
    for row, target in zip(rows, TARGETS):
        cells = [c.strip() for c in row.strip("|").split("|")]
        name = f"`{target.name}`" + (" (default)" if target.name == DEFAULT_TARGET else "")
        assert cells[0] == name and cells[1] == f"`{target.version_line}`"
        assert re.findall(r"`(precision [^`]*)`", cells[2]) == list(target.precision_lines)
