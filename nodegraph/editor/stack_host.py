"""The effect stack on the preview thread: an EffectStack whose library builds GL programs there.

:class:`StackHost` owns the Effects panel's :class:`~nodegraph.editor.effect_stack.EffectStack`
on the preview worker's thread. With OpenGL its library is the one of a
:class:`renderer.library.LibraryRenderer` on the worker's context: adding an
effect generates its GLSL and compiles its programs, a new combination
compiles only its new passes, and a cached combination keeps its programs,
so switching back to it compiles nothing. Without OpenGL (a preview that is
off) the library only combines, and the panel still shows pass counts,
the merge log and the effects lost. Either way the library culls the passes
nothing on screen depends on, as ``passgraph combine`` does.

The panel sends commands (the names of ``EffectStack`` methods with their
arguments); :meth:`StackHost.run` applies them in order and returns a
:class:`~nodegraph.editor.effect_stack.StackView`. Nothing here touches Dear PyGui.
"""

from __future__ import annotations

from codegen.diagnostics import PassgraphError
from codegen.library import EffectLibrary
from nodegraph.editor.effect_stack import EffectStack, StackView

#: the EffectStack methods the panel may ask for
COMMANDS = ("add_file", "set_enabled", "move", "remove")
CACHE_SIZE = 8


class StackHost:
    """The stack and, with OpenGL, its :class:`LibraryRenderer` (see the module notes).

    Parameters
    ----------
    ctx : moderngl.Context or None
        The preview worker's context (current on the calling thread); None: combine only.
    size : (int, int)
        The preview size.
    """

    def __init__(self, ctx=None, size=(448, 336)):
        self.renderer = None      # the LibraryRenderer, with OpenGL
        if ctx is not None:
            from renderer.library import LibraryRenderer

            self.renderer = LibraryRenderer(ctx, size=size, cache_size=CACHE_SIZE, cull=True)
            library = self.renderer.library
        else:
            library = EffectLibrary(cache_size=CACHE_SIZE, cull=True)
        self.stack = EffectStack(library)
        self.shown = False        # the combination is on the LibraryRenderer's screen

    def run(self, commands, serial: int, time: float = 0.0) -> StackView:
        """Apply ``commands`` (``(name, args)`` pairs) in order and show the result; returns the new view.

        Never raises for what the library or the renderer does: a failure
        is the view's ``render_error``.

        Raises
        ------
        ValueError
            A command that is not an ``EffectStack`` method the panel may call.
        """
        for name, _ in commands:
            if name not in COMMANDS:
                raise ValueError(f"unknown effect stack command '{name}'")
        try:
            return self._run(commands, serial, time)
        except Exception as exc:  # a library or renderer bug must not stop the preview thread
            self.shown = False
            return self.stack.view(serial, None, f"internal error: {type(exc).__name__}: {exc}")

    def _run(self, commands, serial: int, time: float) -> StackView:
        lr = self.renderer
        if lr is not None:
            lr.last_compiled = []
        for name, args in commands:
            try:
                getattr(self.stack, name)(*args)
            except KeyError:      # an entry removed since the panel drew it: nothing to do
                pass
        error = ""
        self.shown = False
        if lr is not None and self.stack.on:
            if lr.renderer is None:
                # relative model and image paths: from the folder of the first file shown
                lr.base_dir = self.stack.base_dir
            try:
                self.shown = lr.frame(time)   # follows the library's current combination
            except PassgraphError as exc:
                error = "\n".join(d.format() for d in exc.diagnostics) or str(exc)
        compiled = list(lr.last_compiled) if lr is not None else None
        return self.stack.view(serial, compiled, error)

    @property
    def drawn(self):
        """The EffectRenderer drawing the combination, or None when it is not shown."""
        return self.renderer.renderer if self.shown and self.renderer is not None else None

    def release(self) -> None:
        """Release the programs and the renderer (on the worker's thread)."""
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None
        self.shown = False
