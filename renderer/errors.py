"""The renderer's error: an effect it cannot run, with the node each problem belongs to.

No GUI here; the renderer's modules raise it, the command line and the editor
print its diagnostics.
"""

from __future__ import annotations

from codegen.diagnostics import PassgraphError


class RenderError(PassgraphError):
    """The renderer cannot run an effect: no OpenGL context, a model or image that cannot be read, a framebuffer that is not complete."""
