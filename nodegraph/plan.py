"""The plan of a compiled effect: ``plan.json`` and the geometry files beside it (format 2, docs/plan.md).

A plan says everything an engine needs to run the generated shaders without
passgraph: per pass, in order, its shader files, the OpenGL state to set,
the textures it samples (with their sampler state) and writes (formats and
sizes resolved at the plan's viewport), its uniforms with their values, the
built-in uniforms its shaders declare and how each is computed, its light
and material blocks; the cameras, lights and scenes resolved (camera
parameters and matrices, light values, each scene's models and transforms);
the std140 layouts of the blocks. Each scene a pass draws is also written,
exactly as the renderer uploads it, to a binary file the plan names
(``scene_ID.bin``: vertex arrays, indices, material textures), so even the
built-in models need nothing from passgraph. Paths in the plan are relative
to the plan's folder.

:func:`build_plan` computes it (loading the scenes, without OpenGL); the
command line's ``compile -o`` and ``combine -o`` write it. The values come
from the renderer's own pure-numpy code (:mod:`renderer.camera`,
:mod:`renderer.frame_cameras`, :mod:`renderer.lights`,
:mod:`renderer.scene_export`), so a plan and ``passgraph render`` agree.

This module never imports moderngl or any GUI: ``compile`` needs no OpenGL.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codegen.errors import RenderError
from codegen.glsl_types import VALUE_TYPES
from codegen.ir import ATTRIBUTES, CameraSpec, Effect, LightSpec, ModelSpec, Pass, SceneSpec, Size, TextureSpec
from codegen.memory import pass_needs_private_depth, private_depth_spec
from codegen.names import ATTRIBUTE_TYPES, BUILTIN_UNIFORMS, MATERIAL_SAMPLERS, MATERIAL_TEXTURES
from codegen.targets import DEFAULT_TARGET
from nodegraph.fileformat import format_json
from renderer.camera import Camera, light_camera
from renderer.frame_cameras import FrameCameras, all_cameras
from renderer.lights import LIGHT_SIZE, LIGHT_TYPES
from renderer.materials import MATERIAL_SIZE
from renderer.mesh import model_matrix
from renderer.scene_export import scene_arrays

#: The version of the plan's layout, the value of its ``"format"`` key (a plan without one is format 1).
PLAN_FORMAT = 2

#: GL internal format of each texture format of the IR.
GL_FORMATS = {
    "r8": "GL_R8", "rg8": "GL_RG8", "rgb8": "GL_RGB8", "rgba8": "GL_RGBA8",
    "r16f": "GL_R16F", "rg16f": "GL_RG16F", "rgb16f": "GL_RGB16F", "rgba16f": "GL_RGBA16F",
    "r32f": "GL_R32F", "rg32f": "GL_RG32F", "rgb32f": "GL_RGB32F", "rgba32f": "GL_RGBA32F",
    "depth16": "GL_DEPTH_COMPONENT16", "depth24": "GL_DEPTH_COMPONENT24",
    "depth32f": "GL_DEPTH_COMPONENT32F", "depth24_stencil8": "GL_DEPTH24_STENCIL8",
}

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
_WRAPS = {"clamp": "clamp_to_edge", "repeat": "repeat", "mirror": "mirrored_repeat"}
_BUILTIN_TYPES = {**BUILTIN_UNIFORMS, "light_count": "int"}


@dataclass
class Plan:
    """A compiled effect's plan: the content of ``plan.json`` and the files it names.

    ``files`` maps a file name (beside ``plan.json``) to its bytes: one
    ``scene_ID.bin`` per scene a pass draws.
    """

    data: dict
    files: dict[str, bytes] = field(default_factory=dict)


# ---------------------------------------------------------------------------
# small conversions

def _size(size: Size) -> object:
    """The format-1 size value: ``[w, h]``, ``"viewport"`` or ``{"scale": s}``."""
    if size.width is not None:
        return [size.width, size.height]
    if size.scale == 1.0:
        return "viewport"
    return {"scale": size.scale}


def _plain(value):
    """Dataclasses, tuples and IR sizes as JSON data."""
    if isinstance(value, Size):
        return _size(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _rows(m) -> list:
    """A matrix as a list of rows of floats (the mathematical layout, not GL's column-major upload)."""
    return [[float(x) for x in row] for row in np.asarray(m, dtype=np.float64)]


def _vec(v) -> list[float]:
    """A vector as a list of plain floats."""
    return [float(x) for x in v]


def _relative(path: str, directory: Path) -> str:
    """``path`` relative to ``directory``, with forward slashes (absolute when no relative path exists)."""
    try:
        return Path(os.path.relpath(path, directory)).as_posix()
    except ValueError:       # another drive on Windows
        return Path(path).as_posix()


def sampling(filter: str, mipmaps: bool, wrap: str, depth: bool = False) -> dict:
    """The GL sampler state the renderer gives a texture (``renderer.materials.set_sampling``).

    Examples
    --------
    >>> sampling("linear", True, "repeat")["min_filter"]
    'linear_mipmap_linear'
    """
    one = "nearest" if filter == "nearest" else "linear"
    if mipmaps:
        minify = "nearest_mipmap_nearest" if one == "nearest" else "linear_mipmap_linear"
    else:
        minify = one
    wrap_gl = _WRAPS.get(wrap, "clamp_to_edge")
    return {"min_filter": minify, "mag_filter": one, "wrap_s": wrap_gl, "wrap_t": wrap_gl,
            "mipmaps": bool(mipmaps), "compare_mode": "none" if depth else None}


def uniform_data(type_name: str, array: int, value) -> list | None:
    """Every scalar of a static uniform value, in upload order (matrices column by column).

    As the renderer does: no value is zeros; one number fills a vector or
    is the diagonal of a square matrix. None when the value does not fit
    the type (the renderer refuses such a uniform) or the type is not a
    value type.

    Examples
    --------
    >>> uniform_data("vec3", 0, (0.5,))
    [0.5, 0.5, 0.5]
    >>> uniform_data("mat2", 0, (2.0,))
    [2.0, 0.0, 0.0, 2.0]
    """
    kind = VALUE_TYPES.get(type_name)
    if kind is None:
        return None
    count = kind.components * max(1, array)
    cast = float if kind.scalar == "float" else int
    if value is None:
        return [cast(0)] * count
    values = np.asarray(value, dtype=np.float64).ravel()
    if values.size == 1 and count > 1 and not array:
        if kind.components in (2, 3, 4) and not type_name.startswith("mat"):
            values = np.repeat(values, count)
        else:
            side = int(round(kind.components ** 0.5))
            values = (np.identity(side) * values[0]).T.ravel()
    if values.size != count:
        return None
    return [cast(x) for x in values]


# ---------------------------------------------------------------------------
# textures

def _texture(tex: TextureSpec, viewport: tuple[int, int], directory: Path, image_sizes: dict) -> dict:
    """A texture's entry: format 1's keys, then sampling, the GL format and the size in pixels."""
    entry = {"name": tex.name, "kind": tex.kind, "format": tex.format, "size": _size(tex.size),
             "samples": tex.samples, "semantic": tex.semantic, "image": None, "origin": tex.origin,
             "filter": tex.filter, "wrap": tex.wrap, "mipmaps": tex.mipmaps, "srgb": tex.srgb, "keep": tex.keep,
             "gl_format": GL_FORMATS.get(tex.format), "scale": tex.size.scale if tex.size.relative else None,
             "pixels": list(tex.size.resolve(viewport)),
             "sampling": sampling(tex.filter, tex.mipmaps, tex.wrap, tex.is_depth)}
    if tex.image is not None:
        # An image is uploaded as 8-bit RGBA at the file's own size, whatever the node said.
        width, height = _image_size(tex, image_sizes)
        entry.update(image=_relative(tex.image, directory), format="rgba8", size=[width, height], scale=None,
                     pixels=[width, height], samples=0, gl_format="GL_SRGB8_ALPHA8" if tex.srgb else "GL_RGBA8")
    return entry


def _image_size(tex: TextureSpec, known: dict) -> tuple[int, int]:
    if tex.image not in known:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(tex.image) as img:
                known[tex.image] = img.size
        except FileNotFoundError:
            raise RenderError(f"image node '{tex.origin or tex.name}': image file '{tex.image}' does not exist",
                              node=tex.origin or tex.name) from None
        except (UnidentifiedImageError, OSError) as exc:
            raise RenderError(f"image node '{tex.origin or tex.name}': image file '{tex.image}' cannot be read: "
                              f"{exc}", node=tex.origin or tex.name) from None
    return known[tex.image]


# ---------------------------------------------------------------------------
# scenes

def _scene_key(spec: SceneSpec) -> tuple:
    """What tells scenes apart, as the renderer's scene cache has it: their models (none: the default scene)."""
    return spec.models or (ModelSpec("builtin:default"),)


class _Scenes:
    """The scenes of an effect, each loaded once (as arrays) and named uniquely in the plan."""

    def __init__(self):
        self.loaded: dict[tuple, object] = {}     # scene key -> SceneArrays
        self.names: dict[tuple, str] = {}         # scene key -> name in the plan
        self.specs: dict[str, SceneSpec] = {}     # name -> the first spec of that name

    def arrays(self, spec: SceneSpec):
        """The scene's arrays (:func:`renderer.scene_export.scene_arrays`), loaded on first use."""
        key = _scene_key(spec)
        if key not in self.loaded:
            try:
                self.loaded[key] = scene_arrays(spec)
            except RenderError as exc:
                raise RenderError(f"scene node '{spec.id}': {exc.message}", node=spec.id) from None
        return self.loaded[key]

    def name(self, spec: SceneSpec) -> str:
        """The scene's name in the plan: its id, with a number added when two different scenes share one."""
        key = _scene_key(spec)
        if key not in self.names:
            name, n = spec.id, 2
            while name in self.specs:
                name, n = f"{spec.id}_{n}", n + 1
            self.names[key] = name
            self.specs[name] = spec
        return self.names[key]

    def bounds(self, spec: SceneSpec) -> tuple[np.ndarray, np.ndarray]:
        return self.arrays(spec).bounds


def _scene_entry(name: str, spec: SceneSpec, arrays, directory: Path) -> tuple[dict, bytes]:
    """A scene's entry in the plan and the bytes of its geometry file."""
    blob = bytearray()

    def put(array: np.ndarray, dtype: str) -> dict:
        data = np.ascontiguousarray(array, dtype=dtype)
        view = {"offset": len(blob), "length": data.nbytes, "type": dtype, "shape": list(data.shape)}
        blob.extend(data.tobytes())
        return view

    materials = []
    for m in arrays.materials:
        mat = m.material
        textures = {}
        for kind in MATERIAL_TEXTURES:
            if kind in m.textures:
                # bottom row first: what glTexImage2D takes for texture coordinate (0, 0) at the bottom left
                textures[kind] = {**put(m.textures[kind][::-1], "uint8"), "format": "rgba8",
                                  "sampling": sampling("linear", True, "repeat")}
        materials.append({
            "name": mat.name, "ambient": _vec(mat.ambient), "diffuse": _vec(mat.diffuse),
            "specular": _vec(mat.specular), "emissive": _vec(mat.emissive), "alpha": float(mat.alpha),
            "shininess": float(mat.shininess), "shininess_strength": float(mat.shininess_strength),
            "flags": int(mat.flags), "textures": textures})
    meshes = []
    for mesh in arrays.meshes:
        count = len(mesh.arrays["position"])
        meshes.append({
            "name": mesh.name, "material": mesh.material, "matrix": _rows(mesh.matrix),
            "vertices": count, "triangles": len(mesh.indices),
            "attributes": {name: put(a, "float32") for name, a in mesh.arrays.items()},
            "indices": put(mesh.indices, "uint32")})
    models = []
    for model in spec.models or ():
        source = model.source if model.source.startswith("builtin:") else _relative(model.source, directory)
        models.append({"source": source, "translate": _vec(model.translate), "rotate_deg": _vec(model.rotate_deg),
                       "scale": _vec(model.scale),
                       "matrix": _rows(model_matrix(model.translate, model.rotate_deg, model.scale))})
    lo, hi = arrays.bounds
    entry = {"id": spec.id, "models": models, "lights": list(spec.lights), "geometry": f"scene_{name}.bin",
             "bounds": [_vec(lo), _vec(hi)], "materials": materials, "meshes": meshes}
    return entry, bytes(blob)


# ---------------------------------------------------------------------------
# cameras and lights

def _light_entry(light: LightSpec) -> dict:
    d = np.asarray(light.direction, dtype=np.float64)
    norm = float(np.linalg.norm(d))
    direction = d / norm if norm > 0.0 else np.array([0.0, -1.0, 0.0])
    cutoff = math.cos(math.radians(min(max(light.cutoff_deg, 0.0), 180.0)))
    return {"id": light.id, "kind": light.kind, "type": LIGHT_TYPES[light.kind], "position": _vec(light.position),
            "direction": _vec(direction), "intensity": _vec(light.intensity),
            "attenuation": _vec(light.attenuation), "cutoff_deg": float(light.cutoff_deg),
            "spot_cutoff": cutoff, "exponent": float(light.exponent), "enabled": bool(light.enabled)}


def _look_at_up(eye, target, up) -> np.ndarray:
    """The up vector lookAt really uses (renderer.camera.look_at replaces one parallel to the view)."""
    f = np.asarray(target, np.float64) - np.asarray(eye, np.float64)
    f = f / np.linalg.norm(f)
    up = np.asarray(up, np.float64)
    if abs(float(np.dot(f, up / np.linalg.norm(up)))) > 0.999:
        return np.array([0.0, 0.0, -1.0]) if abs(f[1]) > 0.5 else np.array([0.0, 1.0, 0.0])
    return up


def _cameras(effect: Effect, used: list[str], scenes: _Scenes, size: tuple[int, int]) -> dict:
    """Every camera a pass or a uniform uses, resolved as the renderer resolves it for its first frame."""
    cams = all_cameras(effect)
    viewer_spec = next((c for c in cams.values() if c.mode == "viewer"), CameraSpec(id="viewer"))
    viewer = Camera.from_spec(viewer_spec)
    frames = FrameCameras(effect, cams, viewer, scenes.bounds)
    aspect = size[0] / size[1]
    out = {}
    for cid in used:
        spec = cams[cid]
        if spec.mode == "viewer":
            cam = viewer
        elif spec.mode == "light":
            light = effect.lights.get(spec.light or "")
            if light is None:
                raise RenderError(f"light camera '{spec.id}' has no light; link a light node to its light pin",
                                  node=spec.id)
            cam = light_camera(light, spec, frames.light_bounds(light) if light.kind == "directional" else None)
        else:
            cam = Camera.from_spec(spec)
        view = cam.view()
        proj = cam.projection_matrix(aspect)
        out[cid] = {
            "id": cid, "mode": spec.mode, "light": spec.light,
            "follows": viewer_spec.id if spec.mode == "viewer" else None,
            "projection": cam.projection, "eye": _vec(cam.eye), "target": _vec(cam.target),
            "up": _vec(_look_at_up(cam.eye, cam.target, cam.up)),
            "fov_deg": float(cam.fov_deg) if cam.projection == "perspective" else None,
            "ortho_half_height": float(cam.ortho_size) if cam.projection == "orthographic" else None,
            "aspect": float(cam.aspect) if cam.aspect is not None else "viewport",
            "near": float(cam.near), "far": float(cam.far),
            "view": _rows(view), "projection_matrix": _rows(proj), "view_projection": _rows(proj @ view),
        }
    return out


# ---------------------------------------------------------------------------
# passes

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
    cull = {"none": None, "both": "front_and_back"}.get(s.cull, s.cull)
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
        "blend": [_plain(o.blend) for o in p.outputs],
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
        colors = [[i, _vec(clear.color)] for i, o in enumerate(p.outputs) if o.blend is None]
    if private:
        depth = 1.0 if clear.depth is None else clear.depth
    elif p.depth is not None and clear.depth is not None and p.state.depth_write:
        depth = clear.depth
    else:
        depth = None
    has_stencil = (p.depth is not None and p.depth.has_stencil) or (private and p.state.stencil is not None)
    return {"color": colors, "depth": depth, "stencil": clear.stencil if has_stencil else None}


def _pass_entry(index: int, p: Pass, source, ctx: dict) -> dict:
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
        entry = {**_texture(i.texture, viewport, directory, images), "stage": i.stage, "uniform": i.texture.name,
                 "stages": [s for s in ("vertex", "fragment") if i.texture.name in loose[s]]}
        inputs.append(entry)
    outputs = [{**_texture(o.texture, viewport, directory, images), "location": n, "attachment": n,
                "variable": o.texture.name, "blend": _plain(o.blend), "color_mask": list(o.color_mask),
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
                         "value": _plain(u.value),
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
        "state": _plain(p.state),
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
        "viewport": _size(p.viewport),
        "viewport_scale": p.viewport.scale if p.viewport.relative else None,
        "viewport_pixels": list(pixels),
        "inputs": inputs,
        "outputs": outputs,
        "depth": _texture(p.depth, viewport, directory, images) if p.depth is not None else None,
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
    }


# ---------------------------------------------------------------------------
# the plan

def _used_cameras(effect: Effect) -> list[str]:
    """Ids of the cameras passes draw through or uniforms take values from, in order of first use."""
    cams = all_cameras(effect)
    used: list[str] = []
    for p in effect.passes:
        if p.camera is not None and p.camera.id not in used:
            used.append(p.camera.id)
        for u in p.uniforms:
            if u.source is not None and u.source.node in cams and u.source.node not in used:
                used.append(u.source.node)
    return used


def build_plan(effect: Effect, sources, culled=(), lifetimes=None, target: str = DEFAULT_TARGET,
               directory=None, combined_from=None, merge_log=None) -> Plan:
    """The plan of a compiled effect: ``plan.json`` (format 2) and the scene files it names.

    Parameters
    ----------
    effect : codegen.ir.Effect
        The compiled effect; its ``size`` is the plan's viewport size.
    sources : list
        One ``PassSource`` per pass (``name``, ``vertex.text``, ``fragment.text``).
    culled : sequence of str
        Passes dropped because nothing shown depends on them (default ``effect.culled``).
    lifetimes : dict, optional
        Texture -> (first writer, last reader) pass indices; defaults to ``effect.lifetimes``.
    target : str
        The GLSL target the shaders were generated for.
    directory : path, optional
        The folder ``plan.json`` goes into: image and model paths are written
        relative to it (default: the current folder).
    combined_from : list of str, optional
        The graph files a combined effect came from (``combine -o``).
    merge_log : list of MergeLogEntry, optional
        What combining decided (``combine -o``).

    Returns
    -------
    Plan
        ``data`` as docs/plan.md describes it; ``files`` the ``scene_ID.bin``
        geometry of every scene a pass draws.

    Raises
    ------
    RenderError
        A model or image file that is missing or cannot be read, an unknown
        built-in model, or a light camera without its light: what would stop
        ``passgraph render`` too.
    """
    directory = Path(directory if directory is not None else Path.cwd()).resolve()
    size = (int(effect.size[0]), int(effect.size[1]))
    files = {s.name: s for s in sources}
    scenes = _Scenes()
    drawn = []
    for p in effect.passes:
        if p.kind == "3d" and p.scene is not None:
            name = scenes.name(p.scene)
            if name not in drawn:
                drawn.append(name)
    used_cameras = _used_cameras(effect)
    ctx = {"size": size, "directory": directory, "images": {}, "scenes": scenes, "effect": effect,
           "camera_ids": set(used_cameras)}
    passes = [_pass_entry(i, p, files.get(p.name), ctx) for i, p in enumerate(effect.passes)]
    scene_entries, blobs = {}, {}
    for name in drawn:
        spec = scenes.specs[name]
        entry, blob = _scene_entry(name, spec, scenes.arrays(spec), directory)
        scene_entries[name] = entry
        blobs[entry["geometry"]] = blob
    lifetimes = effect.lifetimes if lifetimes is None else lifetimes
    data = {
        "format": PLAN_FORMAT,
        "graph": effect.name,
        "glsl": target,
        "size": list(size),
        "screen": effect.screen,
        "order": [p.name for p in effect.passes],
        "passes": passes,
        "culled": list(culled or effect.culled),
        "lifetimes": {k: list(v) for k, v in sorted(lifetimes.items())},
        "textures": {name: _texture(t, size, directory, ctx["images"]) for name, t in sorted(effect.textures.items())},
        "cameras": _cameras(effect, used_cameras, scenes, size),
        "lights": {lid: _light_entry(light) for lid, light in effect.lights.items()},
        "scenes": scene_entries,
        "blocks": {
            "LightBlock": {"layout": "std140", "stride": LIGHT_SIZE,
                           "members": [{"name": n, "type": t, "offset": o} for n, t, o in LIGHT_LAYOUT]},
            "MaterialBlock": {"layout": "std140", "size": MATERIAL_SIZE,
                              "members": [{"name": n, "type": t, "offset": o} for n, t, o in MATERIAL_LAYOUT]},
        },
    }
    if combined_from is not None:
        data["combined_from"] = [str(p) for p in combined_from]
    if merge_log is not None:
        data["merge_log"] = [dataclasses.asdict(entry) for entry in merge_log]
    return Plan(data, blobs)


def write_plan(directory, plan: Plan) -> list[Path]:
    """Write ``plan.json`` and the files it names into ``directory``; return the paths written.

    Raises
    ------
    OSError
        A file cannot be written.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, blob in plan.files.items():
        path = directory / name
        path.write_bytes(blob)
        written.append(path)
    path = directory / "plan.json"
    path.write_text(format_json(plan.data), encoding="utf-8")
    written.append(path)
    return written
