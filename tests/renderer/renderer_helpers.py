"""Small hand-written GL programs and readers for the exact-byte tests of the renderer."""

from __future__ import annotations

import numpy as np

VERTEX = """#version 330 core
in vec3 position;
void main() { gl_Position = vec4(position, 1.0); }
"""

FRAGMENT = """#version 330 core
uniform vec4 color;
out vec4 out_color;
void main() { out_color = color; }
"""

FRAGMENT_MRT = """#version 330 core
uniform vec4 color0;
uniform vec4 color1;
layout(location = 0) out vec4 first;
layout(location = 1) out vec4 second;
void main() { first = color0; second = color1; }
"""


def program(ctx, fragment: str = FRAGMENT):
    return ctx.program(vertex_shader=VERTEX, fragment_shader=fragment)


def quad(ctx, prog, z: float = 0.0, rect=(-1.0, -1.0, 1.0, 1.0), clockwise: bool = False):
    """Two triangles covering ``rect`` in clip space at depth ``z`` (counter-clockwise unless asked)."""
    x0, y0, x1, y1 = rect
    tris = [(x0, y0), (x1, y0), (x1, y1), (x0, y0), (x1, y1), (x0, y1)]
    if clockwise:
        tris = [tris[0], tris[2], tris[1], tris[3], tris[5], tris[4]]
    data = np.array([(x, y, z) for x, y in tris], dtype=np.float32)
    vbo = ctx.buffer(data.tobytes())
    return ctx.vertex_array(prog, [(vbo, "3f", "position")]), vbo


def rgba(texture) -> np.ndarray:
    """A 4-channel uint8 texture as (rows, cols, 4), row 0 at the bottom as OpenGL stores it."""
    w, h = texture.size
    return np.frombuffer(texture.read(), dtype=np.uint8).reshape(h, w, texture.components)


def render_once(ctx, effect, **kw) -> np.ndarray:
    """One frame (at time 0) of ``effect`` by a fresh EffectRenderer, read as uint8 RGBA, top row first.

    ``kw`` goes to :class:`renderer.effect_renderer.EffectRenderer` (size, base_dir...).
    """
    from renderer.effect_renderer import EffectRenderer

    r = EffectRenderer(ctx, effect, **kw)
    try:
        r.build()
        r.frame(0.0)
        return r.read()
    finally:
        r.release()


def render_graph_float(ctx, graph: dict, size, texture: str = "shown"):
    """Compile graph-file data ``graph`` and draw one frame at ``size``.

    Returns ``texture`` read as floats, the GPU texture of each named
    texture (by ``id``: names that share one were aliased), and the
    compile result.
    """
    import json

    from nodegraph.compiler import compile_document
    from nodegraph.fileformat import loads
    from renderer.effect_renderer import EffectRenderer

    result = compile_document(loads(json.dumps(graph)))
    r = EffectRenderer(ctx, result.effect, size=size)
    try:
        r.build()
        r.frame(0.0)
        image = r.read_float(texture)
        slots = {name: id(target) for name, target in r.targets.by_name.items()}
    finally:
        r.release()
    return image, slots, result
