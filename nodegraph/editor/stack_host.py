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
:class:`~nodegraph.editor.effect_stack.StackView`.

:class:`WorkerStack` is the preview worker's side of it (``PreviewWorker``
is one): the queue of commands the UI thread sends, the host made on the
first command, and which renderer the preview draws (the stack's
combination while an effect is on, else the graph's). Nothing here
touches Dear PyGui.
"""

from __future__ import annotations

import time
from dataclasses import replace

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


class WorkerStack:
    """The Effects stack's part of the preview worker: commands in, ``StackView`` out, and what is drawn.

    Mixed into ``PreviewWorker``, which provides ``_cv`` (the condition
    guarding what the threads share), ``_ctx``, ``context_fn``,
    ``render_enabled``, ``size``, ``status``, ``_t0`` and the graph's
    ``_renderer`` / ``_render_ok``, and calls :meth:`_init_stack` in its
    constructor and :meth:`_run_stack` on its thread.
    """

    def _init_stack(self) -> None:
        self._stack_jobs: list = []               # Effects panel commands not yet run
        self._stack_sent = 0
        self._stack_view = None                   # the newest StackView not yet taken
        self._stack = None                        # StackHost, made on the first command

    # ---- UI thread side ---------------------------------------------------
    def stack_command(self, name: str, *args) -> int:
        """Queue an Effects stack command (an ``EffectStack`` method and its arguments); returns its serial.

        The worker runs it, shows the stack's combination when an effect is
        on (the graph when none is) and publishes a ``StackView`` with that
        serial (:meth:`stack_view`).
        """
        with self._cv:
            self._stack_sent += 1
            self._stack_jobs.append((name, args))
            self._cv.notify()
            return self._stack_sent

    def stack_view(self):
        """The newest ``StackView`` not yet taken, or None."""
        with self._cv:
            view, self._stack_view = self._stack_view, None
        return view

    # ---- worker thread ------------------------------------------------------
    def _stack_shown(self) -> bool:
        return self._stack is not None and self._stack.drawn is not None

    def _drawn(self):
        """The renderer the preview draws: the stack's combination while one is on, else the graph's."""
        return self._stack.drawn if self._stack_shown() else self._renderer

    def _can_render(self) -> bool:
        return self._stack_shown() or (self._render_ok and self._renderer is not None)

    def _run_stack(self, commands, serial: int) -> None:
        if self._stack is None:
            if self.render_enabled and self._ctx is None:
                try:
                    self._ctx = self.context_fn()
                except Exception as exc:  # no OpenGL: the stack still combines
                    self.status = f"no preview: {exc}"
            try:
                self._stack = StackHost(self._ctx if self.render_enabled else None, self.size)
            except Exception as exc:  # no library renderer here: the stack still combines
                self.status = f"effects stack without a preview: {exc}"
                self._stack = StackHost(None, self.size)
        try:
            view = self._stack.run(commands, serial, time.monotonic() - self._t0)
        except ValueError as exc:   # a command the stack does not know: the panel's mistake, reported
            view = replace(self._stack.stack.view(serial), render_error=str(exc))
        if view.render_error:
            self.status = "effects stack: see the Effects panel"
        elif self.status.startswith("effects stack"):
            self.status = "ok"
        with self._cv:
            self._stack_view = view
