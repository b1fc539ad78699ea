"""Lowering: a scheduled document of primitive nodes -> the pass IR (:class:`codegen.ir.Effect`).

Each live pass becomes a :class:`codegen.ir.Pass` holding, by value, every
texture, uniform, varying and function it uses; cameras, lights and scenes
go into the effect's tables. Every IR element records the node it came from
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

from pathlib import Path

import nodes  # noqa: F401  (registers the node types)
from codegen.errors import CodegenError, Diagnostic, GraphFormatError, PassgraphError, PinTypeError
from codegen.functions import identifiers, parse_function
from codegen.ir import (
    Blend, CameraSpec, Clear, Effect, FunctionSpec, InputSpec, LightSpec, ModelSpec, OutputSpec, Pass,
    RenderState, SceneSpec, Stencil, TextureSpec, UniformSource, UniformSpec, VaryingSpec,
)
from codegen.paths import ANYWHERE, BUILTIN_PREFIX, PathPolicy, PathRefused, builtin_problem, shown
from nodegraph.document import Document
from nodes import glsl_types
from nodes.compose import GeneratedNames, compose_output, glsl_name, graph_symbols
from nodes.glsl_types import CHANNEL_TYPES
from nodes.registry import get_type
from nodes.scene import CAMERA_VALUE_PINS, LIGHT_VALUE_PINS, Light
from nodes.textures import parse_size
from nodes.values import Varying


def _fail(doc: Document, cls, message: str, node: str | None, pin: str | None = None):
    node_type = doc.nodes[node].type if node in doc.nodes else None
    return cls(message, [Diagnostic(message, node=node, node_type=node_type, pin=pin)])


class _Lowering:
    def __init__(self, doc: Document, schedule):
        self.doc = doc
        self.schedule = schedule
        self.into: dict[tuple[str, str], list] = {}
        self.out_of: dict[tuple[str, str], list] = {}
        for link in doc.links:
            self.into.setdefault((link.dst, link.dst_pin), []).append(link)
            self.out_of.setdefault((link.src, link.src_pin), []).append(link)
        self.params: dict[str, dict] = {}
        self.textures: dict[str, TextureSpec] = {}      # node id -> spec
        self.texture_names: dict[str, str] = {}         # GLSL name -> node id
        self.cameras: dict[str, CameraSpec] = {}
        self.lights: dict[str, LightSpec] = {}
        self.scenes: dict[str, SceneSpec] = {}
        self.functions: dict[str, FunctionSpec] = {}
        # One table for the whole effect: an implicit uniform keeps its name in
        # every pass, and no made-up name meets a symbol of any pass.
        self.names = GeneratedNames(graph_symbols(doc))
        settings = doc.settings or {}
        self.base = (doc.path.parent if doc.path is not None else Path.cwd()).resolve()
        self.paths = PathPolicy.for_graph(self.base, settings.get("allow_outside_paths") is True)

    # ---- small helpers -------------------------------------------------------
    def fail(self, cls, message: str, node: str | None, pin: str | None = None):
        return _fail(self.doc, cls, message, node, pin)

    def p(self, node_id: str) -> dict:
        if node_id not in self.params:
            node = self.doc.nodes[node_id]
            # Read only, so no copies: defaults overlaid with the node's own values.
            self.params[node_id] = get_type(node.type, node=node_id).params_view(node.params)
        return self.params[node_id]

    def type_of(self, node_id: str) -> str:
        return self.doc.nodes[node_id].type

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

    # ---- textures ------------------------------------------------------------
    def texture(self, node_id: str) -> TextureSpec:
        if node_id in self.textures:
            return self.textures[node_id]
        t = self.type_of(node_id)
        p = self.p(node_id)
        name = glsl_name(self.doc.nodes[node_id])
        if t == "texture":
            try:
                size = parse_size(p["size"])
            except ValueError as exc:
                raise self.fail(GraphFormatError, f"texture '{node_id}': {exc}", node_id) from None
            spec = TextureSpec(name=name, kind=p["kind"], format=p["format"], size=size, samples=int(p["samples"]),
                               semantic=p["semantic"] or "", filter=p["filter"], wrap=p["wrap"],
                               mipmaps=bool(p["mipmaps"]), keep=bool(p["keep"]), origin=node_id)
        elif t == "image":
            if not isinstance(p["path"], str) or not p["path"].strip():
                raise self.fail(GraphFormatError, f"image node '{node_id}' has no path", node_id)
            spec = TextureSpec(name=name, kind="color", format="rgba8", filter=p["filter"], wrap=p["wrap"],
                               mipmaps=bool(p["mipmaps"]), image=self.resolve_path(node_id, p["path"], "image path"),
                               srgb=bool(p["srgb"]), origin=node_id)
        else:
            raise self.fail(PinTypeError, f"node '{node_id}' ({t}) is not a texture", node_id)
        other = self.texture_names.get(name)
        if other is not None and other != node_id:
            raise self.fail(CodegenError, f"textures '{other}' and '{node_id}' both have the GLSL name '{name}'", node_id)
        self.texture_names[name] = node_id
        self.textures[node_id] = spec
        return spec

    # ---- scene, lights, cameras ------------------------------------------------
    def light(self, node_id: str) -> LightSpec:
        if node_id not in self.lights:
            p = self.p(node_id)
            self.lights[node_id] = LightSpec(
                id=node_id, kind=p["kind"], position=_vec3(p["position"]),
                direction=Light.direction_of(self.doc.nodes[node_id].params),
                intensity=_vec3(p["intensity"]), attenuation=_vec3(p["attenuation"]),
                cutoff_deg=float(p["cutoff_deg"]), exponent=float(p["exponent"]), enabled=bool(p["enabled"]))
        return self.lights[node_id]

    def camera(self, node_id: str) -> CameraSpec:
        if node_id in self.cameras:
            return self.cameras[node_id]
        if self.type_of(node_id) != "camera":
            raise self.fail(PinTypeError, f"node '{node_id}' ({self.type_of(node_id)}) is not a camera", node_id)
        p = self.p(node_id)
        fields = dict(id=node_id, mode=p["mode"], position=_vec3(p["position"]), target=_vec3(p["target"]),
                      up=_vec3(p["up"]), projection=p["projection"],
                      fov_deg=float(p["fov_deg"]) if p["fov_deg"] is not None else None, near=float(p["near"]),
                      far=float(p["far"]), ortho_size=p["ortho_size"])
        if p["mode"] == "light":
            link = self.one_linked(node_id, "light", required=True)
            light = self.light(link.src)
            fields["light"] = light.id
            fields["position"] = light.position
            fields["target"] = tuple(a + b for a, b in zip(light.position, light.direction, strict=True))
            if abs(light.direction[1]) > 0.999:  # looking straight up or down: 'up' must not be parallel
                fields["up"] = (0.0, 0.0, -1.0)
            if light.kind == "directional":
                fields["projection"] = "orthographic"
            elif p["fov_deg"] is None:
                # A spot's camera covers its cone (the thesis: 2 x cutoff); a point light looks 90 degrees.
                fields["fov_deg"] = 2.0 * light.cutoff_deg if light.kind == "spot" else 90.0
        elif p["fov_deg"] is None:
            fields["fov_deg"] = 60.0
        self.cameras[node_id] = CameraSpec(**fields)
        return self.cameras[node_id]

    def scene(self, node_id: str) -> SceneSpec:
        if node_id in self.scenes:
            return self.scenes[node_id]
        if self.type_of(node_id) != "scene":
            raise self.fail(PinTypeError, f"node '{node_id}' ({self.type_of(node_id)}) is not a scene", node_id)
        models = []
        for i, m in enumerate(self.p(node_id)["models"]):
            source, paths = self.model_source(node_id, m["source"], f"model {i} source")
            scale = m.get("scale", (1.0, 1.0, 1.0))
            if isinstance(scale, (int, float)):
                scale = (scale, scale, scale)
            models.append(ModelSpec(source=source, translate=_vec3(m.get("translate", (0, 0, 0))),
                                    rotate_deg=_vec3(m.get("rotate_deg", (0, 0, 0))), scale=_vec3(scale), paths=paths))
        light_ids = []
        for link in self.linked(node_id, "lights"):
            light_ids.append(self.light(link.src).id)
        self.scenes[node_id] = SceneSpec(id=node_id, models=tuple(models), lights=tuple(light_ids))
        return self.scenes[node_id]

    # ---- values -------------------------------------------------------------------
    def function(self, node_id: str) -> FunctionSpec:
        if node_id not in self.functions:
            p = self.p(node_id)
            try:
                self.functions[node_id] = parse_function(p["code"], node_id, p["stage"], int(p["priority"]))
            except PassgraphError as exc:
                raise self.fail(type(exc), exc.message, node_id) from None
        return self.functions[node_id]

    def uniform(self, node_id: str, stage: str | None = None) -> UniformSpec:
        p = self.p(node_id)
        base, size = glsl_types.parse_type(p["type"])
        value = None
        if p["value"] is not None:
            try:
                value = glsl_types.flatten(p["type"], p["value"])
            except ValueError as exc:
                raise self.fail(GraphFormatError, f"uniform '{node_id}': {exc}", node_id) from None
        source = None
        link = self.one_linked(node_id, "value")
        if link is not None:
            st = self.type_of(link.src)
            pins = CAMERA_VALUE_PINS if st == "camera" else LIGHT_VALUE_PINS if st == "light" else {}
            if link.src_pin not in pins:
                raise self.fail(PinTypeError, f"pin 'value' of node '{node_id}' takes a camera or light value pin, "
                                              f"got '{link.src_ref}' of a {st} node", node_id, "value")
            if pins[link.src_pin] != p["type"]:
                raise self.fail(PinTypeError, f"pin 'value' of node '{node_id}' expects {p['type']}, "
                                              f"got {pins[link.src_pin]} from '{link.src_ref}'", node_id, "value")
            if st == "camera":
                self.camera(link.src)
            else:
                self.light(link.src)
            source = UniformSource(link.src, link.src_pin)
        rng = p["ui_range"]
        return UniformSpec(name=glsl_name(self.doc.nodes[node_id]), type=base, stage=stage or p["stage"], array=size,
                           value=value, source=source, ui_range=tuple(float(v) for v in rng) if rng else None,
                           origin=node_id)

    def varying(self, node_id: str) -> VaryingSpec:
        p = self.p(node_id)
        name = glsl_name(self.doc.nodes[node_id])
        problems = Varying.check_code(p, name)
        if problems:
            raise self.fail(CodegenError, f"varying '{node_id}': {problems[0]}", node_id)
        return VaryingSpec(name=name, type=p["type"], vertex_code=p["vertex"], fragment_code=p["fragment"] or "",
                           flat=bool(p["flat"]), origin=node_id)

    # ---- passes ---------------------------------------------------------------------
    def lower_pass(self, pass_id: str) -> Pass:
        t = self.type_of(pass_id)
        p = self.p(pass_id)
        kind = "3d" if t == "pass3d" else "2d"
        camera = scene = None
        cam_link = self.one_linked(pass_id, "camera", required=kind == "3d")
        if cam_link is not None:
            camera = self.camera(cam_link.src)
        scene_link = self.one_linked(pass_id, "scene", required=kind == "3d")
        if scene_link is not None:
            scene = self.scene(scene_link.src)

        # by node id; implicit ones by their source pin, a key no node id can equal
        uniforms: dict[str | tuple[str, str], UniformSpec] = {}
        varyings: dict[str, VaryingSpec] = {}
        functions: dict[str, FunctionSpec] = {}
        inputs: list[str] = []                      # texture node ids

        def add_uniform(uid: str, frag_use: bool) -> None:
            spec = uniforms.get(uid) or self.uniform(uid)
            if frag_use and spec.stage == "vertex":
                # used by a fragment output too: one instance shared by both stages
                spec = UniformSpec(**{**spec.__dict__, "stage": "both"})
            uniforms[uid] = spec

        for link in self.linked(pass_id, "uniforms"):
            add_uniform(link.src, False)
        for link in self.linked(pass_id, "functions"):
            functions[link.src] = self.function(link.src)
        for link in self.linked(pass_id, "varyings"):
            varyings[link.src] = self.varying(link.src)
        for link in self.linked(pass_id, "textures"):
            if link.src not in inputs:
                inputs.append(link.src)
                self.texture(link.src)

        outputs = []
        for out_id in self.schedule.outputs.get(pass_id, []):
            target_link = self.one_linked_from(out_id, "target")
            target = self.texture(target_link.dst)
            if target.is_depth:
                raise self.fail(PinTypeError, f"output '{out_id}' writes depth texture '{target_link.dst}': colour outputs "
                                              f"need a colour texture (link a pass3d's 'depth' pin for depth)", out_id, "target")
            op = self.p(out_id)
            value_linked = bool(self.linked(out_id, "value"))
            code = op["code"] if isinstance(op["code"], str) else ""
            if value_linked and code.strip():
                raise self.fail(GraphFormatError, f"output '{out_id}' has both code and a linked value; "
                                                  f"use one of them", out_id, "value")
            if value_linked:
                comp = compose_output(self.doc, out_id, target.name, CHANNEL_TYPES[target.channels], self.into,
                                      self.names)
                code = comp.code
                for fid in comp.functions:
                    functions[fid] = self.function(fid)
                for uid in comp.uniforms:
                    add_uniform(uid, True)
                for vid in comp.varyings:
                    varyings.setdefault(vid, self.varying(vid))
                for tid in comp.textures:
                    self.texture(tid)
                    if tid not in inputs:
                        inputs.append(tid)
                for iu in comp.implicit_uniforms:
                    if self.type_of(iu.node) == "camera":
                        self.camera(iu.node)
                    else:
                        self.light(iu.node)
                    uniforms.setdefault((iu.node, iu.pin), UniformSpec(
                        name=iu.name, type=iu.type, stage="fragment", source=UniformSource(iu.node, iu.pin),
                        origin=iu.node))
            elif not code.strip():
                raise self.fail(GraphFormatError, f"output '{out_id}' has no code and no value linked: give it "
                                                  f"statements ending in '{target.name} = ...;' or link a value",
                                out_id, "value")
            elif target.name not in identifiers(code):
                raise self.fail(CodegenError, f"the code of output '{out_id}' never writes '{target.name}', the texture "
                                              f"it targets (end it with '{target.name} = ...;')", out_id)
            blend = None
            if op["blend"] is not None:
                blend = Blend(**{**{"src": "one", "dst": "one", "op": "add"}, **op["blend"]})
            outputs.append(OutputSpec(texture=target, code=code, blend=blend,
                                      color_mask=tuple(bool(v) for v in op["color_mask"]),
                                      priority=int(op["priority"]), origin=out_id))

        depth = None
        if kind == "3d":
            depth_link = self.one_linked_from(pass_id, "depth", required=False)
            if depth_link is not None:
                depth = self.texture(depth_link.dst)
                if not depth.is_depth:
                    raise self.fail(PinTypeError, f"pin 'depth' of pass '{pass_id}' writes '{depth_link.dst}', a "
                                                  f"{depth.format} texture: expected a depth format", pass_id, "depth")

        state = self.render_state(kind, p)
        input_specs = tuple(InputSpec(texture=self.textures[tid], stage=self.sampler_stage(
            self.textures[tid].name, functions.values(), varyings.values(), outputs), origin=tid) for tid in inputs)
        after = tuple(k.src for k in self.linked(pass_id, "after"))
        attributes = tuple(p["attributes"]) if kind == "3d" else ()
        return Pass(
            name=pass_id, kind=kind, semantics=p["semantics"], state=state, camera=camera, scene=scene,
            lights=int(p["lights"]), materials=bool(p.get("materials", False)) if kind == "3d" else False,
            attributes=attributes, space=p["space"], inputs=input_specs, outputs=tuple(outputs), depth=depth,
            uniforms=tuple(uniforms.values()), varyings=tuple(varyings.values()),
            functions=tuple(functions.values()), mergeable=bool(p["mergeable"]), after=after, origin=pass_id)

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

    @staticmethod
    def sampler_stage(name: str, functions, varyings, outputs) -> str:
        """The stage(s) whose code names the sampler: vertex, fragment or both."""
        vert = frag = False
        for f in functions:
            if name in identifiers(f.code):
                vert = vert or f.stage in ("vertex", "both")
                frag = frag or f.stage in ("fragment", "both")
        for v in varyings:
            vert = vert or name in identifiers(v.vertex_code)
            frag = frag or bool(v.fragment_code) and name in identifiers(v.fragment_code)
        frag = frag or any(name in identifiers(o.code) for o in outputs)
        if vert and frag:
            return "both"
        return "vertex" if vert else "fragment"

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
        screen = None
        if self.schedule.screen is not None:
            screen = self.texture(self.schedule.screen).name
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
            size=(int(size[0]), int(size[1])), glsl=str(self.doc.settings.get("glsl", "330")),
            description=self.doc.description)


def _vec3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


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
