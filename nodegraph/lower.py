"""Lowering: a scheduled document of primitive nodes -> the pass IR (:class:`codegen.ir.Effect`).

Each live pass becomes a :class:`codegen.ir.Pass` holding, by value, every
texture, uniform, varying and function it uses; cameras, lights and scenes
go into the effect's tables. What a node becomes is its type's to say,
through the ``lower`` hook (``nodes.hooks``), given this module's
:class:`_Lowering` as its context; passes and their outputs are put
together here. Every IR element records the node it came from
(``origin``). Output values are composed into GLSL by ``nodes.compose``.
Paths (images, models) are resolved against the graph file's folder through
the graph's ``codegen.paths.PathPolicy``: they may not leave it unless
``settings["allow_outside_paths"]`` is true, and each model carries the policy
for the files it names itself.

Input: a document after ``nodegraph.expand`` (no macros) and its
``nodegraph.schedule.Schedule``. The document is never changed. No OpenGL,
no GUI and no GLSL generation here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import nodes  # noqa: F401  (registers the node types)
from codegen.cube import cube_pass_problem
from codegen.diagnostics import CodegenError, Diagnostic
from codegen.functions import identifiers
from codegen.glsl_types import CHANNEL_TYPES
from codegen.ir import (
    Blend, CameraSpec, Clear, Effect, FunctionSpec, InputSpec, LightSpec, OutputSpec, Pass, RenderState, SceneSpec,
    Stencil, TextureSpec, UniformSource, UniformSpec, VaryingSpec,
)
from codegen.paths import ANYWHERE, BUILTIN_PREFIX, PathPolicy, PathRefused, builtin_problem, shown
from codegen.targets import DEFAULT_TARGET
from nodegraph.document import Document, with_node_types
from nodegraph.model_checks import model_uniform_problems, selected_models
from nodes.compose import GeneratedNames, compose_output, graph_symbols
from nodes.errors import GraphFormatError, PinTypeError
from nodes.registry import get_type


def _fail(doc: Document, cls, message: str, node: str | None, pin: str | None = None):
    return cls(message, with_node_types([Diagnostic(message, node=node, pin=pin)], doc))


@dataclass
class _PassParts:
    """What one pass declares, gathered from its pins and from its outputs' values."""

    # by node id; implicit uniforms by their source pin, a key no node id can equal
    uniforms: dict[str | tuple[str, str], UniformSpec] = field(default_factory=dict)
    varyings: dict[str, VaryingSpec] = field(default_factory=dict)
    functions: dict[str, FunctionSpec] = field(default_factory=dict)
    inputs: dict[str, None] = field(default_factory=dict)  # texture node ids in order; a dict finds repeats at once


#: What the nodes a composition uses must lower to, by the list that names them.
_USED_AS = {"function": FunctionSpec, "uniform": UniformSpec, "varying": VaryingSpec}


class _Lowering:
    """The lowering of one document; the :class:`nodes.hooks.LoweringContext` of the ``lower`` hooks."""

    def __init__(self, doc: Document, schedule):
        self.doc = doc
        self.schedule = schedule
        self.into: dict[tuple[str, str], list] = {}
        self.out_of: dict[tuple[str, str], list] = {}
        for link in doc.links:
            self.into.setdefault((link.dst, link.dst_pin), []).append(link)
            self.out_of.setdefault((link.src, link.src_pin), []).append(link)
        self._params: dict[str, dict] = {}
        self.ir: dict[str, object] = {}                 # node id -> what its lower() hook gave
        self.textures: dict[str, TextureSpec] = {}      # node id -> spec
        self.texture_names: dict[str, str] = {}         # GLSL name -> node id
        self.cameras: dict[str, CameraSpec] = {}
        self.lights: dict[str, LightSpec] = {}
        self.scenes: dict[str, SceneSpec] = {}
        # One table for the whole effect: an implicit uniform keeps its name in
        # every pass, and no made-up name meets a symbol of any pass.
        self.names = GeneratedNames(graph_symbols(doc))
        settings = doc.settings or {}
        self.base = (doc.path.parent if doc.path is not None else Path.cwd()).resolve()
        self.paths = PathPolicy.for_graph(self.base, settings.get("allow_outside_paths") is True)

    # ---- what the hooks may ask (nodes.hooks.LoweringContext) ------------------------
    def fail(self, cls, message: str, node: str | None, pin: str | None = None):
        return _fail(self.doc, cls, message, node, pin)

    def node(self, node_id: str):
        return self.doc.nodes[node_id]

    def params(self, node_id: str) -> dict:
        if node_id not in self._params:
            node = self.doc.nodes[node_id]
            # Read only, so no copies: defaults overlaid with the node's own values.
            self._params[node_id] = get_type(node.type, node=node_id).params_view(node.params)
        return self._params[node_id]

    def linked(self, node_id: str, pin: str) -> list:
        return self.into.get((node_id, pin), [])

    def one_linked(self, node_id: str, pin: str, required: bool = False):
        links = self.linked(node_id, pin)
        if len(links) > 1:
            srcs = ", ".join(f"'{k.src_ref}'" for k in links)
            raise self.fail(GraphFormatError, f"pin '{pin}' of node '{node_id}' takes one link, got {len(links)} "
                                              f"(from {srcs})", node_id, pin)
        if not links:
            if required:
                raise self.fail(GraphFormatError, f"pin '{pin}' of node '{node_id}' must be linked", node_id, pin)
            return None
        return links[0]

    def resolve_path(self, node_id: str, value: str, what: str) -> str:
        """Absolute path of ``value``, relative to the graph's folder, refused by the graph's path policy
        (outside the folder, a URL, a NUL character)."""
        try:
            return str(self.paths.resolve(value, self.base))
        except PathRefused as exc:
            raise self.fail(GraphFormatError, exc.describe(f"{what} '{shown(value)}' of node '{node_id}'"),
                            node_id) from None

    def model_source(self, node_id: str, source: str, what: str) -> tuple[str, PathPolicy]:
        """A model's source for the IR (a built-in's name or an absolute path) and the policy for the files
        the model names; an unknown built-in is refused."""
        if source.startswith(BUILTIN_PREFIX):
            problem = builtin_problem(source)
            if problem is not None:
                raise self.fail(GraphFormatError, f"{what} '{shown(source)}' of node '{node_id}' {problem}", node_id)
            return source, ANYWHERE
        return self.resolve_path(node_id, source, what), self.paths

    def lowered(self, node_id: str):
        """What node ``node_id`` becomes in the IR, made once by its type's ``lower`` hook.

        Textures, cameras, lights and scenes are entered in the effect's
        tables on the way (a texture refused when another has its GLSL name).
        """
        found = self.ir.get(node_id)
        if found is not None:
            return found
        node = self.doc.nodes[node_id]
        ntype = get_type(node.type, node=node_id)
        if not ntype.has_hook("lower"):
            raise self.fail(CodegenError, f"node '{node_id}' ({node.type}) has no place in the pass IR: "
                                          f"its type defines no lower() hook", node_id)
        spec = ntype.lower(node, self)
        self._enter(node_id, ntype.role, spec)
        self.ir[node_id] = spec
        return spec

    # ---- the effect's tables -------------------------------------------------------------
    def _enter(self, node_id: str, role: str, spec) -> None:
        if role == "texture":
            other = self.texture_names.get(spec.name)
            if other is not None and other != node_id:
                raise self.fail(CodegenError, f"textures '{other}' and '{node_id}' both have the GLSL name "
                                              f"'{spec.name}'", node_id)
            self.texture_names[spec.name] = node_id
            self.textures[node_id] = spec
        elif role == "camera":
            self.cameras[node_id] = spec
        elif role == "light":
            self.lights[node_id] = spec
        elif role == "scene":
            self.scenes[node_id] = spec

    def _of_role(self, node_id: str, role: str, what: str):
        """The IR of ``node_id``, refused (naming its type) when the node is not a ``role`` node."""
        node = self.doc.nodes[node_id]
        if get_type(node.type, node=node_id).role != role:
            raise self.fail(PinTypeError, f"node '{node_id}' ({node.type}) is not a {what}", node_id)
        return self.lowered(node_id)

    def texture(self, node_id: str) -> TextureSpec:
        return self._of_role(node_id, "texture", "texture")

    def camera(self, node_id: str) -> CameraSpec:
        return self._of_role(node_id, "camera", "camera")

    def scene(self, node_id: str) -> SceneSpec:
        return self._of_role(node_id, "scene", "scene")

    def _used_as(self, node_id: str, what: str):
        """The IR of a node a pass declares as a ``what`` (function, uniform, varying), of the class that needs."""
        spec = self.lowered(node_id)
        if not isinstance(spec, _USED_AS[what]):
            raise self.fail(CodegenError, f"node '{node_id}' ({self.doc.nodes[node_id].type}) is used as a {what}, "
                                          f"but its lower() hook gives a {type(spec).__name__}", node_id)
        return spec

    # ---- passes ---------------------------------------------------------------------
    def lower_pass(self, pass_id: str) -> Pass:
        p = self.params(pass_id)
        kind = get_type(self.doc.nodes[pass_id].type, node=pass_id).pass_kind
        camera, scene = self._view(pass_id, kind)
        parts = _PassParts()
        self._gather_pins(pass_id, parts)
        outputs = tuple(self._lower_output(out_id, parts) for out_id in self.schedule.outputs.get(pass_id, []))
        depth = self._depth_target(pass_id) if kind == "3d" else None
        state = self.render_state(kind, p)
        inputs = self._input_specs(parts, outputs)
        after = tuple(k.src for k in self.linked(pass_id, "after"))
        attributes = tuple(p["attributes"]) if kind == "3d" else ()
        models = None
        if kind == "3d":
            models, problem = selected_models(scene, p.get("models"), pass_id)
            if problem:
                raise self.fail(GraphFormatError, problem, pass_id)
        lowered = Pass(
            name=pass_id, kind=kind, semantics=p["semantics"], state=state, camera=camera, scene=scene,
            lights=int(p["lights"]), materials=bool(p.get("materials", False)) if kind == "3d" else False,
            attributes=attributes, space=p["space"], inputs=inputs, outputs=outputs, depth=depth,
            uniforms=tuple(parts.uniforms.values()), varyings=tuple(parts.varyings.values()),
            functions=tuple(parts.functions.values()), mergeable=bool(p["mergeable"]), after=after, origin=pass_id,
            models=models)
        problem = cube_pass_problem(lowered)
        if problem is not None:
            raise self.fail(GraphFormatError, problem, pass_id)
        return lowered

    def _view(self, pass_id: str, kind: str) -> tuple[CameraSpec | None, SceneSpec | None]:
        """The camera and scene linked into the pass (both required for a 3D pass)."""
        camera = scene = None
        cam_link = self.one_linked(pass_id, "camera", required=kind == "3d")
        if cam_link is not None:
            camera = self.camera(cam_link.src)
        scene_link = self.one_linked(pass_id, "scene", required=kind == "3d")
        if scene_link is not None:
            scene = self.scene(scene_link.src)
        return camera, scene

    def _gather_pins(self, pass_id: str, parts: _PassParts) -> None:
        """What the pass's own uniforms, functions, varyings and textures pins bring."""
        for link in self.linked(pass_id, "uniforms"):
            self._add_uniform(parts, link.src, False)
        for link in self.linked(pass_id, "functions"):
            parts.functions[link.src] = self._used_as(link.src, "function")
        for link in self.linked(pass_id, "varyings"):
            parts.varyings[link.src] = self._used_as(link.src, "varying")
        for link in self.linked(pass_id, "textures"):
            self._add_input(parts, link.src)

    def _add_uniform(self, parts: _PassParts, uid: str, frag_use: bool) -> None:
        spec = parts.uniforms.get(uid) or self._used_as(uid, "uniform")
        if frag_use and spec.stage == "vertex":
            # used by a fragment output too: one instance shared by both stages
            spec = UniformSpec(**{**spec.__dict__, "stage": "both"})
        parts.uniforms[uid] = spec

    def _add_input(self, parts: _PassParts, tid: str) -> None:
        self.texture(tid)
        parts.inputs[tid] = None

    def _lower_output(self, out_id: str, parts: _PassParts) -> OutputSpec:
        target_link = self.one_linked_from(out_id, "target")
        target = self.texture(target_link.dst)
        if target.is_depth:
            raise self.fail(PinTypeError, f"output '{out_id}' writes depth texture '{target_link.dst}': colour outputs "
                                          f"need a colour texture (link a pass3d's 'depth' pin for depth)", out_id, "target")
        op = self.params(out_id)
        code = self._output_code(out_id, op, target, parts)
        blend = None
        if op["blend"] is not None:
            blend = Blend(**{**{"src": "one", "dst": "one", "op": "add"}, **op["blend"]})
        return OutputSpec(texture=target, code=code, blend=blend, color_mask=tuple(bool(v) for v in op["color_mask"]),
                          priority=int(op["priority"]), origin=out_id)

    def _output_code(self, out_id: str, op: dict, target: TextureSpec, parts: _PassParts) -> str:
        """An output's statements: its own ``code``, or those composed from the value linked into it."""
        value_linked = bool(self.linked(out_id, "value"))
        code = op["code"] if isinstance(op["code"], str) else ""
        if value_linked and code.strip():
            raise self.fail(GraphFormatError, f"output '{out_id}' has both code and a linked value; "
                                              f"use one of them", out_id, "value")
        if value_linked:
            return self._composed(out_id, target, parts)
        if not code.strip():
            raise self.fail(GraphFormatError, f"output '{out_id}' has no code and no value linked: give it "
                                              f"statements ending in '{target.name} = ...;' or link a value",
                            out_id, "value")
        if target.name not in identifiers(code):
            raise self.fail(CodegenError, f"the code of output '{out_id}' never writes '{target.name}', the texture "
                                          f"it targets (end it with '{target.name} = ...;')", out_id)
        return code

    def _composed(self, out_id: str, target: TextureSpec, parts: _PassParts) -> str:
        """The code composed from an output's value; what it uses joins the pass."""
        comp = compose_output(self.doc, out_id, target.name, CHANNEL_TYPES[target.channels], self.into, self.names)
        for fid in comp.functions:
            parts.functions[fid] = self._used_as(fid, "function")
        for uid in comp.uniforms:
            self._add_uniform(parts, uid, True)
        for vid in comp.varyings:
            parts.varyings.setdefault(vid, self._used_as(vid, "varying"))
        for tid in comp.textures:
            self._add_input(parts, tid)
        for iu in comp.implicit_uniforms:
            self.lowered(iu.node)  # the camera or light goes into the effect's tables
            parts.uniforms.setdefault((iu.node, iu.pin), UniformSpec(
                name=iu.name, type=iu.type, stage="fragment", source=UniformSource(iu.node, iu.pin), origin=iu.node))
        return comp.code

    def _depth_target(self, pass_id: str) -> TextureSpec | None:
        """The depth texture a 3D pass writes through its ``depth`` pin, or None."""
        depth_link = self.one_linked_from(pass_id, "depth", required=False)
        if depth_link is None:
            return None
        depth = self.texture(depth_link.dst)
        if not depth.is_depth:
            raise self.fail(PinTypeError, f"pin 'depth' of pass '{pass_id}' writes '{depth_link.dst}', a "
                                          f"{depth.format} texture: expected a depth format", pass_id, "depth")
        return depth

    def _input_specs(self, parts: _PassParts, outputs) -> tuple[InputSpec, ...]:
        """The textures the pass samples, each with the stage(s) whose code names its sampler."""
        if not parts.inputs:
            return ()
        words = _stage_words(parts.functions.values(), parts.varyings.values(), outputs)
        return tuple(InputSpec(texture=self.textures[tid], stage=_sampler_stage(self.textures[tid].name, *words),
                               origin=tid) for tid in parts.inputs)

    def one_linked_from(self, node_id: str, pin: str, required: bool = True):
        links = self.out_of.get((node_id, pin), [])
        if len(links) > 1:
            dsts = ", ".join(f"'{k.dst_ref}'" for k in links)
            raise self.fail(GraphFormatError, f"pin '{pin}' of node '{node_id}' writes one texture, got {len(links)} "
                                              f"links (to {dsts})", node_id, pin)
        if not links:
            if required:
                raise self.fail(GraphFormatError, f"pin '{pin}' of node '{node_id}' must be linked to a texture's "
                                                  f"'write'", node_id, pin)
            return None
        return links[0]

    def render_state(self, kind: str, p: dict) -> RenderState:
        clear_p = p["clear"] or {}
        if kind == "2d":
            clear = Clear(color=_clear_color(clear_p, (0.0, 0.0, 0.0, 1.0)), depth=None, stencil=None)
            return RenderState(cull="none", depth_test=False, depth_write=False, stencil=None,
                               scissor=_scissor(p["scissor"]), samples=int(p["samples"]), clear=clear)
        # A key left out keeps its default; a key set to null means "do not clear this".
        depth = clear_p.get("depth", 1.0)
        stencil_value = clear_p.get("stencil", 0)
        clear = Clear(color=_clear_color(clear_p, (0.0, 0.0, 0.0, 1.0)),
                      depth=float(depth) if depth is not None else None,
                      stencil=int(stencil_value) if stencil_value is not None else None)
        stencil = None
        if p["stencil"] is not None:
            st = dict(p["stencil"])
            if st.get("back") is not None:
                st["back"] = tuple(st["back"])
            stencil = Stencil(**st)
        return RenderState(cull=p["cull"], depth_test=bool(p["depth_test"]), depth_write=bool(p["depth_write"]),
                           depth_func=p["depth_func"], stencil=stencil, scissor=_scissor(p["scissor"]),
                           samples=int(p["samples"]), early_depth=bool(p["early_depth"]), clear=clear)

    # ---- the whole effect -----------------------------------------------------------
    def run(self) -> Effect:
        passes = tuple(self.lower_pass(pid) for pid in self.schedule.passes)
        for scene_id in self.scenes:
            drawing = [p for p in passes if p.kind == "3d" and p.scene is not None and p.scene.id == scene_id]
            problems = model_uniform_problems(scene_id, self.params(scene_id)["models"], drawing)
            if problems:
                raise self.fail(GraphFormatError, problems[0], scene_id)
        screen = None
        if self.schedule.screen is not None:
            shown_spec = self.texture(self.schedule.screen)
            if shown_spec.is_cube:
                raise self.fail(GraphFormatError, f"the screen shows cube texture '{self.schedule.screen}': a frame "
                                                  f"is one 2D image; draw the cube with a pass (a skybox) and show "
                                                  f"that", self.schedule.screen)
            screen = shown_spec.name
        for tid in getattr(self.schedule, "kept", []) or []:
            self.texture(tid)
        textures = {}
        for spec in sorted(self.textures.values(), key=lambda s: s.name):
            textures[spec.name] = spec
        lifetimes = {self.textures[tid].name: span for tid, span in self.schedule.lifetimes.items()
                     if tid in self.textures}
        size = self.doc.settings.get("size", (800, 600))
        return Effect(
            name=self.doc.name, passes=passes, textures=textures, screen=screen,
            cameras=dict(sorted(self.cameras.items())), lights=dict(sorted(self.lights.items())),
            scenes=dict(sorted(self.scenes.items())), lifetimes=lifetimes, culled=tuple(self.schedule.culled),
            size=(int(size[0]), int(size[1])), glsl=str(self.doc.settings.get("glsl", DEFAULT_TARGET)),
            description=self.doc.description)


def _stage_words(functions, varyings, outputs) -> tuple[set[str], set[str]]:
    """The words the pass's code uses in its vertex stage, and in its fragment stage.

    Gathered once per pass, so each input texture's stage is one lookup, not
    a scan of every snippet (a pass of many inputs and functions).
    """
    vert: set[str] = set()
    frag: set[str] = set()
    for f in functions:
        words = identifiers(f.code)
        if f.stage in ("vertex", "both"):
            vert |= words
        if f.stage in ("fragment", "both"):
            frag |= words
    for v in varyings:
        vert |= identifiers(v.vertex_code)
        if v.fragment_code:
            frag |= identifiers(v.fragment_code)
    for o in outputs:
        frag |= identifiers(o.code)
    return vert, frag


def _sampler_stage(name: str, vert: set[str], frag: set[str]) -> str:
    """The stage(s) whose code names the sampler: vertex, fragment or both."""
    in_vert, in_frag = name in vert, name in frag
    if in_vert and in_frag:
        return "both"
    return "vertex" if in_vert else "fragment"


def _scissor(v):
    return tuple(int(x) for x in v) if v is not None else None


def _clear_color(clear_p: dict, default):
    if "color" not in clear_p:
        return default
    col = clear_p["color"]
    return tuple(float(c) for c in col) if col is not None else None


def lower(doc: Document, schedule) -> Effect:
    """Turn a scheduled document into the pass IR.

    Parameters
    ----------
    doc : Document
        Primitive nodes only (run ``nodegraph.expand.expand_macros`` first);
        ``doc.path`` anchors relative paths (the working folder when None).
    schedule : nodegraph.schedule.Schedule
        From ``nodegraph.schedule.schedule(doc)``: the live passes in order,
        each pass's output nodes, lifetimes and culled passes.

    Returns
    -------
    codegen.ir.Effect
        Passes in schedule order; textures, cameras, lights and scenes by
        name or id; ``screen`` the name of the texture shown.

    Raises
    ------
    PinTypeError
        A value does not fit its pin (both pins named), a colour output
        targets a depth texture, a uniform's source has another type.
    GraphFormatError
        A required link is missing, an output has neither code nor value, a
        path leaves the graph's folder.
    CodegenError
        Two textures share a GLSL name, an output's code never writes its
        target, a varying's functions are misnamed.
    """
    return _Lowering(doc, schedule).run()
