"""Model files: OBJ (with MTL and texture maps), glTF/GLB, PLY, STL and OFF read through trimesh.

:func:`load_model_file` gives :class:`~renderer.mesh.MeshData` (normals
generated where missing) with a :class:`~renderer.materials.Material` each.

Every file a model reaches is opened through the model's
:class:`codegen.paths.PathPolicy` (``ModelSpec.paths``): the model file
itself, and through a trimesh resolver of our own every file it names (an
OBJ's MTL library and texture maps, glTF buffers and images, a PLY's
texture). A name the policy refuses ends the load with a
:class:`~codegen.errors.RenderError` naming the model and the name; nothing
here joins a folder and a name any other way.

This module never imports moderngl (nor any GUI): it reads files into
numpy arrays, and uploading is :class:`renderer.scene.GpuScene`'s.
"""

from __future__ import annotations

import contextlib
import logging
from pathlib import Path

import numpy as np

from codegen.errors import RenderError
from codegen.paths import ANYWHERE, PathPolicy, PathRefused, file_problem, shown
from renderer.materials import DEFAULT_MATERIAL, Material, TextureLayer
from renderer.mesh import MeshData, crease_normals

MODEL_SUFFIXES = {".obj": "obj", ".gltf": "gltf", ".glb": "glb", ".ply": "ply", ".stl": "stl", ".off": "off"}


def _color(value, default):
    """An RGB colour as floats: integer values are 0..255 bytes, float values are taken as they are.

    Float colours (MTL's ``Kd``/``Ke``, glTF's factors) may exceed 1 (HDR
    emission); only the type tells bytes from floats, never the size.
    """
    if value is None:
        return default
    raw = np.asarray(value)
    if raw.dtype.kind in "US":       # numbers still as text (trimesh keeps unknown MTL keys so)
        raw = raw.astype(np.float64)
    arr = raw.astype(np.float64).ravel()
    if arr.size == 0:
        return default
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    if raw.dtype.kind in "uib":
        arr = arr / 255.0
    return tuple(float(x) for x in arr[:3])


def _mtl_color(extra: dict, key: str, fallback):
    """An MTL colour from the file's own numbers (trimesh keeps them under the lower-case key).

    trimesh also stores ``Kd``/``Ka``/``Ks`` as RGBA bytes, clipped to 1 and
    rounded to 8 bits; the file's floats are preferred.
    """
    value = extra.get(key)
    if value is None:
        return fallback
    try:
        return _color([float(x) for x in np.asarray(value).ravel()], fallback)
    except (TypeError, ValueError):
        return fallback


def _pil_layer(image) -> TextureLayer:
    return TextureLayer(pixels=np.asarray(image.convert("RGBA"), dtype=np.uint8).copy())


# MTL keys trimesh keeps as extra arguments -> our texture kinds.
_MTL_MAPS = {"map_ka": "ambient", "map_ks": "specular", "map_ke": "emissive", "map_ns": "shininess",
             "map_d": "alpha", "map_bump": "normal", "bump": "normal", "norm": "normal", "disp": "height",
             "map_disp": "height"}

# Options a texture statement of an MTL file may put before its file name,
# with how many values each takes (least, most): the MTL specification's list.
_MTL_MAP_OPTIONS = {"-blendu": (1, 1), "-blendv": (1, 1), "-bm": (1, 1), "-boost": (1, 1), "-cc": (1, 1),
                    "-clamp": (1, 1), "-imfchan": (1, 1), "-mm": (2, 2), "-o": (1, 3), "-s": (1, 3),
                    "-t": (1, 3), "-texres": (1, 1), "-type": (1, 1)}


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def mtl_map_file(arguments: str) -> str:
    """The file name of an MTL texture statement's arguments, past its options.

    Examples
    --------
    >>> mtl_map_file("-bm 0.5 -s 2 2 maps/bump.png")
    'maps/bump.png'
    >>> mtl_map_file("brick wall.png")
    'brick wall.png'
    """
    words = arguments.split()
    i = 0
    while i < len(words) and words[i].lower() in _MTL_MAP_OPTIONS:
        least, most = _MTL_MAP_OPTIONS[words[i].lower()]
        i += 1
        taken = 0
        while i < len(words) and taken < most and (taken < least or _is_number(words[i])):
            i += 1
            taken += 1
    return " ".join(words[i:])


class _ModelFiles:
    """The files one model names, each through the model's path policy; trimesh's resolver for the model.

    trimesh asks a resolver for every file a model file names (``get``):
    an OBJ's ``mtllib``, the ``map_Kd`` of its MTL (options included), glTF
    buffers and images by URI (``data:`` URIs it decodes itself), a PLY's
    texture. Names are taken from the model's folder. trimesh swallows some
    errors of a resolver (a missing MTL or texture is skipped), so each
    refusal is also kept in ``refused`` and the load ends with the first.
    """

    def __init__(self, model: Path, paths: PathPolicy):
        self.folder = model.parent
        self.paths = paths
        self.file_name = model.name        # trimesh names unnamed geometry after it
        root = paths.root
        self.model_name = model.relative_to(root) if root is not None and model.is_relative_to(root) else model
        self.refused: list[str] = []

    def path(self, name: str) -> Path:
        """The file ``name`` leads to; refused (and noted) when the policy says no."""
        try:
            return self.paths.resolve(name.strip(), self.folder)
        except PathRefused as exc:
            self.refused.append(exc.describe(f"model '{self.model_name}' refers to '{shown(name.strip())}', which"))
            raise

    def get(self, name: str) -> bytes:
        """The bytes of the file ``name``; FileNotFoundError when it is missing (trimesh then skips it)."""
        if name.lstrip().startswith("-"):       # map_Kd reaches here with its options
            name = mtl_map_file(name) or name
        if not name.strip():                    # nothing named: nothing to refuse, and nothing to read
            raise FileNotFoundError(2, "no file named", name)
        path = self.path(name)
        if not path.is_file():
            raise FileNotFoundError(2, "no such file", str(path))
        return path.read_bytes()

    __getitem__ = get


def _material_from_trimesh(visual, files: _ModelFiles, name: str) -> Material:
    import trimesh

    mat = getattr(visual, "material", None)
    if mat is None:
        return DEFAULT_MATERIAL
    out = Material(name=getattr(mat, "name", None) or name)
    if isinstance(mat, trimesh.visual.material.PBRMaterial):
        factor = mat.baseColorFactor
        out.diffuse = _color(factor, (1.0, 1.0, 1.0))
        if factor is not None:
            alpha = np.asarray(factor, dtype=np.float64).ravel()[3]
            out.alpha = float(alpha / 255.0 if np.asarray(factor).dtype.kind in "ui" else alpha)
        out.ambient = tuple(0.2 * c for c in out.diffuse)
        rough = 1.0 if mat.roughnessFactor is None else float(mat.roughnessFactor)
        out.shininess = float(min(256.0, 2.0 / max(rough, 0.05) ** 4 - 2.0)) if rough < 1.0 else 4.0
        out.specular = (0.04, 0.04, 0.04)
        out.emissive = _color(mat.emissiveFactor, (0.0, 0.0, 0.0))
        for attr, kind in (("baseColorTexture", "diffuse"), ("normalTexture", "normal"),
                           ("emissiveTexture", "emissive")):
            image = getattr(mat, attr, None)
            if image is not None:
                out.textures[kind] = [_pil_layer(image)]
        return out
    extra = getattr(mat, "kwargs", {}) or {}
    out.diffuse = _mtl_color(extra, "kd", _color(getattr(mat, "diffuse", None), out.diffuse))
    out.ambient = _mtl_color(extra, "ka", _color(getattr(mat, "ambient", None), out.ambient))
    out.specular = _mtl_color(extra, "ks", _color(getattr(mat, "specular", None), out.specular))
    gloss = getattr(mat, "glossiness", None)
    if gloss is not None:
        out.shininess = float(np.asarray(gloss).ravel()[0])
    if getattr(mat, "image", None) is not None:
        out.textures["diffuse"] = [_pil_layer(mat.image)]
    for key, kind in _MTL_MAPS.items():
        value = extra.get(key)
        if value and kind not in out.textures:
            # trimesh keeps the statement's words, options (such as "-bm 1.0") first.
            words = value if isinstance(value, (list, tuple)) else [value]
            file = mtl_map_file(" ".join(str(w) for w in words))
            path = files.path(file) if file else None
            if path is not None and path.is_file():
                out.textures[kind] = [TextureLayer(path=str(path))]
    if "d" in extra:
        try:
            out.alpha = float(extra["d"][0])
        except (TypeError, ValueError, IndexError):
            pass
    out.emissive = _mtl_color(extra, "ke", out.emissive)
    return out


def _mesh_from_trimesh(geometry, transform: np.ndarray, files: _ModelFiles, name: str) -> MeshData | None:
    import trimesh

    if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
        return None
    positions = np.asarray(geometry.vertices, dtype=np.float64)
    faces = np.asarray(geometry.faces, dtype=np.int64)
    # trimesh keeps normals read from the file in its cache; without any there,
    # its own would be smooth everywhere (a box would look rounded).
    has_normals = "vertex_normals" in geometry._cache
    normals = np.asarray(geometry.vertex_normals, dtype=np.float64) if has_normals else None
    visual = geometry.visual
    texcoords = colors = None
    material = DEFAULT_MATERIAL
    if isinstance(visual, trimesh.visual.TextureVisuals):
        if visual.uv is not None and len(visual.uv) == len(positions):
            texcoords = np.asarray(visual.uv, dtype=np.float32)[:, :2]
        material = _material_from_trimesh(visual, files, name)
    elif isinstance(visual, trimesh.visual.ColorVisuals):
        if visual.kind == "vertex":
            colors = np.asarray(visual.vertex_colors, dtype=np.float32) / 255.0
        elif visual.kind == "face":
            # Unshare vertices so each face keeps its own colour.
            face_colors = np.asarray(visual.face_colors, dtype=np.float32) / 255.0
            if normals is None:
                normals, faces, source = crease_normals(positions, faces)
                positions = positions[source]
            positions = positions[faces].reshape(-1, 3)
            normals = normals[faces].reshape(-1, 3)
            colors = np.repeat(face_colors, 3, axis=0)
            faces = np.arange(len(positions)).reshape(-1, 3)
    if normals is None:
        normals, faces, source = crease_normals(positions, faces)
        positions = positions[source]
        texcoords = texcoords[source] if texcoords is not None else None
        colors = colors[source] if colors is not None else None
    if not np.allclose(transform, np.identity(4)):
        positions = positions @ transform[:3, :3].T + transform[:3, 3]
        nm = np.linalg.inv(transform[:3, :3]).T
        normals = normals @ nm.T
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    return MeshData(positions.astype(np.float32), normals.astype(np.float32), faces.astype(np.uint32),
                    texcoords, colors, None, material, name)


@contextlib.contextmanager
def _quiet_trimesh():
    """trimesh logs tracebacks for fallbacks it handles itself (no scipy for smoothing normals):
    keep them off the user's terminal."""
    logger = logging.getLogger("trimesh")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def load_model_file(path: str | Path, paths: PathPolicy = ANYWHERE, folder: str | Path | None = None
                    ) -> list[MeshData]:
    """Read a model file (OBJ with MTL and textures, glTF/GLB, PLY, STL, OFF) into meshes.

    Parameters
    ----------
    path : path
        The model file.
    paths : PathPolicy
        Where the model file and every file it names may lie (default: anywhere).
    folder : path, optional
        What a relative ``path`` is relative to (default: the working folder).

    Raises
    ------
    RenderError
        The file is missing, has an unknown suffix, or cannot be parsed; the
        message names the file. Or the policy refuses the file or a file it
        names; the message names the model and the name it wrote.
    """
    import trimesh

    try:
        real = paths.resolve(str(path), Path.cwd() if folder is None else folder)
    except PathRefused as exc:
        raise RenderError(exc.describe(f"model file '{shown(str(path))}'")) from None
    problem = file_problem(real)
    if problem is not None:
        raise RenderError(f"model file '{real}' {problem}")
    suffix = Path(path).suffix       # the name given tells the format, not a link's target
    kind = MODEL_SUFFIXES.get(suffix.lower())
    if kind is None:
        raise RenderError(f"model file '{real}' has suffix '{suffix}'; expected one of "
                          f"{', '.join(sorted(MODEL_SUFFIXES))}")
    path = real
    files = _ModelFiles(real, paths)
    with _quiet_trimesh():
        try:
            # trimesh opens the file the policy let through (resolved: no link to
            # follow) and every file it names through ``files``.
            loaded = trimesh.load(str(path), file_type=kind, resolver=files, force="scene", process=False)
        except Exception as exc:  # trimesh's parsers raise many unrelated types on bad input
            if files.refused:     # a refused glTF buffer ends the load inside trimesh
                raise RenderError(files.refused[0]) from None
            raise RenderError(f"model file '{path}' cannot be read as {kind.upper()}: {exc}") from None
        if files.refused:         # trimesh skipped a refused MTL or image; the user must hear of it
            raise RenderError(files.refused[0])
        meshes = []
        try:
            for node in loaded.graph.nodes_geometry:
                transform, geom_name = loaded.graph[node]
                geometry = loaded.geometry.get(geom_name)
                mesh = _mesh_from_trimesh(geometry, np.asarray(transform, dtype=np.float64), files, str(geom_name))
                if mesh is not None:
                    meshes.append(mesh)
        except PathRefused:       # a texture map of the MTL that trimesh left to us
            raise RenderError(files.refused[0]) from None
    if not meshes:
        raise RenderError(f"model file '{path}' holds no triangles")
    return meshes
