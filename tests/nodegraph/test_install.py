"""The package as a user installs it: the wheel built from this tree, in a fresh venv, run from another folder.

The wheel is built from a copy of the tree (so no build output lands in the
checkout) without build isolation, with the test environment's setuptools,
and installed with ``--no-deps --no-index``: nothing comes from the network.
The fresh venv sees the test environment's dependencies (moderngl, numpy, ...)
through a ``.pth`` file listing that environment's site-packages folders. A
plain folder line in a ``.pth`` file does not run the ``.pth`` files inside
that folder, so the editable install of this checkout that the test
environment may have stays inactive there: the tests check that ``nodegraph``
is imported from the fresh venv, and the commands run with no ``PYTHONPATH``
and from a folder outside the repository.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
import venv
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]
VERSION = PYPROJECT["project"]["version"]
# the wheel's home of the repository's examples/ (pyproject.toml's package-dir)
BUNDLED = "nodegraph.bundled_examples"
# left out of the copy the wheel is built from: build output, environments, caches
TOP_NOT_SOURCE = {".git", ".venv", "build", "out", ".pytest_cache", ".gl", ".whl"}
ANYWHERE_NOT_SOURCE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "_failures")
# files of the source tree that are not in the wheel on purpose
NOT_SHIPPED = ("examples/assets/make_assets.py", "examples/assets/make_cube_assets.py")


def _setuptools_can_build() -> str | None:
    """Why the test environment cannot build the wheel offline, or None when it can."""
    (requirement,) = [r for r in PYPROJECT["build-system"]["requires"] if r.startswith("setuptools")]
    minimum = tuple(int(n) for n in re.search(r">=\s*([\d.]+)", requirement).group(1).split("."))
    try:
        have = metadata.version("setuptools")
    except metadata.PackageNotFoundError:
        return f"setuptools is not installed; the build needs {requirement} (pip install -e '.[test]')"
    if tuple(int(n) for n in re.findall(r"\d+", have)[:len(minimum)]) < minimum:
        return f"setuptools {have} is too old to build the wheel, which needs {requirement} (pip install -e '.[test]')"
    return None


def _package_dirs() -> dict[str, Path]:
    """Every regular package of the source tree under the wheel's top-level packages, by dotted name."""
    tops = {name.split(".")[0] for name in SETUPTOOLS["packages"] if name not in SETUPTOOLS["package-dir"]}
    found = {}
    for top in tops:
        for init in (ROOT / top).rglob("__init__.py"):
            found[".".join(init.parent.relative_to(ROOT).parts)] = init.parent
    return found


def _source_files(folder: Path) -> list[Path]:
    """The files under ``folder`` that are not build output or caches."""
    return [p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"]


def _not_source(folder: str, names: list[str]) -> set[str]:
    """``shutil.copytree``'s ignore: what in ``folder`` is not part of the source tree."""
    top = TOP_NOT_SOURCE.intersection(names) if Path(folder) == ROOT else set()
    return top | ANYWHERE_NOT_SOURCE(folder, names)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of this tree, offline."""
    reason = _setuptools_can_build()
    if reason:
        pytest.skip(reason)
    base = tmp_path_factory.mktemp("wheel")
    source = base / "source"
    shutil.copytree(ROOT, source, ignore=_not_source)
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                           "-q", "-w", str(base / "dist"), str(source)],
                          capture_output=True, text=True, timeout=300, env=_pip_env())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (built,) = (base / "dist").glob("passgraph-*.whl")
    return built


@pytest.fixture(scope="module")
def fresh_venv(wheel, tmp_path_factory) -> Path:
    """A new venv with only the wheel installed in it, then given the test environment's dependencies."""
    env_dir = tmp_path_factory.mktemp("venv") / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    # installed before the dependencies are visible, so pip sees no other passgraph to replace
    proc = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                           "--no-index", "-q", str(wheel)], capture_output=True, text=True, timeout=300,
                          env=_pip_env())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (site_packages,) = (env_dir / "lib").glob("python*/site-packages")
    # the test environment's own folders (make's .venv lies inside the checkout), never the checkout itself
    ours = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages") and Path(p).is_dir()]
    (site_packages / "test_environment.pth").write_text("".join(f"{p}\n" for p in ours), encoding="utf-8")
    return env_dir


@pytest.fixture()
def elsewhere(tmp_path) -> Path:
    """A working folder outside the repository."""
    assert not tmp_path.resolve().is_relative_to(ROOT)
    return tmp_path


def _user_env() -> dict[str, str]:
    """The environment of a user's shell: none of this checkout on the import path, no display."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "DISPLAY")}


def _pip_env() -> dict[str, str]:
    """pip's: a user's, and pip asks nothing and looks for no newer pip."""
    return {**_user_env(), "PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INPUT": "1"}


def _run(fresh_venv: Path, cwd: Path, *argv: str) -> subprocess.CompletedProcess:
    """``passgraph ARGV`` (or another program of the venv's bin/) run in ``cwd`` as a user would."""
    program, *rest = argv
    proc = subprocess.run([str(fresh_venv / "bin" / program), *rest], capture_output=True, text=True, cwd=cwd,
                          env=_user_env(), timeout=300)
    assert "Traceback" not in proc.stdout + proc.stderr, proc.stderr
    return proc


@pytest.fixture(scope="module")
def installed_examples(fresh_venv, tmp_path_factory) -> Path:
    """The examples folder of the installed package, as its ``examples_dir()`` says."""
    proc = _run(fresh_venv, tmp_path_factory.mktemp("ask"), "python", "-c",
                "from nodegraph.examples import examples_dir; print(examples_dir())")
    assert proc.returncode == 0, proc.stderr
    return Path(proc.stdout.strip())


def test_the_wheels_package_list_is_every_package_of_the_source_tree():
    listed = set(SETUPTOOLS["packages"]) - set(SETUPTOOLS["package-dir"])
    assert listed == set(_package_dirs())
    assert SETUPTOOLS["package-dir"] == {BUNDLED: "examples"}


def test_the_wheel_carries_every_module_data_file_example_and_asset(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    expected = set()
    for dotted, folder in _package_dirs().items():
        for path in folder.iterdir():
            if path.is_file() and path.suffix != ".pyc":
                expected.add(f"{dotted.replace('.', '/')}/{path.name}")
    examples = ROOT / "examples"
    for path in _source_files(examples):
        rel = path.relative_to(ROOT).as_posix()
        if rel not in NOT_SHIPPED:
            expected.add(f"{BUNDLED.replace('.', '/')}/{path.relative_to(examples).as_posix()}")
    assert "nodegraph/schema.json" in expected and "nodegraph/bundled_examples/assets/brick.png" in expected
    assert sorted(expected - names) == []
    shipped = {n for n in names if not n.startswith(f"passgraph-{VERSION}.dist-info/")}
    assert sorted(shipped - expected) == []


def test_the_installed_package_is_imported_from_the_fresh_venv_with_its_examples(fresh_venv, elsewhere):
    code = ("import nodegraph, codegen, nodes, renderer; from nodegraph.examples import examples_dir, list_examples; "
            "print(nodegraph.__file__, codegen.__file__, nodes.__file__, renderer.__file__, examples_dir()); "
            "print(' '.join(list_examples()))")
    proc = _run(fresh_venv, elsewhere, "python", "-c", code)
    assert proc.returncode == 0, proc.stderr
    paths, names = proc.stdout.splitlines()
    for path in paths.split():
        assert Path(path).resolve().is_relative_to(fresh_venv.resolve()), path
    assert paths.split()[-1].endswith("/nodegraph/bundled_examples")
    assert names.split() == sorted(p.stem for p in (ROOT / "examples").glob("*.json"))


def test_version_prints_the_distributions_version(fresh_venv, elsewhere):
    for argv in (("passgraph", "--version"), ("python", "-m", "nodegraph", "--version")):
        proc = _run(fresh_venv, elsewhere, *argv)
        assert (proc.returncode, proc.stdout, proc.stderr) == (0, f"passgraph {VERSION}\n", ""), argv


def test_python_m_nodegraph_runs_the_command_line(fresh_venv, installed_examples, elsewhere):
    proc = _run(fresh_venv, elsewhere, "python", "-m", "nodegraph", "validate", "--no-glslang",
                str(installed_examples / "blur.json"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.endswith("blur.json: ok (3 passes)\n")


@pytest.mark.gl
def test_render_with_no_graph_draws_the_default_example_from_another_folder(fresh_venv, elsewhere):
    proc = _run(fresh_venv, elsewhere, "passgraph", "render")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == f"wrote {Path('out') / 'shadow_mapping.png'}\n"
    size = tuple(json.loads((ROOT / "examples" / "shadow_mapping.json").read_text(encoding="utf-8"))["settings"]["size"])
    with Image.open(elsewhere / "out" / "shadow_mapping.png") as im:
        assert (im.format, im.size) == ("PNG", size)
        assert len(im.convert("RGB").getcolors(maxcolors=1 << 20)) > 10  # a lit scene, not a cleared target


@pytest.mark.gl
def test_render_finds_an_installed_examples_model_and_texture_assets(fresh_venv, installed_examples, elsewhere):
    phong = installed_examples / "phong.json"
    assert "assets/brick_cube.obj" in phong.read_text(encoding="utf-8")
    proc = _run(fresh_venv, elsewhere, "passgraph", "render", str(phong), "-o", "phong.png", "--size", "64x48")
    assert proc.returncode == 0, proc.stderr
    with Image.open(elsewhere / "phong.png") as im:
        assert (im.format, im.size) == ("PNG", (64, 48))


def test_compile_writes_the_shaders_and_plan_of_an_installed_example(fresh_venv, installed_examples, elsewhere):
    from nodegraph.compiler import compile_file

    proc = _run(fresh_venv, elsewhere, "passgraph", "compile",
                str(installed_examples / "shadow_mapping.json"), "-o", "out/")
    assert proc.returncode == 0, proc.stderr
    out = elsewhere / "out"
    assert json.loads((out / "plan.json").read_text(encoding="utf-8"))["passes"]
    # the same shaders as this checkout generates from its own examples/
    sources = compile_file(ROOT / "examples" / "shadow_mapping.json").sources
    assert [s.name for s in sources] == ["shadow_pass", "surface"]
    for s in sources:
        assert (out / f"{s.name}.vert").read_text(encoding="utf-8") == s.vertex.text
        assert (out / f"{s.name}.frag").read_text(encoding="utf-8") == s.fragment.text


def test_validate_accepts_an_installed_example(fresh_venv, installed_examples, elsewhere):
    path = installed_examples / "deferred.json"
    proc = _run(fresh_venv, elsewhere, "passgraph", "validate", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"{path}: ok (")


@pytest.mark.gl
def test_demo_without_a_display_renders_the_default_example(fresh_venv, elsewhere):
    proc = _run(fresh_venv, elsewhere, "passgraph", "demo")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["no display: rendering the example instead of opening the editor",
                                        f"wrote {Path('out') / 'shadow_mapping.png'}"]
    with Image.open(elsewhere / "out" / "shadow_mapping.png") as im:
        assert im.format == "PNG"
