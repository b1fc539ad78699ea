"""Checks of a pass (and of an effect) before GLSL is generated from it.

These are the thesis's pass checks (name collisions, no function named
``main``, one sample count and one size for all targets, 2D passes with
outputs and inputs) and the ones the generated layout of
docs/generated-glsl.md adds: user names that collide with GLSL's keywords,
reserved words and built-in functions or with the generator's own names,
functions whose code does not parse, varyings without their ``tout_`` /
``tin_`` functions, materials and lights used without being enabled,
attributes used without being interpolated.

Every problem is a :class:`~codegen.diagnostics.Diagnostic` naming the node(s) it
comes from, so the editor can mark them. Validation reports; it never raises
for bad input, never rewrites the IR and imports no OpenGL.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import NamedTuple

from codegen import glsl_types, names
from codegen.diagnostics import CodegenError, Diagnostic
from codegen.functions import identifiers, parse_function
from codegen.ir import ATTRIBUTES, SEMANTICS, STAGES, TEXTURE_FORMATS, Effect, Pass, TextureSpec

_BOTH = ("vertex", "fragment")
_CAMERA_BUILTINS = ("view_matrix", "projection_matrix", "camera_position")
_MODEL_BUILTINS = ("model_matrix", "mv_matrix", "mvp_matrix", "normal_matrix")
# an accessor reads these interpolated attributes; without them it cannot compile
_ACCESSOR_NEEDS = {"get_normal": ("normal",)}
# word sets the use checks meet in every snippet, built once
_LIGHT_WORDS = frozenset(("lights", "light_count"))
_ACCESSOR_WORDS = frozenset(names.MATERIAL_ACCESSORS)
_MATERIAL_WORDS = _ACCESSOR_WORDS | frozenset(names.MATERIAL_SAMPLERS) | {"material"}
_MODEL_WORDS = frozenset(_MODEL_BUILTINS)
_CAMERA_WORDS = frozenset(_CAMERA_BUILTINS)
_ATTRS_2D = {"fragment": frozenset(("position", "normal", "tangent", "color")),
             "vertex": frozenset(("position", "normal", "tangent", "color", "texcoord"))}
_ATTRS_3D = {"fragment": frozenset(("position", "normal", "tangent", "texcoord", "color")),
             "vertex": frozenset(("normal", "tangent", "texcoord", "color"))}


def stages_of(stage: str) -> tuple[str, ...]:
    """The shader stages a ``stage`` field names: ``"both"`` is vertex and fragment."""
    return _BOTH if stage == "both" else (stage,)


@dataclass(frozen=True)
class Snippet:
    """A piece of user GLSL of a pass: its code, its stage and the node it belongs to."""

    code: str
    stage: str
    node: str | None
    what: str
    defines: str = ""      # the function the snippet defines (not a use of that name)

    def __init__(self, code: str, stage: str, node: str | None, what: str, defines: str = "") -> None:
        # Written straight into the instance (the generated frozen __init__ goes through
        # object.__setattr__ for each field): the validation makes one for every snippet of every pass.
        d = self.__dict__
        d["code"], d["stage"], d["node"], d["what"], d["defines"] = code, stage, node, what, defines

    @property
    def used(self) -> frozenset[str]:
        """Identifiers the snippet uses, its own function's name left out."""
        return identifiers(self.code) - {self.defines}


def snippets(p: Pass) -> list[Snippet]:
    """Every piece of user code of ``p``, one entry per stage it is compiled in."""
    found = []
    for f in p.functions:
        for stage in stages_of(f.stage):
            found.append(Snippet(f.code, stage, _node(f.origin, p), f"function '{f.name}'", f.name))
    for v in p.varyings:
        found.append(Snippet(v.vertex_code, "vertex", _node(v.origin, p), f"vertex code of varying '{v.name}'",
                             f"tout_{v.name}"))
        if v.fragment_code:
            found.append(Snippet(v.fragment_code, "fragment", _node(v.origin, p),
                                 f"fragment code of varying '{v.name}'", f"tin_{v.name}"))
    for o in p.outputs:
        found.append(Snippet(o.code, "fragment", _node(o.origin or o.texture.origin, p),
                             f"code of output '{o.texture.name}'"))
    return found


def _node(origin: str, p: Pass) -> str | None:
    return origin or p.origin or None


_VALUE_TYPE_WORDS = "|".join(sorted(glsl_types.VALUE_TYPES))


def _declares(code: str, name: str) -> bool:
    """True when ``code`` declares its own variable or parameter ``name`` (``vec3 normal = ...``)."""
    return re.search(rf"\b(?:{_VALUE_TYPE_WORDS})\s+{re.escape(name)}\b", code) is not None


class _Symbol(NamedTuple):
    # a tuple, not a frozen dataclass: a big effect makes thousands of these
    name: str
    what: str
    node: str | None
    stages: tuple[str, ...]
    program: bool          # uniforms, varyings, textures: one name for the whole program
    key: object = None     # equal keys are the same symbol listed twice, not a collision


def _symbols(p: Pass) -> list[_Symbol]:
    syms: list[_Symbol] = []
    for u in p.uniforms:
        syms.append(_Symbol(u.name, f"uniform '{u.name}'", _node(u.origin, p), stages_of(u.stage), True, u))
    for v in p.varyings:
        node = _node(v.origin, p)
        syms.append(_Symbol(v.name, f"varying '{v.name}'", node, _BOTH, True, v))
        for derived, role in ((f"vs_{v.name}", "interpolated variable"), (f"tout_{v.name}", "vertex transform"),
                              (f"tin_{v.name}", "fragment transform")):
            syms.append(_Symbol(derived, f"{role} '{derived}' of varying '{v.name}'", node, _BOTH, True, (v, derived)))
    for i in p.inputs:
        t = i.texture
        syms.append(_Symbol(t.name, f"input texture '{t.name}'", _node(i.origin or t.origin, p),
                            stages_of(i.stage), True, t))
    for o in p.outputs:
        t = o.texture
        syms.append(_Symbol(t.name, f"output '{t.name}'", _node(o.origin or t.origin, p), ("fragment",), True,
                            ("output", t.name)))
    for f in p.functions:
        syms.append(_Symbol(f.name, f"function '{f.name}'", _node(f.origin, p), stages_of(f.stage), False, f))
    return syms


def declared_attributes(p: Pass) -> tuple[str, ...]:
    """The standard attribute names the generated shaders of ``p`` declare.

    3D passes always have ``position`` (a vertex input) and the attributes
    they ask for; 2D passes have ``texcoord`` (a fragment global).
    """
    if p.kind == "2d":
        return ("texcoord",)
    return tuple(a for a in ATTRIBUTES if a == "position" or a in p.attributes)


def _check_names(p: Pass, out: list[Diagnostic], syms: list[_Symbol]) -> None:
    for s in syms:
        # the words naming the node are written only for a symbol that has a problem (most have none)
        if names.is_identifier(s.name) and s.name != "main" and names.glsl_owner(s.name) is None \
                and names.project_owner(s.name) is None:
            continue
        of = f" of node '{s.node}'" if s.node else ""
        if not names.is_identifier(s.name):
            out.append(Diagnostic(f"{s.what}{of} is not a GLSL identifier: expected letters, digits and '_', "
                                  f"not starting with a digit", node=s.node))
            continue
        if s.name == "main":
            out.append(Diagnostic(f"{s.what}{of} may not be named 'main': the generator writes the shader's "
                                  f"main() itself; rename it", node=s.node))
            continue
        owner = names.glsl_owner(s.name)
        if owner:
            out.append(Diagnostic(f"{s.what}{of}: '{s.name}' is {owner}; choose another name", node=s.node))
            continue
        owner = names.project_owner(s.name)
        if owner == "standard attribute" and s.name not in declared_attributes(p):
            owner = None  # the generator declares an attribute's name only in passes that use it
        if owner:
            out.append(Diagnostic(f"{s.what}{of} collides with the {owner} '{s.name}' of the generated shader "
                                  f"(docs/generated-glsl.md); choose another name", node=s.node))
    # Only symbols of one name can collide: pair them up by name, in list order, so
    # a pass of many symbols is not compared pair by pair.
    by_name: dict[str, list[int]] = {}
    for i, sym in enumerate(syms):
        by_name.setdefault(sym.name, []).append(i)
    reported = set()
    for i, a in enumerate(syms):
        for j in by_name[a.name]:
            if j <= i:
                continue
            b = syms[j]
            if a.key is not None and a.key == b.key:
                continue
            if not (a.program or b.program or set(a.stages) & set(b.stages)):
                continue  # functions of one name in different stages never meet
            pair = (a.name, a.node, b.node, a.what, b.what)
            if pair in reported:
                continue
            reported.add(pair)
            shared = "" if a.program or b.program else f" in the {'/'.join(sorted(set(a.stages) & set(b.stages)))} stage"
            out.append(Diagnostic(
                f"{b.what} of node '{b.node}' collides with {a.what} of node '{a.node}'{shared}; "
                f"rename one of them", node=b.node))


def _check_functions(p: Pass, out: list[Diagnostic]) -> None:
    for f in p.functions:
        node = _node(f.origin, p)
        if f.stage not in STAGES:
            out.append(Diagnostic(f"function '{f.name}' of node '{node}' has stage '{f.stage}': expected one of "
                                  f"{', '.join(STAGES)}", node=node))
        try:
            parsed = parse_function(f.code, node or "")
        except CodegenError as exc:
            out.extend(exc.diagnostics)
            continue
        if parsed.name != f.name:
            out.append(Diagnostic(f"the code of function '{f.name}' (node '{node}') defines '{parsed.name}' "
                                  f"instead; the code's name and the function's name must agree", node=node))


def _check_varyings(p: Pass, out: list[Diagnostic]) -> None:
    for v in p.varyings:
        node = _node(v.origin, p)
        label = f"varying '{v.name}' (node '{node}')"
        if v.type not in glsl_types.VALUE_TYPES or v.type == "bool" or v.type.startswith("bvec"):
            out.append(Diagnostic(f"{label} has type '{v.type}': expected a float, int or uint scalar, vector "
                                  f"or matrix type", node=node))
            continue
        if glsl_types.is_integer_type(v.type) and not v.flat:
            out.append(Diagnostic(f"{label} has the integer type '{v.type}' and must be flat "
                                  f"(integers are not interpolated)", node=node))
        want = f"tout_{v.name}"
        try:
            tout = parse_function(v.vertex_code, node or "")
        except CodegenError as exc:
            out.append(Diagnostic(f"{label}: its vertex code must define '{v.type} {want}()'; "
                                  f"{exc.diagnostics[0].message}", node=node, line=exc.diagnostics[0].line))
        else:
            if tout.name != want:
                out.append(Diagnostic(f"{label}: its vertex code defines '{tout.name}' but must define "
                                      f"'{v.type} {want}()'", node=node))
            elif tout.params or tout.return_type != v.type:
                out.append(Diagnostic(f"{label}: '{tout.prototype[:-1]}' must be '{v.type} {want}()' "
                                      f"(no parameters, returning the varying's type)", node=node))
        if not v.fragment_code:
            continue
        want = f"tin_{v.name}"
        try:
            tin = parse_function(v.fragment_code, node or "")
        except CodegenError as exc:
            out.append(Diagnostic(f"{label}: its fragment code must define '{v.type} {want}({v.type} v)'; "
                                  f"{exc.diagnostics[0].message}", node=node, line=exc.diagnostics[0].line))
            continue
        if tin.name != want:
            out.append(Diagnostic(f"{label}: its fragment code defines '{tin.name}' but must define "
                                  f"'{v.type} {want}({v.type} v)'", node=node))
        elif (len(tin.params) != 1 or tin.params[0].type != v.type or tin.params[0].qualifier not in ("", "in")
              or tin.return_type != v.type):
            out.append(Diagnostic(f"{label}: '{tin.prototype[:-1]}' must be '{v.type} {want}({v.type} v)' "
                                  f"(one parameter and the result, both of the varying's type)", node=node))


def _check_uniforms(p: Pass, out: list[Diagnostic]) -> None:
    for u in p.uniforms:
        node = _node(u.origin, p)
        label = f"uniform '{u.name}' (node '{node}')"
        if u.type not in glsl_types.VALUE_TYPES:
            out.append(Diagnostic(f"{label} has type '{u.type}': expected a GLSL value type such as float, "
                                  f"vec3, ivec2 or mat4 (textures are inputs, not uniforms)", node=node))
            continue
        if u.stage not in STAGES:
            out.append(Diagnostic(f"{label} has stage '{u.stage}': expected one of {', '.join(STAGES)}", node=node))
        if u.array < 0:
            out.append(Diagnostic(f"{label} has array size {u.array}: expected 0 (a scalar) or more", node=node))
        elif u.value is not None:
            want = glsl_types.components(u.type) * max(1, u.array)
            if len(u.value) != want:
                shape = f"{u.type}[{u.array}]" if u.array else u.type
                out.append(Diagnostic(f"{label}: its value has {len(u.value)} numbers but a {shape} holds {want}",
                                      node=node))


def _texture_label(t: TextureSpec) -> str:
    return f"texture '{t.name}'" + (f" (node '{t.origin}')" if t.origin and t.origin != t.name else "")


def _check_targets(p: Pass, out: list[Diagnostic], where: str, pnode: str | None) -> None:
    for o in p.outputs:
        t = o.texture
        node = _node(o.origin or t.origin, p)
        if t.format not in TEXTURE_FORMATS:
            out.append(Diagnostic(f"output {_texture_label(t)} of {where} has format '{t.format}': expected one "
                                  f"of {', '.join(TEXTURE_FORMATS)}", node=node))
            continue
        if t.is_depth:
            out.append(Diagnostic(f"output {_texture_label(t)} of {where} has the depth format '{t.format}': a "
                                  f"colour output needs a colour format; link depth textures to the pass's "
                                  f"depth pin", node=node))
        if not o.code.strip():
            out.append(Diagnostic(f"output '{t.name}' of {where} has no code: expected statements ending in "
                                  f"'{t.name} = ...;'", node=node))
        elif t.name not in identifiers(o.code):
            out.append(Diagnostic(f"the code of output '{t.name}' of {where} never writes '{t.name}': its last "
                                  f"statement must assign it", node=node))
    if p.depth is not None:
        d = p.depth
        if p.kind == "2d":
            out.append(Diagnostic(f"2D {where} has the depth texture '{d.name}': 2D passes have no depth buffer",
                                  node=d.origin or pnode))
        elif d.format in TEXTURE_FORMATS and not d.is_depth:
            out.append(Diagnostic(f"the depth target {_texture_label(d)} of {where} has the colour format "
                                  f"'{d.format}': expected depth16, depth24, depth32f or depth24_stencil8",
                                  node=d.origin or pnode))
    targets = [o.texture for o in p.outputs] + ([p.depth] if p.depth is not None else [])
    if len({t.samples for t in targets}) > 1:
        listed = ", ".join(f"'{t.name}' {t.samples}" for t in targets)
        out.append(Diagnostic(f"the targets of {where} have different sample counts ({listed}): all outputs and "
                              f"the depth buffer must have the same", node=pnode))
    if len({t.size for t in targets}) > 1:
        listed = ", ".join(f"'{t.name}' {_size_text(t)}" for t in targets)
        out.append(Diagnostic(f"the targets of {where} have different sizes ({listed}): all outputs and the "
                              f"depth buffer must have the same size", node=pnode))
    written = {t.name: t for t in targets}
    for i in p.inputs:
        if i.texture.name in written:
            out.append(Diagnostic(f"{where} reads the texture '{i.texture.name}' that it writes; a pass cannot "
                                  f"sample its own target (use another texture and a second pass)",
                                  node=pnode))


def _size_text(t: TextureSpec) -> str:
    s = t.size
    if s.width is not None:
        return f"{s.width}x{s.height}"
    return "viewport" if s.scale == 1.0 else f"{s.scale}x viewport"


def _check_uses(p: Pass, out: list[Diagnostic], where: str, syms: list[_Symbol], snips: list[Snippet]) -> None:
    """Built-in names that user code uses without the pass providing them."""
    attrs = set(p.attributes)
    # a user's own uniform, texture or output may take an attribute's name where the pass lacks it
    own = {sym.name for sym in syms}
    for s in snips:
        used = s.used
        if p.lights <= 0 and used & _LIGHT_WORDS:
            out.append(Diagnostic(f"{_label(s)} uses lights[...] but {where} has no lights: set its light count to "
                                  f"1 or more", node=s.node))
        material = sorted(used & _MATERIAL_WORDS)
        if material and not p.materials:
            out.append(Diagnostic(f"{_label(s)} uses the material ({', '.join(material)}) but {where} has materials "
                                  f"off: turn materials on", node=s.node))
        elif material and s.stage == "vertex" and used & _ACCESSOR_WORDS:
            out.append(Diagnostic(f"{_label(s)} calls a material accessor in the vertex stage; accessors exist in "
                                  f"the fragment stage only", node=s.node))
        if p.kind == "3d":
            need = set(used & _ATTRS_3D["vertex" if s.stage == "vertex" else "fragment"])
            if s.stage == "fragment":
                for acc, attrs_needed in _ACCESSOR_NEEDS.items():
                    if acc in used and p.materials:
                        need |= set(attrs_needed)
            for a in sorted(need - attrs - own):
                if not _declares(s.code, a) or a in _accessor_needs(used):
                    out.append(Diagnostic(f"{_label(s)} uses the attribute '{a}' but {where} does not interpolate it: "
                                          f"add '{a}' to its attributes", node=s.node))
        else:
            for b in sorted(used & _MODEL_WORDS):
                out.append(Diagnostic(f"{_label(s)} uses '{b}' but a 2D pass draws no model; use view_matrix or "
                                      f"projection_matrix with a camera", node=s.node))
            if p.camera is None:
                for b in sorted(used & _CAMERA_WORDS):
                    out.append(Diagnostic(f"{_label(s)} uses '{b}' but 2D {where} has no camera: link one to its "
                                          f"camera pin", node=s.node))
            attrs2d = _ATTRS_2D["vertex" if s.stage == "vertex" else "fragment"]
            for a in sorted((used & attrs2d) - own):
                if not _declares(s.code, a):
                    extra = " (the full-screen triangle's texcoord is a fragment value)" if a == "texcoord" else ""
                    out.append(Diagnostic(f"{_label(s)} uses the attribute '{a}' but 2D passes draw a full-screen "
                                          f"triangle without vertex attributes{extra}", node=s.node))


def _label(s: Snippet) -> str:
    """How a diagnostic names a snippet: "the function 'f' (node 'n')"."""
    return f"the {s.what} (node '{s.node}')"


def _accessor_needs(used: frozenset[str]) -> set[str]:
    return {a for acc, attrs in _ACCESSOR_NEEDS.items() if acc in used for a in attrs}


def _check_pass_shape(p: Pass, out: list[Diagnostic], where: str, pnode: str | None) -> None:
    if p.kind not in ("2d", "3d"):
        out.append(Diagnostic(f"{where} has kind '{p.kind}': expected '2d' or '3d'", node=pnode))
        return
    if p.semantics not in SEMANTICS:
        out.append(Diagnostic(f"{where} has semantics '{p.semantics}': expected one of {', '.join(SEMANTICS)}",
                              node=pnode))
    if p.space not in ("world", "view"):
        out.append(Diagnostic(f"{where} has space '{p.space}': expected 'world' or 'view'", node=pnode))
    if p.lights < 0:
        out.append(Diagnostic(f"{where} has {p.lights} lights: expected 0 or more", node=pnode))
    for a in p.attributes:
        if a not in ATTRIBUTES:
            out.append(Diagnostic(f"{where} asks for the attribute '{a}': expected some of {', '.join(ATTRIBUTES)}",
                                  node=pnode))
    for i in p.inputs:
        if i.stage not in STAGES:
            out.append(Diagnostic(f"input texture '{i.texture.name}' of {where} has stage '{i.stage}': expected "
                                  f"one of {', '.join(STAGES)}", node=i.origin or pnode))
    if p.kind == "3d":
        if p.camera is None:
            out.append(Diagnostic(f"3D {where} has no camera: link a camera node to its camera pin", node=pnode))
        if p.scene is None:
            out.append(Diagnostic(f"3D {where} has no scene: link a scene node to its scene pin", node=pnode))
    else:
        if not p.outputs:
            out.append(Diagnostic(f"2D {where} has no outputs: link at least one output to a texture", node=pnode))
        if not p.inputs:
            out.append(Diagnostic(f"2D {where} reads no input textures", node=pnode, severity="warning"))
        if p.materials:
            out.append(Diagnostic(f"2D {where} has materials on, but a full-screen triangle has no material: "
                                  f"turn materials off", node=pnode))
        if p.attributes:
            out.append(Diagnostic(f"2D {where} asks for attributes ({', '.join(p.attributes)}), which a "
                                  f"full-screen triangle does not have; they are ignored", node=pnode,
                                  severity="warning"))


def validate_pass(p: Pass) -> list[Diagnostic]:
    """Check one pass; return every problem found, errors and warnings, in a stable order.

    Parameters
    ----------
    p : Pass
        The pass to check.

    Returns
    -------
    list of Diagnostic
        Empty when the pass is fine. Each names the node(s) involved; a
        collision names both nodes in its message and points ``node`` at
        the second one.

    Examples
    --------
    A uniform called ``filter`` (a word GLSL reserves) gives ``uniform
    'filter' of node 'u1': 'filter' is a word GLSL reserves for future use;
    choose another name``.
    """
    out: list[Diagnostic] = []
    pnode = p.origin or None
    where = f"pass '{p.name}'"
    _check_pass_shape(p, out, where, pnode)
    if p.kind not in ("2d", "3d"):
        return out
    syms, snips = _symbols(p), snippets(p)
    _check_names(p, out, syms)
    _check_functions(p, out)
    _check_varyings(p, out)
    _check_uniforms(p, out)
    _check_targets(p, out, where, pnode)
    _check_uses(p, out, where, syms, snips)
    if p.materials and "texcoord" not in p.attributes and p.kind == "3d":
        used = set().union(*(s.used for s in snips if s.stage == "fragment"))
        textured = sorted(used & (set(names.MATERIAL_ACCESSORS) - {"get_normal"}))
        if textured:
            out.append(Diagnostic(f"{where} uses {', '.join(textured)} without the texcoord attribute: the "
                                  f"material's textures are not read, only its parameters", node=pnode,
                                  severity="warning"))
    return out


def validate_effect(effect: Effect) -> list[Diagnostic]:
    """Check every pass of ``effect`` and what they share.

    Besides :func:`validate_pass` on each pass: pass names are unique (they
    name the shader files) and the screen texture exists.
    """
    out: list[Diagnostic] = []
    seen: dict[str, Pass] = {}
    for p in effect.passes:
        if p.name in seen:
            out.append(Diagnostic(f"two passes are named '{p.name}' (nodes '{seen[p.name].origin}' and "
                                  f"'{p.origin}'); pass names must be unique", node=p.origin or None))
        seen.setdefault(p.name, p)
        out.extend(validate_pass(p))
    if effect.screen is not None and effect.textures and effect.screen not in effect.textures:
        out.append(Diagnostic(f"effect '{effect.name}' shows the texture '{effect.screen}', which no pass "
                              f"writes and no image provides"))
    return out


def errors_of(diagnostics: list[Diagnostic]) -> list[Diagnostic]:
    """The diagnostics of severity ``"error"``."""
    return [d for d in diagnostics if d.severity == "error"]
