"""What ``passgraph validate`` checks beyond the compile, with no OpenGL.

The files a graph names must be there and load (images by Pillow, models
by trimesh), and the generated shaders compile with glslangValidator when
it is installed; every problem found in several passes is one diagnostic
naming them. This module must never import moderngl or the GUI: validating
needs neither a GPU nor a display.
"""

from __future__ import annotations

import dataclasses
import re
import sys

from codegen import glslang
from codegen.data_textures import DataTextureError, texels
from codegen.diagnostics import Diagnostic
from codegen.ir import Effect, ModelSpec
from codegen.paths import BUILTIN_PREFIX, file_problem
from nodegraph.cli_report import load_and_compile, report

# "fragment shader line 57" in a mapped glslang message (codegen.linemap): the same
# error of a shared function sits on a different generated line in each pass
_SHADER_LINE = re.compile(r"^((?:vertex|fragment) shader) line \d+")


def merge_passes(found: list[tuple[str, list[Diagnostic]]]) -> list[Diagnostic]:
    """One diagnostic per node, line and message, naming the passes it was found in.

    Parameters
    ----------
    found : list of (str, list of Diagnostic)
        Each pass's name with the problems its shaders gave, in pass order.

    Returns
    -------
    list of Diagnostic
        In order of first appearance, each message ending ``(in pass A)`` or
        ``(in passes A, B)``. Problems that differ only in the generated
        shader's line number (a shared function sits lower in one pass than
        in another) are one problem; their message then names the stage but
        no shader line.
    """
    groups: dict[tuple, list[tuple[str, Diagnostic]]] = {}
    for name, diagnostics in found:
        for d in diagnostics:
            key = (d.severity, d.node, d.line, _SHADER_LINE.sub(r"\1", d.message))
            groups.setdefault(key, []).append((name, d))
    merged = []
    for key, hits in groups.items():
        passes = list(dict.fromkeys(name for name, _ in hits))
        first = hits[0][1]
        message = first.message if all(d.message == first.message for _, d in hits) else key[3]
        where = f"pass {passes[0]}" if len(passes) == 1 else f"passes {', '.join(passes)}"
        merged.append(dataclasses.replace(first, message=f"{message} (in {where})"))
    return merged


def shader_problems(result) -> list[Diagnostic]:
    """The generated shaders compiled by glslangValidator, problems mapped to nodes, one per node and message."""
    return merge_passes([(source.name, glslang.check_pass(source, result.target)) for source in result.sources])


def _image_problem(path: str) -> str | None:
    """Why Pillow cannot read the image file at ``path`` (None when it can): no OpenGL needed."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            image.verify()
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        # verify() raises SyntaxError for a broken chunk, as Pillow's parsers do
        return f"cannot be read as an image: {exc}"
    return None


def _model_problem(model: ModelSpec) -> str | None:
    """Why the model file cannot be loaded (None when it can), in words naming the file.

    It is read whole, as a render reads it, by
    :func:`renderer.model_files.load_model_file` (trimesh, no OpenGL),
    with the model's path policy for the files it names.
    """
    from renderer.errors import RenderError
    from renderer.model_files import load_model_file

    try:
        load_model_file(model.source, model.paths)
    except RenderError as exc:
        return exc.message
    return None


def file_problems(effect: Effect) -> list[Diagnostic]:
    """The image and model files of ``effect`` that a render could not open: missing, folders, or unreadable.

    Files that are there are also read (Pillow for images, trimesh for
    models: no OpenGL), so a corrupt PNG or a broken OBJ is found before a
    render.
    """
    found = []
    for tex in effect.textures.values():
        if tex.data is not None and tex.data.kind == "file":
            try:
                texels(tex)
            except DataTextureError as exc:
                found.append(Diagnostic(f"data path of node '{tex.origin}': {exc}", node=tex.origin))
        for face, path in zip(("+x", "-x", "+y", "-y", "+z", "-z"), tex.faces):
            problem = file_problem(path) or _image_problem(path)
            if problem is not None:
                found.append(Diagnostic(f"face {face} path '{path}' of node '{tex.origin}' {problem}", node=tex.origin))
        if tex.image is None:
            continue
        problem = file_problem(tex.image) or _image_problem(tex.image)
        if problem is not None:
            found.append(Diagnostic(f"image path '{tex.image}' of node '{tex.origin}' {problem}", node=tex.origin))
    for scene in effect.scenes.values():
        for i, model in enumerate(scene.models):
            if model.source.startswith(BUILTIN_PREFIX):
                continue
            problem = file_problem(model.source)
            if problem is not None:
                found.append(Diagnostic(f"model {i} source '{model.source}' of node '{scene.id}' {problem}",
                                        node=scene.id))
            elif (reason := _model_problem(model)) is not None:
                found.append(Diagnostic(f"model {i} of node '{scene.id}' cannot be loaded: {reason}", node=scene.id))
    return found


def cmd_validate(args) -> int:
    """``passgraph validate [--glsl T] GRAPH...``: file format, graph checks, files, scheduling and code generation.

    The files the graph names must be there (no folders) and load (images
    by Pillow, models by trimesh), and the generated shaders are also
    compiled by glslangValidator when it is installed, so GLSL mistakes
    inside function code are found with no OpenGL. ``--glsl`` generates and
    checks for that target instead of each graph's ``settings.glsl``.
    """
    status = 0
    compile_shaders = not args.no_glslang and glslang.available()
    if not args.no_glslang and not compile_shaders:
        print("passgraph: note: glslangValidator not found, so the generated GLSL is not compiled "
              "(install Debian's glslang-tools)", file=sys.stderr)
    for path in args.graphs:
        doc, result, failed = load_and_compile(path, args.glsl)
        if result is None:
            status = max(status, failed)
            continue
        diagnostics = list(result.diagnostics) + file_problems(result.effect)
        if compile_shaders:
            diagnostics += shader_problems(result)
        if report(path, diagnostics, doc):
            status = 1
            continue
        culled = f", {len(result.schedule.culled)} culled" if result.schedule and result.schedule.culled else ""
        checked = ", GLSL compiled by glslangValidator" if compile_shaders else ""
        count = len(result.effect.passes)
        print(f"{path}: ok ({count} pass{'' if count == 1 else 'es'}{culled}{checked})")
    return status
