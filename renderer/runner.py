"""EffectRenderer: runs an effect's passes with moderngl, frame after frame.

Building an effect: generate each pass's GLSL (``codegen.glsl.generate_pass``),
take its program from the :class:`~renderer.programs.ProgramCache`, allocate
the textures (:class:`~renderer.targets.Targets`, aliasing transient ones),
load the scenes (:mod:`renderer.scene`), and make each pass's framebuffer,
texture units, uniform buffers and vertex arrays. A phase log reports each
step as the thesis did.

Drawing a frame, for each pass in order: apply the render state by
difference (:class:`~renderer.state.StateCache`), bind the framebuffer
(which carries viewport, scissor and masks), clear — colour unless the
output blends, depth when the pass writes it, stencil — bind textures to
units, write uniforms (built-ins, static values, values from camera and
light nodes), draw (3D: every mesh of the scene grouped by material; 2D: one
full-screen triangle), then resolve multisampled targets and build mipmaps.

This module drives OpenGL through moderngl and :mod:`renderer.gl`; it never
imports GUI code. The editor embeds it by passing a context from
:func:`renderer.context.attach`.
"""

from __future__ import annotations

import itertools
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import moderngl
import numpy as np

from codegen.errors import CodegenError, PassgraphError, RenderError
from codegen.glsl import generate_pass
from codegen.ir import CameraSpec, Effect, LightSpec, ModelSpec, Pass, SceneSpec, UniformSpec
from codegen.linemap import PassSource
from codegen.names import BUILTIN_UNIFORMS, MATERIAL_SAMPLERS
from renderer import gl as G
from renderer.camera import Camera, FreeFlyController, OrbitController, gl_bytes, light_camera, normal_matrix
from renderer.context import check_thread
from renderer.lights import pack_lights
from renderer.materials import TEXTURE_KINDS
from renderer.programs import ProgramCache, phase
from renderer.scene import GpuScene, Scene, load_scene
from renderer.state import StateCache
from renderer.targets import (
    GpuTarget,
    Targets,
    make_framebuffer,
    park_framebuffer,
    pass_needs_private_depth,
    release_framebuffer,
    resolve,
)
from renderer.timing import PassTimer, PassTiming

Log = Callable[[str], None] | None

# GLSL type -> (numpy dtype, components)
_UNIFORM_TYPES = {"float": ("f4", 1), "int": ("i4", 1), "uint": ("u4", 1), "bool": ("i4", 1)}
for _n in (2, 3, 4):
    _UNIFORM_TYPES[f"vec{_n}"] = ("f4", _n)
    _UNIFORM_TYPES[f"ivec{_n}"] = ("i4", _n)
    _UNIFORM_TYPES[f"uvec{_n}"] = ("u4", _n)
    _UNIFORM_TYPES[f"bvec{_n}"] = ("i4", _n)
    _UNIFORM_TYPES[f"mat{_n}"] = ("f4", _n * _n)
    for _m in (2, 3, 4):
        _UNIFORM_TYPES[f"mat{_n}x{_m}"] = ("f4", _n * _m)

_CAMERA_PINS = {"view_projection": "mat4", "view": "mat4", "projection": "mat4", "position": "vec3"}
_LIGHT_PINS = {"position": "vec3", "direction": "vec3"}
# the built-in uniforms a pass may declare, looked up once per program
_BUILTINS = (*BUILTIN_UNIFORMS, "light_count")
_IDENTITY_BYTES = gl_bytes(np.identity(4))


def _fit_bytes(data: bytes, uniform) -> bytes:
    """Trim or zero-pad to what the linked uniform holds (drivers shorten arrays to the last used index)."""
    size = uniform.array_length * uniform.element_size
    return data[:size] if len(data) >= size else data + bytes(size - len(data))


def static_uniform_bytes(spec: UniformSpec) -> bytes:
    """The bytes of a uniform's static value (zeros when it has none), as ``glUniform*v`` takes them.

    Matrices are given column by column, as GLSL constructors take them.

    Raises
    ------
    RenderError
        A type the renderer cannot set, or a value of the wrong length.
    """
    try:
        dtype, comps = _UNIFORM_TYPES[spec.type]
    except KeyError:
        raise RenderError(f"uniform '{spec.name}' has type {spec.type}, which the renderer cannot set; "
                          f"expected a scalar, vector or matrix type", node=spec.origin or spec.name) from None
    count = comps * max(1, spec.array)
    if spec.value is None:
        return bytes(np.zeros(count, dtype=dtype))
    values = np.asarray(spec.value, dtype=np.float64).ravel()
    if values.size == 1 and count > 1 and not spec.array:
        values = np.repeat(values, count) if comps in (2, 3, 4) and not spec.type.startswith("mat") \
            else (np.identity(int(round(comps ** 0.5))) * values[0]).T.ravel()
    if values.size != count:
        raise RenderError(f"uniform '{spec.name}' ({spec.type}{f'[{spec.array}]' if spec.array else ''}) needs "
                          f"{count} numbers, its value has {values.size}", node=spec.origin or spec.name)
    return np.asarray(values, dtype=dtype).tobytes()


def _light_pin_bytes(light: LightSpec, pin: str) -> bytes:
    """The vec3 bytes of a light's ``position`` or ``direction`` value pin (the direction normalised)."""
    if pin == "position":
        return np.asarray(light.position, np.float32).tobytes()
    v = np.asarray(light.direction, np.float64)
    return np.asarray(v / max(float(np.linalg.norm(v)), 1e-12), np.float32).tobytes()


_SERIALS = itertools.count(1)
_UNPACKED = object()   # a light buffer's key before its first packing


@dataclass
class _CameraFrame:
    view: np.ndarray
    projection: np.ndarray
    view_projection: np.ndarray
    position: np.ndarray
    bytes: dict = field(default_factory=dict)
    meshes: dict = field(default_factory=dict)   # (id(mesh), space) -> per-mesh uniform bytes
    serial: int = field(default_factory=lambda: next(_SERIALS))   # tells camera states apart


@dataclass
class _PassRuntime:
    index: int
    spec: Pass
    source: PassSource
    program: moderngl.Program
    key: str
    size: tuple[int, int]
    colors: list[GpuTarget] = field(default_factory=list)
    depth: GpuTarget | None = None
    private_depth: bool = False
    fbo: moderngl.Framebuffer | None = None
    fbo_key: tuple | None = None
    clear_colors: list = field(default_factory=list)
    clear_all: bool = False                          # every colour target cleared alike: one glClear
    clear_all_color: tuple | None = None
    clear_depth: float | None = None
    clear_stencil: int | None = None
    blends: tuple = ()
    inputs: list = field(default_factory=list)         # (unit, texture name)
    textures: list = field(default_factory=list)       # (unit, moderngl texture), refreshed with targets
    material_units: list = field(default_factory=list)  # (unit, texture kind)
    builtins: dict = field(default_factory=dict)       # name -> moderngl Uniform
    statics: list = field(default_factory=list)        # (Uniform, bytes)
    camera_sourced: list = field(default_factory=list)  # (Uniform, UniformSource) of camera value pins
    light_sourced: list = field(default_factory=list)   # (Uniform, bytes): light values are fixed per effect
    state_plan: list = field(default_factory=list)      # StateCache.plan of the pass's render state
    light_buffer: moderngl.Buffer | None = None
    lights: tuple = ()                                  # LightSpecs packed into light_buffer
    light_key: object = _UNPACKED                       # camera serial the buffer was packed for
    light_total: int = 0
    light_count: object = None
    scene: GpuScene | None = None
    groups: list = field(default_factory=list)         # (GpuMaterial, [(vao, GpuMesh)])
    vao: moderngl.VertexArray | None = None            # 2D passes
    resolves: list = field(default_factory=list)       # (src fbo, dst fbo, size, depth, stencil)
    mipmaps: list = field(default_factory=list)
    camera: CameraSpec | None = None

    def release(self) -> None:
        ctx = self.program.ctx
        if self.fbo is not None:
            release_framebuffer(ctx, self.fbo)
            self.fbo = None
        for src, dst, *_ in self.resolves:
            release_framebuffer(ctx, src)
            release_framebuffer(ctx, dst)
        self.resolves = []
        if self.light_buffer is not None:
            self.light_buffer.release()
        if self.vao is not None:
            self.vao.release()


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
        self._passes: list[_PassRuntime] = []
        self._scenes: dict[tuple, GpuScene] = {}
        self._cpu_scenes: dict[tuple, Scene] = {}
        self._program_owner: dict[str, int] = {}
        self._camera_cache: dict[str, tuple] = {}
        self._cameras_by_id: dict[str, CameraSpec] = self._all_cameras(effect)
        self._start = _time.perf_counter()
        self._white = None
        # The framebuffer bound before the renderer drew (bound again by release()), and
        # the one the renderer itself left bound (so the two are told apart).
        self._outer_fbo: moderngl.Framebuffer | None = None
        self._left_bound: moderngl.Framebuffer | None = None
        viewer = next((c for c in self._cameras_by_id.values() if c.mode == "viewer"),
                      CameraSpec(id="viewer"))
        self.viewer_camera = Camera.from_spec(viewer)
        self.camera_controller = OrbitController(self.viewer_camera)
        self._fly: FreeFlyController | None = None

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
            target; the renderer then generates nothing. By default each pass
            is generated here.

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
                self._attach_targets(rt)

    def frame(self, time: float | None = None) -> None:
        """Draw one frame of every pass.

        Parameters
        ----------
        time : float, optional
            The ``time`` uniform in seconds; by default the seconds since the renderer was made.
        """
        check_thread(self.ctx)
        if not self.built:
            self.build()
        self._note_outer_framebuffer()
        t = _time.perf_counter() - self._start if time is None else float(time)
        # Other code (an editor's UI) may have changed GL state since the last frame.
        self.state.invalidate()
        cameras: dict[str, _CameraFrame] = {}
        timer = self.timer
        timer.begin_frame()
        for rt in self._passes:
            timer.begin(rt.index, rt.spec.name, rt.spec.origin)
            self._run_pass(rt, t, cameras)
            timer.end()
        self.timings = timer.end_frame()
        self.frame_index += 1
        self._left_bound = getattr(self.ctx, "fbo", None)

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
        tex = self.targets.sampled(name)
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
        tex = self.targets.sampled(name)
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
        for scene in self._scenes.values():
            scene.release()
        self._scenes.clear()
        if self.targets is not None:
            self.targets.release()
            self.targets = None
        self.programs.release()
        self.timer.release()
        if self._white is not None:
            self._white.release()
            self._white = None

    # ------------------------------------------------------------------ building
    def _require_built(self) -> None:
        if not self.built:
            raise RenderError("the renderer is not built yet: call build() first")

    @staticmethod
    def _all_cameras(effect: Effect) -> dict[str, CameraSpec]:
        cams = dict(effect.cameras)
        for p in effect.passes:
            if p.camera is not None:
                cams.setdefault(p.camera.id, p.camera)
        return cams

    def _white_texture(self):
        if self._white is None:
            self._white = self.ctx.texture((1, 1), 4, b"\xff\xff\xff\xff")
        return self._white

    def _scene_key(self, spec: SceneSpec) -> tuple:
        return spec.models or (ModelSpec("builtin:default"),)

    def _cpu_scene(self, spec: SceneSpec) -> Scene:
        key = self._scene_key(spec)
        for (models, _), gpu in self._scenes.items():
            if models == key:
                return gpu.scene
        if key not in self._cpu_scenes:
            self._cpu_scenes[key] = load_scene(spec, self.base_dir)
        return self._cpu_scenes[key]

    # ------------------------------------------------------------------ framebuffer binding
    def _note_outer_framebuffer(self) -> None:
        """Remember the framebuffer bound now, unless the renderer itself left it bound."""
        bound = getattr(self.ctx, "fbo", None)
        if bound is not None and bound is not self._left_bound:
            self._outer_fbo = bound

    def _leave_framebuffers(self, passes: list[_PassRuntime]) -> None:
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

    # ------------------------------------------------------------------ building (continued)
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
        # 1. Generate and compile: nothing the current effect uses is touched.
        generated = []
        for p, source in zip(effect.passes, given):
            if source is None:
                try:
                    source = generate_pass(p, effect.glsl, effect.name)
                except CodegenError:
                    phase(log, p.name, "processing definitions", "FAILED")
                    raise
                phase(log, p.name, "processing definitions", "OK")
            else:
                phase(log, p.name, "processing definitions", "given")
            program, key = self.programs.get(source, log, node=p.origin or p.name)
            generated.append((p, source, program, key))
        # 2. Scenes (kept across rebuilds while their models are unchanged).
        scenes = self._load_scenes(effect, log)
        cameras = self._all_cameras(effect)
        # 3. Textures and 4. per-pass GL objects; on failure go back to the old effect.
        passes: list[_PassRuntime] = []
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
                passes.append(self._make_pass(i, p, source, program, key, scenes, effect, cameras, log))
        except PassgraphError:
            for rt in passes:
                rt.release()
            self._restore()
            raise
        old_passes, old_programs = self._passes, {rt.key: rt.program for rt in self._passes}
        self._passes = passes
        self.effect = effect
        self._cameras_by_id = cameras
        self._camera_cache = {}
        self._leave_framebuffers(old_passes)
        for rt in old_passes:
            rt.release()
        self.last_rebuilt = [rt.spec.name for rt in passes if old_keys.get(rt.spec.name) != rt.key]
        self._program_owner = {}
        # Programs (and their vertex arrays) that no pass uses any more go.
        in_use = {rt.key for rt in passes}
        for key, program in old_programs.items():
            if key not in in_use:
                for scene in self._scenes.values():
                    scene.forget_program(program)
        self.programs.retain(in_use)
        used_scenes = {id(s) for s in scenes.values()}
        for key in [k for k, v in self._scenes.items() if id(v) not in used_scenes]:
            self._scenes.pop(key).release()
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
            self._attach_targets(rt)

    def _load_scenes(self, effect: Effect, log: Log) -> dict[tuple, GpuScene]:
        """The GPU scene of every scene a 3D pass draws, by its models."""
        tangents: dict[tuple, bool] = {}
        specs: dict[tuple, SceneSpec] = {}
        for p in effect.passes:
            if p.kind != "3d":
                continue
            if p.scene is None:
                raise RenderError(f"3D pass '{p.name}' has no scene to draw; link a scene node to its scene pin",
                                  node=p.origin or p.name)
            if p.camera is None:
                raise RenderError(f"3D pass '{p.name}' has no camera; link a camera node to its camera pin",
                                  node=p.origin or p.name)
            models = self._scene_key(p.scene)
            tangents[models] = tangents.get(models, False) or "tangent" in p.attributes
            specs.setdefault(models, p.scene)
        scenes = {}
        for models, with_tangents in tangents.items():
            key = (models, with_tangents)
            if key not in self._scenes:
                spec = specs[models]
                try:
                    cpu = self._cpu_scenes.pop(models, None) or load_scene(spec, self.base_dir)
                except RenderError as exc:
                    if log:
                        log(f"loading scene '{spec.id}' ... FAILED")
                    raise RenderError(f"scene node '{spec.id}': {exc.message}", node=spec.id) from None
                self._scenes[key] = GpuScene(self.ctx, cpu, with_tangents)
                if log:
                    log(f"loading scene '{spec.id}' ... OK ({len(cpu.meshes)} meshes, "
                        f"{len(self._scenes[key].groups)} materials)")
            scenes[models] = self._scenes[key]
        return scenes

    def _make_pass(self, index: int, p: Pass, source: PassSource, program, key: str, scenes, effect: Effect,
                   cameras: dict[str, CameraSpec], log: Log) -> _PassRuntime:
        size = p.viewport.resolve(self.size)
        rt = _PassRuntime(index, p, source, program, key, size, camera=p.camera)
        try:
            self._bind_program(rt, effect, cameras)
        except PassgraphError:
            phase(log, p.name, "processing uniforms", "FAILED")
            raise
        phase(log, p.name, "processing uniforms", "OK")
        if p.kind == "3d":
            rt.scene = scenes[self._scene_key(p.scene)]
            rt.groups = [(material, [(rt.scene.vertex_array(program, mesh), mesh) for mesh in meshes])
                         for material, meshes in rt.scene.groups]
        else:
            rt.vao = self.ctx.vertex_array(program, [])
        # Clear rules: colour unless the output blends into its target.
        clear = p.state.clear
        rt.blends = tuple(o.blend for o in p.outputs)
        if clear.color is not None:
            rt.clear_colors = [(i, tuple(clear.color)) for i, o in enumerate(p.outputs) if o.blend is None]
        rt.clear_all = len(rt.clear_colors) == len(p.outputs)
        rt.clear_all_color = tuple(clear.color) if rt.clear_all and p.outputs else None
        try:
            rt.state_plan = self.state.plan(p.state, rt.blends, p.name)
            self._attach_targets(rt)
        except PassgraphError:
            phase(log, p.name, "initializing framebuffer", "FAILED")
            rt.release()
            raise
        phase(log, p.name, "initializing framebuffer", "OK")
        return rt

    def _bind_program(self, rt: _PassRuntime, effect: Effect, cameras: dict[str, CameraSpec]) -> None:
        p, program = rt.spec, rt.program
        node = p.origin or p.name
        # Texture units: inputs first, then material maps; the last unit stays free
        # for moderngl's own uploads.
        unit = 0
        seen = set()
        for inp in p.inputs:
            name = inp.texture.name
            if name in seen:
                continue
            seen.add(name)
            uniform = program.get(name, None)
            if isinstance(uniform, moderngl.Uniform):
                uniform.value = unit
                rt.inputs.append((unit, name))
                unit += 1
        for kind, sampler in zip(TEXTURE_KINDS, MATERIAL_SAMPLERS):
            uniform = program.get(sampler, None)
            if isinstance(uniform, moderngl.Uniform):
                uniform.value = unit
                rt.material_units.append((unit, kind))
                unit += 1
        limit = self.ctx.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"] - 1
        if unit > limit:
            raise RenderError(f"pass '{p.name}' samples {unit} textures; this OpenGL allows {limit}", node=node)
        for name in _BUILTINS:
            uniform = program.get(name, None)
            if isinstance(uniform, moderngl.Uniform):
                rt.builtins[name] = uniform
        for spec in p.uniforms:
            uniform = program.get(spec.name, None)
            if not isinstance(uniform, moderngl.Uniform):
                continue          # optimised away by the driver
            src = spec.source
            if src is None:
                rt.statics.append((uniform, _fit_bytes(static_uniform_bytes(spec), uniform)))
                continue
            pins = _CAMERA_PINS if src.node in cameras else _LIGHT_PINS if src.node in effect.lights else None
            if pins is None:
                raise RenderError(f"uniform '{spec.name}' takes its value from '{src.node}.{src.pin}', but "
                                  f"'{src.node}' is not a camera or light of this effect",
                                  node=spec.origin or spec.name)
            if src.pin not in pins:
                raise RenderError(f"uniform '{spec.name}': node '{src.node}' has no value pin '{src.pin}'; "
                                  f"expected one of {', '.join(pins)}", node=spec.origin or spec.name)
            if pins[src.pin] != spec.type or spec.array:
                raise RenderError(f"uniform '{spec.name}' is {spec.type} but '{src.node}.{src.pin}' gives "
                                  f"{pins[src.pin]}", node=spec.origin or spec.name)
            if src.node in cameras:
                rt.camera_sourced.append((uniform, src))
            else:
                rt.light_sourced.append((uniform, _light_pin_bytes(effect.lights[src.node], src.pin)))
        # Blocks.
        if p.lights > 0:
            block = program.get("LightBlock", None)
            if isinstance(block, moderngl.UniformBlock):
                block.binding = 0
                if block.size != 64 * p.lights:
                    raise RenderError(f"pass '{p.name}': the driver's LightBlock is {block.size} bytes, "
                                      f"expected {64 * p.lights} (std140, 64 per light)", node=node)
                ids = p.scene.lights if p.scene is not None else tuple(effect.lights)
                missing = [i for i in ids if i not in effect.lights]
                if missing:
                    raise RenderError(f"pass '{p.name}': light '{missing[0]}' of its scene is not a light of "
                                      f"the effect", node=node)
                rt.lights = tuple(effect.lights[i] for i in ids)
                rt.light_buffer = self.ctx.buffer(reserve=64 * p.lights)
        block = program.get("MaterialBlock", None)
        if isinstance(block, moderngl.UniformBlock):
            block.binding = 1
            if block.size != 64:
                raise RenderError(f"pass '{p.name}': the driver's MaterialBlock is {block.size} bytes, expected 64",
                                  node=node)

    def _attach_targets(self, rt: _PassRuntime) -> None:
        """Point a pass at its current GPU textures; remake its framebuffer when they changed."""
        p = rt.spec
        node = p.origin or p.name
        targets = self.targets
        rt.size = p.viewport.resolve(self.size)
        rt.colors = [targets.target(o.texture.name) for o in p.outputs]
        private = targets.private_depth(rt.index) if pass_needs_private_depth(p) else None
        rt.private_depth = private is not None
        rt.depth = private if private is not None else (targets.target(p.depth.name) if p.depth is not None else None)
        for t in rt.colors + ([rt.depth] if rt.depth is not None else []):
            if t.size != rt.size:
                raise RenderError(f"pass '{p.name}': its targets differ in size ({t.names[0]} is "
                                  f"{t.size[0]}x{t.size[1]}, the pass {rt.size[0]}x{rt.size[1]})", node=node)
        clear = p.state.clear
        rt.clear_depth = None
        if rt.private_depth:
            # A private depth buffer belongs to this pass alone: always start it clean.
            rt.clear_depth = 1.0 if clear.depth is None else clear.depth
        elif rt.depth is not None and clear.depth is not None and p.state.depth_write:
            rt.clear_depth = clear.depth
        rt.clear_stencil = clear.stencil if rt.depth is not None and rt.depth.stencil else None
        masks = [o.color_mask for o in p.outputs]
        fbo_key = (tuple(id(t.texture) for t in rt.colors), id(rt.depth.texture) if rt.depth else None,
                   tuple(masks), p.state.depth_write, p.state.scissor)
        if rt.fbo is None or rt.fbo_key != fbo_key:
            if rt.fbo is not None:
                release_framebuffer(self.ctx, rt.fbo)
            for src, dst, *_ in rt.resolves:
                release_framebuffer(self.ctx, src)
                release_framebuffer(self.ctx, dst)
            rt.fbo = make_framebuffer(self.ctx, rt.colors, rt.depth, p.name, color_masks=masks,
                                      depth_mask=p.state.depth_write, scissor=p.state.scissor)
            rt.fbo_key = fbo_key
            rt.resolves = []
            for t in rt.colors:
                if t.texture.samples:
                    rt.resolves.append((self.ctx.framebuffer([t.texture]), self.ctx.framebuffer([t.resolved]),
                                        t.size, False, False))
            if rt.depth is not None and rt.depth.texture.samples and not rt.private_depth:
                rt.resolves.append((self.ctx.framebuffer([], rt.depth.texture),
                                    self.ctx.framebuffer([], rt.depth.resolved), rt.depth.size, True,
                                    rt.depth.stencil))
        rt.textures = [(unit, targets.sampled(name)) for unit, name in rt.inputs]
        rt.mipmaps = [t.resolved for t, o in zip(rt.colors, p.outputs) if o.texture.mipmaps]

    # ------------------------------------------------------------------ drawing
    def _camera(self, spec: CameraSpec, cameras: dict[str, _CameraFrame]) -> _CameraFrame:
        """This frame's matrices of a camera (kept from frame to frame while the camera stands still)."""
        frame = cameras.get(spec.id)
        if frame is not None:
            return frame
        aspect = self.size[0] / self.size[1]
        light = None
        if spec.mode == "viewer":
            v = self.viewer_camera
            signature = (spec, aspect, tuple(v.eye.tolist()), tuple(v.target.tolist()), tuple(v.up.tolist()),
                         v.projection, v.fov_deg, v.near, v.far, v.ortho_size)
        elif spec.mode == "light":
            light = self.effect.lights.get(spec.light or "")
            if light is None:
                raise RenderError(f"light camera '{spec.id}' has no light; link a light node to its light pin",
                                  node=spec.id)
            signature = (spec, light)
        else:
            signature = (spec, aspect)
        kept = self._camera_cache.get(spec.id)
        if kept is not None and kept[0] == signature:
            cameras[spec.id] = kept[1]
            return kept[1]
        if spec.mode == "viewer":
            cam = self.viewer_camera
        elif light is not None:
            cam = light_camera(light, spec, self._light_bounds(light) if light.kind == "directional" else None)
        else:
            cam = Camera.from_spec(spec)
        view = cam.view()
        proj = cam.projection_matrix(aspect)
        frame = _CameraFrame(view, proj, proj @ view, np.asarray(cam.eye, dtype=np.float64))
        self._camera_cache[spec.id] = (signature, frame)
        cameras[spec.id] = frame
        return frame

    def _light_bounds(self, light: LightSpec):
        scenes = [s for s in self.effect.scenes.values() if light.id in s.lights] or list(self.effect.scenes.values())
        if not scenes:
            scenes = [p.scene for p in self.effect.passes if p.scene is not None]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for spec in scenes:
            a, b = self._cpu_scene(spec).bounds()
            lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        if not np.all(np.isfinite(lo)):
            return None
        return lo, hi

    def _camera_bytes(self, cam: _CameraFrame, what: str) -> bytes:
        data = cam.bytes.get(what)
        if data is None:
            value = getattr(cam, what)
            data = gl_bytes(value) if value.ndim == 2 else np.asarray(value, np.float32).tobytes()
            cam.bytes[what] = data
        return data

    def _run_pass(self, rt: _PassRuntime, t: float, cameras: dict[str, _CameraFrame]) -> None:
        p = rt.spec
        gl = self.gl
        self.state.apply_plan(rt.state_plan)
        rt.fbo.use()
        # Clears honour the masks the framebuffer just applied (colour mask, depth
        # mask, stencil write mask), like glClear.
        if rt.clear_stencil is not None:
            stencil = p.state.stencil
            self.state.stencil_write_mask(stencil.write_mask if stencil is not None else 0xFF)
        if rt.clear_depth is not None and not p.state.depth_write:
            gl.glDepthMask(1)         # a private depth buffer is cleared even when the pass does not write it
        if rt.clear_all:
            self.state.clear(rt.clear_all_color, rt.clear_depth, rt.clear_stencil)
        else:
            for i, rgba in rt.clear_colors:
                gl.clear_color(i, rgba)
            self.state.clear(None, rt.clear_depth, rt.clear_stencil)
        if rt.clear_depth is not None and not p.state.depth_write:
            gl.glDepthMask(0)
        for unit, tex in rt.textures:
            tex.use(unit)
        b = rt.builtins
        owner = self._program_owner.get(rt.key)
        if owner != rt.index:
            # Another pass with the same program set its values last.
            for uniform, data in rt.statics:
                uniform.write(data)
            for uniform, data in rt.light_sourced:
                uniform.write(data)
            if "resolution" in b:
                b["resolution"].value = (float(rt.size[0]), float(rt.size[1]))
            if "tex_offset_hor" in b:
                b["tex_offset_hor"].value = (1.0 / rt.size[0], 0.0)
            if "tex_offset_vert" in b:
                b["tex_offset_vert"].value = (0.0, 1.0 / rt.size[1])
            self._program_owner[rt.key] = rt.index
        if "time" in b:
            b["time"].value = t
        if "frame" in b:
            b["frame"].value = self.frame_index
        for uniform, src in rt.camera_sourced:
            uniform.write(self._camera_bytes(self._camera(self._cameras_by_id[src.node], cameras), src.pin))
        cam = self._camera(rt.camera, cameras) if rt.camera is not None else None
        view_space = p.space == "view"
        if cam is not None:
            if "view_matrix" in b:
                b["view_matrix"].write(self._camera_bytes(cam, "view"))
            if "projection_matrix" in b:
                b["projection_matrix"].write(self._camera_bytes(cam, "projection"))
            if "camera_position" in b:
                b["camera_position"].write(b"\0" * 12 if view_space else self._camera_bytes(cam, "position"))
        if rt.light_buffer is not None:
            view = cam.view if (view_space and cam is not None) else None
            # world-space lights are packed once; view-space ones again whenever the camera moved
            key = cam.serial if view is not None else None
            if key != rt.light_key:
                data, rt.light_total = pack_lights(rt.lights, p.lights, view)
                rt.light_buffer.write(data)
                rt.light_key = key
            if "light_count" in b:
                b["light_count"].value = rt.light_total
            rt.light_buffer.bind_to_uniform_block(0)
        if p.kind == "3d":
            self._draw_scene(rt, cam, view_space)
        else:
            if "model_matrix" in b:
                b["model_matrix"].write(_IDENTITY_BYTES)
            if cam is not None:
                if "mv_matrix" in b:
                    b["mv_matrix"].write(self._camera_bytes(cam, "view"))
                if "mvp_matrix" in b:
                    b["mvp_matrix"].write(self._camera_bytes(cam, "view_projection"))
            rt.vao.render(moderngl.TRIANGLES, vertices=3)
        for src, dst, size, depth, stencil in rt.resolves:
            resolve(src, dst, size, depth, stencil)
        for tex in rt.mipmaps:
            tex.build_mipmaps()

    def _mesh_bytes(self, cam: _CameraFrame, mesh, view_space: bool) -> tuple[bytes, bytes, bytes, bytes]:
        key = (id(mesh), view_space)
        data = cam.meshes.get(key)
        if data is None:
            model = mesh.matrix
            mv = cam.view @ model
            nm = normal_matrix(mv if view_space else model)
            data = (gl_bytes(model), gl_bytes(mv), gl_bytes(cam.projection @ mv), gl_bytes(nm))
            cam.meshes[key] = data
        return data

    def _draw_scene(self, rt: _PassRuntime, cam: _CameraFrame, view_space: bool) -> None:
        b = rt.builtins
        u_model, u_mv, u_mvp, u_nm = (b.get(n) for n in ("model_matrix", "mv_matrix", "mvp_matrix", "normal_matrix"))
        white = self._white_texture() if rt.material_units else None
        bound: dict[int, object] = {}
        for material, items in rt.groups:
            material.buffer.bind_to_uniform_block(1)
            for unit, kind in rt.material_units:
                tex = material.textures.get(kind, white)
                if bound.get(unit) is not tex:
                    tex.use(unit)
                    bound[unit] = tex
            for vao, mesh in items:
                model, mv, mvp, nm = self._mesh_bytes(cam, mesh, view_space)
                if u_model is not None:
                    u_model.write(model)
                if u_mv is not None:
                    u_mv.write(mv)
                if u_mvp is not None:
                    u_mvp.write(mvp)
                if u_nm is not None:
                    u_nm.write(nm)
                vao.render(moderngl.TRIANGLES)


def render_png(effect: Effect, path, size=(800, 600), frames: int = 1, time: float = 0.0, profile: bool = False,
               base_dir=None) -> dict:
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
    from renderer.context import create_headless, release
    from renderer.timing import timings_table

    if frames < 1:
        raise RenderError(f"frames must be at least 1, got {frames}")
    ctx = create_headless()
    try:
        r = EffectRenderer(ctx, effect, size=size, base_dir=base_dir, profile=profile)
        try:
            r.build()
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

