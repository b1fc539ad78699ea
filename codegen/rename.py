"""Renaming identifiers inside GLSL snippets, by whole words.

When combining gives a texture a new name, the snippets that name it (output
code, functions, varying transforms) must say the new name. :class:`Renaming`
rewrites whole identifiers only, and never a member after a ``.``, so
``light.color`` keeps its member when a texture ``color`` is renamed.

Like :mod:`codegen.functions` beside it, this is a scanner over text, not a
GLSL parser: a name in a comment is renamed too, which changes no program.
It never compiles anything or imports OpenGL.
"""

from __future__ import annotations

import re
from collections.abc import Mapping


class Renaming:
    """Old identifier -> new identifier, applied to GLSL code.

    Parameters
    ----------
    names : mapping of str to str
        The identifiers to rename and their new names; at least one.

    Example
    -------
    >>> r = Renaming({"color": "color_2"})
    >>> r.apply("color = vec4(light.color, 1.0) * color;")
    'color_2 = vec4(light.color, 1.0) * color_2;'
    >>> r.finds("fragColor = vec4(1.0);")
    False
    """

    def __init__(self, names: Mapping[str, str]):
        if not names:
            raise ValueError("a renaming needs at least one name")
        self.names = dict(names)
        # longest first, so that a name that begins another is not matched inside it
        alt = "|".join(re.escape(n) for n in sorted(self.names, key=len, reverse=True))
        self._pattern = re.compile(rf"(?<![\w.])(?:{alt})(?!\w)")

    def finds(self, code: str) -> bool:
        """Whether ``code`` names any identifier this renaming changes."""
        return bool(code) and self._pattern.search(code) is not None

    def apply(self, code: str) -> str:
        """``code`` with every renamed identifier replaced; ``code`` itself when it names none."""
        if not self.finds(code):
            return code
        return self._pattern.sub(lambda m: self.names[m.group(0)], code)
