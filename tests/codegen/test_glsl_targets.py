"""The GLSL target records: one per target, in order, with what each writes, looked up by name, and the docs'
table says the same."""

from __future__ import annotations

import re
from dataclasses import FrozenInstanceError
from pathlib import Path

import pytest

from codegen.errors import CodegenError
from codegen.targets import DEFAULT_TARGET, TARGETS, GlslTarget, get_target, target_names

DOCS = Path(__file__).resolve().parents[2] / "docs" / "generated-glsl.md"


def test_the_targets_in_order_with_their_first_lines():
    assert target_names() == ("330", "410", "420", "450", "300es", "vulkan")
    assert [t.version_line for t in TARGETS] == [
        "#version 330 core", "#version 410 core", "#version 420 core", "#version 450 core", "#version 300 es",
        "#version 450"]
    assert [t.name for t in TARGETS if t.es] == ["300es"]
    assert get_target("300es").header_lines == (
        "#version 300 es", "precision highp float;", "precision highp int;", "precision highp sampler2D;")
    assert all(t.precision_lines == () for t in TARGETS if not t.es)
    assert DEFAULT_TARGET in target_names()


def test_what_each_target_writes_explicitly_and_how_it_is_checked():
    explicit = [t.name for t in TARGETS if t.explicit_locations]
    assert explicit == [t.name for t in TARGETS if t.explicit_bindings] == ["420", "450", "vulkan"]
    assert [t.name for t in TARGETS if not t.loose_uniforms] == ["vulkan"]
    assert [(t.name, t.descriptor_set) for t in TARGETS if t.descriptor_set is not None] == [("vulkan", 0)]
    assert [t.name for t in TARGETS if t.spirv] == ["vulkan"]
    vulkan = get_target("vulkan")
    assert vulkan.glslang_options == ("-V",) and vulkan.drawn_as == "450"
    assert vulkan.vertex_defines == ("#define gl_VertexID gl_VertexIndex", "#define gl_InstanceID gl_InstanceIndex")
    # every target the OpenGL renderer cannot draw names one it can
    for t in TARGETS:
        assert t.drawn_as is None or get_target(t.drawn_as).drawn_as is None
    assert all(t.glslang_options == () and t.vertex_defines == () for t in TARGETS if t.name != "vulkan")


def test_lookup_returns_the_record_and_refuses_an_unknown_name_listing_the_known_ones():
    assert get_target("410") is TARGETS[1]
    for bad in ("460", 330, ["330"]):
        with pytest.raises(CodegenError) as info:
            get_target(bad)
        assert info.value.message.endswith("': expected one of 330, 410, 420, 450, 300es, vulkan")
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
        assert re.findall(r"`(#define [^`]*)`", cells[2]) == list(target.vertex_defines)
        assert cells[3] == ("in, out, outputs" if target.explicit_locations else "outputs")
        binding = f"`set = {target.descriptor_set}, binding = N`" if target.descriptor_set is not None \
            else "`binding = N`" if target.explicit_bindings else "none"
        assert cells[4] == binding
        assert cells[5] == ("loose" if target.loose_uniforms else "block `PassUniforms`")
        assert cells[6] == f"`{' '.join(('glslangValidator', *target.glslang_options))}`"
