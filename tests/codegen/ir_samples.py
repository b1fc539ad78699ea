"""Pass IR built by hand for tests: the thesis tutorial's shadow mapping and a 2D blur.

Other test modules may import these builders; each returns fresh frozen
objects, so a test can ``dataclasses.replace`` one field to make a bad case.
Node ids follow examples/shadow_mapping.json where it has the same node.
"""

from __future__ import annotations

import math

from codegen.ir import (
    CameraSpec,
    Clear,
    Effect,
    FunctionSpec,
    InputSpec,
    LightSpec,
    ModelSpec,
    OutputSpec,
    Param,
    Pass,
    RenderState,
    SceneSpec,
    Size,
    TextureSpec,
    UniformSource,
    UniformSpec,
    VaryingSpec,
)

LIGHT = LightSpec(
    id="light", kind="spot", position=(10.0, 10.0, 10.0),
    direction=tuple(-c / math.sqrt(3.0) for c in (1.0, 1.0, 1.0)), cutoff_deg=30.0,
)
LIGHT_CAM = CameraSpec(id="light_cam", mode="light", position=(10.0, 10.0, 10.0), fov_deg=None, near=1.0, far=31.0,
                       light="light")
VIEWER = CameraSpec(id="viewer", mode="viewer")
SCENE = SceneSpec(id="scene", models=(ModelSpec("builtin:default"),), lights=("light",))

SHADOW_MAP = TextureSpec(name="shadow_map", kind="depth", format="depth32f", size=Size(1024, 1024),
                         semantic="shadow", origin="shadow_map")
COLOR_BUFFER = TextureSpec(name="color_buffer", format="rgba8", semantic="surface", origin="color_buffer")

SHADOW_CODE = """\
float shadow()
{
    // front faces are culled in the depth pass, so lit faces need no bias
    return (texture(shadow_map, lposition.xy).r < lposition.z) ? 0.0 : 1.0;
}"""

SHADING_CODE = """\
vec3 shading()
{
    vec3 L = normalize(lights[0].position - position);
    float dp = max(0.0, dot(L, normal));
    vec3 color = get_diffuse();
    return 0.1 * color + shadow() * dp * lights[0].intensity * color;
}"""

TOUT_LPOSITION = """\
vec4 tout_lposition()
{
    return light_vp_matrix * model_matrix * vec4(position, 1.0);
}"""

TIN_LPOSITION = """\
vec4 tin_lposition(vec4 lp)
{
    lp.xyz /= lp.w;
    lp.xyz = 0.5 * lp.xyz + 0.5;
    return lp;
}"""


def shadow_pass() -> Pass:
    """The tutorial's first pass: depth from the light, front faces culled, into a 1024² depth32f map."""
    return Pass(
        name="shadow_pass",
        kind="3d",
        semantics="pre",
        state=RenderState(cull="front", clear=Clear(color=None, depth=1.0)),
        camera=LIGHT_CAM,
        scene=SCENE,
        depth=SHADOW_MAP,
        origin="shadow_pass",
    )


def light_vp_uniform() -> UniformSpec:
    return UniformSpec(name="light_vp_matrix", type="mat4", stage="vertex",
                       source=UniformSource("light_cam", "view_projection"), origin="light_vp")


def lposition_varying() -> VaryingSpec:
    return VaryingSpec(name="lposition", type="vec4", vertex_code=TOUT_LPOSITION, fragment_code=TIN_LPOSITION,
                       origin="lposition")


def shadow_function() -> FunctionSpec:
    return FunctionSpec(name="shadow", code=SHADOW_CODE, return_type="float", stage="fragment", priority=1,
                        origin="shadow_fn")


def shading_function() -> FunctionSpec:
    return FunctionSpec(name="shading", code=SHADING_CODE, return_type="vec3", stage="fragment",
                        origin="shading_fn")


def surface_output() -> OutputSpec:
    return OutputSpec(texture=COLOR_BUFFER, code="color_buffer = vec4(shading(), 1.0);", origin="out_color")


def surface_pass() -> Pass:
    """The tutorial's second pass: shading with one light, materials and the shadow map."""
    return Pass(
        name="surface_pass",
        kind="3d",
        semantics="surface",
        camera=VIEWER,
        scene=SCENE,
        lights=1,
        materials=True,
        attributes=("position", "normal", "texcoord"),
        space="world",
        inputs=(InputSpec(SHADOW_MAP, origin="shadow_map"),),
        outputs=(surface_output(),),
        uniforms=(light_vp_uniform(),),
        varyings=(lposition_varying(),),
        functions=(shadow_function(), shading_function()),
        after=("shadow_pass",),
        origin="surface_pass",
    )


BLURRED = TextureSpec(name="blurred", format="rgba8", origin="blurred")

BLUR_CODE = """\
vec4 blur5(sampler2D image, vec2 uv, vec2 delta)
{
    // 5-tap Gaussian (binomial 1 4 6 4 1 / 16) along one axis
    vec4 sum = 6.0 * texture(image, uv);
    sum += 4.0 * (texture(image, uv + delta) + texture(image, uv - delta));
    sum += texture(image, uv + 2.0 * delta) + texture(image, uv - 2.0 * delta);
    return sum / 16.0;
}"""


def blur_function() -> FunctionSpec:
    return FunctionSpec(name="blur5", code=BLUR_CODE, return_type="vec4",
                        params=(Param("sampler2D", "image"), Param("vec2", "uv"), Param("vec2", "delta")),
                        origin="blur_fn")


def blur_pass() -> Pass:
    """A 2D pass blurring the surface colour horizontally into ``blurred``."""
    return Pass(
        name="blur_pass",
        kind="2d",
        semantics="post",
        state=RenderState(cull="none", depth_test=False, depth_write=False),
        inputs=(InputSpec(COLOR_BUFFER, origin="color_buffer"),),
        outputs=(OutputSpec(BLURRED, code="blurred = blur5(color_buffer, texcoord, radius * tex_offset_hor);",
                            origin="blur_out"),),
        uniforms=(UniformSpec(name="radius", type="float", value=(1.5,), ui_range=(0.0, 4.0), origin="radius"),),
        functions=(blur_function(),),
        origin="blur_pass",
    )


def shadow_effect(glsl: str = "330") -> Effect:
    """The tutorial's two passes and a blur of the result, as one effect."""
    return Effect(
        name="Shadow mapping",
        passes=(shadow_pass(), surface_pass(), blur_pass()),
        textures={t.name: t for t in (SHADOW_MAP, COLOR_BUFFER, BLURRED)},
        screen="blurred",
        cameras={c.id: c for c in (LIGHT_CAM, VIEWER)},
        lights={LIGHT.id: LIGHT},
        scenes={SCENE.id: SCENE},
        lifetimes={"shadow_map": (0, 1), "color_buffer": (1, 2), "blurred": (2, 2)},
        glsl=glsl,
    )
