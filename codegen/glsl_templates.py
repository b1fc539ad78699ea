"""The fixed GLSL text of generated shaders: blocks, notes, the start of each ``main``, material accessors.

Tables and templates the generator (:mod:`codegen.glsl`) writes as they are,
filling in only a count or a ``layout(...)``, and the text that follows from
the shape of a pass alone (its kind, space, attributes and varyings): the
vertex stage's ``main``, the statements the fragment ``main`` starts with, the
material accessors (``get_diffuse()``...). The byte layout of the blocks is
the renderer's contract (docs/generated-glsl.md): the comments give each
member's std140 offset.

Pure text: it never decides what a shader declares, nor any binding or
location; no OpenGL, no files, no GUI.
"""

from __future__ import annotations

from codegen import names

__all__ = ["BUILTIN_NOTES", "LIGHTS_BLOCK", "LIGHT_COUNT_LINE", "LIGHT_COUNT_NOTE", "MATERIAL_BLOCK",
           "accessor_code", "fragment_main_head", "vertex_main"]

#: The comment after each built-in uniform's declaration.
BUILTIN_NOTES = {
    "model_matrix": "model -> world",
    "view_matrix": "world -> view",
    "projection_matrix": "view -> clip",
    "mv_matrix": "view_matrix * model_matrix",
    "mvp_matrix": "projection_matrix * mv_matrix",
    "normal_matrix": "inverse transpose of the model matrix",
    "camera_position": "in the pass's space",
    "time": "seconds since the start",
    "frame": "frame number, from 0",
    "resolution": "viewport in pixels",
    "tex_offset_hor": "vec2(1 / width, 0): one texel to the right",
    "tex_offset_vert": "vec2(0, 1 / height): one texel up",
}

_ATTRIBUTE_TRANSFORMS = {
    # (world space, view space) expressions for the vertex stage
    "position": ("(model_matrix * vec4(position, 1.0)).xyz", "(mv_matrix * vec4(position, 1.0)).xyz"),
    "normal": ("normalize(normal_matrix * normal)", "normalize(normal_matrix * normal)"),
    "tangent": ("vec4(normalize(normal_matrix * tangent.xyz), tangent.w)",
                "vec4(normalize(normal_matrix * tangent.xyz), tangent.w)"),
    "texcoord": ("texcoord", "texcoord"),
    "color": ("color", "color"),
}

_FRAGMENT_GLOBALS = {
    # how the fragment stage sets each attribute's global from its interpolated input
    "position": "vs_position",
    "normal": "normalize(vs_normal)",
    "tangent": "vec4(normalize(vs_tangent.xyz), vs_tangent.w)",
    "texcoord": "vs_texcoord",
    "color": "vs_color",
}

#: The lights' std140 block: ``{LAYOUT}`` is its ``layout(...)``, ``{N}`` the pass's light count.
LIGHTS_BLOCK = """\
struct Light {
    vec3 position;               // offset 0, in the pass's space
    int type;                    // 0 directional, 1 point, 2 spot
    vec3 direction;              // 16: from the light into the scene, normalised
    int enabled;                 // 1 on, 0 off
    vec3 intensity;              // 32: rgb
    float spot_cutoff;           // 44: cosine of the cone's half angle
    float spot_exponent;         // 48
    float constant_attenuation;  // 52
    float linear_attenuation;    // 56
    float quadratic_attenuation; // 60: 64 bytes in all
};
{LAYOUT}uniform LightBlock {
    Light lights[{N}];
};"""
# where uniforms may stand alone, light_count follows the block; elsewhere it is a member of PassUniforms
LIGHT_COUNT_LINE = "uniform int light_count;         // lights actually filled, <= {N}"
LIGHT_COUNT_NOTE = "lights actually filled, <= {N}"

#: The material's std140 block: ``{LAYOUT}`` is its ``layout(...)``.
MATERIAL_BLOCK = """\
{LAYOUT}uniform MaterialBlock {
    vec3 ambient;  float alpha;               // offsets 0, 12
    vec3 diffuse;  float shininess;           // 16, 28
    vec3 specular; float shininess_strength;  // 32, 44
    vec3 emissive; uint flags;                // 48, 60: bits 24-31 mark the textures
} material;"""



def accessor_code(name: str, attributes) -> str:
    """The GLSL function of one material accessor.

    Parameters
    ----------
    name : str
        One of :data:`codegen.names.MATERIAL_ACCESSORS` (``get_diffuse``...).
    attributes : collection of str
        The vertex attributes the pass has: without ``texcoord`` the
        accessor returns the material's value alone, and ``get_normal``
        reads the normal map only with ``tangent`` as well.

    Returns
    -------
    str
        The function's definition, lines joined by ``"\\n"``, no final newline.
    """
    kind = name[len("get_"):]
    ret = names.MATERIAL_ACCESSORS[name]
    has_uv = "texcoord" in attributes
    if name == "get_normal":
        if not (has_uv and "tangent" in attributes):
            return "vec3 get_normal()\n{\n    return normal;\n}"
        bit = names.MATERIAL_FLAG_BIT["normal"]
        return (
            "vec3 get_normal()\n{\n"
            f"    if ((material.flags & (1u << {bit})) == 0u)\n"
            "        return normal;\n"
            "    // tangent space (tangent, bitangent, normal) -> the pass's space\n"
            "    vec3 t = normalize(tangent.xyz - normal * dot(normal, tangent.xyz));\n"
            "    vec3 b = cross(normal, t) * tangent.w;\n"
            "    vec3 n = texture(material_normal_map, texcoord).xyz * 2.0 - 1.0;\n"
            "    return normalize(mat3(t, b, normal) * n);\n"
            "}"
        )
    field = kind
    if not has_uv:
        return f"{ret} {name}()\n{{\n    return material.{field};\n}}"
    bit = names.MATERIAL_FLAG_BIT[kind]
    swizzle = ".rgb" if ret == "vec3" else ".r"
    return (
        f"{ret} {name}()\n{{\n"
        f"    {ret} value = material.{field};\n"
        f"    if ((material.flags & (1u << {bit})) != 0u)\n"
        f"        value *= texture(material_{kind}_map, texcoord){swizzle};\n"
        "    return value;\n"
        "}"
    )


def vertex_main(kind: str, space: str, attributes, varyings) -> str:
    """The vertex stage's ``main``: the clip position, then every interpolated output.

    Parameters
    ----------
    kind : str
        The pass's kind: ``"3d"`` transforms the mesh's attributes, ``"2d"``
        draws one triangle covering the viewport.
    space : str
        ``"world"`` or ``"view"``: the space a 3D pass's attributes are given in.
    attributes : sequence of str
        The vertex attributes of a 3D pass, in declaration order.
    varyings : sequence of VaryingSpec
        Each sets ``vs_<name>`` from its vertex transform ``tout_<name>()``, in this order.

    Returns
    -------
    str
        The function, lines joined by ``"\\n"``, no final newline; one line per varying at its end.
    """
    body = []
    if kind == "3d":
        body.append("gl_Position = mvp_matrix * vec4(position, 1.0);")
        column = 0 if space == "world" else 1
        for a in attributes:
            body.append(f"vs_{a} = {_ATTRIBUTE_TRANSFORMS[a][column]};")
    else:
        body += [
            "// one triangle covering the viewport: vertex 0 at (-1, -1), 1 at (3, -1), 2 at (-1, 3)",
            "vec2 corner = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1));",
            "gl_Position = vec4(corner - 1.0, 0.0, 1.0);",
            "vs_texcoord = 0.5 * corner;",
        ]
    for v in varyings:
        body.append(f"vs_{v.name} = tout_{v.name}();")
    return "void main()\n{\n" + "\n".join(f"    {line}" for line in body) + "\n}"


def fragment_main_head(kind: str, attributes, varyings) -> str:
    """The statements the fragment stage's ``main`` starts with: each interpolated global set from its input.

    Parameters
    ----------
    kind : str
        The pass's kind: a ``"3d"`` pass sets one global per attribute, a
        ``"2d"`` pass ``texcoord`` alone.
    attributes : sequence of str
        The vertex attributes of a 3D pass, in declaration order.
    varyings : sequence of VaryingSpec
        Each sets its global from ``vs_<name>``, through ``tin_<name>`` where it has fragment code.

    Returns
    -------
    str
        One statement a line, unindented, joined by ``"\\n"``: the attributes' (or ``texcoord``) first,
        then one per varying in order.
    """
    body = []
    if kind == "3d":
        for a in attributes:
            body.append(f"{a} = {_FRAGMENT_GLOBALS[a]};")
    else:
        body.append("texcoord = vs_texcoord;")
    for v in varyings:
        value = f"tin_{v.name}(vs_{v.name})" if v.fragment_code else f"vs_{v.name}"
        body.append(f"{v.name} = {value};")
    return "\n".join(body)
