"""Cube textures on the GPU: rendered ones drawn face by face, loaded ones from six images or a panorama.

A rendered cube texture is a :class:`renderer.targets.GpuTarget` whose
``texture`` is a 2D ``n`` x ``n`` face the pass's framebuffer draws into and
whose ``resolved`` is the ``samplerCube`` texture later passes read.
:func:`run_cube_pass` runs such a pass six times, each time through the face
camera of ``codegen.cube.FACES`` (90 degrees, square, at the pass camera's
position: a light camera's is its light's), and copies the drawn face into
its side of the cube through a pixel buffer, on the GPU; the face camera
stands in for the pass camera in every camera value the pass reads (the
built-in matrices and ``camera_position``, and uniforms linked from the
camera's pins). Mip levels are renewed once, after the sixth face.

:func:`load_cube` makes a cube from six images (+x, -x, +y, -y, +z, -z,
each resampled to the face size) or one equirectangular image
(``renderer.cube_images``). Seamless cube filtering is switched on with the
first cube. No GUI here.
"""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np

from codegen.cube import FACE_FOV_DEG, FACES
from codegen.ir import TextureSpec
from codegen.samplers import sampler_state
from renderer import gl as G
from renderer.camera import look_at, perspective
from renderer.cube_images import equirect_to_faces
from renderer.errors import RenderError
from renderer.frame_cameras import CameraFrame
from renderer.materials import load_image

_TEXTURE_CUBE_MAP = 0x8513
_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
_SRGB8_ALPHA8 = 0x8C43
_FILTERS = {"nearest": 0x2600, "linear": 0x2601, "nearest_mipmap_nearest": 0x2700, "linear_mipmap_nearest": 0x2701,
            "nearest_mipmap_linear": 0x2702, "linear_mipmap_linear": 0x2703}
_DTYPES = {"8": "f1", "16f": "f2", "32f": "f4"}


def _dtype(fmt: str) -> str:
    return next(_DTYPES[k] for k in ("32f", "16f", "8") if fmt.endswith(k))


_SEAMLESS: set[int] = set()   # the contexts seamless cube filtering was switched on in


def _seamless(ctx) -> None:
    # filtering across the edges of faces (always on in GLSL ES 3.0, a switch on desktop GL)
    if id(ctx) not in _SEAMLESS:
        G.GL.get().glEnable(_TEXTURE_CUBE_MAP_SEAMLESS)
        _SEAMLESS.add(id(ctx))


def apply_cube_sampler(tex, spec: TextureSpec) -> None:
    """Set the filters, anisotropy and edge clamping of ``spec`` on the moderngl cube texture ``tex``."""
    state = sampler_state(spec)
    tex.filter = (_FILTERS[state.min_filter], _FILTERS[state.mag_filter])
    if state.max_anisotropy > 1.0:
        tex.anisotropy = state.max_anisotropy
    gl = G.GL.get()
    gl.use_scratch_unit(tex.ctx)
    gl.glBindTexture(_TEXTURE_CUBE_MAP, tex.glo)
    for wrap in (G.TEXTURE_WRAP_S, G.TEXTURE_WRAP_T, 0x8072):   # S, T and R
        gl.glTexParameteri(_TEXTURE_CUBE_MAP, wrap, 0x812F)     # clamp to edge
    gl.glBindTexture(_TEXTURE_CUBE_MAP, 0)


def create_cube_target(ctx, spec: TextureSpec, size: tuple[int, int]):
    """The 2D face a cube pass draws into and the cube texture shaders sample: ``(face, cube)``.

    Raises
    ------
    RenderError
        A multisampled cube (not supported), or a format the driver refuses.
    """
    if spec.samples:
        raise RenderError(f"cube texture '{spec.name}' cannot be multisampled", node=spec.origin or spec.name)
    _seamless(ctx)
    dtype = _dtype(spec.format)
    try:
        face = ctx.texture(size, spec.channels, dtype=dtype)
        face.filter = (moderngl.NEAREST, moderngl.NEAREST)
        cube = ctx.texture_cube(size, spec.channels, dtype=dtype)
        if spec.mipmaps:
            cube.build_mipmaps()
        apply_cube_sampler(cube, spec)
    except moderngl.Error as exc:
        raise RenderError(f"cube texture '{spec.name}' ({spec.format}, {size[0]}x{size[1]}) cannot be created: "
                          f"{exc}", node=spec.origin or spec.name) from None
    return face, cube


def _resized(pixels: np.ndarray, n: int) -> np.ndarray:
    if pixels.shape[0] == n and pixels.shape[1] == n:
        return pixels
    from PIL import Image

    return np.asarray(Image.fromarray(pixels, "RGBA").resize((n, n), Image.Resampling.BILINEAR), dtype=np.uint8)


def cube_faces(spec: TextureSpec, base_dir=None) -> list[np.ndarray]:
    """The six RGBA8 faces ``(n, n, 4)`` of a loaded cube texture, first row first (GL's ``t = 0``).

    Raises
    ------
    RenderError
        A face or panorama that cannot be read, naming the node and the file.
    """
    n = spec.size.width or 1
    node = spec.origin or spec.name

    def read(path: str) -> np.ndarray:
        p = Path(path)
        if not p.is_absolute() and base_dir is not None:
            p = Path(base_dir) / p
        try:
            return load_image(p)
        except RenderError as exc:
            raise RenderError(f"cube node '{node}': {exc.message}", node=node) from None

    if spec.faces:
        return [_resized(read(path), n) for path in spec.faces]
    return equirect_to_faces(read(spec.image), n)


def load_cube(ctx, spec: TextureSpec, base_dir=None) -> moderngl.TextureCube:
    """A cube texture from the six images or the equirectangular image ``spec`` names."""
    _seamless(ctx)
    faces = cube_faces(spec, base_dir)
    n = faces[0].shape[0]
    kw = {"internal_format": _SRGB8_ALPHA8} if spec.srgb else {}
    cube = ctx.texture_cube((n, n), 4, **kw)
    for i, pixels in enumerate(faces):
        cube.write(i, np.ascontiguousarray(pixels).tobytes())
    if spec.mipmaps:
        cube.build_mipmaps()
    apply_cube_sampler(cube, spec)
    return cube


def face_frames(base: CameraFrame, near: float, far: float) -> list[CameraFrame]:
    """The six face cameras at ``base``'s position, in GL's face order."""
    eye = np.asarray(base.position, dtype=np.float64)
    proj = perspective(FACE_FOV_DEG, 1.0, near, far)
    frames = []
    for face in FACES:
        view = look_at(eye, eye + np.asarray(face.forward), face.up)
        frames.append(CameraFrame(view, proj, proj @ view, eye.copy()))
    return frames


class CubePass:
    """What a cube pass keeps between frames: its face cameras (per camera state) and its copy buffer."""

    def __init__(self):
        self.serial = None
        self.frames: list[CameraFrame] = []
        self.buffer: moderngl.Buffer | None = None

    def faces_for(self, base: CameraFrame, near: float, far: float) -> list[CameraFrame]:
        if base.serial != self.serial:
            self.frames, self.serial = face_frames(base, near, far), base.serial
        return self.frames

    def release(self) -> None:
        if self.buffer is not None:
            self.buffer.release()
            self.buffer = None


def run_cube_pass(rt, frame, run_pass) -> None:
    """Draw pass ``rt`` (a :class:`renderer.pass_runtime.PassRuntime` writing cubes) once per face.

    ``run_pass(rt, frame)`` draws one face; after each, every colour target's
    drawn face is copied into its side of the cube.
    """
    p = rt.spec
    if rt.cube is None:
        rt.cube = CubePass()
    cams = frame.cameras
    spec = rt.camera
    base = cams.of(spec)
    faces = rt.cube.faces_for(base, float(spec.near), float(spec.far))
    mipmapped = []
    try:
        for i, face_cam in enumerate(faces):
            cams.stand_in(spec.id, face_cam)
            run_pass(rt, frame)
            for k, (target, out) in enumerate(zip(rt.colors, p.outputs)):
                _copy_face(rt, k, target, i)
                if i == 0 and out.texture.mipmaps:
                    mipmapped.append((target.resolved, out.texture))
    finally:
        cams.stand_in(spec.id, base)
    for cube, tex_spec in mipmapped:
        cube.build_mipmaps()
        apply_cube_sampler(cube, tex_spec)


def _copy_face(rt, attachment: int, target, face: int) -> None:
    tex = target.texture
    n = tex.width * tex.height * tex.components * int(tex.dtype[1])
    holder = rt.cube
    if holder.buffer is None or holder.buffer.size < n:
        if holder.buffer is not None:
            holder.buffer.release()
        holder.buffer = rt.program.ctx.buffer(reserve=n)
    rt.fbo.read_into(holder.buffer, attachment=attachment, components=tex.components, dtype=tex.dtype)
    target.resolved.write(face, holder.buffer)


def read_cube_face(tex: moderngl.TextureCube, face: int) -> np.ndarray:
    """Face ``face`` of a cube texture as float32 ``(n, n, channels)``, first row (GL's ``t = 0``) first."""
    dtype = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[tex.dtype]
    w, h = tex.size
    data = np.frombuffer(tex.read(face), dtype=dtype).reshape(h, w, tex.components)
    return data.astype(np.float32) / 255.0 if dtype is np.uint8 else data.astype(np.float32)
