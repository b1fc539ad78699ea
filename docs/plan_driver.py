"""Render a compiled passgraph effect from its plan.json and shader files alone: an example for engine authors.

    passgraph compile examples/shadow_mapping.json -o out/shadow
    python docs/plan_driver.py out/shadow -o shadow.png [--size 640x480] [--time 0] [--frames 1]

This script imports nothing of passgraph: it reads ``plan.json`` (format 2,
docs/plan.md), the ``PASS.vert``/``PASS.frag`` files and the ``scene_ID.bin``
geometry beside it, and drives OpenGL with moderngl and numpy (Pillow for
image files and the PNG). moderngl has no call for a few pieces of state
(stencil, blending per colour attachment, depth formats other than 24-bit,
mirrored wrapping, per-attachment clears); those few GL functions are called
through ctypes, as an engine would call them directly. It draws what
``passgraph render`` draws, pixel for pixel on the same OpenGL.

Read it top to bottom: textures, then scenes, then per pass the program,
framebuffer, GL state, clears, uniforms, blocks and draw calls.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import struct
from ctypes import c_double, c_float, c_int, c_uint, c_void_p
from pathlib import Path

import moderngl
import numpy as np

# ---------------------------------------------------------------------------
# the GL calls moderngl does not offer

GL_ENUMS = {
    "blend": 0x0BE2, "cull_face": 0x0B44, "depth_test": 0x0B71, "stencil_test": 0x0B90,
    "scissor_test": 0x0C11, "multisample": 0x809D,
    "front": 0x0404, "back": 0x0405, "front_and_back": 0x0408, "ccw": 0x0901, "cw": 0x0900,
    "never": 0x0200, "less": 0x0201, "equal": 0x0202, "lequal": 0x0203, "less_equal": 0x0203,
    "greater": 0x0204, "notequal": 0x0205, "not_equal": 0x0205, "gequal": 0x0206, "greater_equal": 0x0206,
    "always": 0x0207,
    "keep": 0x1E00, "zero": 0, "replace": 0x1E01, "incr": 0x1E02, "decr": 0x1E03, "invert": 0x150A,
    "incr_wrap": 0x8507, "decr_wrap": 0x8508,
}
BLEND_FACTORS = {
    "zero": 0, "one": 1, "src_color": 0x0300, "one_minus_src_color": 0x0301, "src_alpha": 0x0302,
    "one_minus_src_alpha": 0x0303, "dst_alpha": 0x0304, "one_minus_dst_alpha": 0x0305, "dst_color": 0x0306,
    "one_minus_dst_color": 0x0307, "src_alpha_saturate": 0x0308, "constant_color": 0x8001,
    "one_minus_constant_color": 0x8002, "constant_alpha": 0x8003, "one_minus_constant_alpha": 0x8004,
}
BLEND_OPS = {"add": 0x8006, "subtract": 0x800A, "reverse_subtract": 0x800B, "min": 0x8007, "max": 0x8008}
# depth format -> (internal format, pixel format, pixel type) for glTexImage2D
DEPTH_FORMATS = {
    "depth16": (0x81A5, 0x1902, 0x1406), "depth24": (0x81A6, 0x1902, 0x1406),
    "depth32f": (0x8CAC, 0x1902, 0x1406), "depth24_stencil8": (0x88F0, 0x84F9, 0x84FA),
}
WRAPS = {"clamp_to_edge": 0x812F, "repeat": 0x2901, "mirrored_repeat": 0x8370, "clamp_to_border": 0x812D}
MIN_FILTERS = {"nearest": moderngl.NEAREST, "linear": moderngl.LINEAR,
               "linear_mipmap_linear": moderngl.LINEAR_MIPMAP_LINEAR,
               "nearest_mipmap_nearest": moderngl.NEAREST_MIPMAP_NEAREST,
               "linear_mipmap_nearest": moderngl.LINEAR_MIPMAP_NEAREST,
               "nearest_mipmap_linear": moderngl.NEAREST_MIPMAP_LINEAR}
COMPARE_FUNCS = {"lequal": "<=", "less": "<", "gequal": ">=", "greater": ">", "equal": "==", "notequal": "!=",
                 "always": "1", "never": "0"}
TEXTURE_2D, TEXTURE_2D_MULTISAMPLE = 0x0DE1, 0x9100
COLOR_BIT, DEPTH_BIT, STENCIL_BIT = 0x4000, 0x0100, 0x0400


class GL:
    """The dozen OpenGL functions this driver calls itself, resolved through EGL."""

    SIGNATURES = {
        "glEnable": (c_uint,), "glDisable": (c_uint,), "glEnablei": (c_uint, c_uint),
        "glDisablei": (c_uint, c_uint), "glCullFace": (c_uint,), "glFrontFace": (c_uint,),
        "glDepthFunc": (c_uint,), "glDepthMask": (ctypes.c_ubyte,),
        "glBlendFuncSeparate": (c_uint,) * 4, "glBlendEquationSeparate": (c_uint,) * 2,
        "glBlendFuncSeparatei": (c_uint,) * 5, "glBlendEquationSeparatei": (c_uint,) * 3,
        "glStencilFuncSeparate": (c_uint, c_uint, c_int, c_uint), "glStencilOpSeparate": (c_uint,) * 4,
        "glStencilMaskSeparate": (c_uint, c_uint), "glClear": (c_uint,), "glClearDepth": (c_double,),
        "glClearStencil": (c_int,), "glClearBufferfv": (c_uint, c_int, ctypes.POINTER(c_float)),
        "glTexImage2D": (c_uint, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint, c_void_p),
        "glTexImage2DMultisample": (c_uint, c_int, c_uint, c_int, c_int, ctypes.c_ubyte),
        "glTexParameteri": (c_uint, c_uint, c_int), "glTexParameterfv": (c_uint, c_uint, ctypes.POINTER(c_float)),
        "glBindFramebuffer": (c_uint, c_uint),
        "glFramebufferTexture2D": (c_uint, c_uint, c_uint, c_uint, c_int),
        "glBlitFramebuffer": (c_int,) * 8 + (c_uint, c_uint),
    }

    def __init__(self):
        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetProcAddress.restype = c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        for name, args in self.SIGNATURES.items():
            address = egl.eglGetProcAddress(name.encode())
            setattr(self, name, ctypes.CFUNCTYPE(None, *args)(address) if address else None)


# ---------------------------------------------------------------------------
# the matrices of docs/plan.md ("Cameras")

def look_at(eye, target, up) -> np.ndarray:
    """World -> view: gluLookAt (the plan's ``up`` is already the one to use)."""
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -s @ eye, -u @ eye, f @ eye
    return m


def perspective(fov_deg, aspect, near, far) -> np.ndarray:
    """View -> clip: gluPerspective, vertical field of view in degrees, OpenGL clip z in -1..1."""
    f = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(half_height, aspect, near, far) -> np.ndarray:
    """View -> clip: glOrtho(-h*aspect, h*aspect, -h, h, near, far)."""
    w = half_height * aspect
    m = np.identity(4)
    m[0, 0], m[1, 1], m[2, 2] = 1.0 / w, 1.0 / half_height, -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m


def camera_matrices(cam: dict, size) -> dict:
    """A plan camera's view, projection and view_projection matrices and eye at a screen ``size``."""
    aspect = size[0] / size[1] if cam["aspect"] == "viewport" else cam["aspect"]
    view = look_at(cam["eye"], cam["target"], cam["up"])
    if cam["projection"] == "orthographic":
        proj = orthographic(cam["ortho_half_height"], aspect, cam["near"], cam["far"])
    else:
        proj = perspective(cam["fov_deg"], aspect, cam["near"], cam["far"])
    return {"view": view, "projection": proj, "view_projection": proj @ view,
            "position": np.asarray(cam["eye"], np.float64)}


def normal_matrix(m: np.ndarray) -> np.ndarray:
    """transpose(inverse(mat3(m))), identity when singular."""
    try:
        return np.linalg.inv(m[:3, :3]).T
    except np.linalg.LinAlgError:
        return np.identity(3)


def gl_matrix(m) -> bytes:
    """Column-major float32 bytes: how a GLSL matN uniform takes a matrix."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


def pixels(tex: dict, size) -> tuple[int, int]:
    """A texture's size at a screen ``size``: fixed, or the viewport times its scale (round half to even)."""
    if tex["scale"] is None:
        return tuple(tex["pixels"])
    return (max(1, round(size[0] * tex["scale"])), max(1, round(size[1] * tex["scale"])))


# ---------------------------------------------------------------------------
# the driver

class PlanDriver:
    """Everything made from one plan: textures, scenes, and per pass its program, framebuffer and arrays."""

    def __init__(self, ctx: moderngl.Context, folder, size=None):
        self.ctx = ctx
        self.gl = GL()
        self.folder = Path(folder)
        self.plan = json.loads((self.folder / "plan.json").read_text(encoding="utf-8"))
        if self.plan.get("format") != 2:
            raise ValueError(f"{self.folder / 'plan.json'} is not a format 2 plan")
        self.size = tuple(size or self.plan["size"])
        self.textures: dict[str, tuple] = {}       # name -> (drawn-into texture, sampled texture)
        self.white = ctx.texture((1, 1), 4, b"\xff\xff\xff\xff")
        self.scenes = {name: self.load_scene(name, s) for name, s in self.plan["scenes"].items()}
        for p in self.plan["passes"]:
            for tex in p["inputs"] + p["outputs"] + ([p["depth"]] if p["depth"] else []):
                if tex["name"] not in self.textures:
                    self.textures[tex["name"]] = self.make_texture(tex)
        self.passes = [self.make_pass(p) for p in self.plan["passes"]]

    # -- textures ---------------------------------------------------------------------
    def make_texture(self, tex: dict) -> tuple:
        if tex.get("cube") is not None:
            return self.make_cube(tex)
        if tex["image"] is not None:
            return (self.load_image(tex),) * 2
        if tex.get("data") is not None:
            return (self.load_data(tex),) * 2
        size = pixels(tex, self.size)
        samples = tex["samples"]
        drawn = self.new_texture(tex["format"], size, samples)
        sampled = self.new_texture(tex["format"], size, 0) if samples else drawn
        if tex["sampling"]["mipmaps"] and tex["kind"] == "color":
            sampled.build_mipmaps()        # every level exists before a framebuffer is made on the texture
        self.set_sampling(sampled, tex["sampling"])
        return drawn, sampled

    def make_cube(self, tex: dict) -> tuple:
        """A cube texture: (the 2D face a cube pass draws into, the cube), or (cube, cube) when loaded from files."""
        cube, n = tex["cube"], tuple(tex["cube"]["face_pixels"])
        self.gl.glEnable(0x884F)                                     # GL_TEXTURE_CUBE_MAP_SEAMLESS
        if cube["source"] == "equirect":
            raise ValueError(f"cube texture '{tex['name']}': this driver loads six face images, not a panorama")
        if cube["source"] == "faces":
            from PIL import Image

            sampled = self.ctx.texture_cube(n, 4, internal_format=0x8C43 if tex["srgb"] else None)
            for i, name in enumerate(cube["files"]):
                with Image.open(self.folder / name) as img:          # first (top) row first: the face's t = 0
                    sampled.write(i, np.asarray(img.convert("RGBA").resize(n), np.uint8).tobytes())
            drawn = sampled
        else:
            drawn = self.new_texture(tex["format"], n, 0)
            sampled = self.ctx.texture_cube(n, drawn.components, dtype=drawn.dtype)
        if tex["sampling"]["mipmaps"]:
            sampled.build_mipmaps()
        self.set_cube_sampling(sampled, tex["sampling"])
        return drawn, sampled

    def set_cube_sampling(self, tex, s: dict) -> None:
        tex.filter = (MIN_FILTERS[s["min_filter"]], MIN_FILTERS[s["mag_filter"]])
        tex.use(0)
        for wrap in (0x2802, 0x2803, 0x8072):                         # S, T, R: clamp to edge
            self.gl.glTexParameteri(0x8513, wrap, 0x812F)

    def new_texture(self, fmt: str, size, samples: int):
        if fmt in DEPTH_FORMATS:
            tex = self.ctx.depth_texture(size, samples=samples)
            if fmt != "depth24":
                # moderngl makes 24-bit depth only: give the texture its real format
                internal, pixel_format, pixel_type = DEPTH_FORMATS[fmt]
                tex.use(0)
                if samples:
                    self.gl.glTexImage2DMultisample(TEXTURE_2D_MULTISAMPLE, samples, internal, *size, 1)
                else:
                    self.gl.glTexImage2D(TEXTURE_2D, 0, internal, *size, 0, pixel_format, pixel_type, None)
            return tex
        channels = {"r": 1, "rg": 2, "rgb": 3, "rgba": 4}[fmt.rstrip("0123456789f")]
        dtype = "f4" if fmt.endswith("32f") else "f2" if fmt.endswith("16f") else "f1"
        return self.ctx.texture(size, channels, samples=samples, dtype=dtype)

    def set_sampling(self, tex, s: dict) -> None:
        tex.filter = (MIN_FILTERS[s["min_filter"]], MIN_FILTERS[s["mag_filter"]])
        if s["compare_mode"] == "none":
            tex.compare_func = ""          # a depth texture is read as a plain sampler2D
        elif s["compare_mode"] == "compare_ref_to_texture":
            tex.compare_func = COMPARE_FUNCS[s["compare_func"]]      # read as a sampler2DShadow
        if s.get("max_anisotropy", 1.0) > 1.0:
            tex.anisotropy = s["max_anisotropy"]
        tex.use(0)
        self.gl.glTexParameteri(TEXTURE_2D, 0x2802, WRAPS[s["wrap_s"]])
        self.gl.glTexParameteri(TEXTURE_2D, 0x2803, WRAPS[s["wrap_t"]])
        if s.get("border_color") is not None:
            self.gl.glTexParameterfv(TEXTURE_2D, 0x1004, (c_float * 4)(*s["border_color"]))   # GL_TEXTURE_BORDER_COLOR

    def load_data(self, tex: dict):
        d = tex["data"]
        h, w, c = d["shape"]
        blob = (self.folder / d["file"]).read_bytes()       # rows bottom first, as OpenGL takes them
        dtype = {"uint8": "f1", "float16": "f2", "float32": "f4"}[d["type"]]
        texture = self.ctx.texture((w, h), c, blob, dtype=dtype)
        if tex["sampling"]["mipmaps"]:
            texture.build_mipmaps()
        self.set_sampling(texture, tex["sampling"])
        return texture

    def load_image(self, tex: dict):
        from PIL import Image

        with Image.open(self.folder / tex["image"]) as img:
            rgba = np.asarray(img.convert("RGBA"), np.uint8)[::-1]      # bottom row first
        texture = self.ctx.texture((rgba.shape[1], rgba.shape[0]), 4, rgba.tobytes(),
                                   internal_format=0x8C43 if tex["srgb"] else None)
        if tex["sampling"]["mipmaps"]:
            texture.build_mipmaps()
        self.set_sampling(texture, tex["sampling"])
        return texture

    # -- scenes -----------------------------------------------------------------------
    def load_scene(self, name: str, scene: dict) -> dict:
        blob = (self.folder / scene["geometry"]).read_bytes()

        def array(view):
            return np.frombuffer(blob, view["type"], math.prod(view["shape"]), view["offset"]).reshape(view["shape"])

        materials = []
        for m in scene["materials"]:
            block = struct.pack("<3ff3ff3ff3fI", *m["ambient"], m["alpha"], *m["diffuse"], m["shininess"],
                                *m["specular"], m["shininess_strength"], *m["emissive"], m["flags"])
            textures = {}
            for kind, view in m["textures"].items():
                rgba = array(view)
                tex = self.ctx.texture((rgba.shape[1], rgba.shape[0]), 4, rgba.tobytes())
                tex.build_mipmaps()
                self.set_sampling(tex, view["sampling"])
                textures[kind] = tex
            materials.append({"buffer": self.ctx.buffer(block), "textures": textures})
        meshes = []
        for mesh in scene["meshes"]:
            meshes.append({
                "buffers": {a: (self.ctx.buffer(array(v).tobytes()), v["shape"][1])
                            for a, v in mesh["attributes"].items()},
                "indices": self.ctx.buffer(array(mesh["indices"]).tobytes()),
                "matrix": np.array(mesh["matrix"]), "material": materials[mesh["material"]],
                "model": mesh["model"]})
        return {"meshes": meshes, "materials": materials}

    # -- passes -----------------------------------------------------------------------
    def make_pass(self, p: dict) -> dict:
        program = self.ctx.program(vertex_shader=(self.folder / p["vertex"]).read_text(),
                                   fragment_shader=(self.folder / p["fragment"]).read_text())
        size = pixels({"scale": p["viewport_scale"], "pixels": p["viewport_pixels"]}, self.size)
        colors = [self.textures[o["name"]][0] for o in p["outputs"]]
        depth = self.textures[p["depth"]["name"]][0] if p["depth"] else None
        if p["private_depth"] is not None:
            depth = self.new_texture(p["private_depth"]["format"], size, p["private_depth"]["samples"])
        fbo = self.ctx.framebuffer(colors, depth)
        if depth is not None and (p["private_depth"] or p["depth"])["format"] == "depth24_stencil8":
            fbo.use()
            target = TEXTURE_2D_MULTISAMPLE if depth.samples else TEXTURE_2D
            self.gl.glFramebufferTexture2D(0x8D40, 0x8D20, target, depth.glo, 0)
        state = p["gl_state"]
        if colors:
            masks = [tuple(m) for m in state["color_mask"]]
            fbo.color_mask = masks[0] if len(masks) == 1 else masks
        fbo.depth_mask = state["depth_mask"]
        fbo.scissor = tuple(state["scissor"]) if state["scissor"] else None
        # texture units: the generator's binding table (skipping samplers the linker dropped)
        samplers = p["bindings"]["samplers"]
        for name, unit in samplers.items():
            if isinstance(program.get(name, None), moderngl.Uniform):
                program[name].value = unit
        units = [(i["uniform"], samplers[i["uniform"]]) for i in p["inputs"]
                 if isinstance(program.get(i["uniform"], None), moderngl.Uniform)]
        material_units = [(s["kind"], samplers[s["uniform"]]) for s in (p["material_block"] or {}).get("samplers", [])
                          if isinstance(program.get(s["uniform"], None), moderngl.Uniform)]
        for block in (p["light_block"], p["material_block"]):
            if block is not None and isinstance(program.get(block["block"], None), moderngl.UniformBlock):
                program[block["block"]].binding = block["binding"]
        light_buffer = None
        if p["light_block"] is not None:
            light_buffer = self.ctx.buffer(reserve=64 * p["light_block"]["capacity"])
        arrays = []
        if p["draw"] == "scene":
            for mesh in self.scenes[p["scene"]]["meshes"]:
                if p["models"] is not None and mesh["model"] not in p["models"]:
                    continue            # the pass draws a subset of the scene's models
                content = [(buf, f"{n}f", name) for name, (buf, n) in mesh["buffers"].items()
                           if isinstance(program.get(name, None), moderngl.Attribute)]
                arrays.append((self.ctx.vertex_array(program, content, index_buffer=mesh["indices"],
                                                     index_element_size=4), mesh))
        else:
            arrays.append((self.ctx.vertex_array(program, []), None))
        return {"plan": p, "program": program, "fbo": fbo, "size": size, "units": units,
                "material_units": material_units, "light_buffer": light_buffer, "arrays": arrays,
                "resolves": self.make_resolves(p, colors, depth)}

    def make_resolves(self, p: dict, colors, depth) -> list:
        """(multisampled framebuffer, single-sampled one, blit mask) for each target to resolve after drawing."""
        out = []
        for o, tex in zip(p["outputs"], colors):
            if o["name"] in p["after_draw"]["resolve"]:
                out.append((self.ctx.framebuffer([tex]), self.ctx.framebuffer([self.textures[o["name"]][1]]),
                            COLOR_BIT))
        if p["depth"] is not None and p["depth"]["name"] in p["after_draw"]["resolve"]:
            mask = DEPTH_BIT | (STENCIL_BIT if p["depth"]["format"] == "depth24_stencil8" else 0)
            out.append((self.ctx.framebuffer([], depth), self.ctx.framebuffer([], self.textures[p["depth"]["name"]][1]),
                        mask))
        return out

    # -- one frame --------------------------------------------------------------------
    def frame(self, time: float = 0.0, index: int = 0) -> None:
        cameras = {cid: camera_matrices(c, self.size) for cid, c in self.plan["cameras"].items()}
        for rt in self.passes:
            faces = rt["plan"]["cube_faces"]
            if faces is None:
                self.draw_pass(rt, cameras, time, index)
                continue
            # a cube pass: once per face, through the face's camera, the drawn face copied into the cube
            for face in faces:
                cam = {"view": np.array(face["view"]), "projection": np.array(face["projection_matrix"]),
                       "view_projection": np.array(face["view_projection"]), "position": np.array(face["eye"])}
                self.draw_pass(rt, {**cameras, rt["plan"]["camera"]: cam}, time, index)
                for k, o in enumerate(rt["plan"]["outputs"]):
                    drawn, cube = self.textures[o["name"]]
                    data = rt["fbo"].read(components=drawn.components, attachment=k, dtype=drawn.dtype)
                    cube.write(face["face"], data)
            for o in rt["plan"]["outputs"]:
                if o["sampling"]["mipmaps"]:
                    self.textures[o["name"]][1].build_mipmaps()
                    self.set_cube_sampling(self.textures[o["name"]][1], o["sampling"])

    def apply_state(self, state: dict) -> None:
        gl = self.gl
        enable = lambda cap, on: (gl.glEnable if on else gl.glDisable)(GL_ENUMS[cap])  # noqa: E731
        enable("cull_face", state["cull_face"] is not None)
        if state["cull_face"]:
            gl.glCullFace(GL_ENUMS[state["cull_face"]])
        gl.glFrontFace(GL_ENUMS[state["front_face"]])
        enable("depth_test", state["depth_test"])
        if state["depth_test"]:
            gl.glDepthFunc(GL_ENUMS[state["depth_func"]])
        st = state["stencil"]
        enable("stencil_test", st is not None)
        if st is not None:
            gl.glStencilFuncSeparate(GL_ENUMS["front_and_back"], GL_ENUMS[st["func"]], st["ref"], st["mask"])
            gl.glStencilOpSeparate(GL_ENUMS["front"], *(GL_ENUMS[x] for x in st["front"]))
            gl.glStencilOpSeparate(GL_ENUMS["back"], *(GL_ENUMS[x] for x in st["back"]))
            gl.glStencilMaskSeparate(GL_ENUMS["front_and_back"], st["write_mask"])
        enable("multisample", state["multisample"])
        blends = state["blend"]
        for i, b in enumerate(blends):
            (gl.glEnablei if b else gl.glDisablei)(GL_ENUMS["blend"], i)
        used = [(i, b) for i, b in enumerate(blends) if b]
        if used and all(b == used[0][1] for _, b in used):
            b = used[0][1]
            gl.glBlendFuncSeparate(BLEND_FACTORS[b["src"]], BLEND_FACTORS[b["dst"]],
                                   BLEND_FACTORS[b["src"]], BLEND_FACTORS[b["dst"]])
            gl.glBlendEquationSeparate(BLEND_OPS[b["op"]], BLEND_OPS[b["op"]])
        else:
            for i, b in used:
                gl.glBlendFuncSeparatei(i, BLEND_FACTORS[b["src"]], BLEND_FACTORS[b["dst"]],
                                        BLEND_FACTORS[b["src"]], BLEND_FACTORS[b["dst"]])
                gl.glBlendEquationSeparatei(i, BLEND_OPS[b["op"]], BLEND_OPS[b["op"]])

    def clear(self, p: dict) -> None:
        gl, clears = self.gl, p["clears"]
        for attachment, rgba in clears["color"]:
            gl.glClearBufferfv(0x1800, attachment, (c_float * 4)(*rgba))
        mask = 0
        if clears["depth"] is not None:
            if not p["gl_state"]["depth_mask"]:
                gl.glDepthMask(1)          # a private depth buffer is cleared even when the pass does not write it
            gl.glClearDepth(clears["depth"])
            mask |= DEPTH_BIT
        if clears["stencil"] is not None:
            st = p["gl_state"]["stencil"]
            gl.glStencilMaskSeparate(GL_ENUMS["front_and_back"], st["write_mask"] if st else 0xFF)
            gl.glClearStencil(clears["stencil"])
            mask |= STENCIL_BIT
        if mask:
            gl.glClear(mask)
        if clears["depth"] is not None and not p["gl_state"]["depth_mask"]:
            gl.glDepthMask(0)

    def draw_pass(self, rt: dict, cameras: dict, time: float, index: int) -> None:
        p, program = rt["plan"], rt["program"]
        self.apply_state(p["gl_state"])
        rt["fbo"].use()                     # viewport (the whole target), scissor, colour and depth masks
        self.clear(p)
        for name, unit in rt["units"]:
            self.textures[name][1].use(unit)

        def put(name: str, data: bytes) -> None:
            uniform = program.get(name, None)
            if isinstance(uniform, moderngl.Uniform):
                size = uniform.array_length * uniform.element_size     # the driver may shorten arrays
                uniform.write(data[:size] if len(data) >= size else data + bytes(size - len(data)))

        for u in p["uniforms"]:
            if u["source"] is None:
                dtype = {"float": "f4", "int": "i4", "bool": "i4", "uint": "u4"}[u["scalar"]]
                put(u["name"], np.asarray(u["data"], dtype).tobytes())
            elif u["source_kind"] == "camera":
                value = cameras[u["source"]["node"]][u["source"]["pin"]]
                put(u["name"], gl_matrix(value) if value.ndim == 2 else np.asarray(value, np.float32).tobytes())
            else:
                light = self.plan["lights"][u["source"]["node"]]
                put(u["name"], np.asarray(light[u["source"]["pin"]], np.float32).tobytes())
        w, h = rt["size"]
        put("resolution", struct.pack("2f", w, h))
        put("tex_offset_hor", struct.pack("2f", 1.0 / w, 0.0))
        put("tex_offset_vert", struct.pack("2f", 0.0, 1.0 / h))
        put("time", struct.pack("f", time))
        put("frame", struct.pack("i", index))
        cam = cameras[p["camera"]] if p["camera"] else None
        view_space = p["space"] == "view"
        if cam is not None:
            put("view_matrix", gl_matrix(cam["view"]))
            put("projection_matrix", gl_matrix(cam["projection"]))
            put("camera_position", bytes(12) if view_space else np.asarray(cam["position"], np.float32).tobytes())
        if rt["light_buffer"] is not None:
            block = p["light_block"]
            data = b"".join(self.pack_light(self.plan["lights"][lid], cam["view"] if view_space and cam else None)
                            for lid in block["lights"])
            rt["light_buffer"].write(data + bytes(64 * block["capacity"] - len(data)))
            rt["light_buffer"].bind_to_uniform_block(block["binding"])
            put("light_count", struct.pack("i", block["count"]))
        for vao, mesh in rt["arrays"]:
            if mesh is None:                # a 2D pass: one triangle over the viewport
                put("model_matrix", gl_matrix(np.identity(4)))
                if cam is not None:
                    put("mv_matrix", gl_matrix(cam["view"]))
                    put("mvp_matrix", gl_matrix(cam["view_projection"]))
                vao.render(moderngl.TRIANGLES, vertices=3)
                continue
            material = mesh["material"]
            if p["material_block"] is not None:
                material["buffer"].bind_to_uniform_block(p["material_block"]["binding"])
            for kind, unit in rt["material_units"]:
                material["textures"].get(kind, self.white).use(unit)
            scalars = {u["name"]: u["scalar"] for u in p["uniforms"]}
            for u in p["model_uniforms"]:     # this model's value, or the pass's own
                dtype = {"float": "f4", "int": "i4", "bool": "i4", "uint": "u4"}[scalars[u["name"]]]
                put(u["name"], np.asarray(u["data"][mesh["model"]], dtype).tobytes())
            if p["model_cull"] is not None:
                face = p["model_cull"][mesh["model"]]
                (self.gl.glEnable if face else self.gl.glDisable)(GL_ENUMS["cull_face"])
                if face:
                    self.gl.glCullFace(GL_ENUMS[face])
            model = mesh["matrix"]
            mv = cam["view"] @ model
            put("model_matrix", gl_matrix(model))
            put("mv_matrix", gl_matrix(mv))
            put("mvp_matrix", gl_matrix(cam["projection"] @ mv))
            put("normal_matrix", gl_matrix(normal_matrix(mv if view_space else model)))
            vao.render(moderngl.TRIANGLES)
        for src, dst, mask in rt["resolves"]:
            size = dst.size
            self.gl.glDisable(GL_ENUMS["scissor_test"])     # blits obey the scissor
            self.gl.glBindFramebuffer(0x8CA8, src.glo)
            self.gl.glBindFramebuffer(0x8CA9, dst.glo)
            self.gl.glBlitFramebuffer(0, 0, *size, 0, 0, *size, mask, 0x2600)
            dst.use()                       # so moderngl knows what is bound
        for o in p["outputs"]:
            if o["name"] in p["after_draw"]["mipmaps"] and o.get("cube") is None:
                tex = self.textures[o["name"]][1]
                tex.build_mipmaps()
                self.set_sampling(tex, o["sampling"])     # moderngl's build_mipmaps sets a trilinear filter

    @staticmethod
    def pack_light(light: dict, view) -> bytes:
        """One light's 64 std140 bytes (docs/plan.md, "Blocks"), in view space when ``view`` is given."""
        position, direction = np.asarray(light["position"]), np.asarray(light["direction"])
        if view is not None:
            position = (view @ np.append(position, 1.0))[:3]
            direction = view[:3, :3] @ direction
            direction = direction / max(float(np.linalg.norm(direction)), 1e-12)
        return struct.pack("<3fi3fi3ff4f", *position, light["type"], *direction, int(light["enabled"]),
                           *light["intensity"], light["spot_cutoff"], light["exponent"], *light["attenuation"])

    # -- reading the result -----------------------------------------------------------
    def read(self, name: str | None = None) -> np.ndarray:
        """A texture (the screen by default) as uint8 RGBA, top row first, as ``passgraph render`` saves it."""
        name = name or self.plan["screen"] or self.plan["passes"][-1]["outputs"][0]["name"]
        tex = self.textures[name][1]
        if tex.depth:
            raw = np.frombuffer(tex.read(), np.float32).reshape(tex.height, tex.width, 1)
        else:
            dtype = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[tex.dtype]
            raw = np.frombuffer(tex.read(), dtype).reshape(tex.height, tex.width, tex.components)
        if raw.dtype != np.uint8:
            raw = np.clip(raw.astype(np.float32) * 255.0 + 0.5, 0, 255).astype(np.uint8)
        raw = raw[::-1]
        out = np.zeros(raw.shape[:2] + (4,), np.uint8)
        out[..., 3] = 255
        if raw.shape[2] == 1:
            out[..., :3] = raw
        else:
            out[..., :raw.shape[2]] = raw
        return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Render a passgraph plan.json with moderngl alone.")
    parser.add_argument("folder", help="the folder passgraph compile -o wrote")
    parser.add_argument("-o", "--output", required=True, help="the PNG to write")
    parser.add_argument("--size", help="WIDTHxHEIGHT (default: the plan's size)")
    parser.add_argument("--time", type=float, default=0.0, help="the time uniform of the first frame, in seconds")
    parser.add_argument("--frames", type=int, default=1, help="frames to draw; frame k is at time + k/60")
    args = parser.parse_args(argv)
    size = tuple(int(x) for x in args.size.lower().split("x")) if args.size else None
    from PIL import Image

    ctx = moderngl.create_context(standalone=True, backend="egl", require=330)
    try:
        driver = PlanDriver(ctx, args.folder, size)
        for k in range(args.frames):
            driver.frame(args.time + k / 60.0, k)
        Image.fromarray(driver.read(), "RGBA").save(args.output)
    finally:
        ctx.release()
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
