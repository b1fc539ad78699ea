"""Cube textures: the six faces, the camera that renders each, and which passes may write a cube.

A cube texture (:attr:`codegen.ir.TextureSpec.is_cube`) has six square
faces in GL's order (``GL_TEXTURE_CUBE_MAP_POSITIVE_X + i``): +x, -x, +y,
-y, +z, -z. A 3D pass whose colour outputs are cube textures runs once per
face; face ``i`` is drawn through a camera with a 90-degree field of view
and a square frame, standing at the pass camera's position and looking
along :data:`FACES` ``[i].forward`` with ``up`` its up vector — GL's cube
map convention, so the texel a shader reads with ``texture(cube, d)`` is the
one the face camera saw in direction ``d``. The near and far planes are the
pass camera's. The renderer (``renderer.cube_targets``) and ``plan.json``
(docs/plan.md) both read these tables. No OpenGL here.
"""

from __future__ import annotations

from dataclasses import dataclass

@dataclass(frozen=True)
class Face:
    """One face of a cube texture: its name and the direction and up vector of its camera."""

    name: str
    forward: tuple[float, float, float]
    up: tuple[float, float, float]


#: the six faces in GL's order, with the camera GL's cube map convention gives each
FACES = (
    Face("+x", (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    Face("-x", (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    Face("+y", (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    Face("-y", (0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),
    Face("+z", (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),
    Face("-z", (0.0, 0.0, -1.0), (0.0, -1.0, 0.0)),
)
#: the field of view of every face camera, degrees (with a square frame it covers one face exactly)
FACE_FOV_DEG = 90.0


def cube_pass_problem(p) -> str | None:
    """Why pass ``p`` (a :class:`codegen.ir.Pass`) cannot write the cube textures it targets, or None.

    A pass writes cubes only when it is a 3D pass whose every colour output
    is a rendered cube of one size and it has no depth target of its own
    (each face gets the private depth buffer, cleared before every face).
    """
    cubes = [o.texture for o in p.outputs if o.texture.is_cube]
    if not cubes:
        return None
    names = ", ".join(f"'{t.name}'" for t in cubes)
    if p.kind != "3d":
        return (f"pass '{p.name}' writes cube texture {names}: a cube is rendered face by face through a camera, "
                f"so only a pass3d may write it")
    loaded = [t.name for t in cubes if t.loaded]
    if loaded:
        return f"pass '{p.name}' writes cube texture '{loaded[0]}', which is loaded from images: no pass may write it"
    flat = [o.texture.name for o in p.outputs if not o.texture.is_cube]
    if flat:
        return (f"pass '{p.name}' writes cube texture {names} and 2D texture '{flat[0]}': a pass drawing six faces "
                f"writes only cube textures")
    if len({t.size for t in cubes}) > 1:
        return f"pass '{p.name}' writes cube textures of different sizes ({names})"
    if p.depth is not None:
        return (f"pass '{p.name}' writes cube texture {names} and depth texture '{p.depth.name}': a cube pass "
                f"tests depth in a private buffer of its own; store distance in a float cube instead")
    return None


def is_cube_pass(p) -> bool:
    """True for a pass that draws six faces (its outputs are cube textures)."""
    return any(o.texture.is_cube for o in p.outputs)

