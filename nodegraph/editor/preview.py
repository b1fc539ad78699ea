"""The live preview: compile and render the graph off the UI thread, show the image.

:class:`PreviewWorker` owns a thread with its own headless EGL OpenGL context
(contexts are current per thread, and a context made on Dear PyGui's thread
breaks its drawing, docs/editor.md). Given a copy of the document it compiles
it (GLSL, diagnostics), builds or updates the renderer (which recompiles only
the passes whose source changed), renders a frame and reads it back as
float RGBA. The UI thread picks up results and frames without waiting.

Its Dear PyGui side, the image with the frame time and orbit / zoom / pan by
mouse, is :class:`~nodegraph.editor.preview_panel.PreviewPanel`.

A scene file chosen for the preview (View > Preview scene file...,
:meth:`PreviewPanel.choose_scene`) is shown as ``passgraph render --scene``
shows it (:mod:`nodegraph.scene_file`): the graph's models dropped from the
worker's copy, the file on the built-in ground, fitted, and the viewer
camera fitted to it. The document itself is never changed.

The Effects panel's stack lives on this thread too (``stack_host``, whose
:class:`~nodegraph.editor.stack_host.WorkerStack` part of the worker holds
it): the panel sends commands (:meth:`PreviewWorker.stack_command`), the worker
switches effects through the effect library, whose GL programs are built
on this context, and hands back a ``StackView``. While an effect of the
stack is on the worker still compiles the document (its problems and GLSL
stay current) but draws the library's combination instead.

The worker never touches Dear PyGui or the editor's document: it gets copies
(``nodegraph.expand.copy_document``) and hands back plain results.
"""

from __future__ import annotations

import threading
import time
import traceback
from dataclasses import dataclass, field, replace

import numpy as np

from codegen.diagnostics import Diagnostic, PassgraphError
from nodegraph.compiler import compile_document
from nodegraph.document import Document
from nodegraph.editor.frame_probe import FrameProbe, pass_list
from nodegraph.editor.stack_host import WorkerStack
from nodegraph.scene_file import drop_models, show_scene_file
from nodegraph.validation import merge_passes


@dataclass
class BuildResult:
    """What one build of the graph produced, for the problems and GLSL panels.

    ``sources`` are the compiler's per-pass sources (``name``, ``vertex``,
    ``fragment`` as text); ``log`` the phase-by-phase report.
    """

    serial: int
    diagnostics: list[Diagnostic] = field(default_factory=list)
    sources: list = field(default_factory=list)
    log: str = ""
    compiled: bool = False
    rendered: bool = False
    seconds: float = 0.0
    passes: list = field(default_factory=list)   # frame_probe.PassInfo of the built effect, in frame order


@dataclass(frozen=True)
class PassText:
    """A pass's generated shaders as plain text (whatever shape the compiler returns)."""

    name: str
    vertex: str
    fragment: str


def _text(stage) -> str:
    if stage is None:
        return ""
    return stage if isinstance(stage, str) else str(getattr(stage, "text", stage))


# The renderer is imported on first use: a preview that is off (``render=False``)
# loads no OpenGL at all.
def default_context():
    """A headless OpenGL context, current on the calling (worker) thread."""
    from renderer.context import create_headless

    return create_headless()


def default_renderer(ctx, effect, size, base_dir=None):
    """A renderer for ``effect`` on ``ctx`` (not yet built); relative paths from ``base_dir``."""
    from renderer.effect_renderer import EffectRenderer

    return EffectRenderer(ctx, effect, size, base_dir=base_dir)


class PreviewWorker(WorkerStack):
    """A thread that compiles and renders the latest submitted document.

    Parameters
    ----------
    size : (int, int)
        Preview image size in pixels.
    render : bool
        False compiles only (no OpenGL at all).
    compile_fn, context_fn, renderer_fn : callables
        Injected for tests; the defaults use ``nodegraph.compiler`` and
        ``renderer``.
    """

    def __init__(self, size=(448, 336), render: bool = True, compile_fn=compile_document,
                 context_fn=default_context, renderer_fn=default_renderer):
        self.size = (int(size[0]), int(size[1]))
        self.render_enabled = render
        self.compile_fn = compile_fn
        self.context_fn = context_fn
        self.renderer_fn = renderer_fn
        self.animate = False
        self.frame_ms: float | None = None
        self.status = "waiting for the first build" if render else "preview off"
        self._cv = threading.Condition()
        self._pending: tuple[int, Document] | None = None
        self._camera: list[tuple[str, float, float]] = []
        self._results: list[BuildResult] = []
        self._frame: np.ndarray | None = None
        self._frame_serial = 0
        self._taken_serial = 0
        self._stop = False
        self._ctx = None
        self._renderer = None
        self._render_ok = False
        self._scene_file: str | None = None
        self._renderer_scene: str | None = None   # the scene file the renderer was made for
        self._init_stack()
        #: The effect the preview draws now (after a scene file replaced the graph's scenes), or None.
        self.effect = None
        self._t0 = time.monotonic()
        # called (on the worker thread) when a result or a frame is ready: wakes a paced UI loop
        self.on_ready = None
        self.probe = FrameProbe()   # the frame inspector's captures and per-pass times
        self._thread = threading.Thread(target=self._run, name="passgraph-preview", daemon=True)
        self._thread.start()

    # ---- UI thread side ---------------------------------------------------
    def submit(self, doc: Document, serial: int) -> None:
        """Build ``doc`` (a copy owned by the worker from now on); newer submits replace older ones."""
        with self._cv:
            self._pending = (serial, doc)
            self._cv.notify()

    def camera(self, action: str, a: float, b: float = 0.0) -> None:
        """Queue a camera move: ``"rotate"`` (dx, dy), ``"zoom"`` (d) or ``"pan"`` (dx, dy), in pixels."""
        with self._cv:
            self._camera.append((action, float(a), float(b)))
            self._cv.notify()

    def set_scene_file(self, path: str | None) -> None:
        """Show the model file ``path`` in the preview, as ``render --scene`` does, from the next build on.

        None shows the graph's own scenes again. Submit a document to see it:
        the scene is applied when a build starts.
        """
        with self._cv:
            self._scene_file = None if path is None else str(path)

    @property
    def scene_file(self) -> str | None:
        """The model file the preview shows instead of the graph's scenes, or None."""
        with self._cv:
            return self._scene_file

    def set_animate(self, on: bool) -> None:
        """Render continuously (for effects that use ``time``) or only after changes."""
        with self._cv:
            self.animate = bool(on)
            self._cv.notify()

    def inspect(self, pass_index: int | None, textures: tuple[str, ...] | None = None) -> int:
        """Capture pass ``pass_index``'s textures right after it (None: stop); see ``frame_probe``."""
        with self._cv:
            serial = self.probe.ask(pass_index, textures)
            self._cv.notify()
        return serial

    def results(self) -> list[BuildResult]:
        """Build results finished since the last call, oldest first."""
        with self._cv:
            out, self._results = self._results, []
        return out

    def take_frame(self, out: np.ndarray) -> bool:
        """Copy the newest frame into ``out`` (h*w*4 float32) if there is one not yet taken."""
        with self._cv:
            if self._frame is None or self._frame_serial == self._taken_serial:
                return False
            np.copyto(out, self._frame.reshape(out.shape))
            self._taken_serial = self._frame_serial
        return True

    @property
    def busy(self) -> bool:
        """True while a submitted document waits to be built."""
        with self._cv:
            return self._pending is not None

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the thread and release its OpenGL context; waits up to ``timeout`` seconds."""
        with self._cv:
            self._stop = True
            self._cv.notify()
        self._thread.join(timeout)

    # ---- worker thread ------------------------------------------------------
    def _run(self) -> None:
        try:
            while True:
                with self._cv:
                    while not (self._stop or self._pending or self._camera or self._stack_jobs
                               or (self.animate and self._can_render())
                               or (self.probe.pending and self._can_render())):
                        self._cv.wait()
                    if self._stop:
                        break
                    job, self._pending = self._pending, None
                    moves, self._camera = self._camera, []
                    stacked, self._stack_jobs, sent = self._stack_jobs, [], self._stack_sent
                if stacked:
                    self._run_stack(stacked, sent)
                if job is not None:
                    result = self._build(*job)
                    with self._cv:
                        self._results.append(result)
                if moves and self._can_render():
                    self._apply_camera(moves)
                rendering = self._can_render() and (job is not None or moves or self.animate or bool(stacked))
                if rendering:
                    self._render(timed=job is not None)
                probed = self._can_render() and self._probe(rendering)
                if job is not None or moves or self.animate or probed or stacked:
                    self._notify()   # once per job: the result and its image are shown by one UI frame
                if rendering and self.animate and not moves and job is None:
                    time.sleep(1 / 30)  # an animated preview at 30 fps at most: leave the CPU to the UI
        finally:
            self._release()

    def _build(self, serial: int, doc: Document) -> BuildResult:
        t0 = time.perf_counter()
        res = BuildResult(serial)
        log: list[str] = [f"graph '{doc.name}': {len(doc.nodes)} nodes, {len(doc.links)} links"]
        effect = None
        sources = None
        scene_file = None if self._stack_shown() else self.scene_file   # the stack's effects show their own scenes
        try:
            if scene_file is not None:
                drop_models(doc, scene_file)   # the worker's own copy
                log.append(f"scene file {scene_file}: shown on the built-in ground instead of the graph's scenes")
            compiled = self.compile_fn(doc)
            effect = getattr(compiled, "effect", None)
            if scene_file is not None and effect is not None:
                effect = show_scene_file(effect, scene_file, doc.settings.get("allow_outside_paths") is True, None,
                                         aspect=self.size[0] / self.size[1])
        except PassgraphError as exc:
            effect = None   # not the one compiled either, when showing the scene file failed
            res.diagnostics = list(exc.diagnostics)
            log.append("generating GLSL ... FAILED")
            if self.render_enabled:
                self.status = ("the graph has errors: showing the last good image" if self._frame is not None
                               else "no image until the problems are fixed")
            log.extend(f"  {d.format()}" for d in res.diagnostics)
        except OSError as exc:   # the scene file went away since it was chosen
            effect = None
            res.diagnostics = [Diagnostic(f"preview scene file '{scene_file}': {exc.strerror or exc}")]
            log.append(f"showing the scene file ... FAILED ({exc.strerror or exc})")
            self.status = f"scene file: {exc.strerror or exc}"
        except Exception as exc:  # a compiler bug must not stop the worker: report it as a problem
            res.diagnostics = [Diagnostic(f"internal error while compiling: {type(exc).__name__}: {exc}")]
            log.append(f"generating GLSL ... FAILED ({type(exc).__name__}: {exc})")
            log.append(traceback.format_exc(limit=4))
            self.status = f"build failed: {exc}"
        else:
            res.compiled = True
            sources = getattr(compiled, "sources", None)
            res.diagnostics = list(getattr(compiled, "diagnostics", []) or [])
            res.passes = pass_list(effect, getattr(compiled, "document_node", None)) if effect is not None else []
            res.sources = [PassText(s.name, _text(getattr(s, "vertex", "")), _text(getattr(s, "fragment", "")))
                           for s in sources or []]
            log.append(f"generating GLSL ... OK ({len(res.sources)} passes)")
            for d in res.diagnostics:
                log.append(f"  {d.format()}")
        if self._stack_shown():
            # the graph is compiled for its problems and GLSL; the preview draws the stack
            res.passes = pass_list(self._stack.renderer.current)
            res.rendered = True
            log.append(f"effects stack: showing '{self._stack.stack.current.name}' "
                       f"({self._stack.stack.combined_passes} passes) instead of the graph")
        elif effect is not None and self.render_enabled:
            base_dir = doc.path.parent if doc.path is not None else None
            self._build_renderer(effect, res, log, base_dir, sources, getattr(compiled, "document_node", None),
                                 scene_file)
        res.log = "\n".join(log)
        res.seconds = time.perf_counter() - t0
        return res

    def _build_renderer(self, effect, res: BuildResult, log: list[str], base_dir=None, sources=None,
                        document_node=None, scene_file=None) -> None:
        # the compiler's own sources go to the renderer: the GLSL panel shows exactly what runs
        kw = {"sources": list(sources)} if sources else {}
        self._render_ok = False
        phases: list[str] = []
        try:
            if self._ctx is None:
                self._ctx = self.context_fn()
            # a new scene file gets a new renderer: its viewer camera starts where the fitting put it
            if (self._renderer is None or getattr(self._renderer, "base_dir", None) != base_dir
                    or scene_file != self._renderer_scene):
                if self._renderer is not None:
                    self._renderer.release()
                    self._renderer = None
                r = self.renderer_fn(self._ctx, effect, self.size, base_dir)
                try:
                    r.build(log=phases.append, **kw)
                except BaseException:
                    r.release()
                    raise
                self._renderer = r
                self._renderer_scene = scene_file
                rebuilt = "all passes"
            else:
                names = self._renderer.update(effect, log=phases.append, **kw)
                rebuilt = ", ".join(names) if names else "no pass changed"
            self._render_ok = True
            self.effect = effect
            log.extend(f"  {line}" for line in phases)
            log.append(f"building programs ... OK (recompiled: {rebuilt})")
            res.rendered = True
            self.status = "ok"
        except PassgraphError as exc:
            # a driver's compile error names the node and the line in that node's code; the
            # compile result knows which document node (a macro, say) that node belongs to
            by_pass = getattr(exc, "by_pass", None)
            # a mistake in a function that several passes share: one problem naming the passes
            found = merge_passes(by_pass) if by_pass else list(exc.diagnostics)
            if document_node is not None:
                found = [d if d.owner is not None or d.node is None else replace(d, owner=document_node(d.node))
                         for d in found]
            res.diagnostics = res.diagnostics + found
            log.extend(f"  {line}" for line in phases)
            log.append("building programs ... FAILED")
            log.extend(f"  {d.format()}" for d in found)
            self.status = "shader error: see problems"
            # the renderer keeps the last effect that built; keep showing it
            self._render_ok = self._renderer is not None and getattr(self._renderer, "built", True)
        except ImportError as exc:
            self.render_enabled = False
            self.status = f"no preview: {exc}"
            log.append(f"building programs ... not available ({exc})")
        except Exception as exc:  # a renderer bug must not stop the worker: report it
            self.status = f"preview failed: {exc}"
            log.append(f"building programs ... FAILED ({type(exc).__name__}: {exc})")
            log.append(traceback.format_exc(limit=4))
            if self._ctx is None:
                self.render_enabled = False

    def _apply_camera(self, moves) -> None:
        ctl = getattr(self._drawn(), "camera_controller", None)
        if ctl is None:
            return
        for action, a, b in moves:
            if action == "rotate":
                ctl.rotate(a, b)
            elif action == "zoom":
                ctl.zoom(a)
            elif action == "pan":
                ctl.pan(a, b)

    def _probe(self, rendered: bool) -> bool:
        try:
            return self.probe.answer(self._drawn(), time.monotonic() - self._t0, rendered)
        except Exception as exc:  # the inspector's capture must not stop the preview
            self.status = f"frame capture failed: {exc}"
            return False

    def _render(self, timed: bool = False) -> None:
        try:
            t0 = time.perf_counter()
            drawn = self._drawn()
            if timed:   # the first frame of a build is timed pass by pass, for the frame inspector
                self.probe.time_frame(drawn, time.monotonic() - self._t0)
            else:
                drawn.frame(time.monotonic() - self._t0)
            img = np.asarray(drawn.read_float(), dtype=np.float32)
            self.frame_ms = (time.perf_counter() - t0) * 1000.0
        except Exception as exc:  # keep the last good frame; tell the user why there is no new one
            self.status = f"render failed: {exc}"
            return
        h, w = self.size[1], self.size[0]
        img = img.reshape(h, w, -1)
        if img.shape[2] != 4:
            rgba = np.ones((h, w, 4), np.float32)
            rgba[..., : min(3, img.shape[2])] = img[..., :3]
            if img.shape[2] == 1:
                rgba[..., 1] = rgba[..., 2] = img[..., 0]
            img = rgba
        with self._cv:
            self._frame = np.ascontiguousarray(img)
            self._frame_serial += 1

    def _notify(self) -> None:
        callback = self.on_ready
        if callback is not None:
            callback()

    def _release(self) -> None:
        # the effect stack and the renderer before the context they live in
        for attr in ("_stack", "_renderer", "_ctx"):
            held = getattr(self, attr)
            if held is not None:
                try:
                    held.release()
                except Exception:  # releasing at exit: nothing useful to do with a failure
                    pass
                setattr(self, attr, None)
