"""The shipped example graphs: each compiles for every target, and outside compilers accept the GLSL.

This is the one place where every example's shaders go through
glslangValidator for every GLSL target (example x target, one linked run per
pass); the effect tests in ``tests/effects/`` check images and leave the
GLSL to this module.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from codegen import glslang as glslang_check
from codegen.targets import TARGETS
from nodegraph.compiler import compile_file
from nodegraph.fileformat import dumps, load

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ALL = sorted(EXAMPLES.glob("*.json"))


def test_the_examples_folder_has_the_tutorial_and_a_2d_example():
    names = {p.name for p in ALL}
    assert {"shadow_mapping.json", "blur.json"} <= names


@pytest.mark.parametrize("path", ALL, ids=lambda p: p.stem)
def test_every_example_has_a_name_and_description(path):
    doc = load(path)
    assert doc.name.strip() and doc.name != "untitled"
    assert len(doc.description.strip()) > 20


@pytest.mark.parametrize("path", ALL, ids=lambda p: p.stem)
@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.name)
def test_every_example_compiles_and_glslang_accepts_every_shader(path, target, glslang, tmp_path):
    result = compile_file(path, target.name)
    assert result.sources, f"{path.name} has no live pass"
    assert [d for d in result.diagnostics if d.severity == "error"] == []
    for src in result.sources:
        vert = tmp_path / f"{src.name}.vert"
        frag = tmp_path / f"{src.name}.frag"
        vert.write_text(src.vertex.text)
        frag.write_text(src.fragment.text)
        first = target.version_line
        assert src.vertex.text.startswith(first) and src.fragment.text.startswith(first)
        # -l links the two stages, so an out/in mismatch between them fails too; the target's own
        # options (-V for Vulkan) make glslang check its rules and write SPIR-V into tmp_path
        run = subprocess.run([glslang, *target.glslang_options, "-l", str(vert), str(frag)], capture_output=True,
                             text=True, cwd=tmp_path)
        if run.returncode != 0:
            # only on failure: each stage again through codegen.glslang, whose
            # problems name the node and the line of its code
            mapped = "\n".join(d.format() for d in glslang_check.check_pass(src, target.name))
            pytest.fail(f"{path.name} pass {src.name} ({target.name}):\n{run.stdout}{run.stderr}{mapped}")
        if target.spirv:
            modules = [tmp_path / "vert.spv", tmp_path / "frag.spv"]
            assert all(m.stat().st_size > 0 for m in modules)
            _spirv_val(modules, f"{path.name} pass {src.name}")


def _spirv_val(modules, what: str) -> None:
    """spirv-val (Debian's spirv-tools) on SPIR-V modules, when it is installed."""
    exe = shutil.which("spirv-val")
    if exe is None:
        return  # glslang's own -V compile above stands; spirv-val adds the Khronos validator's rules
    for module in modules:
        run = subprocess.run([exe, "--target-env", "vulkan1.0", str(module)], capture_output=True, text=True)
        assert run.returncode == 0, f"{what}: spirv-val rejects {module.name}:\n{run.stdout}{run.stderr}"


@pytest.mark.gl
@pytest.mark.parametrize("path", ALL, ids=lambda p: p.stem)
def test_every_example_compiles_and_links_on_real_opengl(path, ctx):
    result = compile_file(path, "330")
    for src in result.sources:
        prog = ctx.program(vertex_shader=src.vertex.text, fragment_shader=src.fragment.text)
        try:
            assert prog.glo > 0
        finally:
            prog.release()


def test_compiling_an_example_twice_gives_identical_bytes():
    a = compile_file(EXAMPLES / "shadow_mapping.json")
    b = compile_file(EXAMPLES / "shadow_mapping.json")
    assert [(s.vertex.text, s.fragment.text) for s in a.sources] == [(s.vertex.text, s.fragment.text) for s in b.sources]


@pytest.mark.parametrize("name", ["shadow_mapping.json", "blur.json"])
def test_example_files_are_in_the_canonical_saved_form(name):
    path = EXAMPLES / name
    assert dumps(load(path)) == path.read_text()


def test_shadow_mapping_is_the_thesis_tutorial():
    doc = load(EXAMPLES / "shadow_mapping.json")
    p = {nid: n.params for nid, n in doc.nodes.items()}
    assert p["light"] == {"kind": "spot", "position": [10, 10, 10], "target": [0, 0, 0], "cutoff_deg": 30}
    assert p["light_cam"] == {"mode": "light", "near": 1, "far": 31}
    assert p["shadow_map"] == {"kind": "depth", "format": "depth32f", "size": [1024, 1024]}
    assert p["shadow_pass"] == {"semantics": "pre", "cull": "front"}
    assert p["viewer"] == {"mode": "viewer", "position": [0, 1.5, 5], "fov_deg": 60, "near": 0.01, "far": 100}
    assert p["light_vp_matrix"] == {"type": "mat4", "stage": "vertex"}
    assert "return light_vp_matrix * model_matrix * vec4(position, 1.0);" in p["lposition"]["vertex"]
    assert "lp.xyz /= lp.w;" in p["lposition"]["fragment"]
    assert "lp.xyz = 0.5 * lp.xyz + 0.5;" in p["lposition"]["fragment"]
    assert "texture(shadow_map, lposition.xy).r < lposition.z) ? 0.0 : 1.0" in p["shadow_fn"]["code"]
    assert "(shadow() * dp * lights[0].intensity * color)" in p["shading_fn"]["code"]
    assert p["color_buffer"] == {"format": "rgba8", "size": "viewport", "semantic": "surface"}
    assert p["scene"] == {"models": [{"source": "builtin:default"}]}
    frag = compile_file(EXAMPLES / "shadow_mapping.json").sources[1].fragment.text
    assert "color_buffer = vec4(shading(), 1.0);" in frag
