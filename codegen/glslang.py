"""Checking generated shaders with glslangValidator, the Khronos reference compiler, and writing SPIR-V.

``glslangValidator`` is an external program (Debian package
``glslang-tools``); this module runs it on one shader, with the options the
target's record names (``-V``, SPIR-V for Vulkan, for the ``vulkan`` target),
and maps its log through the shader's line map, so each error names the node
and the line of its code. It is how a graph is checked for every target on a
machine with no OpenGL, and how ``passgraph compile --spirv`` writes ``.spv``
files: this module never imports OpenGL.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from codegen.errors import Diagnostic, ShaderCompileError
from codegen.linemap import PassSource, ShaderSource, map_log
from codegen.targets import TARGETS, get_target

EXECUTABLE = "glslangValidator"
_SUFFIX = {"vertex": "vert", "fragment": "frag"}
_COMPILE_FAILED = re.compile(r"^ERROR: \d+ compilation errors?\.", re.MULTILINE)
_LINK_STEP = re.compile(r"^ERROR: Linking \w+ stage:.*$", re.MULTILINE)


class GlslangNotFound(ShaderCompileError):
    """glslangValidator is not installed, so shaders cannot be checked without OpenGL."""


def available() -> bool:
    """True when glslangValidator can be run."""
    return shutil.which(EXECUTABLE) is not None


def check(source: ShaderSource, target: str, timeout: float = 30.0) -> list[Diagnostic]:
    """Compile one generated shader with glslangValidator and return its problems.

    The validator runs with the options of the target's record
    (:attr:`codegen.targets.GlslTarget.glslang_options`): ``-V`` for
    ``vulkan``, which compiles to SPIR-V and so checks Vulkan's rules (every
    uniform in a block, locations and bindings on everything); the module it
    writes is thrown away (:func:`write_spirv` keeps it).

    Parameters
    ----------
    source : ShaderSource
        The shader; its ``stage`` picks the file suffix (``.vert``/``.frag``).
    target : str
        The name of the GLSL target it was generated for
        (:data:`codegen.targets.TARGETS`); its ``#version`` line must be the
        first line of the source.
    timeout : float
        Seconds before the validator is given up on.

    Returns
    -------
    list of Diagnostic
        Empty when the shader is accepted; otherwise errors and warnings
        mapped to nodes (:func:`codegen.linemap.map_log`), or one error when
        the validator does not finish within ``timeout``.

    Raises
    ------
    GlslangNotFound
        When glslangValidator is not installed.
    CodegenError
        When ``target`` is not a known target.
    ValueError
        When the source was not generated for ``target`` (a caller's mistake).
    """
    return _run(source, target, timeout, None)


def write_spirv(source: ShaderSource, target: str, path, timeout: float = 30.0) -> list[Diagnostic]:
    """Compile one generated shader to SPIR-V with ``glslangValidator -V`` and write it to ``path``.

    Parameters
    ----------
    source : ShaderSource
        The shader, generated for ``target``.
    target : str
        A target glslangValidator compiles to SPIR-V (its record's
        :attr:`~codegen.targets.GlslTarget.spirv`; ``"vulkan"``).
    path : path
        The ``.spv`` file to write; written only when the shader compiles.
    timeout : float
        Seconds before the validator is given up on.

    Returns
    -------
    list of Diagnostic
        As :func:`check`: empty when the shader compiled and ``path`` was written.

    Raises
    ------
    GlslangNotFound
        When glslangValidator is not installed.
    ValueError
        When ``target`` is not compiled to SPIR-V, or the source was not generated for it.
    OSError
        When ``path`` cannot be written.
    """
    if not get_target(target).spirv:
        spirv = ", ".join(t.name for t in TARGETS if t.spirv)
        raise ValueError(f"target {target!r} is not compiled to SPIR-V; generate for a SPIR-V target ({spirv})")
    return _run(source, target, timeout, Path(path))


def _run(source: ShaderSource, target: str, timeout: float, output: Path | None) -> list[Diagnostic]:
    """Run glslangValidator on ``source`` with the target's options; copy its SPIR-V to ``output`` if given."""
    glsl_target = get_target(target)
    version = glsl_target.version_line
    first = source.text.split("\n", 1)[0].strip()
    if first != version:
        raise ValueError(f"the {source.stage} shader starts with {first!r}, not {version!r} of target {target!r}")
    exe = shutil.which(EXECUTABLE)
    if exe is None:
        raise GlslangNotFound(f"{EXECUTABLE} not found: install Debian's glslang-tools to check shaders "
                              f"without OpenGL")
    if source.stage not in _SUFFIX:
        raise ValueError(f"unknown shader stage {source.stage!r}: expected 'vertex' or 'fragment'")
    with tempfile.TemporaryDirectory(prefix="passgraph-glslang-") as folder:
        name = f"shader.{_SUFFIX[source.stage]}"
        # A character UTF-8 cannot encode (a lone surrogate) becomes '?': the
        # validator then reports it in place instead of the write failing.
        Path(folder, name).write_bytes(source.text.encode("utf-8", errors="replace"))
        # SPIR-V targets write a module even when only checked: into this folder, under a name of ours
        spv = ["-o", "shader.spv"] if glsl_target.spirv else []
        # run inside the folder with a relative name, so the log never holds a path
        try:
            done = subprocess.run([exe, *glsl_target.glslang_options, *spv, name], cwd=folder, capture_output=True,
                                  timeout=timeout)
        except subprocess.TimeoutExpired:
            return [Diagnostic(f"{source.stage} shader: {EXECUTABLE} did not finish within {timeout:g} s")]
        if output is not None and done.returncode == 0:
            output.write_bytes(Path(folder, "shader.spv").read_bytes())
    log = _decoded(done.stdout) + _decoded(done.stderr)
    if _COMPILE_FAILED.search(log):
        # -V links the one stage after compiling it; a stage that did not compile then has no
        # entry point, which repeats the real error without a line
        log = _LINK_STEP.sub("", log)
    found = map_log(log, source)
    if done.returncode != 0 and not any(d.severity == "error" for d in found):
        # the validator failed without a message we can read: keep its words
        found.append(Diagnostic(f"{source.stage} shader: {EXECUTABLE} failed (exit {done.returncode}): "
                                f"{' '.join(log.split())[:300]}"))
    return found


def _decoded(output: bytes) -> str:
    """The validator's output as text, whatever bytes it holds.

    It quotes the shader's bytes in its messages, and it tokenises bytes, not
    characters: a quoted non-ASCII character may be cut in the middle of its
    UTF-8 sequence. Undecodable bytes become U+FFFD instead of an exception.
    """
    return output.decode("utf-8", errors="replace").replace("\r\n", "\n").replace("\r", "\n")


def check_pass(source: PassSource, target: str) -> list[Diagnostic]:
    """:func:`check` both shaders of a pass, vertex first."""
    return check(source.vertex, target) + check(source.fragment, target)
