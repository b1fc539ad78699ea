"""``passgraph compile --spirv``: SPIR-V modules beside the Vulkan GLSL, for every example, and its refusals.

The modules are checked with spirv-val (Debian's spirv-tools) when it is
installed; glslangValidator wrote them with ``-V``, which compiles only what
Vulkan accepts, so they are checked either way.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from codegen import glslang as glslang_tool
from nodegraph import cli

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.json"))
DEFERRED = ROOT / "examples" / "deferred.json"


def _run(capsys, *argv):
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return status, out, err


def _spirv_val(paths) -> None:
    exe = shutil.which("spirv-val")
    if exe is None:
        return  # the spirv-val part only: glslangValidator -V already accepted the shaders
    for path in paths:
        run = subprocess.run([exe, "--target-env", "vulkan1.0", str(path)], capture_output=True, text=True)
        assert run.returncode == 0, f"spirv-val rejects {path.name}:\n{run.stdout}{run.stderr}"


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_compiles_to_spirv_beside_its_vulkan_sources(path, glslang, tmp_path, capsys):
    status, out, err = _run(capsys, "compile", str(path), "--glsl", "vulkan", "--spirv", "-o", str(tmp_path))
    assert (status, err) == (0, ""), err
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert plan["glsl"] == "vulkan"
    live = [p["name"] for p in plan["passes"]]
    modules = sorted(tmp_path.glob("*.spv"))
    assert [m.name for m in modules] == sorted(f"{name}.{s}.spv" for name in live for s in ("vert", "frag"))
    for name in live:
        assert (tmp_path / f"{name}.vert").read_text().startswith("#version 450\n")
    # a SPIR-V module starts with the magic number 0x07230203 (little-endian here)
    assert all(m.read_bytes()[:4] == bytes.fromhex("03022307") for m in modules)
    _spirv_val(modules)
    # shaders, modules, plan.json, the geometry file of each scene the plan names and the texels of each data texture
    data = sum(1 for t in plan["textures"].values() if t["data"] is not None)
    assert out.endswith(f"wrote {2 * len(live) + len(live) * 2 + 1 + len(plan['scenes']) + data} files to {tmp_path}\n")


def test_spirv_implies_the_vulkan_target(glslang, tmp_path, capsys):
    status, _, err = _run(capsys, "compile", str(DEFERRED), "--spirv", "-o", str(tmp_path))
    assert (status, err) == (0, "")
    assert json.loads((tmp_path / "plan.json").read_text())["glsl"] == "vulkan"
    assert (tmp_path / "gbuffer_pass.frag.spv").is_file()


def test_spirv_with_an_opengl_target_or_without_a_folder_is_a_usage_error(tmp_path, capsys):
    status, _, err = _run(capsys, "compile", str(DEFERRED), "--glsl", "450", "--spirv", "-o", str(tmp_path))
    assert status == 2
    assert "--spirv needs a SPIR-V target: use --glsl vulkan (or leave --glsl out), not 450" in err
    status, _, err = _run(capsys, "compile", str(DEFERRED), "--spirv")
    assert status == 2 and "--spirv writes files: give the folder with -o DIR" in err
    assert list(tmp_path.iterdir()) == []


def test_spirv_without_glslang_says_what_to_install_and_writes_nothing(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(glslang_tool, "available", lambda: False)
    status, _, err = _run(capsys, "compile", str(DEFERRED), "--spirv", "-o", str(tmp_path))
    assert status == 1
    assert err == ("passgraph: error: --spirv needs glslangValidator to write SPIR-V; install Debian's "
                   "glslang-tools\n")
    assert list(tmp_path.iterdir()) == []


def test_a_shader_glslang_rejects_is_reported_on_its_node(glslang, tmp_path, capsys, monkeypatch):
    from codegen.diagnostics import Diagnostic

    def rejecting(source, target, path, timeout=30.0):
        return [Diagnostic("'x' : undeclared identifier", node="gbuffer_pass")]

    monkeypatch.setattr(glslang_tool, "write_spirv", rejecting)
    status, _, err = _run(capsys, "compile", str(DEFERRED), "--spirv", "-o", str(tmp_path))
    assert status == 1
    assert "node 'gbuffer_pass'" in err and "'x' : undeclared identifier" in err
    assert list(tmp_path.glob("*.spv")) == []
