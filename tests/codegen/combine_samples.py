"""Passes built by hand for the combining tests: one of everything, named after a tag.

``p3("a")`` is a 3D surface pass whose every element (input, output, uniform,
varying, function) is named after ``"a"``, so two such passes differ in
nothing but their names and merge; a test changes one field to make a case.
"""

from __future__ import annotations

from codegen.ir import (
    CameraSpec,
    FunctionSpec,
    InputSpec,
    ModelSpec,
    OutputSpec,
    Pass,
    RenderState,
    SceneSpec,
    TextureSpec,
    UniformSpec,
    VaryingSpec,
)

CAM = CameraSpec("cam")
SCENE = SceneSpec("scene", models=(ModelSpec("builtin:default"),))


def tex(name: str, **kw) -> TextureSpec:
    return TextureSpec(name, **kw)


def p3(tag: str, **kw) -> Pass:
    """A 3D surface pass with one of everything, all named after ``tag``."""
    fields = dict(
        name=f"p_{tag}", kind="3d", semantics="surface", camera=CAM, scene=SCENE, attributes=("normal",),
        inputs=(InputSpec(tex(f"in_{tag}")),),
        outputs=(OutputSpec(tex(f"out_{tag}"), code=f"out_{tag} = vec4(f_{tag}(), 1.0);"),),
        uniforms=(UniformSpec(f"u_{tag}", "float"),),
        varyings=(VaryingSpec(f"v_{tag}", "vec3", f"vec3 tout_v_{tag}() {{ return position; }}"),),
        functions=(FunctionSpec(f"f_{tag}", f"vec3 f_{tag}() {{ return vec3(u_{tag}); }}", "vec3"),),
    )
    fields.update(kw)
    return Pass(**fields)


def p2(tag: str, **kw) -> Pass:
    """A 2D post pass reading ``in_TAG`` and writing ``out_TAG``."""
    fields = dict(
        name=f"p_{tag}", kind="2d", semantics="post",
        state=RenderState(cull="none", depth_test=False, depth_write=False),
        inputs=(InputSpec(tex(f"in_{tag}")),),
        outputs=(OutputSpec(tex(f"out_{tag}"), code=f"out_{tag} = texture(in_{tag}, texcoord);"),),
    )
    fields.update(kw)
    return Pass(**fields)


def state(**kw) -> RenderState:
    return RenderState(**kw)


def out(name, code=None, **kw) -> OutputSpec:
    tex_kw = {k: kw.pop(k) for k in ("semantic", "format", "size", "samples") if k in kw}
    return OutputSpec(tex(name, **tex_kw), code or f"{name} = vec4(1.0);", **kw)
