"""The GLSL targets the generator writes for: one record per target, in a fixed order.

A target is a GLSL dialect and version: what the first lines of every
generated shader say (``#version`` and, for GLSL ES, the default precisions)
and whether it is the embedded dialect. The generator writes these lines,
the glslangValidator check compares a shader's first line with them, and the
file format, the editor and the command line offer the names in this order.
Adding a target is adding one :class:`GlslTarget` to :data:`TARGETS` (and
checking that every example still passes glslangValidator for it: the tests
run over :data:`TARGETS`).

Data only: no OpenGL, no GUI, no imports from other layers.
"""

from __future__ import annotations

from dataclasses import dataclass

from codegen.errors import CodegenError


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
        True for GLSL ES (OpenGL ES and WebGL 2), False for desktop core GLSL.
    """

    name: str
    version_line: str
    precision_lines: tuple[str, ...] = ()
    es: bool = False

    @property
    def header_lines(self) -> tuple[str, ...]:
        """The lines every shader for this target starts with: the version line, then the precisions."""
        return (self.version_line, *self.precision_lines)


#: Every target, in the order the file format, the editor and the command line list them.
TARGETS: tuple[GlslTarget, ...] = (
    GlslTarget("330", "#version 330 core"),
    GlslTarget("410", "#version 410 core"),
    GlslTarget("420", "#version 420 core"),
    GlslTarget("450", "#version 450 core"),
    GlslTarget("300es", "#version 300 es",
               ("precision highp float;", "precision highp int;", "precision highp sampler2D;"), es=True),
)

#: The target of a graph that names none (a new document, an effect built in code).
DEFAULT_TARGET = "330"

_BY_NAME = {t.name: t for t in TARGETS}


def target_names() -> tuple[str, ...]:
    """The names of :data:`TARGETS`, in order: ``("330", "410", "420", "450", "300es")``."""
    return tuple(_BY_NAME)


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
    codegen.errors.CodegenError: unknown GLSL target '460': expected one of 330, 410, 420, 450, 300es
    """
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):  # TypeError: an unhashable name, from a hand-written file say
        raise CodegenError(f"unknown GLSL target '{name}': expected one of {', '.join(_BY_NAME)}") from None
