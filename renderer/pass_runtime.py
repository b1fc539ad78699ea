"""One pass at run time: its record of GL objects, how it is made, and how it draws.

:func:`make_pass` turns a pass of the IR and its linked program into a
:class:`PassRuntime`: the program's binding by the generator's binding table
(:mod:`renderer.uniforms`; the units textures are bound to and the binding
points the light and material buffers go to are the table's),
the vertex arrays (3D: one per mesh of the scene, grouped by material; 2D:
one full-screen triangle), the clear rules, the render-state plan and the
framebuffer over its targets (:func:`attach_targets`, again whenever the
targets are reallocated).

:func:`run_pass` draws it, in this order: apply the render state by
difference (:class:`~renderer.state.StateCache`), bind the framebuffer
(which carries viewport, scissor and masks), clear — colour unless the
output blends, depth when the pass writes it, stencil — bind textures to
units, write uniforms (built-ins, static values, values from camera and
light nodes), draw (each model's own uniform values and culling before its
meshes, only the models the pass selects), then resolve multisampled
targets and build mipmaps.

This module handles one pass at a time; the order of the passes, the
textures' allocation and the scenes' loading belong to
:class:`renderer.effect_renderer.EffectRenderer`. No GUI code here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import moderngl
import numpy as np

from codegen.diagnostics import PassgraphError
from codegen.ir import CameraSpec, Effect, Pass
from codegen.linemap import PassSource
from renderer.camera import gl_bytes
from renderer.errors import RenderError
from renderer.frame_cameras import CameraFrame, FrameCameras
from renderer.gl import GL
from renderer.lights import pack_lights
from renderer.programs import Log, phase
from renderer.scene import GpuScene
from renderer.state import StateCache
from renderer.targets import (
    GpuTarget,
    Targets,
    make_framebuffer,
    pass_needs_private_depth,
    rebuild_mipmaps,
    release_framebuffer,
    resolve,
)
from renderer.uniforms import ProgramBinding, bind_program

_IDENTITY_BYTES = gl_bytes(np.identity(4))
_UNPACKED = object()   # a light buffer's key before its first packing


@dataclass
class PassRuntime:
    """A built pass: its program and binding, targets and framebuffer, clears, vertex arrays."""

    index: int
    spec: Pass
    source: PassSource
    program: moderngl.Program
    key: str                                           # the program's key in the program cache
    size: tuple[int, int]
    binding: ProgramBinding
    colors: list[GpuTarget] = field(default_factory=list)
    depth: GpuTarget | None = None
    private_depth: bool = False
    fbo: moderngl.Framebuffer | None = None
    fbo_key: tuple | None = None
    clear_colors: list = field(default_factory=list)
    clear_all: bool = False                            # every colour target cleared alike: one glClear
    clear_all_color: tuple | None = None
    clear_depth: float | None = None
    clear_stencil: int | None = None
    blends: tuple = ()
    textures: list = field(default_factory=list)       # (unit, moderngl texture), refreshed with targets
    state_plan: list = field(default_factory=list)     # StateCache.plan of the pass's render state
    light_key: object = _UNPACKED                      # camera serial the light buffer was packed for
    light_total: int = 0
    scene: GpuScene | None = None
    groups: list = field(default_factory=list)         # (GpuMaterial, [(vao, GpuMesh)])
    vao: moderngl.VertexArray | None = None            # 2D passes
    resolves: list = field(default_factory=list)       # (src fbo, dst fbo, size, depth, stencil)
    mipmaps: list = field(default_factory=list)        # (texture, TextureSpec) whose mip levels a draw renews
    camera: CameraSpec | None = None
    cube: object = None                                # renderer.cube_targets.CubePass of a pass writing cubes
    model_cull: dict = field(default_factory=dict)     # model index -> StateCache cull plan (models with a cull)

    def release(self) -> None:
        """Free the pass's framebuffers, light buffer and vertex array (programs and scenes are shared)."""
        ctx = self.program.ctx
        if self.fbo is not None:
            release_framebuffer(ctx, self.fbo)
            self.fbo = None
        for src, dst, *_ in self.resolves:
            release_framebuffer(ctx, src)
            release_framebuffer(ctx, dst)
        self.resolves = []
        self.binding.release()
        if self.vao is not None:
            self.vao.release()
        if self.cube is not None:
            self.cube.release()


@dataclass
class FrameContext:
    """What the passes of one frame share.

    ``owners`` maps a program's key to the index of the pass that last wrote
    its per-pass values (passes with the same source share a program);
    ``white`` makes (once) the 1x1 white texture bound for missing material maps.
    """

    gl: GL
    state: StateCache
    cameras: FrameCameras
    owners: dict[str, int]
    time: float
    index: int
    white: Callable[[], moderngl.Texture]


def make_pass(ctx, index: int, p: Pass, source: PassSource, program: moderngl.Program, key: str, *,
              viewport: tuple[int, int], scene: GpuScene | None, effect: Effect, cameras: dict[str, CameraSpec],
              state: StateCache, targets: Targets, log: Log = None) -> PassRuntime:
    """Make a pass's GL objects around its linked program.

    Parameters
    ----------
    ctx : moderngl.Context
    index : int
        The pass's place in the effect.
    p : Pass
    source : PassSource
        The pass's generated GLSL and its binding table, which the program is bound by.
    program : moderngl.Program
    key : str
        The program's key in the program cache.
    viewport : (int, int)
        The renderer's size, which relative pass sizes follow.
    scene : GpuScene or None
        The scene a 3D pass draws (None for a 2D pass).
    effect : Effect
    cameras : dict
        Every camera of the effect by id.
    state : StateCache
        Plans the pass's render state.
    targets : Targets
        The effect's allocated textures.
    log : callable, optional
        Receives the "processing uniforms" and "initializing framebuffer" phases.

    Returns
    -------
    PassRuntime

    Raises
    ------
    RenderError
        From binding the program, planning the render state or making the framebuffer.
    """
    size = p.viewport.resolve(viewport)
    try:
        binding = bind_program(ctx, p, program, effect, cameras, source.bindings)
    except PassgraphError:
        phase(log, p.name, "processing uniforms", "FAILED")
        raise
    phase(log, p.name, "processing uniforms", "OK")
    rt = PassRuntime(index, p, source, program, key, size, binding, camera=p.camera)
    if p.kind == "3d":
        rt.scene = scene
        drawn = None if p.models is None else set(p.models)
        groups = [(material, [(scene.vertex_array(program, mesh, source.bindings.attributes), mesh)
                              for mesh in meshes if drawn is None or mesh.item.model in drawn])
                  for material, meshes in scene.groups]
        rt.groups = [(material, items) for material, items in groups if items]
        models = p.scene.models if p.scene is not None else ()
        if any(m.cull is not None for m in models):
            # each model's culling, its own or the pass's, set by difference before its meshes
            rt.model_cull = {i: state.cull_plan(m.cull or p.state.cull, p.name) for i, m in enumerate(models)}
    else:
        rt.vao = ctx.vertex_array(program, [])
    # Clear rules: colour unless the output blends into its target.
    clear = p.state.clear
    rt.blends = tuple(o.blend for o in p.outputs)
    if clear.color is not None:
        rt.clear_colors = [(i, tuple(clear.color)) for i, o in enumerate(p.outputs) if o.blend is None]
    rt.clear_all = len(rt.clear_colors) == len(p.outputs)
    rt.clear_all_color = tuple(clear.color) if rt.clear_all and p.outputs else None
    try:
        rt.state_plan = state.plan(p.state, rt.blends, p.name)
        attach_targets(ctx, rt, targets, viewport)
    except PassgraphError:
        phase(log, p.name, "initializing framebuffer", "FAILED")
        rt.release()
        raise
    phase(log, p.name, "initializing framebuffer", "OK")
    return rt


def attach_targets(ctx, rt: PassRuntime, targets: Targets, viewport: tuple[int, int]) -> None:
    """Point a pass at its current GPU textures; remake its framebuffer when they changed.

    Raises
    ------
    RenderError
        Targets of different sizes, or a framebuffer the driver refuses.
    """
    p = rt.spec
    node = p.origin or p.name
    rt.size = p.viewport.resolve(viewport)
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
            release_framebuffer(ctx, rt.fbo)
        for src, dst, *_ in rt.resolves:
            release_framebuffer(ctx, src)
            release_framebuffer(ctx, dst)
        rt.fbo = make_framebuffer(ctx, rt.colors, rt.depth, p.name, color_masks=masks,
                                  depth_mask=p.state.depth_write, scissor=p.state.scissor)
        rt.fbo_key = fbo_key
        rt.resolves = []
        for t in rt.colors:
            if t.texture.samples:
                rt.resolves.append((ctx.framebuffer([t.texture]), ctx.framebuffer([t.resolved]),
                                    t.size, False, False))
        if rt.depth is not None and rt.depth.texture.samples and not rt.private_depth:
            rt.resolves.append((ctx.framebuffer([], rt.depth.texture),
                                ctx.framebuffer([], rt.depth.resolved), rt.depth.size, True,
                                rt.depth.stencil))
    rt.textures = [(unit, targets.sampled(name)) for unit, name in rt.binding.inputs]
    rt.mipmaps = [(t.resolved, o.texture) for t, o in zip(rt.colors, p.outputs) if o.texture.mipmaps and not o.texture.is_cube]


def run_pass(rt: PassRuntime, frame: FrameContext) -> None:
    """Draw one pass of a frame: state, framebuffer, clears, textures, uniforms, draw, resolves, mipmaps.

    Raises
    ------
    RenderError
        A light camera without its light (found when the camera is first resolved).
    """
    p = rt.spec
    gl = frame.gl
    state = frame.state
    state.apply_plan(rt.state_plan)
    rt.fbo.use()
    # Clears honour the masks the framebuffer just applied (colour mask, depth
    # mask, stencil write mask), like glClear.
    if rt.clear_stencil is not None:
        stencil = p.state.stencil
        state.stencil_write_mask(stencil.write_mask if stencil is not None else 0xFF)
    if rt.clear_depth is not None and not p.state.depth_write:
        gl.glDepthMask(1)         # a private depth buffer is cleared even when the pass does not write it
    if rt.clear_all:
        state.clear(rt.clear_all_color, rt.clear_depth, rt.clear_stencil)
    else:
        for i, rgba in rt.clear_colors:
            gl.clear_color(i, rgba)
        state.clear(None, rt.clear_depth, rt.clear_stencil)
    if rt.clear_depth is not None and not p.state.depth_write:
        gl.glDepthMask(0)
    for unit, tex in rt.textures:
        tex.use(unit)
    binding = rt.binding
    b = binding.builtins
    if frame.owners.get(rt.key) != rt.index:
        # Another pass with the same program set its values last.
        binding.write_pass_values(rt.size)
        frame.owners[rt.key] = rt.index
    if "time" in b:
        b["time"].value = frame.time
    if "frame" in b:
        b["frame"].value = frame.index
    cameras = frame.cameras
    for uniform, src in binding.camera_sourced:
        uniform.write(cameras.of_node(src.node).value_bytes(src.pin))
    cam = cameras.of(rt.camera) if rt.camera is not None else None
    view_space = p.space == "view"
    if cam is not None:
        if "view_matrix" in b:
            b["view_matrix"].write(cam.value_bytes("view"))
        if "projection_matrix" in b:
            b["projection_matrix"].write(cam.value_bytes("projection"))
        if "camera_position" in b:
            b["camera_position"].write(b"\0" * 12 if view_space else cam.value_bytes("position"))
    if binding.light_buffer is not None:
        view = cam.view if (view_space and cam is not None) else None
        # world-space lights are packed once; view-space ones again whenever the camera moved
        key = cam.serial if view is not None else None
        if key != rt.light_key:
            data, rt.light_total = pack_lights(binding.lights, p.lights, view)
            binding.light_buffer.write(data)
            rt.light_key = key
        if "light_count" in b:
            b["light_count"].value = rt.light_total
        binding.light_buffer.bind_to_uniform_block(binding.light_block)
    if p.kind == "3d":
        _draw_scene(rt, cam, view_space, frame.white, state)
    else:
        if "model_matrix" in b:
            b["model_matrix"].write(_IDENTITY_BYTES)
        if cam is not None:
            if "mv_matrix" in b:
                b["mv_matrix"].write(cam.value_bytes("view"))
            if "mvp_matrix" in b:
                b["mvp_matrix"].write(cam.value_bytes("view_projection"))
        rt.vao.render(moderngl.TRIANGLES, vertices=3)
    for src, dst, size, depth, stencil in rt.resolves:
        resolve(src, dst, size, depth, stencil)
    for tex, spec in rt.mipmaps:
        rebuild_mipmaps(tex, spec)


def _draw_scene(rt: PassRuntime, cam: CameraFrame, view_space: bool,
                white: Callable[[], moderngl.Texture], state: StateCache) -> None:
    """Draw the meshes of a 3D pass's scene, material by material, with per-mesh matrices and per-model values.

    A model's uniform values and culling are set before its meshes; the
    pass's own values go to the models that give none.
    """
    binding = rt.binding
    b = binding.builtins
    u_model, u_mv, u_mvp, u_nm = (b.get(n) for n in ("model_matrix", "mv_matrix", "mvp_matrix", "normal_matrix"))
    blank = white() if binding.material_units else None
    bound: dict[int, object] = {}
    for material, items in rt.groups:
        if binding.material_block is not None:
            material.buffer.bind_to_uniform_block(binding.material_block)
        for unit, kind in binding.material_units:
            tex = material.textures.get(kind, blank)
            if bound.get(unit) is not tex:
                tex.use(unit)
                bound[unit] = tex
        for vao, mesh in items:
            for uniform, data in binding.model_values.get(mesh.item.model, ()):
                uniform.write(data)
            if rt.model_cull:
                state.apply_plan(rt.model_cull[mesh.item.model])
            model, mv, mvp, nm = cam.mesh_bytes(mesh, view_space)
            if u_model is not None:
                u_model.write(model)
            if u_mv is not None:
                u_mv.write(mv)
            if u_mvp is not None:
                u_mvp.write(mvp)
            if u_nm is not None:
                u_nm.write(nm)
            vao.render(moderngl.TRIANGLES)
