"""EffectRenderer: runs an effect's passes with moderngl, frame after frame.

Building an effect: take each pass's GLSL as the compile generated it (the
``sources`` of :meth:`EffectRenderer.build`; only a caller that has none
leaves the renderer to generate it, ``codegen.glsl.generate_pass``), take its
program from the :class:`~renderer.programs.ProgramCache`, allocate
the textures (:class:`~renderer.targets.Targets`, aliasing transient ones),
load the scenes (:class:`~renderer.scene_cache.SceneCache`), and make each
pass's framebuffer, texture units, uniform buffers and vertex arrays
(:func:`renderer.pass_runtime.make_pass`), bound by the binding table that
came with each source. A phase log reports each step, one line per pass and
phase. An effect whose target OpenGL cannot compile (``vulkan``) is drawn
from the GLSL of the target its record names instead
(:attr:`codegen.targets.GlslTarget.drawn_as`, ``450``): from the given
sources when they were generated for that target
(:func:`codegen.targets.drawn_target`), else generated here.

Drawing a frame: resolve the cameras for it (:mod:`renderer.frame_cameras`)
and draw every pass in order (:func:`renderer.pass_runtime.run_pass`).
Reading back: any texture of the effect as bytes or floats, or as a PNG.

This module owns the renderer's lifecycle (build, update, resize, release),
the frame loop and readback; how one pass is made and drawn lives in
:mod:`renderer.pass_runtime`, uniform binding in :mod:`renderer.uniforms`.
It drives OpenGL through moderngl and :mod:`renderer.gl`; it never imports
GUI code. The editor embeds it by passing a context from
:func:`renderer.context.attach`.
"""

from __future__ import annotations

import time as _time
from pathlib import Path

import moderngl
import numpy as np

from codegen.diagnostics import CodegenError, PassgraphError, ShaderCompileError
from codegen.glsl import generate_pass
from codegen.ir import CameraSpec, Effect
from codegen.linemap import PassSource
from codegen.targets import get_target
from renderer import gl as G
from renderer.camera import Camera, FreeFlyController, OrbitController
from renderer.context import check_thread
from renderer.errors import RenderError
from renderer.frame_cameras import FrameCameras, all_cameras
from renderer.cube_targets import run_cube_pass
from renderer.pass_runtime import FrameContext, PassRuntime, attach_targets, make_pass, run_pass
from renderer.programs import Log, ProgramCache, phase
from renderer.scene_cache import SceneCache
from renderer.state import StateCache
from renderer.targets import Targets, park_framebuffer
from renderer.timing import PassTimer, PassTiming


class EffectRenderer:
    """Render an effect (the pass IR) with moderngl.

    Parameters
    ----------
    ctx : moderngl.Context
        From :func:`renderer.context.create_headless` or :func:`renderer.context.attach`.
    effect : Effect
    size : (int, int), optional
        The viewport in pixels; defaults to ``effect.size``.
    base_dir : path, optional
        Folder for relative model and image paths.
    aliasing : bool
        Let transient textures whose lifetimes do not overlap share memory.
    profile : bool
        Time every pass (GPU timer queries, finished and CPU time); see
        :attr:`timings` and :mod:`renderer.timing`. Each profiled pass waits
        for the GL to finish (``glFinish``) before and after it, so profile
        only to measure: normal frames never wait.

    Notes
    -----
    The renderer binds its own framebuffers through moderngl.
    :meth:`release` binds again the framebuffer that was bound before the
    renderer last built or drew (the default framebuffer when that one is
    gone), so moderngl never re-binds a framebuffer the renderer deleted.

    Examples
    --------
    >>> ctx = renderer.context.create_headless()            # doctest: +SKIP
    >>> r = EffectRenderer(ctx, compile_file("examples/shadow_mapping.json").effect)  # doctest: +SKIP
    >>> r.build(log=print); r.frame(); r.save_png("shadow.png")                       # doctest: +SKIP
    """

    def __init__(self, ctx, effect: Effect, size: tuple[int, int] | None = None, base_dir=None,
                 aliasing: bool = True, profile: bool = False):
        self.ctx = ctx
        self.effect = effect
        self.size = tuple(int(x) for x in (size or effect.size))
        self.base_dir = base_dir
        self.aliasing = aliasing
        self.profile = profile
        self.gl = G.GL.get()
        self.state = StateCache(self.gl)
        self.programs = ProgramCache(ctx)
        self.timer = PassTimer(ctx, profile)
        self.targets: Targets | None = None
        self.timings: list[PassTiming] = []
        self.frame_index = 0
        self.last_rebuilt: list[str] = []
        self._passes: list[PassRuntime] = []
        self._scenes = SceneCache(ctx, base_dir)
        self._program_owner: dict[str, int] = {}
        self._start = _time.perf_counter()
        self._white = None
        # The framebuffer bound before the renderer drew (bound again by release()), and
        # the one the renderer itself left bound (so the two are told apart).
        self._outer_fbo: moderngl.Framebuffer | None = None
        self._left_bound: moderngl.Framebuffer | None = None
        cameras = all_cameras(effect)
        viewer = next((c for c in cameras.values() if c.mode == "viewer"), CameraSpec(id="viewer"))
        self.viewer_camera = Camera.from_spec(viewer)
        self.camera_controller = OrbitController(self.viewer_camera)
        self._fly: FreeFlyController | None = None
        self._cameras = FrameCameras(effect, cameras, self.viewer_camera, self._scenes.bounds)

    # ------------------------------------------------------------------ public API
    @property
    def fly_controller(self) -> FreeFlyController:
        """Free-fly controls for the same viewer camera (made on first use)."""
        if self._fly is None:
            self._fly = FreeFlyController(self.viewer_camera)
        return self._fly

    @property
    def built(self) -> bool:
        return self.targets is not None

    def build(self, log: Log = None, sources: list[PassSource] | None = None) -> None:
        """Generate, compile and link every pass and create its GL objects.

        Parameters
        ----------
        log : callable, optional
            Receives the phase log, one line per call.
        sources : list of PassSource, optional
            The GLSL of every pass, in pass order, already generated (and so
            validated) by :func:`codegen.glsl.generate_pass` for this effect's
            target, with their binding tables; the renderer then generates
            nothing. By default each pass is generated here. For a target
            OpenGL cannot compile, give the sources of the target that draws
            in its place (:func:`codegen.targets.drawn_target`); sources of
            the target itself are checked and set aside, and the passes are
            generated for the target that draws.

        Raises
        ------
        CodegenError, ShaderCompileError, RenderError
            With diagnostics naming the node; the renderer keeps whatever it
            had built before (nothing on a first build). RenderError too when
            ``sources`` do not match the passes one to one.
        """
        self._rebuild(self.effect, log, sources)

    def update(self, effect: Effect, log: Log = None, sources: list[PassSource] | None = None) -> list[str]:
        """Switch to an edited effect, recompiling only passes whose generated source changed.

        Programs, textures of unchanged shape, scenes and framebuffers whose
        attachments did not change are kept. On an error the previous effect
        stays in place.

        Parameters
        ----------
        effect : Effect
        log : callable, optional
            Receives the phase log.
        sources : list of PassSource, optional
            The already generated GLSL of every pass of ``effect``, in pass
            order (as :meth:`build` takes it): a caller that generated it
            (:class:`renderer.library.LibraryRenderer`) saves generating and
            validating every pass again.

        Returns
        -------
        list of str
            Names of the passes whose program was compiled anew (also :attr:`last_rebuilt`).
        """
        self._rebuild(effect, log, sources)
        return self.last_rebuilt

    def resize(self, size: tuple[int, int]) -> None:
        """Change the viewport; textures sized relative to it are reallocated."""
        check_thread(self.ctx)
        size = tuple(int(x) for x in size)
        if size == self.size:
            return
        if size[0] < 1 or size[1] < 1:
            raise RenderError(f"cannot render at {size[0]}x{size[1]} pixels")
        self.size = size
        self._program_owner = {}      # resolution and texel offsets must be written again
        if self.built:
            self.targets.allocate(self.effect, self.size)
            for rt in self._passes:
                attach_targets(self.ctx, rt, self.targets, self.size)

    def frame(self, time: float | None = None, last: int | None = None) -> None:
        """Draw one frame of every pass (or of the first ones).

        Parameters
        ----------
        time : float, optional
            The ``time`` uniform in seconds; by default the seconds since the renderer was made.
        last : int, optional
            Draw passes ``0..last`` only: the targets then hold what they hold
            right after pass ``last``, before later passes overwrite them or
            reuse their memory (a frame inspector's view, ``renderer.capture``).
        """
        check_thread(self.ctx)
        if not self.built:
            self.build()
        self._note_outer_framebuffer()
        t = _time.perf_counter() - self._start if time is None else float(time)
        # Other code (an editor's UI) may have changed GL state since the last frame.
        self.state.invalidate()
        self._cameras.begin_frame(self.size)
        frame = FrameContext(self.gl, self.state, self._cameras, self._program_owner, t, self.frame_index,
                             self._white_texture)
        timer = self.timer
        timer.begin_frame()
        for rt in self._passes if last is None else self._passes[: last + 1]:
            timer.begin(rt.index, rt.spec.name, rt.spec.origin)
            if rt.spec.outputs and rt.spec.outputs[0].texture.is_cube:
                run_cube_pass(rt, frame, run_pass)   # six faces, each through its face camera
            else:
                run_pass(rt, frame)
            timer.end()
        self.timings = timer.end_frame()
        if last is None:
            self.frame_index += 1
        self._left_bound = getattr(self.ctx, "fbo", None)

    def pass_projection(self, index: int) -> np.ndarray | None:
        """The projection matrix pass ``index`` drew with in the last frame (None for a 2D pass)."""
        self._require_built()
        spec = self._passes[index].spec
        return None if spec.camera is None else self._cameras.of(spec.camera).projection

    @property
    def screen_name(self) -> str:
        """Name of the texture shown: ``effect.screen``, else the last pass's first output."""
        if self.effect.screen:
            return self.effect.screen
        for p in reversed(self.effect.passes):
            if p.outputs:
                return p.outputs[0].texture.name
        raise RenderError(f"effect '{self.effect.name}' has no screen texture and no pass writes a colour")

    @property
    def screen_texture(self) -> moderngl.Texture:
        """The (resolved) moderngl texture of the effect's screen."""
        self._require_built()
        return self.targets.sampled(self.screen_name)

    def texture(self, name: str) -> moderngl.Texture:
        """The moderngl texture shaders read for a texture of the effect."""
        self._require_built()
        return self.targets.sampled(name)

    def read_float(self, texture_name: str | None = None) -> np.ndarray:
        """A texture's texels as float32 ``(height, width, channels)``, top row first.

        Depth textures give one channel of depth in 0..1; 8-bit formats give 0..1.
        """
        check_thread(self.ctx)
        self._require_built()
        name = texture_name or self.screen_name
        tex = self._flat(name)
        if tex.depth:
            data = np.frombuffer(tex.read(), dtype=np.float32).reshape(tex.height, tex.width, 1)
        else:
            dtype = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[tex.dtype]
            data = np.frombuffer(tex.read(), dtype=dtype).reshape(tex.height, tex.width, tex.components)
            data = data.astype(np.float32) / 255.0 if dtype is np.uint8 else data.astype(np.float32)
        return np.ascontiguousarray(data[::-1])

    def read(self, texture_name: str | None = None) -> np.ndarray:
        """A texture as uint8 RGBA ``(height, width, 4)``, top row first (the screen by default).

        One-channel textures (depth too) are shown as grey; missing channels
        are 0 and alpha is 255 when the format has none. Float values are
        clamped to 0..1.
        """
        check_thread(self.ctx)
        self._require_built()
        name = texture_name or self.screen_name
        tex = self._flat(name)
        if not tex.depth and tex.dtype == "f1":
            raw = np.frombuffer(tex.read(), dtype=np.uint8).reshape(tex.height, tex.width, tex.components)[::-1]
        else:
            raw = np.clip(self.read_float(name) * 255.0 + 0.5, 0, 255).astype(np.uint8)
        h, w, c = raw.shape
        out = np.zeros((h, w, 4), dtype=np.uint8)
        out[..., 3] = 255
        if c == 1:
            out[..., :3] = raw
        else:
            out[..., :c] = raw
        return out

    def _flat(self, name: str) -> moderngl.Texture:
        """The 2D texture shaders read for ``name``; a cube texture is refused (it has six faces)."""
        tex = self.targets.sampled(name)
        if isinstance(tex, moderngl.TextureCube):
            raise RenderError(f"texture '{name}' is a cube texture: read one face with "
                              f"renderer.cube_targets.read_cube_face", node=name)
        return tex

    def save_png(self, path, texture_name: str | None = None) -> Path:
        """Write a texture (the screen by default) as a PNG; returns the path."""
        from PIL import Image

        path = Path(path)
        try:
            Image.fromarray(self.read(texture_name), "RGBA").save(path)
        except OSError as exc:
            raise RenderError(f"cannot write image '{path}': {exc.strerror or exc}") from None
        return path

    def memory_report(self) -> dict:
        """``bytes_aliased`` and ``bytes_unaliased`` of the rendered textures (and counts)."""
        self._require_built()
        return self.targets.memory_report()

    def release(self) -> None:
        """Free every GL object the renderer made (the context stays).

        The framebuffer that was bound before the renderer last built or
        drew is bound again (the default framebuffer when that one has been
        released meanwhile), so the next framebuffer moderngl makes does not
        re-bind one deleted here.
        """
        self._leave_framebuffers(self._passes)
        for rt in self._passes:
            rt.release()
        self._passes = []
        self._left_bound = None
        self._scenes.release()
        if self.targets is not None:
            self.targets.release()
            self.targets = None
        self.programs.release()
        self.timer.release()
        if self._white is not None:
            self._white.release()
            self._white = None

    # ------------------------------------------------------------------ resources
    def _require_built(self) -> None:
        if not self.built:
            raise RenderError("the renderer is not built yet: call build() first")

    def _white_texture(self):
        if self._white is None:
            self._white = self.ctx.texture((1, 1), 4, b"\xff\xff\xff\xff")
        return self._white

    # ------------------------------------------------------------------ framebuffer binding
    def _note_outer_framebuffer(self) -> None:
        """Remember the framebuffer bound now, unless the renderer itself left it bound."""
        bound = getattr(self.ctx, "fbo", None)
        if bound is not None and bound is not self._left_bound:
            self._outer_fbo = bound

    def _leave_framebuffers(self, passes: list[PassRuntime]) -> None:
        """Before the framebuffers of ``passes`` go: bind the outer one if moderngl holds one of them.

        moderngl re-binds the framebuffer it bound last whenever it makes a
        new one (or reads pixels); if that one was deleted, that is
        GL_INVALID_OPERATION.
        """
        bound = getattr(self.ctx, "fbo", None)
        if bound is None:
            return
        own = set()
        for rt in passes:
            if rt.fbo is not None:
                own.add(id(rt.fbo))
            for src, dst, *_ in rt.resolves:
                own.update((id(src), id(dst)))
        if id(bound) not in own:
            return
        outer = self._outer_fbo
        if outer is not None and id(outer) not in own and not isinstance(outer.mglo, moderngl.InvalidObject):
            outer.use()
        else:
            park_framebuffer(self.ctx)

    # ------------------------------------------------------------------ building
    def _check_sources(self, effect: Effect, sources) -> list[PassSource]:
        sources = list(sources)
        if len(sources) != len(effect.passes):
            raise RenderError(f"effect '{effect.name}' has {len(effect.passes)} passes but {len(sources)} "
                              f"generated sources were given; expected one per pass, in pass order")
        for p, source in zip(effect.passes, sources):
            if not isinstance(source, PassSource) or source.name != p.name:
                got = f"the source of pass '{source.name}'" if isinstance(source, PassSource) \
                    else f"a {type(source).__name__}"
                raise RenderError(f"pass '{p.name}' was given {got}; expected its own generated source "
                                  f"(sources follow the passes in order)", node=p.origin or p.name)
        return sources

    def _rebuild(self, effect: Effect, log: Log, sources: list[PassSource] | None = None) -> None:
        check_thread(self.ctx)
        self._note_outer_framebuffer()
        old_keys = {rt.spec.name: rt.key for rt in self._passes}
        given = self._check_sources(effect, sources) if sources is not None else [None] * len(effect.passes)
        target = get_target(effect.glsl)
        drawn = target.name
        if target.drawn_as is not None:
            # OpenGL cannot compile this target's GLSL: draw the one its record names in its place,
            # from the given sources when they were generated for it (the command line's render does)
            drawn = target.drawn_as
            given = [s if s is not None and s.target == drawn else None for s in given]
        # 1. Generate and compile: nothing the current effect uses is touched.
        generated = []
        failed: list[tuple[str, ShaderCompileError]] = []
        for p, source in zip(effect.passes, given):
            if source is None:
                try:
                    source = generate_pass(p, drawn, effect.name)
                except CodegenError:
                    phase(log, p.name, "processing definitions", "FAILED")
                    raise
                phase(log, p.name, "processing definitions", "OK")
            else:
                phase(log, p.name, "processing definitions", "given")
            try:
                program, key = self.programs.get(source, log, node=p.origin or p.name)
            except ShaderCompileError as exc:
                # go on: a mistake in a function several passes share shows in each of them,
                # and the error names them all (see ShaderCompileError.by_pass)
                failed.append((p.name, exc))
                continue
            generated.append((p, source, program, key))
        if failed:
            raise _compile_failure(failed)
        # 2. Scenes (kept across rebuilds while their models are unchanged).
        scenes = self._scenes.load(effect, log)
        cameras = all_cameras(effect)
        # 3. Textures and 4. per-pass GL objects; on failure go back to the old effect.
        passes: list[PassRuntime] = []
        try:
            if self.targets is None:
                self.targets = Targets(self.ctx, effect, self.size, self.aliasing, self.base_dir)
            else:
                self.targets.allocate(effect, self.size)
            if log:
                report = self.targets.memory_report()
                log(f"allocating textures ... OK ({report['textures']} textures in {report['gpu_textures']}, "
                    f"{report['bytes_aliased'] / 1024:.0f} KiB; {report['bytes_unaliased'] / 1024:.0f} KiB "
                    f"without aliasing)")
            for i, (p, source, program, key) in enumerate(generated):
                passes.append(make_pass(self.ctx, i, p, source, program, key, viewport=self.size,
                                        scene=SceneCache.of_pass(scenes, p),
                                        effect=effect, cameras=cameras, state=self.state, targets=self.targets,
                                        log=log))
        except PassgraphError:
            for rt in passes:
                rt.release()
            self._restore()
            raise
        old_passes, old_programs = self._passes, {rt.key: rt.program for rt in self._passes}
        self._passes = passes
        self.effect = effect
        self._cameras = FrameCameras(effect, cameras, self.viewer_camera, self._scenes.bounds)
        self._leave_framebuffers(old_passes)
        for rt in old_passes:
            rt.release()
        self.last_rebuilt = [rt.spec.name for rt in passes if old_keys.get(rt.spec.name) != rt.key]
        self._program_owner = {}
        # Programs (and their vertex arrays) that no pass uses any more go.
        in_use = {rt.key for rt in passes}
        for key, program in old_programs.items():
            if key not in in_use:
                self._scenes.forget_program(program)
        self.programs.retain(in_use)
        self._scenes.retain(scenes)
        self._left_bound = getattr(self.ctx, "fbo", None)

    def _restore(self) -> None:
        """After a failed rebuild: textures and framebuffers of the effect that was running."""
        if self.targets is None:
            return
        if not self._passes:
            self.targets.release()
            self.targets = None
            return
        self.targets.allocate(self.effect, self.size)
        for rt in self._passes:
            attach_targets(self.ctx, rt, self.targets, self.size)


def _compile_failure(failed: list[tuple[str, ShaderCompileError]]) -> ShaderCompileError:
    """One error for the passes whose programs failed; ``by_pass`` keeps each pass's diagnostics.

    A caller that knows how to merge them (the same mistake in a function
    that several passes share) reads ``by_pass``; ``diagnostics`` has them all.
    """
    if len(failed) == 1:
        exc = failed[0][1]
    else:
        names = ", ".join(name for name, _ in failed)
        exc = ShaderCompileError(f"{len(failed)} passes do not compile: {names}",
                                 [d for _, e in failed for d in e.diagnostics])
    exc.by_pass = [(name, list(e.diagnostics)) for name, e in failed]
    return exc
