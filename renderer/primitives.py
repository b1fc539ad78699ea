"""Built-in models: the primitives and the default scene, generated as :class:`~renderer.mesh.MeshData`.

The primitives ``builtin:plane``, ``cube``, ``sphere``, ``torus``,
``cylinder``, ``cone``, ``capsule`` are each about one unit across, centred
at the origin (the plane is the XZ square at y = 0); ``builtin:default`` is
a ground plane with a sphere, a cube, a torus, a cylinder and a cone, laid
out for the tutorial light at (10, 10, 10) and the viewer at (0, 1.5, 5).
Their names are ``codegen.paths.BUILTIN_MODELS``.

Pure numpy: this module never imports moderngl (nor any GUI) and reads no files.
"""

from __future__ import annotations

import math

import numpy as np

from codegen.errors import RenderError
from codegen.paths import BUILTIN_MODELS, BUILTIN_PREFIX
from renderer.materials import DEFAULT_MATERIAL, Material
from renderer.mesh import MeshData, model_matrix


def _mesh(pos, nrm, uv, idx, name, material=None) -> MeshData:
    pos = np.asarray(pos, np.float32).reshape(-1, 3)
    nrm = np.asarray(nrm, np.float32).reshape(-1, 3)
    idx = np.asarray(idx, np.uint32).reshape(-1, 3)
    # Make every triangle counter-clockwise seen from the side its normals
    # face, so back-face culling works without per-generator care.
    e = np.cross(pos[idx[:, 1]] - pos[idx[:, 0]], pos[idx[:, 2]] - pos[idx[:, 0]])
    facing = np.sum(e * (nrm[idx[:, 0]] + nrm[idx[:, 1]] + nrm[idx[:, 2]]), axis=1)
    flip = facing < 0
    idx[flip] = idx[flip][:, [0, 2, 1]]
    return MeshData(pos, nrm, idx, np.asarray(uv, np.float32).reshape(-1, 2), None, None,
                    material or DEFAULT_MATERIAL, name)


def _grid(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a (rows+1) × (cols+1) vertex grid, row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).ravel()
    b, d = a + cols + 1, a + 1
    return np.stack([np.stack([a, b, d], 1), np.stack([d, b, b + 1], 1)], 1).reshape(-1, 3)


def make_plane(size: float = 1.0, segments: int = 1, material=None) -> MeshData:
    """The XZ square ``size`` across at y = 0, normal +y, in ``segments``² cells."""
    t = np.linspace(-size / 2.0, size / 2.0, segments + 1)
    x, z = np.meshgrid(t, t, indexing="xy")
    pos = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], 1)
    nrm = np.tile([0.0, 1.0, 0.0], (x.size, 1))
    uv = np.stack([(x.ravel() / size) + 0.5, 0.5 - (z.ravel() / size)], 1)
    return _mesh(pos, nrm, uv, _grid(segments, segments), "plane", material)


def make_cube(size: float = 1.0, material=None) -> MeshData:
    """A cube ``size`` across with flat faces (24 vertices) and a 0..1 UV square per face."""
    pos, nrm, uv, idx = [], [], [], []
    h = size / 2.0
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            base = len(pos)
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append(n * h + u * su * h + v * sv * h)
                nrm.append(n)
                uv.append(((su + 1) / 2.0, (sv + 1) / 2.0))
            idx += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return _mesh(pos, nrm, uv, idx, "cube", material)


def _revolve(profile: np.ndarray, normals: np.ndarray, segments: int, name: str, material,
             v_coords: np.ndarray | None = None) -> MeshData:
    """Revolve a (radius, y) profile and its 2D normals around the y axis."""
    rings = len(profile)
    phi = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    cos, sin = np.cos(phi), np.sin(phi)
    r, y = profile[:, 0:1], profile[:, 1:2]
    pos = np.stack([r * sin, np.repeat(y, segments + 1, 1), r * cos], -1).reshape(-1, 3)
    nr, ny = normals[:, 0:1], normals[:, 1:2]
    nrm = np.stack([nr * sin, np.repeat(ny, segments + 1, 1), nr * cos], -1).reshape(-1, 3)
    nrm = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    v = v_coords if v_coords is not None else np.linspace(1.0, 0.0, rings)
    uu, vv = np.meshgrid(phi / (2.0 * math.pi), v, indexing="xy")
    uv = np.stack([uu.ravel(), vv.ravel()], 1)
    return _mesh(pos, nrm, uv, _grid(rings - 1, segments), name, material)


def _merge(parts: list[MeshData], name: str, material=None) -> MeshData:
    pos, nrm, uv, idx, base = [], [], [], [], 0
    for m in parts:
        pos.append(m.positions)
        nrm.append(m.normals)
        uv.append(m.texcoords)
        idx.append(m.indices + base)
        base += len(m.positions)
    return MeshData(np.vstack(pos), np.vstack(nrm), np.vstack(idx).astype(np.uint32), np.vstack(uv),
                    None, None, material or DEFAULT_MATERIAL, name)


def make_sphere(radius: float = 0.5, rings: int = 24, segments: int = 48, material=None) -> MeshData:
    """A UV sphere."""
    theta = np.linspace(0.0, math.pi, rings + 1)
    n = np.stack([np.sin(theta), np.cos(theta)], 1)
    return _revolve(n * radius, n, segments, "sphere", material)


def make_torus(major: float = 0.35, minor: float = 0.15, rings: int = 24, segments: int = 48,
               material=None) -> MeshData:
    """A torus around the y axis (lying flat), ``major`` + ``minor`` wide in each half."""
    a = np.linspace(0.0, 2.0 * math.pi, rings + 1)
    n = np.stack([np.cos(a), np.sin(a)], 1)
    profile = np.stack([major + minor * n[:, 0], minor * n[:, 1]], 1)
    return _revolve(profile, n, segments, "torus", material)


def _disc(radius: float, y: float, up: bool, segments: int) -> MeshData:
    phi = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    ring = np.stack([radius * np.sin(phi), np.full_like(phi, y), radius * np.cos(phi)], 1)
    pos = np.vstack([[0.0, y, 0.0], ring])
    ny = 1.0 if up else -1.0
    nrm = np.tile([0.0, ny, 0.0], (len(pos), 1))
    uv = np.vstack([[0.5, 0.5], np.stack([0.5 + 0.5 * np.sin(phi), 0.5 + 0.5 * np.cos(phi)], 1)])
    idx = [(0, i + 1, i + 2) for i in range(segments)]
    return _mesh(pos, nrm, uv, idx, "disc")


def make_cylinder(radius: float = 0.5, height: float = 1.0, segments: int = 48, material=None) -> MeshData:
    """A capped cylinder along y."""
    h = height / 2.0
    side = _revolve(np.array([[radius, h], [radius, -h]]), np.array([[1.0, 0.0], [1.0, 0.0]]), segments,
                    "side", None)
    return _merge([side, _disc(radius, h, True, segments), _disc(radius, -h, False, segments)],
                  "cylinder", material)


def make_cone(radius: float = 0.5, height: float = 1.0, segments: int = 48, material=None) -> MeshData:
    """A cone along y with its tip at +height/2 and a capped base."""
    h = height / 2.0
    slope = np.array([height, radius]) / math.hypot(height, radius)
    side = _revolve(np.array([[0.0, h], [radius, -h]]), np.array([slope, slope]), segments, "side", None)
    return _merge([side, _disc(radius, -h, False, segments)], "cone", material)


def make_capsule(radius: float = 0.25, height: float = 1.0, rings: int = 12, segments: int = 48,
                 material=None) -> MeshData:
    """A capsule along y, ``height`` tall in all (two hemispheres joined by a cylinder)."""
    half = max(height / 2.0 - radius, 0.0)
    top = np.linspace(0.0, math.pi / 2.0, rings + 1)
    bottom = np.linspace(math.pi / 2.0, math.pi, rings + 1)
    n = np.vstack([np.stack([np.sin(top), np.cos(top)], 1), np.stack([np.sin(bottom), np.cos(bottom)], 1)])
    offset = np.concatenate([np.full(rings + 1, half), np.full(rings + 1, -half)])
    profile = np.stack([n[:, 0] * radius, n[:, 1] * radius + offset], 1)
    v = 0.5 + profile[:, 1] / max(height, 1e-6)
    return _revolve(profile, n, segments, "capsule", material, v_coords=v)


def make_primitive(name: str, material=None) -> MeshData:
    """A built-in primitive by name (one of ``codegen.paths.PRIMITIVE_MODELS``)."""
    makers = {"plane": lambda: make_plane(1.0, 8, material), "cube": lambda: make_cube(1.0, material),
              "sphere": lambda: make_sphere(0.5, material=material),
              "torus": lambda: make_torus(material=material), "cylinder": lambda: make_cylinder(material=material),
              "cone": lambda: make_cone(material=material), "capsule": lambda: make_capsule(material=material)}
    if name not in makers:
        raise RenderError(f"built-in model 'builtin:{name}' does not exist; expected one of "
                          f"{', '.join(BUILTIN_PREFIX + n for n in BUILTIN_MODELS)}")
    mesh = makers[name]()
    mesh.name = name
    return mesh


def _material(name, diffuse, shininess=32.0, specular=(0.5, 0.5, 0.5)) -> Material:
    return Material(name=name, diffuse=diffuse, ambient=tuple(0.25 * c for c in diffuse),
                    specular=specular, shininess=shininess)


def default_scene_meshes() -> list[tuple[MeshData, np.ndarray]]:
    """The meshes of ``builtin:default`` with their model matrices.

    A 12×12 ground plane and five objects standing on it at different
    depths (so depth of field has near and far things), with contact points
    and gaps for ambient occlusion, and room behind them for the shadows of
    a light at (10, 10, 10).
    """
    ground = make_plane(12.0, 12, _material("ground", (0.75, 0.75, 0.72), 8.0, (0.1, 0.1, 0.1)))
    items = [
        (ground, model_matrix()),
        (make_sphere(0.6, material=_material("red", (0.8, 0.2, 0.15), 64.0)), model_matrix((-1.3, 0.6, 0.2))),
        (make_cube(0.9, _material("blue", (0.2, 0.35, 0.8), 16.0)), model_matrix((0.3, 0.45, -0.6), (0, 30, 0))),
        (make_torus(0.4, 0.16, material=_material("gold", (0.85, 0.65, 0.2), 96.0)),
         model_matrix((1.5, 0.56, 0.4), (90, 0, 0))),
        (make_cylinder(0.35, 1.6, material=_material("green", (0.25, 0.7, 0.3), 24.0)),
         model_matrix((-0.6, 0.8, -2.4))),
        (make_cone(0.35, 0.8, material=_material("white", (0.9, 0.9, 0.9), 32.0)), model_matrix((0.5, 0.4, 1.6))),
    ]
    for (mesh, _), name in zip(items, ("ground", "sphere", "cube", "torus", "cylinder", "cone")):
        mesh.name = name
    return items
