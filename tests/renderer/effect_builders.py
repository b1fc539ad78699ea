"""Tiny effects built as IR for the renderer tests: 4x4 textures, 2D passes, a plane seen from above."""

from __future__ import annotations

from codegen.ir import (
    CameraSpec,
    Effect,
    InputSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    Size,
    TextureSpec,
)

# no culling, no depth: a 2D pass's state
FLAT = RenderState(cull="none", depth_test=False, depth_write=False)


def tex(name, fmt="rgba8", size=Size(4, 4), **kw):
    """A rendered texture, 4x4 and nearest-filtered unless told."""
    return TextureSpec(name, format=fmt, size=size, filter="nearest", **kw)


def pass2d(name, outputs, inputs=(), uniforms=(), state=FLAT, functions=()):
    """A full-screen 2D pass with no depth test, its node named like the pass."""
    return Pass(name, kind="2d", semantics="post", state=state, outputs=outputs, inputs=inputs,
                uniforms=uniforms, functions=functions, origin=name)


def make_effect(passes, screen, size=(4, 4), **kw):
    """An effect named ``test`` of these passes, showing ``screen``."""
    return Effect("test", passes=tuple(passes), screen=screen, size=size, **kw)


def plane_pass(name, out, code, samples=0, camera=None, **kw):
    """A 3D pass drawing the built-in plane, by default seen from straight above through an orthographic camera."""
    cam = camera or CameraSpec("above", mode="static", position=(0, 5, 0.001), target=(0, 0, 0),
                               projection="orthographic", ortho_size=0.25, near=1, far=10)
    scene = SceneSpec("ground", models=(ModelSpec("builtin:plane"),))
    return Pass(name, kind="3d", state=RenderState(cull="back", samples=samples), camera=cam, scene=scene,
                attributes=("position", "normal"), outputs=(OutputSpec(out, code),), origin=name, **kw)


def chain():
    """Four 2D passes on 8x8 textures, a -> b -> c -> final, each reading the one before."""
    a, b, c = (TextureSpec(n, format="rgba8", size=Size(8, 8), filter="nearest") for n in "abc")
    final = TextureSpec("final", format="rgba8", size=Size(8, 8), filter="nearest")
    passes = [
        pass2d("pa", (OutputSpec(a, "a = vec4(texcoord, 0.25, 1.0);"),)),
        pass2d("pb", (OutputSpec(b, "b = texture(a, texcoord).gbra;"),), inputs=(InputSpec(a),)),
        pass2d("pc", (OutputSpec(c, "c = texture(b, texcoord) * 0.5;"),), inputs=(InputSpec(b),)),
        pass2d("pd", (OutputSpec(final, "final = texture(c, texcoord) + vec4(0.0, 0.0, 0.0, 0.5);"),),
                inputs=(InputSpec(c),)),
    ]
    return make_effect(passes, "final", size=(8, 8))
