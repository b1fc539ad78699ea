"""The plan's per-pass entries: shaders, GL state, clears, textures, uniforms, built-ins, light and material blocks.

One entry of ``plan.json``'s ``passes`` list (docs/plan.md) per pass of the
effect: what the pass's generated shaders declare (read from their text),
the OpenGL state and clears the renderer sets for it, the textures it
samples and writes, its uniforms with their values, the built-in uniforms
with how each is computed, and the std140 layouts of the light and material
blocks as the renderer packs them.

This module never imports moderngl or any GUI, and loads no scenes: the
plan's scene names come from the ``scenes`` object :func:`pass_entry` is
given.
"""

from __future__ import annotations

import re

from codegen.glsl_types import VALUE_TYPES
from codegen.ir import ATTRIBUTES, Pass
from codegen.memory import pass_needs_private_depth, private_depth_spec
from codegen.names import ATTRIBUTE_TYPES, BUILTIN_UNIFORMS, MATERIAL_SAMPLERS
from nodegraph.plan.values import GL_FORMATS, plain, size_value, texture_entry, uniform_data, vec

#: The std140 layout of one ``Light`` of ``LightBlock`` (as renderer.lights packs it): (member, type, offset).
LIGHT_LAYOUT = (
    ("position", "vec3", 0), ("type", "int", 12), ("direction", "vec3", 16), ("enabled", "int", 28),
    ("intensity", "vec3", 32), ("spot_cutoff", "float", 44), ("spot_exponent", "float", 48),
    ("constant_attenuation", "float", 52), ("linear_attenuation", "float", 56),
    ("quadratic_attenuation", "float", 60),
)

#: The std140 layout of ``MaterialBlock`` (as renderer.materials packs it): (member, type, offset).
MATERIAL_LAYOUT = (
    ("ambient", "vec3", 0), ("alpha", "float", 12), ("diffuse", "vec3", 16), ("shininess", "float", 28),
    ("specular", "vec3", 32), ("shininess_strength", "float", 44), ("emissive", "vec3", 48),
    ("flags", "uint", 60),
)

# declarations in generated GLSL: a loose uniform, a uniform block, one member of a block
_UNIFORM_LINE = re.compile(r"^(?:layout\([^)]*\)\s*)?uniform\s+(\w+)\s+(\w+)\s*(?:\[[^\]]*\])?\s*;", re.MULTILINE)
_BLOCK = re.compile(r"^(?:layout\([^)]*\)\s*)?uniform\s+(\w+)\s*\{([^}]*)\}", re.MULTILINE)
_MEMBER = re.compile(r"(\w+)\s+(\w+)\s*(?:\[[^\]]*\])?\s*;")
_COMMENT = re.compile(r"//[^\n]*")
_BUILTIN_TYPES = {**BUILTIN_UNIFORMS, "light_count": "int"}


def _declared(source_text: str) -> tuple[dict[str, str], set[str]]:
    """The uniforms a generated shader declares (name -> type), loose or as block members, and its blocks."""
    text = _COMMENT.sub("", source_text)
    names = {name: type_name for type_name, name in _UNIFORM_LINE.findall(text)}
    blocks = set()
    for block, body in _BLOCK.findall(text):
        blocks.add(block)
        if block not in ("LightBlock", "MaterialBlock"):   # their members are the lights and material, not uniforms
            names.update({name: type_name for type_name, name in _MEMBER.findall(body)})
    return names, blocks


_CULL_FACE = {"none": None, "both": "front_and_back"}   # cull mode -> the gl_state's cull_face


def _builtin_entries(p: Pass, stages: dict[str, dict[str, str]], pixels: tuple[int, int], light_count: int) -> list:
    """The built-in uniforms a pass's shaders declare, each with how it is computed."""
    cam = f"cameras.{p.camera.id}" if p.camera is not None else None
    three_d = p.kind == "3d"
    view_space = p.space == "view"
    w, h = pixels
    model = "M = scenes[scene].meshes[i].matrix" if three_d else "identity"
    none = "not set (stays 0): the pass has no camera"
    formulas = {
        "model_matrix": ("mesh" if three_d else "pass", model, None),
        "view_matrix": ("frame", f"V = {cam}.view = lookAt(eye, target, up)" if cam else none, None),
        "projection_matrix": ("frame", f"P = {cam}.projection_matrix" if cam else none, None),
        "mv_matrix": ("mesh" if three_d else "frame", ("V * M" if three_d else "V") if cam else none, None),
        "mvp_matrix": ("mesh" if three_d else "frame", ("P * V * M" if three_d else "P * V") if cam else none,
                       None),
        "normal_matrix": ("mesh" if three_d else "pass", (f"transpose(inverse(mat3({'V * M' if view_space else 'M'}))), identity "
                                   f"when that is singular") if three_d else "not set (stays 0) in a 2D pass",
                          None),
        "camera_position": ("frame", ("vec3(0): the eye in view space" if view_space else f"{cam}.eye")
                            if cam else none, None),
        "time": ("frame", "seconds: T + k / 60 at frame k (T is render's --time, 0 by default)", None),
        "frame": ("frame", "k, the frame number from 0", None),
        "resolution": ("pass", "vec2(w, h): the pass's viewport in pixels", [float(w), float(h)]),
        "tex_offset_hor": ("pass", "vec2(1 / w, 0), w the pass's viewport width", [1.0 / w, 0.0]),
        "tex_offset_vert": ("pass", "vec2(0, 1 / h), h the pass's viewport height", [0.0, 1.0 / h]),
        "light_count": ("pass", "min(len(light_block.lights), light_block.capacity)", light_count),
    }
    out = []
    for name, (per, formula, value) in formulas.items():
        where = [stage for stage in ("vertex", "fragment") if name in stages[stage]]
        if where:
            out.append({"name": name, "type": _BUILTIN_TYPES[name], "stages": where, "per": per,
                        "formula": formula, "value": value})
    return out


def _gl_state(p: Pass, pixels: tuple[int, int], has_depth: bool) -> dict:
    """The OpenGL state the renderer sets for a pass (renderer.state and the pass's framebuffer)."""
    s = p.state
    testing = s.depth_test or s.depth_write
    stencil = None
    if s.stencil is not None:
        st = s.stencil
        front = [st.fail, st.depth_fail, st.depth_pass]
        stencil = {"func": st.func, "ref": st.ref, "mask": st.mask, "front": front,
                   "back": list(st.back) if st.back is not None else front, "write_mask": st.write_mask}
    cull = _CULL_FACE.get(s.cull, s.cull)
    return {
        "viewport": [0, 0, pixels[0], pixels[1]],
        "scissor": list(s.scissor) if s.scissor is not None else None,
        "cull_face": cull,
        "front_face": "ccw",
        # OpenGL writes no depth while the test is off, so a pass that writes without testing tests with "always"
        "depth_test": testing,
        "depth_func": (s.depth_func if s.depth_test else "always") if testing else None,
        "depth_mask": bool(s.depth_write and has_depth),
        "stencil": stencil,
        "multisample": s.samples > 0,
        "blend": [plain(o.blend) for o in p.outputs],
        "color_mask": [list(o.color_mask) for o in p.outputs],
    }


def _private_depth(p: Pass, index: int) -> dict | None:
    """The depth buffer the renderer adds to a 3D pass that tests or writes depth with no depth target."""
    if not pass_needs_private_depth(p):
        return None
    spec = private_depth_spec(p, index)
    return {"format": spec.format, "gl_format": GL_FORMATS[spec.format], "samples": spec.samples}


def _clears(p: Pass, private: bool) -> dict:
    """What the renderer clears before a pass draws (renderer.pass_runtime)."""
    clear = p.state.clear
    colors = []
    if clear.color is not None:
        colors = [[i, vec(clear.color)] for i, o in enumerate(p.outputs) if o.blend is None]
    if private:
        depth = 1.0 if clear.depth is None else clear.depth
    elif p.depth is not None and clear.depth is not None and p.state.depth_write:
        depth = clear.depth
    else:
        depth = None
    has_stencil = (p.depth is not None and p.depth.has_stencil) or (private and p.state.stencil is not None)
    return {"color": colors, "depth": depth, "stencil": clear.stencil if has_stencil else None}


def pass_entry(index: int, p: Pass, source, ctx: dict) -> dict:
    """A pass's entry in the plan's ``passes`` list.

    Parameters
    ----------
    index : int
        The pass's place in the effect's order.
    p : codegen.ir.Pass
        The pass.
    source : PassSource or None
        Its generated shaders (``vertex.text``, ``fragment.text``, ``bindings``);
        None for a pass with no shaders.
    ctx : dict
        What the plan's passes share: ``size`` (the plan's viewport), ``directory``
        (paths are written relative to it), ``images`` (image file -> size, filled
        as images are read), ``scenes`` (a :class:`nodegraph.plan.scenes.Scenes`),
        ``effect`` and ``camera_ids`` (the cameras the plan resolves).

    Returns
    -------
    dict
        The entry, as docs/plan.md describes it.

    Raises
    ------
    RenderError
        An image file that is missing or cannot be read.
    """
    viewport = ctx["size"]
    directory = ctx["directory"]
    images = ctx["images"]
    pixels = p.viewport.resolve(viewport)
    stages = {"vertex": ({}, set()), "fragment": ({}, set())}
    if source is not None:
        stages = {"vertex": _declared(source.vertex.text), "fragment": _declared(source.fragment.text)}
    loose = {stage: stages[stage][0] for stage in stages}
    blocks = stages["vertex"][1] | stages["fragment"][1]
    private = _private_depth(p, index)
    bindings = source.bindings.as_dict() if source is not None else None
    blocks_bound = bindings["blocks"] if bindings is not None else {}
    inputs = []
    for i in p.inputs:
        entry = {**texture_entry(i.texture, viewport, directory, images), "stage": i.stage, "uniform": i.texture.name,
                 "stages": [s for s in ("vertex", "fragment") if i.texture.name in loose[s]]}
        inputs.append(entry)
    outputs = [{**texture_entry(o.texture, viewport, directory, images), "location": n, "attachment": n,
                "variable": o.texture.name, "blend": plain(o.blend), "color_mask": list(o.color_mask),
                "origin": o.origin}
               for n, o in enumerate(p.outputs)]
    uniforms = []
    for u in p.uniforms:
        src = u.source
        kind = None
        if src is not None:
            kind = "camera" if src.node in ctx["camera_ids"] else "light" if src.node in ctx["effect"].lights else None
        value_type = VALUE_TYPES.get(u.type)
        uniforms.append({"name": u.name, "type": u.type, "scalar": value_type.scalar if value_type else None,
                         "array": u.array, "stage": u.stage,
                         "value": plain(u.value),
                         "source": {"node": src.node, "pin": src.pin} if src else None,
                         "source_kind": kind,
                         "data": uniform_data(u.type, u.array, u.value) if src is None else None,
                         "origin": u.origin})
    light_block = None
    light_count = 0
    if p.lights > 0:
        ids = list(p.scene.lights) if p.scene is not None else list(ctx["effect"].lights)
        light_count = min(len(ids), p.lights)
        light_block = {"block": "LightBlock", "binding": blocks_bound.get("LightBlock"), "capacity": p.lights,
                       "lights": ids[:p.lights], "count": light_count, "space": p.space,
                       "declared": "LightBlock" in blocks}
    material_block = None
    if p.materials:
        declared = [s for s in MATERIAL_SAMPLERS if s in loose["vertex"] or s in loose["fragment"]]
        material_block = {"block": "MaterialBlock", "binding": blocks_bound.get("MaterialBlock"),
                          "declared": "MaterialBlock" in blocks,
                          "samplers": [{"uniform": s, "kind": s[len("material_"):-len("_map")]} for s in declared]}
    vertex_inputs = []
    if p.kind == "3d":
        vertex_inputs = [{"name": a, "type": ATTRIBUTE_TYPES[a]} for a in ATTRIBUTES
                         if a == "position" or a in p.attributes]
    has_depth = p.depth is not None or private is not None
    resolve = [o.texture.name for o in p.outputs if o.texture.samples]
    if p.depth is not None and p.depth.samples:
        resolve.append(p.depth.name)
    return {
        "index": index,
        "name": p.name,
        "origin": p.origin,
        "kind": p.kind,
        "semantics": p.semantics,
        "vertex": f"{p.name}.vert" if source is not None else None,
        "fragment": f"{p.name}.frag" if source is not None else None,
        "state": plain(p.state),
        "gl_state": _gl_state(p, pixels, has_depth),
        "clears": _clears(p, private is not None),
        "draw": "scene" if p.kind == "3d" else "triangle",
        "camera": p.camera.id if p.camera is not None else None,
        "scene": ctx["scenes"].name(p.scene) if p.kind == "3d" and p.scene is not None else None,
        "lights": p.lights,
        "light_block": light_block,
        "materials": p.materials,
        "material_block": material_block,
        "attributes": list(p.attributes),
        "vertex_inputs": vertex_inputs,
        "space": p.space,
        "viewport": size_value(p.viewport),
        "viewport_scale": p.viewport.scale if p.viewport.relative else None,
        "viewport_pixels": list(pixels),
        "inputs": inputs,
        "outputs": outputs,
        "depth": texture_entry(p.depth, viewport, directory, images) if p.depth is not None else None,
        "private_depth": private,
        "uniforms": uniforms,
        "builtins": _builtin_entries(p, {s: loose[s] for s in loose}, pixels, light_count),
        "varyings": [{"name": v.name, "type": v.type, "flat": v.flat, "origin": v.origin} for v in p.varyings],
        "functions": [{"name": f.name, "stage": f.stage, "priority": f.priority, "origin": f.origin}
                      for f in p.functions],
        "bindings": bindings,
        "after_draw": {"resolve": resolve,
                       "mipmaps": [o.texture.name for o in p.outputs if o.texture.mipmaps]},
        "after": list(p.after),
        **_model_entries(p),
    }


def _model_entries(p: Pass) -> dict:
    """What a 3D pass does per model: which models it draws, their uniform values and their culling.

    ``models`` lists the indices of the scene's models drawn (null: all);
    ``model_uniforms`` gives, per uniform some model sets, the data written
    before each model's meshes (the pass's own value for the models that
    give none); ``model_cull`` the ``cull_face`` set before each model's
    meshes when some model has a ``cull`` of its own (null: culling off).
    """
    models = p.scene.models if p.kind == "3d" and p.scene is not None else ()
    per_model = []
    for u in p.uniforms:
        if u.source is not None or not any(name == u.name for m in models for name, _ in m.uniforms):
            continue
        data = [uniform_data(u.type, u.array, dict(m.uniforms).get(u.name, u.value)) for m in models]
        per_model.append({"name": u.name, "data": data})
    cull = None
    if any(m.cull is not None for m in models):
        cull = [_CULL_FACE.get(m.cull or p.state.cull, m.cull or p.state.cull) for m in models]
    return {"models": list(p.models) if p.models is not None else None, "model_uniforms": per_model,
            "model_cull": cull}
