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

This module decides what each shader declares; :mod:`codegen.glsl_writer`
keeps the lines, :mod:`codegen.glsl_templates` holds the fixed text. Pure
text: no OpenGL, no files, no GUI.
"""

from __future__ import annotations

from codegen import glsl_templates, glsl_types, names
from codegen.bindings import PASS_UNIFORMS, Bindings
from codegen.diagnostics import CodegenError, Diagnostic
from codegen.functions import identifiers
from codegen.glsl_writer import Writer, aligned, comment_text, function_prototype, origin_at, zero
from codegen.ir import ATTRIBUTES, Effect, FunctionSpec, Pass, VaryingSpec
from codegen.linemap import LineOrigin, PassSource, ShaderSource
from codegen.samplers import sampler_type
from codegen.targets import DEFAULT_TARGET, GlslTarget, get_target
from codegen.validate import errors_of, validate_effect, validate_pass

__all__ = ["LineOrigin", "ShaderSource", "PassSource", "Bindings", "generate_pass", "generate_effect"]


def _node(origin: str, p: Pass) -> str | None:
    return origin or p.origin or None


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
        self.effect_note = f" of effect '{comment_text(effect_name)}'" if effect_name else ""
        # Analyse before emitting: which names each stage uses decides what is declared,
        # and the binding table must be known before the first declaration is written.
        self.main_vertex = glsl_templates.vertex_main(p.kind, p.space, self.attrs, self.varyings)
        self.vertex_texts = self.user_code("vertex") + [self.main_vertex]
        self.accessors = self.accessors_used()
        self.main_head = glsl_templates.fragment_main_head(p.kind, self.attrs, self.varyings)
        accessor_texts = [glsl_templates.accessor_code(a, self.attrs) for a in self.accessors]
        self.fragment_texts = self.user_code("fragment") + accessor_texts + [self.main_head]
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

    def header(self, w: Writer) -> None:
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
            note = glsl_templates.BUILTIN_NOTES[b]
            if b == "normal_matrix" and self.p.space == "view":
                note = "inverse transpose of mv_matrix"
            rows.append((f"{names.BUILTIN_UNIFORMS[b]} {b};", note, None))
        for u in user:
            node = _node(u.origin, self.p)
            array = f"[{u.array}]" if u.array else ""
            note = f"node {node}" if node else ""
            if u.source:
                note += f"{', ' if note else ''}set from {u.source.node}.{u.source.pin}"
            rows.append((f"{u.type} {u.name}{array};", note, origin_at(node)))
        return rows

    def uniforms_section(self, w: Writer, stage: str, texts: list[str]) -> None:
        if not self.target.loose_uniforms:
            self.uniform_block_section(w)
            return
        builtins = self.builtins_used(texts)
        user = [u for u in self.uniforms if u.stage in (stage, "both")]
        if not builtins and not user:
            return
        w.section("uniforms")
        aligned(w, [(f"uniform {decl}", note, origin) for decl, note, origin in self.uniform_rows(builtins, user)])

    def uniform_block_section(self, w: Writer) -> None:
        """PassUniforms: every uniform of the pass in one std140 block, written alike in both stages."""
        members = self.bindings.block_members.get(PASS_UNIFORMS, ())
        if not members:
            return
        w.section("uniforms")
        w.line(f"{self.binding_layout(self.bindings.blocks[PASS_UNIFORMS], block=True)}uniform {PASS_UNIFORMS} {{")
        builtins = [m for m in members if m in names.BUILTIN_UNIFORMS]
        rows = self.uniform_rows(builtins, [])
        if "light_count" in members:
            note = glsl_templates.LIGHT_COUNT_NOTE.replace("{N}", str(self.p.lights))
            rows.append(("int light_count;", note, None))
        rows += self.uniform_rows([], self.uniforms)
        aligned(w, [(f"    {decl}", note, origin) for decl, note, origin in rows])
        w.line("};")

    def samplers_section(self, w: Writer, stage: str) -> None:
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
            kind = sampler_type(t)
            # GLSL ES gives sampler2DShadow no default precision: say it on the declaration
            precision = "highp " if self.target.es and kind != "sampler2D" else ""
            if kind == "sampler2DShadow":
                what += f", compare {t.compare}"
            elif kind == "samplerCube":
                what += " cube"
            rows.append((f"{layout}uniform {precision}{kind} {t.name};", what + (f", node {node}" if node else ""),
                         origin_at(node)))
        aligned(w, rows)

    def lights_section(self, w: Writer) -> None:
        n = str(self.p.lights)
        w.section(f"lights ({self.p.lights})")
        layout = self.binding_layout(self.bindings.blocks["LightBlock"], block=True)
        w.block(glsl_templates.LIGHTS_BLOCK.replace("{N}", n).replace("{LAYOUT}", layout))
        if self.target.loose_uniforms:
            w.line(glsl_templates.LIGHT_COUNT_LINE.replace("{N}", n))

    def functions_section(self, w: Writer, fns: list[FunctionSpec], accessors: list[str] | None = None) -> None:
        if fns:
            w.section("function prototypes")
            for f in fns:
                node = _node(f.origin, self.p)
                prototype, line = function_prototype(f.code, node or "")
                w.line(prototype, origin_at(node, line))
        if accessors:
            self.accessors_section(w, accessors)
        if fns:
            w.section("functions")
            for k, f in enumerate(fns):
                if k:
                    w.line()
                node = _node(f.origin, self.p)
                w.line(f"// function '{f.name}'" + (f" (node {node})" if node else ""), origin_at(node))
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
        w = Writer("vertex")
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
            aligned(w, self.interface_rows("out"))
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
                w.line(f"// varying '{v.name}', vertex transform" + (f" (node {node})" if node else ""),
                       origin_at(node))
                w.code(v.vertex_code, node, "vertex")
        w.section("main")
        w.block(main)
        for k, v in enumerate(self.varyings):
            # the varying lines of main belong to their nodes: a type mismatch there is theirs
            w.origins[len(w.origins) - len(self.varyings) - 1 + k] = origin_at(_node(v.origin, p))
        return w.result()

    def interface_row(self, direction: str, type_name: str, name: str, v: VaryingSpec | None, location: int):
        """An ``in``/``out`` declaration as an aligned row: (text, comment, origin)."""
        layout = self.location_layout(location)
        if v is None:
            return (f"{layout}{direction} {type_name} {name};", "", None)
        node = _node(v.origin, self.p)
        flat = "flat " if v.flat else ""
        note = f"varying '{v.name}'" + (f", node {node}" if node else "")
        return (f"{layout}{flat}{direction} {type_name} {name};", note, origin_at(node))

    # ---- fragment stage --------------------------------------------------------------------------

    def accessors_used(self) -> list[str]:
        if not self.p.materials:
            return []
        used = set().union(*(identifiers(t) for t in self.user_code("fragment")))
        return [a for a in names.MATERIAL_ACCESSORS if a in used]

    def accessors_section(self, w: Writer, accessors: list[str]) -> None:
        w.section("material accessors")
        for k, a in enumerate(accessors):
            if k:
                w.line()
            w.block(glsl_templates.accessor_code(a, self.attrs))

    def fragment(self) -> ShaderSource:
        p = self.p
        w = Writer("fragment")
        self.header(w)
        fns = self.stage_functions("fragment")
        accessors = self.accessors
        main_head = self.main_head
        texts = self.fragment_texts
        if self.interface:
            w.section("interpolated inputs")
            aligned(w, self.interface_rows("in"))
            w.section("interpolated values, set at the top of main")
            for type_name, name, v in self.interface:
                node = _node(v.origin, p) if v is not None else None
                w.line(f"{type_name} {name} = {zero(type_name)};", origin_at(node))
        self.uniforms_section(w, "fragment", texts)
        if p.lights > 0:
            self.lights_section(w)
        if p.materials:
            w.section("material")
            layout = self.binding_layout(self.bindings.blocks["MaterialBlock"], block=True)
            w.block(glsl_templates.MATERIAL_BLOCK.replace("{LAYOUT}", layout))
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
                             t.format + (f", node {node}" if node else ""), origin_at(node)))
            aligned(w, rows)
        self.functions_section(w, fns, accessors)
        tins = [v for v in self.varyings if v.fragment_code]
        if tins:
            w.section("varying transforms")
            for k, v in enumerate(tins):
                if k:
                    w.line()
                node = _node(v.origin, p)
                w.line(f"// varying '{v.name}', fragment transform" + (f" (node {node})" if node else ""),
                       origin_at(node))
                w.code(v.fragment_code, node, "fragment")
        w.section("main")
        w.line("void main()")
        w.line("{")
        if not p.outputs:
            w.line("    // no colour outputs: the pass writes depth only")
        for k, text in enumerate(main_head.split("\n") if main_head else []):
            v_index = k - (len(self.attrs) if p.kind == "3d" else 1)
            node = _node(self.varyings[v_index].origin, p) if v_index >= 0 else None
            w.line(f"    {text}", origin_at(node))
        several = len(p.outputs) > 1
        for o in p.outputs:
            t = o.texture
            node = _node(o.origin or t.origin, p)
            w.line()
            w.line(f"    // output '{t.name}'" + (f" (node {node})" if node else ""), origin_at(node))
            if several:
                w.line("    {", origin_at(node))
                w.code(o.code, node, indent="        ")
                w.line("    }", origin_at(node))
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
    return PassSource(p.name, gen.vertex(), gen.fragment(), gen.bindings, target.name)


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
