"""The moderngl renderer: contexts, scenes, materials, lights, cameras, targets and pass execution.

``renderer.render_png``, ``renderer.format_profile`` and
``renderer.EffectRenderer`` are the entry points the command line and the
editor use; they are imported on first access, so the pure modules
(``renderer.camera``, ``renderer.lights``) load without OpenGL.

This package imports no GUI code and never imports ``nodegraph``.
"""

from __future__ import annotations

__all__ = ["EffectRenderer", "render_png", "format_profile", "create_headless", "attach"]


def __getattr__(name):
    if name == "EffectRenderer":
        from renderer.effect_renderer import EffectRenderer
        return EffectRenderer
    if name == "render_png":
        from renderer.headless import render_png
        return render_png
    if name == "format_profile":
        from renderer.timing import format_profile
        return format_profile
    if name in ("create_headless", "attach"):
        from renderer import context
        return getattr(context, name)
    raise AttributeError(f"module 'renderer' has no attribute {name!r}")
