"""The GLSL generator: one pass of the IR in, a vertex and a fragment shader out.

The layout and every name follow docs/generated-glsl.md, the contract with the
renderer and with the people who write GLSL inside graphs. Sections come in
the thesis's order; user functions are prototyped before any body, so they may
call each other; built-in uniforms are declared only in the stages whose code
uses them; every line records the node it came from (:class:`LineOrigin`), so
a compiler error can be shown on the node and the line of its own code.

What differs between targets comes from the target's record
(:class:`codegen.targets.GlslTarget`), never from its name. The generator
also decides the program's binding table (:class:`codegen.bindings.Bindings`:
texture units, block bindings, attribute and output locations), writes it
into the GLSL where the target takes explicit layouts and returns it with
the sources either way, so a renderer binds by it instead of choosing.

The same pass always gives the same bytes: everything is emitted in the order
of the IR's tuples or of fixed tables, never of a set or a clock.

Pure text: no OpenGL, no files, no GUI.
"""

from __future__ import annotations

import textwrap

from codegen import glsl_types, names
from codegen.bindings import PASS_UNIFORMS, Bindings
from codegen.code_cache import code_cache
from codegen.errors import CodegenError, Diagnostic
from codegen.functions import identifiers, parse_function, signature_line
from codegen.ir import ATTRIBUTES, Effect, FunctionSpec, Pass, VaryingSpec
from codegen.linemap import LineOrigin, PassSource, ShaderSource
from codegen.targets import DEFAULT_TARGET, GlslTarget, get_target
from codegen.validate import errors_of, validate_effect, validate_pass

__all__ = ["LineOrigin", "ShaderSource", "PassSource", "Bindings", "generate_pass", "generate_effect"]

_BUILTIN_NOTES = {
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

_LIGHTS_BLOCK = """\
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
_LIGHT_COUNT_LINE = "uniform int light_count;         // lights actually filled, <= {N}"
_LIGHT_COUNT_NOTE = "lights actually filled, <= {N}"

_MATERIAL_BLOCK = """\
{LAYOUT}uniform MaterialBlock {
    vec3 ambient;  float alpha;               // offsets 0, 12
    vec3 diffuse;  float shininess;           // 16, 28
    vec3 specular; float shininess_strength;  // 32, 44
    vec3 emissive; uint flags;                // 48, 60: bits 24-31 mark the textures
} material;"""


class _Writer:
    """Lines of one shader with the origin of each."""

    def __init__(self, stage: str) -> None:
        self.stage = stage
        self.lines: list[str] = []
        self.origins: list[LineOrigin | None] = []

    def line(self, text: str = "", origin: LineOrigin | None = None) -> None:
        self.lines.append(text.rstrip())
        self.origins.append(origin)

    def section(self, title: str) -> None:
        if self.lines and self.lines[-1]:
            self.line()
        self.line(f"// ---- {title} ----")

    def block(self, text: str, origin: LineOrigin | None = None) -> None:
        for raw in text.split("\n"):
            self.line(raw, origin)

    def code(self, code: str, node: str | None, part: str = "", indent: str = "") -> None:
        """User code, dedented and re-indented, each line mapped to its line in the node's code."""
        for number, text in _code_lines(code):
            origin = LineOrigin(node, number, part) if node else None
            self.lines.append(f"{indent}{text}" if text else "")
            self.origins.append(origin)

    def result(self) -> ShaderSource:
        return ShaderSource(self.stage, "\n".join(self.lines) + "\n", tuple(self.origins))


@code_cache
def _code_lines(code: str) -> tuple[tuple[int, str], ...]:
    """(line in ``code``, text) of a snippet's lines: blank lines around it dropped, dedented,
    right-stripped, blank lines inside empty.

    Cached by the code itself: the same function is written into the shaders of
    many passes, and into both stages of one.
    """
    lines = code.replace("\r\n", "\n").split("\n")
    first = 0
    while first < len(lines) and not lines[first].strip():
        first += 1
    last = len(lines)
    while last > first and not lines[last - 1].strip():
        last -= 1
    body = lines[first:last]
    # A line starting at column 0 leaves no common margin to take off; only then is dedent needed.
    if body and not any(line and line[0] not in " \t" for line in body):
        body = textwrap.dedent("\n".join(body)).split("\n")
    return tuple((first + offset + 1, text.rstrip() if text.strip() else "") for offset, text in enumerate(body))


@code_cache
def _prototype(code: str, node: str) -> tuple[str, int]:
    """The prototype of a user function and the line of its code holding the name."""
    return parse_function(code, node).prototype, signature_line(code)


def _comment_text(text: str) -> str:
    """Text safe inside a ``//`` comment on one line (GLSL 3.30 allows ASCII only)."""
    flat = " ".join(text.split())
    return "".join(ch if 32 <= ord(ch) < 127 else "?" for ch in flat)


def _aligned(w: _Writer, rows: list[tuple[str, str, LineOrigin | None]]) -> None:
    """Declarations with their trailing comments lined up in one column."""
    width = max(len(decl) for decl, _, _ in rows)
    for decl, note, origin in rows:
        w.line(f"{decl:<{width}}  // {note}" if note else decl, origin)


def _zero(type_name: str) -> str:
    """A constant zero of a value type; globals start from it so no driver warns they are read unset."""
    return f"{type_name}(0)" if glsl_types.is_integer_type(type_name) else f"{type_name}(0.0)"


def _node(origin: str, p: Pass) -> str | None:
    return origin or p.origin or None


def _at(node: str | None, line: int | None = None, part: str = "") -> LineOrigin | None:
    return LineOrigin(node, line, part) if node else None


def _unique(items):
    """Items in order with exact repeats dropped (a uniform listed twice is one uniform)."""
    names = {item.name for item in items}
    if len(names) == len(items):
        return list(items)  # repeats share a name, so there are none: skip comparing whole specs
    # compared only with the items of the same name already kept
    kept: dict[str, list] = {}
    seen = []
    for item in items:
        same = kept.setdefault(item.name, [])
        if item not in same:
            same.append(item)
            seen.append(item)
    return seen


def _locations(type_name: str) -> int:
    """Interface locations one value of a varying type takes: a matrix one per column, anything else one."""
    if type_name.startswith("mat"):
        return int(type_name[3])
    return 1


class _PassGenerator:
    def __init__(self, p: Pass, target: GlslTarget, effect_name: str) -> None:
        self.p = p
        self.target = target
        self.effect_name = effect_name
        self.attrs = [a for a in ATTRIBUTES if a in p.attributes] if p.kind == "3d" else []
        self.uniforms = _unique(p.uniforms)
        self.varyings: list[VaryingSpec] = _unique(p.varyings)
        self.functions: list[FunctionSpec] = _unique(p.functions)
        self.effect_note = f" of effect '{_comment_text(effect_name)}'" if effect_name else ""
        # Analyse before emitting: which names each stage uses decides what is declared,
        # and the binding table must be known before the first declaration is written.
        self.main_vertex = self.vertex_main()
        self.vertex_texts = self.user_code("vertex") + [self.main_vertex]
        self.accessors = self.accessors_used()
        self.main_head = self.fragment_main()
        self.fragment_texts = (self.user_code("fragment") + [self.accessor_code(a) for a in self.accessors]
                               + [self.main_head])
        fragment_used = set().union(*(identifiers(t) for t in self.fragment_texts))
        self.material_samplers = [s for s in names.MATERIAL_SAMPLERS if s in fragment_used] if p.materials else []
        self.interface = self.interface_values()
        self.bindings = self.binding_table()

    # ---- analysis --------------------------------------------------------------------------------

    def interface_values(self) -> list[tuple[str, str, VaryingSpec | None]]:
        """(type, name, varying) of every interpolated value, in declaration order; the fragment global is
        the name, the vertex output and fragment input ``vs_`` + name."""
        values = [(names.ATTRIBUTE_TYPES[a], a, None) for a in self.attrs]
        if self.p.kind == "2d":
            values.append(("vec2", "texcoord", None))
        values += [(v.type, v.name, v) for v in self.varyings]
        return values

    def sampled_inputs(self, stage: str | None = None):
        """The pass's inputs, one per texture, in order (only those read in ``stage`` when it is given)."""
        inputs, declared = [], set()
        for i in self.p.inputs:
            if (stage is None or i.stage in (stage, "both")) and i.texture.name not in declared:
                declared.add(i.texture.name)
                inputs.append(i)
        return inputs

    def block_members(self) -> list[str]:
        """The members of PassUniforms where uniforms cannot stand alone: built-ins either stage uses,
        ``light_count``, then the pass's uniforms; the same block in both stages, so one buffer serves them."""
        if self.target.loose_uniforms:
            return []
        used = set(self.builtins_used(self.vertex_texts)) | set(self.builtins_used(self.fragment_texts))
        members = [b for b in names.BUILTIN_UNIFORMS if b in used]
        if self.p.lights > 0:
            members.append("light_count")
        return members + [u.name for u in self.uniforms]

    def binding_table(self) -> Bindings:
        """Units, bindings and locations, each in declaration order (see docs/generated-glsl.md)."""
        p = self.p
        members = self.block_members()
        blocks = [name for name, present in ((PASS_UNIFORMS, bool(members)), ("LightBlock", p.lights > 0),
                                              ("MaterialBlock", p.materials)) if present]
        samplers = [i.texture.name for i in self.sampled_inputs()] + self.material_samplers
        # descriptors of one Vulkan set share one numbering: the blocks first, then the samplers
        first_sampler = len(blocks) if self.target.descriptor_set is not None else 0
        attributes = {"position": 0} if p.kind == "3d" else {}
        attributes.update((a, ATTRIBUTES.index(a)) for a in self.attrs)
        return Bindings(
            samplers={name: first_sampler + k for k, name in enumerate(samplers)},
            blocks={name: k for k, name in enumerate(blocks)},
            attributes=dict(sorted(attributes.items(), key=lambda item: item[1])),
            outputs={o.texture.name: k for k, o in enumerate(p.outputs)},
            block_members={PASS_UNIFORMS: tuple(members)} if members else {},
            descriptor_set=self.target.descriptor_set,
        )

    # ---- shared pieces -------------------------------------------------------------------------

    def header(self, w: _Writer) -> None:
        for text in self.target.header_lines:
            w.line(text)
        p = self.p
        node = f" (node {p.origin})" if p.origin and p.origin != p.name else ""
        effect = self.effect_note
        w.line(f"// {w.stage} shader of {p.kind.upper()} pass '{p.name}'{node}{effect}")
        w.line("// generated by passgraph from the effect's graph: edit the graph, not this file")
        if w.stage == "vertex":
            for text in self.target.vertex_defines:
                w.line(text)

    def binding_layout(self, number: int | None, block: bool = False) -> str:
        """The ``layout(...)`` that starts a sampler's or block's declaration on this target ("" for none)."""
        qualifiers = ["std140"] if block else []
        if self.target.explicit_bindings and number is not None:
            if self.target.descriptor_set is not None:
                qualifiers.append(f"set = {self.target.descriptor_set}")
            qualifiers.append(f"binding = {number}")
        return f"layout({', '.join(qualifiers)}) " if qualifiers else ""

    def location_layout(self, location: int) -> str:
        """``layout(location = N) `` where the target writes interface locations, else ""."""
        return f"layout(location = {location}) " if self.target.explicit_locations else ""

    def stage_functions(self, stage: str) -> list[FunctionSpec]:
        return [f for f in self.functions if f.stage in (stage, "both")]

    def user_code(self, stage: str) -> list[str]:
        """Every user snippet compiled in ``stage`` (for the whole-word scans)."""
        codes = [f.code for f in self.stage_functions(stage)]
        if stage == "vertex":
            codes += [v.vertex_code for v in self.varyings]
        else:
            codes += [v.fragment_code for v in self.varyings if v.fragment_code]
            codes += [o.code for o in self.p.outputs]
        return codes

    def builtins_used(self, texts: list[str]) -> list[str]:
        used = frozenset().union(*(identifiers(t) for t in texts))
        return [name for name in names.BUILTIN_UNIFORMS if name in used]

    def uniform_rows(self, builtins: list[str], user) -> list[tuple[str, str, LineOrigin | None]]:
        """Declarations (without ``uniform``) of built-in and user uniforms, with their notes and origins."""
        rows = []
        for b in builtins:
            note = _BUILTIN_NOTES[b]
            if b == "normal_matrix" and self.p.space == "view":
                note = "inverse transpose of mv_matrix"
            rows.append((f"{names.BUILTIN_UNIFORMS[b]} {b};", note, None))
        for u in user:
            node = _node(u.origin, self.p)
            array = f"[{u.array}]" if u.array else ""
            note = f"node {node}" if node else ""
            if u.source:
                note += f"{', ' if note else ''}set from {u.source.node}.{u.source.pin}"
            rows.append((f"{u.type} {u.name}{array};", note, _at(node)))
        return rows

    def uniforms_section(self, w: _Writer, stage: str, texts: list[str]) -> None:
        if not self.target.loose_uniforms:
            self.uniform_block_section(w)
            return
        builtins = self.builtins_used(texts)
        user = [u for u in self.uniforms if u.stage in (stage, "both")]
        if not builtins and not user:
            return
        w.section("uniforms")
        _aligned(w, [(f"uniform {decl}", note, origin) for decl, note, origin in self.uniform_rows(builtins, user)])

    def uniform_block_section(self, w: _Writer) -> None:
        """PassUniforms: every uniform of the pass in one std140 block, written alike in both stages."""
        members = self.bindings.block_members.get(PASS_UNIFORMS, ())
        if not members:
            return
        w.section("uniforms")
        w.line(f"{self.binding_layout(self.bindings.blocks[PASS_UNIFORMS], block=True)}uniform {PASS_UNIFORMS} {{")
        builtins = [m for m in members if m in names.BUILTIN_UNIFORMS]
        rows = self.uniform_rows(builtins, [])
        if "light_count" in members:
            rows.append(("int light_count;", _LIGHT_COUNT_NOTE.replace("{N}", str(self.p.lights)), None))
        rows += self.uniform_rows([], self.uniforms)
        _aligned(w, [(f"    {decl}", note, origin) for decl, note, origin in rows])
        w.line("};")

    def samplers_section(self, w: _Writer, stage: str) -> None:
        inputs = self.sampled_inputs(stage)
        if not inputs:
            return
        w.section("input textures")
        rows = []
        for i in inputs:
            t = i.texture
            node = _node(i.origin or t.origin, self.p)
            what = "depth" if t.is_depth else t.format
            layout = self.binding_layout(self.bindings.samplers[t.name])
            rows.append((f"{layout}uniform sampler2D {t.name};", what + (f", node {node}" if node else ""),
                         _at(node)))
        _aligned(w, rows)

    def lights_section(self, w: _Writer) -> None:
        n = str(self.p.lights)
        w.section(f"lights ({self.p.lights})")
        layout = self.binding_layout(self.bindings.blocks["LightBlock"], block=True)
        w.block(_LIGHTS_BLOCK.replace("{N}", n).replace("{LAYOUT}", layout))
        if self.target.loose_uniforms:
            w.line(_LIGHT_COUNT_LINE.replace("{N}", n))

    def functions_section(self, w: _Writer, fns: list[FunctionSpec], accessors: list[str] | None = None) -> None:
        if fns:
            w.section("function prototypes")
            for f in fns:
                node = _node(f.origin, self.p)
                prototype, line = _prototype(f.code, node or "")
                w.line(prototype, _at(node, line))
        if accessors:
            self.accessors_section(w, accessors)
        if fns:
            w.section("functions")
            for k, f in enumerate(fns):
                if k:
                    w.line()
                node = _node(f.origin, self.p)
                w.line(f"// function '{f.name}'" + (f" (node {node})" if node else ""), _at(node))
                w.code(f.code, node)

    def interface_rows(self, direction: str) -> list[tuple[str, str, LineOrigin | None]]:
        """The ``out`` (vertex) or ``in`` (fragment) declarations of every interpolated value, located alike."""
        rows, location = [], 0
        for type_name, name, v in self.interface:
            rows.append(self.interface_row(direction, type_name, f"vs_{name}", v, location))
            location += _locations(type_name)
        return rows

    # ---- vertex stage ----------------------------------------------------------------------------

    def vertex(self) -> ShaderSource:
        p = self.p
        w = _Writer("vertex")
        self.header(w)
        main = self.main_vertex
        fns = self.stage_functions("vertex")
        texts = self.vertex_texts
        if p.kind == "3d":
            w.section("vertex inputs")
            for a, location in self.bindings.attributes.items():
                w.line(f"{self.location_layout(location)}in {names.ATTRIBUTE_TYPES[a]} {a};")
        if self.interface:
            w.section("interpolated outputs")
            _aligned(w, self.interface_rows("out"))
        self.uniforms_section(w, "vertex", texts)
        used = set().union(*(identifiers(t) for t in self.user_code("vertex")))
        if p.lights > 0 and used & {"lights", "light_count"}:
            self.lights_section(w)
        self.samplers_section(w, "vertex")
        self.functions_section(w, fns)
        if self.varyings:
            w.section("varying transforms")
            for k, v in enumerate(self.varyings):
                if k:
                    w.line()
                node = _node(v.origin, p)
                w.line(f"// varying '{v.name}', vertex transform" + (f" (node {node})" if node else ""), _at(node))
                w.code(v.vertex_code, node, "vertex")
        w.section("main")
        w.block(main)
        for k, v in enumerate(self.varyings):
            # the varying lines of main belong to their nodes: a type mismatch there is theirs
            w.origins[len(w.origins) - len(self.varyings) - 1 + k] = _at(_node(v.origin, p))
        return w.result()

    def interface_row(self, direction: str, type_name: str, name: str, v: VaryingSpec | None, location: int):
        """An ``in``/``out`` declaration as an aligned row: (text, comment, origin)."""
        layout = self.location_layout(location)
        if v is None:
            return (f"{layout}{direction} {type_name} {name};", "", None)
        node = _node(v.origin, self.p)
        flat = "flat " if v.flat else ""
        note = f"varying '{v.name}'" + (f", node {node}" if node else "")
        return (f"{layout}{flat}{direction} {type_name} {name};", note, _at(node))

    def vertex_main(self) -> str:
        p = self.p
        body = []
        if p.kind == "3d":
            body.append("gl_Position = mvp_matrix * vec4(position, 1.0);")
            space = 0 if p.space == "world" else 1
            for a in self.attrs:
                body.append(f"vs_{a} = {_ATTRIBUTE_TRANSFORMS[a][space]};")
        else:
            body += [
                "// one triangle covering the viewport: vertex 0 at (-1, -1), 1 at (3, -1), 2 at (-1, 3)",
                "vec2 corner = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1));",
                "gl_Position = vec4(corner - 1.0, 0.0, 1.0);",
                "vs_texcoord = 0.5 * corner;",
            ]
        for v in self.varyings:
            body.append(f"vs_{v.name} = tout_{v.name}();")
        return "void main()\n{\n" + "\n".join(f"    {line}" for line in body) + "\n}"

    # ---- fragment stage --------------------------------------------------------------------------

    def accessors_used(self) -> list[str]:
        if not self.p.materials:
            return []
        used = set().union(*(identifiers(t) for t in self.user_code("fragment")))
        return [a for a in names.MATERIAL_ACCESSORS if a in used]

    def accessor_code(self, name: str) -> str:
        kind = name[len("get_"):]
        ret = names.MATERIAL_ACCESSORS[name]
        has_uv = "texcoord" in self.attrs
        if name == "get_normal":
            if not (has_uv and "tangent" in self.attrs):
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

    def accessors_section(self, w: _Writer, accessors: list[str]) -> None:
        w.section("material accessors")
        for k, a in enumerate(accessors):
            if k:
                w.line()
            w.block(self.accessor_code(a))

    def fragment_main(self) -> str:
        p = self.p
        body = []
        if p.kind == "3d":
            for a in self.attrs:
                body.append(f"{a} = {_FRAGMENT_GLOBALS[a]};")
        else:
            body.append("texcoord = vs_texcoord;")
        for v in self.varyings:
            value = f"tin_{v.name}(vs_{v.name})" if v.fragment_code else f"vs_{v.name}"
            body.append(f"{v.name} = {value};")
        return "\n".join(body)

    def fragment(self) -> ShaderSource:
        p = self.p
        w = _Writer("fragment")
        self.header(w)
        fns = self.stage_functions("fragment")
        accessors = self.accessors
        main_head = self.main_head
        texts = self.fragment_texts
        if self.interface:
            w.section("interpolated inputs")
            _aligned(w, self.interface_rows("in"))
            w.section("interpolated values, set at the top of main")
            for type_name, name, v in self.interface:
                node = _node(v.origin, p) if v is not None else None
                w.line(f"{type_name} {name} = {_zero(type_name)};", _at(node))
        self.uniforms_section(w, "fragment", texts)
        if p.lights > 0:
            self.lights_section(w)
        if p.materials:
            w.section("material")
            w.block(_MATERIAL_BLOCK.replace("{LAYOUT}",
                                            self.binding_layout(self.bindings.blocks["MaterialBlock"], block=True)))
            for s in self.material_samplers:
                w.line(f"{self.binding_layout(self.bindings.samplers[s])}uniform sampler2D {s};")
        self.samplers_section(w, "fragment")
        if p.outputs:
            w.section("outputs")
            rows = []
            for loc, o in enumerate(p.outputs):
                t = o.texture
                node = _node(o.origin or t.origin, p)
                rows.append((f"layout(location = {loc}) out {glsl_types.CHANNEL_TYPES[t.channels]} {t.name};",
                             t.format + (f", node {node}" if node else ""), _at(node)))
            _aligned(w, rows)
        self.functions_section(w, fns, accessors)
        tins = [v for v in self.varyings if v.fragment_code]
        if tins:
            w.section("varying transforms")
            for k, v in enumerate(tins):
                if k:
                    w.line()
                node = _node(v.origin, p)
                w.line(f"// varying '{v.name}', fragment transform" + (f" (node {node})" if node else ""),
                       _at(node))
                w.code(v.fragment_code, node, "fragment")
        w.section("main")
        w.line("void main()")
        w.line("{")
        if not p.outputs:
            w.line("    // no colour outputs: the pass writes depth only")
        for k, text in enumerate(main_head.split("\n") if main_head else []):
            v_index = k - (len(self.attrs) if p.kind == "3d" else 1)
            node = _node(self.varyings[v_index].origin, p) if v_index >= 0 else None
            w.line(f"    {text}", _at(node))
        several = len(p.outputs) > 1
        for o in p.outputs:
            t = o.texture
            node = _node(o.origin or t.origin, p)
            w.line()
            w.line(f"    // output '{t.name}'" + (f" (node {node})" if node else ""), _at(node))
            if several:
                w.line("    {", _at(node))
                w.code(o.code, node, indent="        ")
                w.line("    }", _at(node))
            else:
                w.code(o.code, node, indent="    ")
        w.line("}")
        return w.result()


def generate_pass(p: Pass, target: str = DEFAULT_TARGET, effect_name: str = "",
                  diagnostics: list[Diagnostic] | None = None) -> PassSource:
    """Generate the vertex and fragment shaders of one pass.

    Parameters
    ----------
    p : Pass
        The pass; it is validated first (:func:`codegen.validate.validate_pass`).
    target : str
        The name of one of :data:`codegen.targets.TARGETS`.
    effect_name : str
        Named in the header comment.
    diagnostics : list of Diagnostic, optional
        What :func:`codegen.validate.validate_pass` returned for ``p``, when
        the caller has validated it already: the pass is then not validated
        again (its errors still raise). Pass the result for this very pass.

    Returns
    -------
    PassSource
        Both shaders with a line map: ``source.fragment.origin_of(n)`` is
        the node (and line of its code) behind line ``n``; and the binding
        table, ``source.bindings`` (units, block bindings, locations).

    Raises
    ------
    CodegenError
        When validation finds errors (name collisions, reserved names, code
        that does not parse...), with every diagnostic, or for an unknown
        target.

    Examples
    --------
    A 2D pass reading ``scene_color`` and writing ``blurred`` gives a
    fragment shader that ends::

        // ---- main ----
        void main()
        {
            texcoord = vs_texcoord;

            // output 'blurred' (node blur_out)
            blurred = vec4(blur(scene_color), 1.0);
        }
    """
    glsl_target = get_target(target)
    problems = errors_of(validate_pass(p) if diagnostics is None else diagnostics)
    if problems:
        raise CodegenError(_summary(f"pass '{p.name}'", problems), problems)
    return _generate(p, glsl_target, effect_name)


def _generate(p: Pass, target: GlslTarget, effect_name: str) -> PassSource:
    gen = _PassGenerator(p, target, effect_name)
    return PassSource(p.name, gen.vertex(), gen.fragment(), gen.bindings)


def _summary(where: str, problems) -> str:
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    return f"cannot generate GLSL for {where}: {problems[0].format()}{more}"


def generate_effect(effect: Effect, target: str | None = None,
                    diagnostics: list[Diagnostic] | None = None) -> list[PassSource]:
    """Generate the shaders of every pass of ``effect``, in pass order.

    Parameters
    ----------
    effect : Effect
        The effect; it is validated as a whole first, so one error report
        lists the problems of every pass.
    target : str, optional
        The name of one of :data:`codegen.targets.TARGETS`; None means ``effect.glsl``.
    diagnostics : list of Diagnostic, optional
        What :func:`codegen.validate.validate_effect` returned for
        ``effect``, when the caller has validated it already (to show its
        warnings, say): the effect is then not validated again, and the
        errors among them raise as they would. Pass the result for this
        very effect; validating is a good part of the cost of generating.

    Raises
    ------
    CodegenError
        With the diagnostics of every pass when any has an error.

    Example
    -------
    >>> found = validate_effect(effect)                              # doctest: +SKIP
    >>> sources = generate_effect(effect, diagnostics=found)         # doctest: +SKIP
    """
    glsl_target = get_target(effect.glsl if target is None else target)
    problems = errors_of(validate_effect(effect) if diagnostics is None else diagnostics)
    if problems:
        raise CodegenError(_summary(f"effect '{effect.name}'", problems), problems)
    return [_generate(p, glsl_target, effect.name) for p in effect.passes]
