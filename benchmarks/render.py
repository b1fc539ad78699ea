"""Benchmark: the renderer's frame cost against hand-written moderngl, and program build cold vs warm.

Not a test: it prints and asserts nothing. Run ``python -m benchmarks render``
(or ``python -m benchmarks.render``); the figures are in docs/performance.md,
section "Renderer".

1. **Frame cost.** ``EffectRenderer`` runs the thesis tutorial
   (examples/shadow_mapping.json: a 1024² depth pass from the spot light, then
   the lit surface reading it) on ``builtin:default``, with the shadow map in
   depth24 (the example asks for depth32f, which plain moderngl cannot make). Beside it, in the same
   process and on the same context, a hand-written moderngl program does the
   same two passes with its own shaders (the same maths) on the same meshes:
   its own buffers, vertex arrays, framebuffers, uniform buffers and
   per-mesh matrices, nothing from the renderer but the mesh data. Frames
   alternate between the two so drift hits both alike. For each, the median
   over many frames of:

   * CPU: thread time of the calling thread while it issues the frame
     (Python and driver submission; llvmpipe rasterises on its own threads);
   * wall: the frame plus ``ctx.finish()``, i.e. until the pixels exist.

   at 64×64 (where overhead shows) and at 800×600.

2. **Program build.** Compile, link and first draw of the tutorial's two
   programs, cold (a source never seen, so neither Mesa's shader cache nor
   the renderer's program cache helps: a unique comment is added), warm
   driver (the same source in a new renderer: Mesa's cache), and warm cache
   (``EffectRenderer.update`` with an unchanged effect: the renderer's own
   program cache).
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "shadow_mapping.json"
FRAMES = {(64, 64): 400, (800, 600): 100}
WARMUP = 5

SHADOW_VS = """#version 330 core
in vec3 position;
uniform mat4 mvp_matrix;
void main() { gl_Position = mvp_matrix * vec4(position, 1.0); }
"""
SHADOW_FS = """#version 330 core
void main() { }
"""
SURFACE_VS = """#version 330 core
in vec3 position;
in vec3 normal;
uniform mat4 model_matrix;
uniform mat4 mvp_matrix;
uniform mat3 normal_matrix;
uniform mat4 light_vp_matrix;
out vec3 vs_position;
out vec3 vs_normal;
out vec4 vs_lposition;
void main() {
    gl_Position = mvp_matrix * vec4(position, 1.0);
    vs_position = (model_matrix * vec4(position, 1.0)).xyz;
    vs_normal = normalize(normal_matrix * normal);
    vs_lposition = light_vp_matrix * model_matrix * vec4(position, 1.0);
}
"""
SURFACE_FS = """#version 330 core
in vec3 vs_position;
in vec3 vs_normal;
in vec4 vs_lposition;
layout(std140) uniform LightBlock { vec3 light_position; int type; vec3 direction; int enabled;
                                    vec3 intensity; float cutoff; vec4 rest; };
layout(std140) uniform MaterialBlock { vec3 ambient; float alpha; vec3 diffuse; float shininess;
                                       vec3 specular; float strength; vec3 emissive; uint flags; };
uniform sampler2D shadow_map;
out vec4 color_buffer;
void main() {
    vec3 n = normalize(vs_normal);
    vec4 lp = vs_lposition;
    lp.xyz = 0.5 * (lp.xyz / lp.w) + 0.5;
    float shadow = (texture(shadow_map, lp.xy).r < lp.z) ? 0.0 : 1.0;
    vec3 L = normalize(light_position - vs_position);
    float dp = max(0.0, dot(L, n));
    color_buffer = vec4(0.1 * diffuse + shadow * dp * intensity * diffuse, 1.0);
}
"""


class HandWritten:
    """The tutorial's two passes in plain moderngl: what a programmer would write without passgraph.

    ``shaders`` is (shadow vertex, shadow fragment, surface vertex, surface
    fragment); by default the hand-written ones above. Given the renderer's
    generated sources instead, the difference to the renderer is its
    run-time overhead alone.
    """

    def __init__(self, ctx, size, effect, shaders=None):
        from renderer.camera import Camera, gl_bytes, light_camera, normal_matrix
        from renderer.lights import pack_light
        from renderer.materials import pack_material
        from renderer.scene import load_scene

        self.ctx = ctx
        self.gl_bytes = gl_bytes
        scene = load_scene(next(iter(effect.scenes.values())))
        light = next(iter(effect.lights.values()))
        viewer = next(c for c in effect.cameras.values() if c.mode == "viewer")
        light_spec = next(c for c in effect.cameras.values() if c.mode == "light")
        self.view_proj = Camera.from_spec(viewer).view_projection(size[0] / size[1])
        self.light_vp = light_camera(light, light_spec).view_projection(1.0)
        svs, sfs, vs, fs = shaders or (SHADOW_VS, SHADOW_FS, SURFACE_VS, SURFACE_FS)
        self.shadow_prog = ctx.program(vertex_shader=svs, fragment_shader=sfs)
        self.surface_prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
        self.surface_prog["shadow_map"].value = 0
        self.surface_prog["LightBlock"].binding = 0
        self.surface_prog["MaterialBlock"].binding = 1
        if "light_count" in self.surface_prog:
            self.surface_prog["light_count"].value = 1
        self.white = ctx.texture((1, 1), 4, b"\xff" * 4)
        uses_uv = "texcoord" in self.surface_prog
        if "material_diffuse_map" in self.surface_prog:
            self.surface_prog["material_diffuse_map"].value = 1
        self.light_ubo = ctx.buffer(pack_light(light))
        self.meshes = []
        for item in scene.meshes:
            m = item.mesh
            uv = m.texcoords if m.texcoords is not None else np.zeros((len(m.positions), 2), "f4")
            vbo = ctx.buffer(np.hstack([m.positions, m.normals, uv]).astype("f4").tobytes())
            ibo = ctx.buffer(m.indices.astype("u4").tobytes())
            shadow_vao = ctx.vertex_array(self.shadow_prog, [(vbo, "3f 20x", "position")], ibo, 4)
            layout = [(vbo, "3f 3f 2f", "position", "normal", "texcoord")] if uses_uv else \
                [(vbo, "3f 3f 8x", "position", "normal")]
            surface_vao = ctx.vertex_array(self.surface_prog, layout, ibo, 4)
            material = ctx.buffer(pack_material(m.material))
            model = item.matrix
            self.meshes.append((shadow_vao, surface_vao, material, model, normal_matrix(model), vbo, ibo))
        self.shadow_map = ctx.depth_texture((1024, 1024))
        self.shadow_map.compare_func = ""
        self.shadow_fbo = ctx.framebuffer(depth_attachment=self.shadow_map)
        self.color = ctx.texture(size, 4)
        self.depth = ctx.depth_texture(size)
        self.fbo = ctx.framebuffer([self.color], self.depth)
        self.light_vp_bytes = gl_bytes(self.light_vp)

    def frame(self):
        import moderngl

        ctx, gl_bytes = self.ctx, self.gl_bytes
        # pass 1: depth from the light, front faces culled
        self.shadow_fbo.use()
        self.shadow_fbo.clear(depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.cull_face = "front"
        mvp = self.shadow_prog["mvp_matrix"]
        for shadow_vao, _, _, model, _, _, _ in self.meshes:
            mvp.write(gl_bytes(self.light_vp @ model))
            shadow_vao.render()
        # pass 2: the lit surface from the viewer, reading the shadow map
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        ctx.cull_face = "back"
        self.shadow_map.use(0)
        self.white.use(1)
        self.light_ubo.bind_to_uniform_block(0)
        prog = self.surface_prog
        prog["light_vp_matrix"].write(self.light_vp_bytes)
        u_model, u_mvp, u_nm = prog["model_matrix"], prog["mvp_matrix"], prog["normal_matrix"]
        for _, surface_vao, material, model, nm, _, _ in self.meshes:
            material.bind_to_uniform_block(1)
            u_model.write(gl_bytes(model))
            u_mvp.write(gl_bytes(self.view_proj @ model))
            u_nm.write(gl_bytes(nm))
            surface_vao.render()

    def release(self):
        for shadow_vao, surface_vao, material, _, _, vbo, ibo in self.meshes:
            for obj in (shadow_vao, surface_vao, material, vbo, ibo):
                obj.release()
        for obj in (self.shadow_fbo, self.fbo, self.shadow_map, self.color, self.depth, self.light_ubo, self.white,
                    self.shadow_prog, self.surface_prog):
            obj.release()


def with_depth24(effect):
    """The effect with its depth32f textures made depth24: the depth format moderngl itself offers,
    so the hand-written program draws into the same kind of shadow map."""
    def fix(t):
        return dataclasses.replace(t, format="depth24") if t is not None and t.format == "depth32f" else t

    passes = []
    for p in effect.passes:
        passes.append(dataclasses.replace(
            p, depth=fix(p.depth), inputs=tuple(dataclasses.replace(i, texture=fix(i.texture)) for i in p.inputs)))
    return dataclasses.replace(effect, passes=tuple(passes),
                               textures={n: fix(t) for n, t in effect.textures.items()})


def _measure(ctx, frame) -> tuple[float, float]:
    cpu0 = time.thread_time_ns()
    wall0 = time.perf_counter_ns()
    frame()
    cpu = time.thread_time_ns() - cpu0
    ctx.finish()
    wall = time.perf_counter_ns() - wall0
    return cpu / 1e3, wall / 1e3


def frame_costs(ctx, effect, size) -> dict:
    """Median per-frame CPU and wall µs of the renderer and the hand-written program, interleaved."""
    from renderer.effect_renderer import EffectRenderer
    from renderer.targets import park_framebuffer

    from codegen.glsl import generate_pass

    r = EffectRenderer(ctx, effect, size=size, base_dir=EXAMPLE.parent)
    r.build()
    hand = HandWritten(ctx, size, effect)
    generated = [generate_pass(p, effect.glsl, effect.name) for p in effect.passes]
    same = HandWritten(ctx, size, effect, shaders=(generated[0].vertex.text, generated[0].fragment.text,
                                                   generated[1].vertex.text, generated[1].fragment.text))
    runs = [("renderer", lambda: r.frame(0.0)), ("hand", hand.frame), ("same", same.frame)]
    for _ in range(WARMUP):
        for _, fn in runs:
            fn()
        ctx.finish()
    samples = {name: ([], []) for name, _ in runs}
    for i in range(FRAMES[size]):
        # rotate the order so that no variant always follows the same one
        for name, fn in runs[i % 3:] + runs[:i % 3]:
            cpu, wall = _measure(ctx, fn)
            samples[name][0].append(cpu)
            samples[name][1].append(wall)
    # the two agree on the image (same maths), up to rasterisation of the same triangles
    ours = r.read()
    theirs = np.frombuffer(hand.color.read(), np.uint8).reshape(size[1], size[0], 4)[::-1]
    differ = float((np.abs(ours.astype(int) - theirs.astype(int)).max(axis=2) > 2).mean())
    if differ and os.environ.get("PASSGRAPH_BENCH_DUMP"):
        from PIL import Image
        Image.fromarray(np.concatenate([ours, theirs], axis=1)).save(
            Path(os.environ["PASSGRAPH_BENCH_DUMP"]) / f"render_{size[0]}x{size[1]}.png")
    r.release()
    park_framebuffer(ctx)
    hand.release()
    same.release()
    return {name: (statistics.median(c), statistics.median(w)) for name, (c, w) in samples.items()} | {
        "pixels_differing": differ}


def _with_nonce(effect, nonce: str):
    """The effect with a comment added to one function of every pass, so no cache knows its source."""
    passes = []
    for p in effect.passes:
        if p.functions:
            f = p.functions[0]
            p = dataclasses.replace(p, functions=(dataclasses.replace(f, code=f.code + f"\n// {nonce}"),
                                                  *p.functions[1:]))
        elif p.outputs:
            o = p.outputs[0]
            p = dataclasses.replace(p, outputs=(dataclasses.replace(o, code=o.code + f" // {nonce}"),
                                                *p.outputs[1:]))
        else:
            code = f"float nonce_{nonce}() {{ return 1.0; }}"
            from codegen.ir import FunctionSpec
            p = dataclasses.replace(p, functions=(FunctionSpec(f"nonce_{nonce}", code, "float"),))
        passes.append(p)
    return dataclasses.replace(effect, passes=tuple(passes))


def _timed_ms(fn, *args):
    """``fn(*args)`` and the milliseconds it took."""
    t = time.perf_counter()
    value = fn(*args)
    return value, (time.perf_counter() - t) * 1e3


def build_costs(ctx, effect, rounds: int = 5) -> dict:
    """Median ms of build + first frame: cold, warm in Mesa's cache, warm in the renderer's cache."""
    from renderer.effect_renderer import EffectRenderer

    def built(fresh):
        r = EffectRenderer(ctx, fresh, size=(64, 64), base_dir=EXAMPLE.parent)
        r.build()
        r.frame(0.0)
        ctx.finish()
        return r

    def updated(r, fresh):
        r.update(fresh)
        r.frame(0.0)
        ctx.finish()

    cold, warm_driver, warm_cache = [], [], []
    for k in range(rounds):
        fresh = _with_nonce(effect, f"n{time.time_ns()}_{k}")
        r, ms = _timed_ms(built, fresh)
        cold.append(ms)
        r.release()
        r, ms = _timed_ms(built, fresh)
        warm_driver.append(ms)
        _, ms = _timed_ms(updated, r, fresh)
        warm_cache.append(ms)
        r.release()
    return {"cold": statistics.median(cold), "warm_driver": statistics.median(warm_driver),
            "warm_cache": statistics.median(warm_cache)}


def main() -> int:
    """Print both measurements; the runner of ``python -m benchmarks`` calls this."""
    from nodegraph.compiler import compile_file
    from renderer.context import create_headless, release

    effect = with_depth24(compile_file(EXAMPLE).effect)
    ctx = create_headless()
    print(f"renderer benchmark: {EXAMPLE.name} on {ctx.info['GL_RENDERER']}, Python {sys.version.split()[0]}")
    print("medians in µs; 'hand' uses its own shaders, 'same' is hand-written moderngl running the renderer's "
          "generated shaders")
    print(f"{'size':>9} {'frames':>6} | {'CPU: renderer':>13} {'hand':>7} {'same':>7} {'r/hand':>6} {'r/same':>6} | "
          f"{'wall: renderer':>14} {'hand':>7} {'same':>7} {'r/hand':>6} {'r/same':>6}")
    for size in FRAMES:
        res = frame_costs(ctx, effect, size)
        (rc, rw), (hc, hw), (sc, sw) = res["renderer"], res["hand"], res["same"]
        print(f"{size[0]:>4}x{size[1]:<4} {FRAMES[size]:>6} | {rc:>13.1f} {hc:>7.1f} {sc:>7.1f} {rc / hc:>5.2f}x "
              f"{rc / sc:>5.2f}x | {rw:>14.1f} {hw:>7.1f} {sw:>7.1f} {rw / hw:>5.2f}x {rw / sw:>5.2f}x   "
              f"({res['pixels_differing']:.2%} of pixels differ from 'hand')")
    build = build_costs(ctx, effect)
    print(f"program build + first frame (2 passes, 64x64, median ms): cold {build['cold']:.1f}, "
          f"warm in Mesa's cache {build['warm_driver']:.1f}, warm in the renderer's cache "
          f"{build['warm_cache']:.2f}")
    release(ctx)
    return 0


if __name__ == "__main__":
    sys.exit(main())
