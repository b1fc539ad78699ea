"""Run one GLSL function over a tiny float target, with no renderer involved.

A helper module for the effect-macro tests (not a test file): they compile a
macro's functions into a bare full-screen program and feed them synthetic
textures whose right answer is known.
"""

from __future__ import annotations

import numpy as np

VERTEX = """#version 330 core
out vec2 vs_texcoord;
void main()
{
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    vs_texcoord = p * 0.5 + 0.5;
    gl_Position = vec4(p, 0.0, 1.0);
}"""


def run_fullscreen(ctx, code: str, call: str, textures: dict, size: tuple[int, int], uniforms: str = "",
                   values: dict | None = None) -> np.ndarray:
    """Draw ``result = vec4(CALL)`` over a float target of ``size``; return its pixels (rows bottom-up).

    The 2D built-ins ``tex_offset_hor`` and ``tex_offset_vert`` are set for
    ``size``, as the renderer sets them for a pass's viewport.
    """
    samplers = "".join(f"uniform sampler2D {name};\n" for name in textures)
    fragment = (f"#version 330 core\nin vec2 vs_texcoord;\nuniform vec2 tex_offset_hor;\nuniform vec2 tex_offset_vert;\n"
                f"{uniforms}\n{samplers}out vec4 result;\n{code}\n"
                f"void main()\n{{\n    vec2 texcoord = vs_texcoord;\n    result = vec4({call});\n}}\n")
    prog = ctx.program(vertex_shader=VERTEX, fragment_shader=fragment)
    target = ctx.texture(size, 4, dtype="f4")
    fbo = ctx.framebuffer([target])
    vao = ctx.vertex_array(prog, [])
    try:
        fbo.use()
        ctx.viewport = (0, 0, *size)
        for name, value in {"tex_offset_hor": (1.0 / size[0], 0.0), "tex_offset_vert": (0.0, 1.0 / size[1]),
                            **(values or {})}.items():
            if name in prog:
                prog[name].value = value
        for unit, (name, tex) in enumerate(textures.items()):
            tex.use(unit)
            prog[name].value = unit
        vao.render(vertices=3)
        return np.frombuffer(target.read(), np.float32).reshape(size[1], size[0], 4).copy()
    finally:
        # moderngl rebinds the last framebuffer it bound when it makes the next one:
        # leave framebuffer 0 bound, not the one released here
        ctx.detect_framebuffer(0).use()
        for obj in (vao, fbo, target, prog):
            obj.release()
