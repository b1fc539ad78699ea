"""Imports point one way: nodegraph -> nodes -> codegen and nodegraph -> renderer -> codegen.

Importing the headless layers (and the command line's headless commands) must
not pull in moderngl or Dear PyGui; no lower layer may import a higher one.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
GL = ("moderngl", "glcontext")
GUI = ("dearpygui",)

# package -> top-level modules it must never import
FORBIDDEN = {
    "codegen": ("nodegraph", "nodes", "renderer", *GL, *GUI),
    "nodes": ("nodegraph", "renderer", *GL, *GUI),
    "renderer": ("nodegraph", "nodes", *GUI),
    "nodegraph": GUI,  # outside nodegraph/editor/, checked below
}


def _imported_in_subprocess(code: str) -> set[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(sorted(m.split('.')[0] for m in sys.modules)))"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return set(proc.stdout.split())


# The road from a graph file to GLSL, and the command line that drives it:
# none of it may need OpenGL (nodegraph modules that drive the renderer may).
HEADLESS_NODEGRAPH = ("document", "links", "fileformat", "json_text", "atomic_write", "migrations", "checks", "expand",
                      "schedule", "lower", "compiler", "builder", "examples", "cli", "cli_report", "validation",
                      "scene_file", "commands", "undo", "clipboard", "limits", "plan")


def _headless_nodegraph_modules() -> list[str]:
    return [f"nodegraph.{m}" for m in HEADLESS_NODEGRAPH if (ROOT / "nodegraph" / f"{m}.py").is_file()]


def test_headless_layers_import_neither_opengl_nor_the_gui():
    modules = ["codegen", "nodes", "nodegraph", *_headless_nodegraph_modules()]
    modules += [f"codegen.{p.stem}" for p in sorted((ROOT / "codegen").glob("*.py")) if p.stem != "__init__"]
    loaded = _imported_in_subprocess("\n".join(f"import {m}" for m in modules))
    assert {"codegen", "nodes", "nodegraph"} <= loaded
    assert loaded.isdisjoint(GL + GUI), sorted(loaded & set(GL + GUI))


def test_the_renderer_imports_no_gui():
    if not (ROOT / "renderer" / "__init__.py").is_file():
        pytest.skip("no renderer package")
    loaded = _imported_in_subprocess("import renderer")
    assert loaded.isdisjoint(GUI)


def _top_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_no_module_imports_a_layer_above_it(package):
    offenders = []
    for path in sorted((ROOT / package).rglob("*.py")):
        if package == "nodegraph" and "editor" in path.relative_to(ROOT / package).parts:
            continue  # the editor is the one place Dear PyGui may be imported
        bad = _top_imports(path) & set(FORBIDDEN[package])
        if bad:
            offenders.append(f"{path.relative_to(ROOT)}: {', '.join(sorted(bad))}")
    assert offenders == []


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> nx.DiGraph:
    """Module -> the project modules it imports (anywhere in it, a function's body too).

    ``from pkg import sub`` counts as importing ``pkg.sub`` when ``sub`` is
    a module, not as importing the package's ``__init__``.
    """
    paths = {_module_name(p): p for pkg in FORBIDDEN for p in (ROOT / pkg).rglob("*.py")}
    graph = nx.DiGraph()
    graph.add_nodes_from(paths)
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, base] if base else up)
                subs = [f"{base}.{alias.name}" for alias in node.names if f"{base}.{alias.name}" in paths]
                targets = subs if len(subs) == len(node.names) else [base, *subs]
            else:
                continue
            graph.add_edges_from((name, t) for t in targets if t in paths and t != name)
    return graph


def test_no_two_modules_import_each_other():
    graph = _import_graph()
    assert len(graph) > 50 and graph.has_edge("nodegraph.compiler", "codegen.glsl")
    cycles = [" -> ".join([*c, c[0]]) for c in nx.simple_cycles(graph)]
    assert cycles == []
