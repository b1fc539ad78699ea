"""Headless rendering to a PNG: the command line's ``render``.

:func:`render_png` makes its own headless EGL context
(:func:`renderer.context.create_headless`), draws an effect with an
:class:`~renderer.effect_renderer.EffectRenderer`, saves the screen
texture and returns the timings and memory figures. Everything it makes,
the context included, is released before it returns.

No GUI code here, and no window: it never attaches to a context it did not make.
"""

from __future__ import annotations

from codegen.errors import RenderError
from codegen.ir import Effect
from renderer.context import create_headless, release
from renderer.effect_renderer import EffectRenderer
from renderer.timing import timings_table


def render_png(effect: Effect, path, size=(800, 600), frames: int = 1, time: float = 0.0, profile: bool = False,
               base_dir=None, sources=None) -> dict:
    """Render an effect headless and save its screen texture as a PNG (the command line's ``render``).

    Frame ``k`` (from 0) is drawn at ``time + k/60`` seconds; the image is
    the last frame. With ``profile`` one more frame is drawn first, untimed,
    so that the timings show the steady state rather than the driver
    compiling shaders on their first draw.

    Parameters
    ----------
    effect : Effect
    path : path
        The PNG to write.
    size : (int, int)
    frames : int
    time : float
    profile : bool
        Time each pass of the last frame (each pass then waits for the GL to
        finish it; see :mod:`renderer.timing`).
    base_dir : path, optional
        Folder for relative model and image paths.
    sources : list of PassSource, optional
        The passes' GLSL as the compile generated it, in pass order
        (:meth:`EffectRenderer.build`); by default the renderer generates it.

    Returns
    -------
    dict
        ``passes`` (rows of pass, node, gpu_ms, cpu_us, query_ms,
        finished_ms; empty without ``profile``), ``total_gpu_ms``,
        ``total_cpu_us``, ``gpu_source`` (with ``profile``: ``"query"`` or
        ``"finished"``, see :mod:`renderer.timing`), ``path``, ``size``,
        ``frames``, ``renderer`` (the GL renderer string) and ``memory``
        (:meth:`EffectRenderer.memory_report`). :func:`renderer.format_profile`
        prints it.

    Raises
    ------
    RenderError, ShaderCompileError, CodegenError
    """
    if frames < 1:
        raise RenderError(f"frames must be at least 1, got {frames}")
    ctx = create_headless()
    try:
        r = EffectRenderer(ctx, effect, size=size, base_dir=base_dir, profile=profile)
        try:
            r.build(sources=sources)
            if profile:
                # llvmpipe compiles shaders on their first draw: time a frame after that one.
                r.frame(time)
            for k in range(frames):
                r.frame(time + k / 60.0)
            r.save_png(path)
            table = timings_table(r.timings, r.timer.gpu_source if profile else None)
            table.update(path=str(path), size=tuple(r.size), frames=frames,
                         renderer=ctx.info.get("GL_RENDERER", ""), memory=r.memory_report())
        finally:
            r.release()
    finally:
        release(ctx)
    return table

