"""The GLSL targets the generator writes for: one record per target, in a fixed order.

A target is a GLSL dialect and version and everything the generator writes
differently for it: the first lines of every shader (``#version`` and, for
GLSL ES, the default precisions), whether vertex inputs and interpolated
values carry ``layout(location = N)``, whether samplers and uniform blocks
carry their binding (``layout(binding = N)``, or ``layout(set = S, binding =
N)`` for Vulkan), whether uniforms may stand outside a block, the built-in
names the vertex stage renames, how glslangValidator checks it and which
target the OpenGL renderer draws in its place when OpenGL cannot compile it.
The generator reads these fields and never a target's name; the
glslangValidator check, the file format, the editor and the command line
offer the names in this order. Adding a target is adding one
:class:`GlslTarget` to :data:`TARGETS` (and checking that every example
still passes glslangValidator for it: the tests run over :data:`TARGETS`).

Data only: no OpenGL, no GUI, no imports from other layers.
"""

from __future__ import annotations

from dataclasses import dataclass

from codegen.diagnostics import CodegenError


@dataclass(frozen=True)
class GlslTarget:
    """One GLSL target.

    Parameters
    ----------
    name : str
        What a graph's ``settings.glsl``, ``--glsl`` and the API call it
        (``"330"``, ``"300es"``).
    version_line : str
        The first line of every shader for it (``"#version 330 core"``).
    precision_lines : tuple of str
        Default-precision statements that follow the version line, one a
        line, in both stages (GLSL ES has no default float precision in the
        fragment stage).
    es : bool
        True for GLSL ES (OpenGL ES and WebGL 2), False for desktop GLSL.
    explicit_locations : bool
        Write ``layout(location = N)`` on every vertex input and every
        interpolated output and input (the same N in both stages). Fragment
        outputs carry their location on every target.
    explicit_bindings : bool
        Write the binding of every sampler (its texture unit) and uniform
        block (its binding point) into the GLSL, ``layout(binding = N)``.
    descriptor_set : int or None
        For Vulkan GLSL: the descriptor set every sampler and block is in,
        written as ``layout(set = S, binding = N)``; samplers and blocks then
        share one numbering, as descriptors of one set do. None for OpenGL,
        where texture units and block binding points are separate.
    loose_uniforms : bool
        Uniforms may stand outside a block (``uniform mat4 mvp_matrix;``).
        When False they are gathered into one std140 block named
        ``PassUniforms`` with no instance name, so code names them as before.
    vertex_defines : tuple of str
        Preprocessor lines the vertex stage starts with (after its header
        comment), giving OpenGL's built-in names their meaning on this
        target (Vulkan GLSL calls ``gl_VertexID`` ``gl_VertexIndex``).
    glslang_options : tuple of str
        Options glslangValidator checks this target's shaders with:
        ``("-V",)`` compiles them to SPIR-V for Vulkan, which is stricter.
    drawn_as : str or None
        The target the OpenGL renderer generates and draws instead, for a
        target OpenGL cannot compile (Vulkan GLSL); None when the renderer
        draws this target's own shaders.
    """

    name: str
    version_line: str
    precision_lines: tuple[str, ...] = ()
    es: bool = False
    explicit_locations: bool = False
    explicit_bindings: bool = False
    descriptor_set: int | None = None
    loose_uniforms: bool = True
    vertex_defines: tuple[str, ...] = ()
    glslang_options: tuple[str, ...] = ()
    drawn_as: str | None = None

    @property
    def header_lines(self) -> tuple[str, ...]:
        """The lines every shader for this target starts with: the version line, then the precisions."""
        return (self.version_line, *self.precision_lines)

    @property
    def spirv(self) -> bool:
        """True when glslangValidator compiles this target to SPIR-V (``-V``), so ``.spv`` files can be written."""
        return "-V" in self.glslang_options


_ES_PRECISIONS = ("precision highp float;", "precision highp int;", "precision highp sampler2D;")

#: Every target, in the order the file format, the editor and the command line list them.
TARGETS: tuple[GlslTarget, ...] = (
    GlslTarget("330", "#version 330 core"),
    GlslTarget("410", "#version 410 core"),
    GlslTarget("420", "#version 420 core", explicit_locations=True, explicit_bindings=True),
    GlslTarget("450", "#version 450 core", explicit_locations=True, explicit_bindings=True),
    GlslTarget("300es", "#version 300 es", _ES_PRECISIONS, es=True),
    GlslTarget("vulkan", "#version 450", explicit_locations=True, explicit_bindings=True, descriptor_set=0,
               loose_uniforms=False,
               vertex_defines=("#define gl_VertexID gl_VertexIndex", "#define gl_InstanceID gl_InstanceIndex"),
               glslang_options=("-V",), drawn_as="450"),
)

#: The target of a graph that names none (a new document, an effect built in code).
DEFAULT_TARGET = "330"

_BY_NAME = {t.name: t for t in TARGETS}


def target_names() -> tuple[str, ...]:
    """The names of :data:`TARGETS`, in order: ``("330", "410", "420", "450", "300es", "vulkan")``."""
    return tuple(_BY_NAME)


def drawn_target(name: str) -> str:
    """The name of the target an OpenGL renderer draws for target ``name``: its ``drawn_as``, else ``name``.

    A caller that generates GLSL only to draw it generates for this target,
    so the renderer draws what it was handed and generates nothing again.

    Raises
    ------
    CodegenError
        When no target has that name.

    Examples
    --------
    >>> drawn_target("vulkan"), drawn_target("300es")
    ('450', '300es')
    """
    target = get_target(name)
    return target.drawn_as or target.name


def get_target(name: str) -> GlslTarget:
    """The target called ``name``.

    Raises
    ------
    CodegenError
        When no target has that name; the message lists the known ones.

    Examples
    --------
    >>> get_target("300es").version_line
    '#version 300 es'
    >>> get_target("460")
    Traceback (most recent call last):
    ...
    codegen.diagnostics.CodegenError: unknown GLSL target '460': expected one of 330, 410, 420, 450, 300es, vulkan
    """
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):  # TypeError: an unhashable name, from a hand-written file say
        raise CodegenError(f"unknown GLSL target '{name}': expected one of {', '.join(_BY_NAME)}") from None
