"""``passgraph render --scene FILE``: a model file of any size and place stands on the built-in ground,
fills a good part of the frame and casts its shadow where the light says.

Each test writes a model far from the origin, in units of its own (tiny
boxes, and a bunny-like figure of spheres a hundred units tall), and renders
the shadow-mapping example with it, in its own process as a user runs it.
"Model pixels" are those that differ from a render of the same ground seen
by the same fitted camera and lit by the same light without the model (a
copy of the example whose scene is that ground and whose viewer camera
stands where the fitting put it). The shadow is found by geometry: ground
points whose way to the spot light passes through the inner half of the
fitted model's box are in its shadow; those the viewer sees past the model
must be clearly darker than without it, and lit ground points away from the
model must stay as they were.
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from codegen.ir import CameraSpec
from renderer.camera import Camera
from renderer.fitting import builtin_stage, fit_placement, fit_viewer

pytestmark = pytest.mark.gl

ROOT = Path(__file__).resolve().parents[2]
SHADOW = ROOT / "examples" / "shadow_mapping.json"
SIZE = (160, 120)
TINY, FAR = 0.01, np.array([50.0, 20.0, 0.0])


# ---------------------------------------------------------------- model files

def _box(extents=(1.0, 1.0, 1.0)):
    """A box centred at the origin: 24 vertices (positions, normals, uvs) and 12 counter-clockwise triangles."""
    half = np.asarray(extents, np.float64) / 2.0
    pos, nrm, uv, faces = [], [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            base = len(pos)
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append((n + u * su + v * sv) * half)
                nrm.append(n)
                uv.append(((su + 1) / 2.0, (sv + 1) / 2.0))
            faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.array(pos), np.array(nrm), np.array(uv), np.array(faces)


def _far_and_tiny(pos):
    return pos * TINY + FAR


def _checker_png(path: Path) -> None:
    from PIL import Image

    cells = (np.indices((8, 8)).sum(axis=0) % 2).astype(bool)
    rgb = np.where(cells[..., None], [230, 90, 30], [40, 90, 220]).astype(np.uint8)
    Image.fromarray(rgb, "RGB").resize((64, 64), Image.NEAREST).save(path)


def write_obj(folder: Path) -> tuple[Path, np.ndarray]:
    """A textured cube: cube.obj naming cube.mtl naming checker.png."""
    pos, nrm, uv, faces = _box()
    _checker_png(folder / "checker.png")
    (folder / "cube.mtl").write_text("newmtl checker\nKd 1 1 1\nmap_Kd checker.png\n")
    lines = ["mtllib cube.mtl", "usemtl checker"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in _far_and_tiny(pos)]
    lines += [f"vn {x} {y} {z}" for x, y, z in nrm]
    lines += [f"vt {s} {t}" for s, t in uv]
    lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in face) for face in faces]
    path = folder / "cube.obj"
    path.write_text("\n".join(lines) + "\n")
    return path, _box_bounds(_far_and_tiny(pos))


def write_gltf(folder: Path) -> tuple[Path, np.ndarray]:
    """A textured box 0.8 × 1 × 0.5: box.gltf with its buffer in box.bin and its image in checker.png."""
    pos, nrm, uv, faces = _box((0.8, 1.0, 0.5))
    pos = _far_and_tiny(pos)
    _checker_png(folder / "checker.png")
    arrays = [pos.astype(np.float32), nrm.astype(np.float32), uv.astype(np.float32), faces.astype(np.uint32)]
    blob, views = b"", []
    for a in arrays:
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": a.nbytes})
        blob += a.tobytes()
    (folder / "box.bin").write_bytes(blob)
    n = len(pos)
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                                    "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}],
        "textures": [{"source": 0}], "images": [{"uri": "checker.png"}],
        "buffers": [{"uri": "box.bin", "byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3",
             "min": pos.min(axis=0).tolist(), "max": pos.max(axis=0).tolist()},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5125, "count": faces.size, "type": "SCALAR"},
        ],
    }
    path = folder / "box.gltf"
    path.write_text(json.dumps(doc))
    return path, _box_bounds(pos)


def write_ply(folder: Path) -> tuple[Path, np.ndarray]:
    """A sphere with vertex colours, binary PLY."""
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.5)
    mesh.apply_scale(TINY)
    mesh.apply_translation(FAR)
    mesh.visual.vertex_colors = np.tile([200, 200, 60, 255], (len(mesh.vertices), 1)).astype(np.uint8)
    path = folder / "ball.ply"
    mesh.export(path)
    return path, _box_bounds(np.asarray(mesh.vertices))


def write_stl(folder: Path) -> tuple[Path, np.ndarray]:
    """A box twice as tall as wide, binary STL."""
    import trimesh

    mesh = trimesh.creation.box(extents=(1.0, 2.0, 1.0))
    mesh.apply_scale(TINY)
    mesh.apply_translation(FAR)
    path = folder / "tower.stl"
    mesh.export(path)
    return path, _box_bounds(np.asarray(mesh.vertices))


#: The bunny-like figure: (radius, centre, stretch, subdivisions) of each ellipsoid, in its own units before
#: BUNNY_SIZE: body, head, tail and two ears.
BUNNY_PARTS = (
    (1.0, (0.0, 1.0, 0.0), (1.3, 1.0, 1.0), 3),
    (0.6, (1.1, 1.8, 0.0), (1.0, 1.0, 1.0), 3),
    (0.3, (-1.35, 1.2, 0.0), (1.0, 1.0, 1.0), 2),
    (0.3, (1.05, 2.55, -0.22), (0.45, 1.3, 0.6), 2),
    (0.3, (1.05, 2.55, 0.22), (0.45, 1.3, 0.6), 2),
)
BUNNY_SIZE, BUNNY_AT = 37.0, FAR * 10


def write_bunny(folder: Path) -> tuple[Path, np.ndarray]:
    """A bunny-like figure of ellipsoids (:data:`BUNNY_PARTS`), about 110 units tall and far away, OBJ."""
    import trimesh

    parts = []
    for radius, centre, stretch, subdivisions in BUNNY_PARTS:
        part = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
        part.apply_scale(stretch)
        part.apply_translation(centre)
        parts.append(part)
    mesh = trimesh.util.concatenate(parts)
    mesh.apply_scale(BUNNY_SIZE)
    mesh.apply_translation(BUNNY_AT)
    path = folder / "bunny.obj"
    mesh.export(path)
    return path, _box_bounds(np.asarray(mesh.vertices))


def _box_bounds(points) -> np.ndarray:
    points = np.asarray(points, np.float64)
    return np.stack([points.min(axis=0), points.max(axis=0)])


WRITERS = {"obj": write_obj, "gltf": write_gltf, "ply": write_ply, "stl": write_stl, "bunny": write_bunny}


# ---------------------------------------------------------------- rendering and looking

def _render_all(jobs: dict[str, list[str]], folder: Path, graphs: dict[str, Path]) -> dict[str, np.ndarray]:
    """Render the example once per job (name -> extra arguments), and each of ``graphs`` (name -> graph file),
    in one process of their own, as a user runs them."""
    from PIL import Image

    size = ["--size", f"{SIZE[0]}x{SIZE[1]}"]
    argv = {name: ["render", str(SHADOW), *size, "-o", str(folder / f"{name}.png"), *extra]
            for name, extra in jobs.items()}
    argv.update({name: ["render", str(graph), *size, "-o", str(folder / f"{name}.png")]
                 for name, graph in graphs.items()})
    # one process for all: starting Python and the renderer once keeps the test quick
    script = ("import json, sys\nfrom nodegraph import cli\n"
              "sys.exit(max(cli.main(a) for a in json.loads(sys.argv[1]).values()))")
    proc = subprocess.run([sys.executable, "-c", script, json.dumps(argv)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    images = {}
    for name in argv:
        with Image.open(folder / f"{name}.png") as im:
            images[name] = np.asarray(im.convert("RGB"), np.float64) / 255.0
    return images


def _example_node(kind: str) -> dict:
    nodes = json.loads(SHADOW.read_text())["nodes"]
    (params,) = [n.get("params", {}) for n in nodes.values() if n["type"] == kind and
                 n.get("params", {}).get("mode", "viewer") == "viewer"]
    return params


def _viewer_spec() -> CameraSpec:
    viewer = _example_node("camera")
    return CameraSpec("viewer", position=tuple(viewer["position"]), target=tuple(viewer.get("target", (0, 0, 0))),
                      fov_deg=viewer["fov_deg"], near=viewer["near"], far=viewer["far"])


def fitted(bounds, scale=None):
    """Where ``render --scene`` puts a model of these bounds: its placed box and the fitted viewer camera."""
    placement = fit_placement(bounds[0], bounds[1], builtin_stage(), scale)
    lo = bounds[0] * placement.scale + placement.translate
    hi = bounds[1] * placement.scale + placement.translate
    return lo, hi, fit_viewer(_viewer_spec(), lo, hi, SIZE[0] / SIZE[1])


def write_reference(folder: Path, camera: CameraSpec) -> Path:
    """The example with the built-in ground alone for its scene and its viewer camera where ``camera`` stands."""
    stage = builtin_stage()
    middle, size = (stage.ground_lo + stage.ground_hi) / 2, stage.ground_hi - stage.ground_lo
    graph = json.loads(SHADOW.read_text())
    graph["nodes"]["scene"]["params"]["models"] = [
        {"source": "builtin:plane", "translate": [float(middle[0]), stage.ground_height, float(middle[2])],
         "scale": [float(size[0]), 1.0, float(size[2])]}]
    viewer = next(n for n in graph["nodes"].values() if n["type"] == "camera" and n["params"].get("mode") == "viewer")
    viewer["params"].update(position=list(camera.position), target=list(camera.target), near=camera.near,
                            far=camera.far)
    path = folder / "reference.json"
    path.write_text(json.dumps(graph))
    return path


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """Each model file written to a folder of its own; per model the render and its reference without the model.

    The OBJ cube is also rendered at its own size (``--scene-scale 1``).
    """
    root = tmp_path_factory.mktemp("framing")
    models, jobs, graphs = {}, {}, {}
    for kind, write in WRITERS.items():
        folder = root / kind
        folder.mkdir()
        models[kind] = write(folder)
        jobs[kind] = ["--scene", str(models[kind][0])]
        graphs[f"{kind}_ground"] = write_reference(folder, fitted(models[kind][1])[2])
    jobs["own_size"] = ["--scene", str(models["obj"][0]), "--scene-scale", "1"]
    own = root / "own_size"
    own.mkdir()
    graphs["own_size_ground"] = write_reference(own, fitted(models["obj"][1], 1.0)[2])
    return models, _render_all(jobs, root, graphs)


def _hits_box(start, end, lo, hi) -> np.ndarray:
    """Per row: whether the segment start -> end passes through the box lo..hi (slab test)."""
    start, end = np.asarray(start, np.float64), np.asarray(end, np.float64)
    d = end - start
    moving = d != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (lo - start) / d, (hi - start) / d
    near = np.max(np.where(moving, np.minimum(t0, t1), -np.inf), axis=1)
    far = np.min(np.where(moving, np.maximum(t0, t1), np.inf), axis=1)
    # a segment parallel to a slab passes only if it lies within it
    within = np.all(moving | ((start >= lo) & (start <= hi)), axis=1)
    return within & (near <= far) & (far > 1e-6) & (near < 1.0 - 1e-6)


def _hits_ellipsoid(start, end, centre, axes) -> np.ndarray:
    """Per row: whether the segment start -> end passes through the ellipsoid (centre, semi-axes)."""
    q0 = (np.asarray(start, np.float64) - centre) / axes
    dq = (np.asarray(end, np.float64) - np.asarray(start, np.float64)) / axes
    a, b, c = np.sum(dq * dq, axis=1), 2 * np.sum(q0 * dq, axis=1), np.sum(q0 * q0, axis=1) - 1
    disc = b * b - 4 * a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    t0, t1 = (-b - root) / (2 * a), (-b + root) / (2 * a)
    return (disc >= 0) & (t1 > 1e-6) & (t0 < 1.0 - 1e-6)


def solids(kind: str, bounds, grow: float = 1.0):
    """The fitted model as solids, each grown about its centre by ``grow``: a test ``(start, end) -> hits``.

    The boxes fill their box, so the box stands for them; the ball is the sphere in its box; the bunny
    is its ellipsoids, placed as the fitting places the mesh written from them.
    """
    placement = fit_placement(bounds[0], bounds[1], builtin_stage())
    scale, translate = placement.scale, np.asarray(placement.translate)
    lo, hi = bounds[0] * scale + translate, bounds[1] * scale + translate
    middle, half = (lo + hi) / 2, (hi - lo) / 2 * grow
    if kind == "ply":
        return lambda start, end: _hits_ellipsoid(start, end, middle, half)
    if kind != "bunny":
        return lambda start, end: _hits_box(start, end, middle - half, middle + half)
    parts = [((np.asarray(centre) * BUNNY_SIZE + BUNNY_AT) * scale + translate,
              np.asarray(stretch) * radius * BUNNY_SIZE * scale * grow)
             for radius, centre, stretch, _ in BUNNY_PARTS]
    return lambda start, end: np.any([_hits_ellipsoid(start, end, c, a) for c, a in parts], axis=0)


def _to_pixels(points, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    clip = np.c_[points, np.ones(len(points))] @ camera.view_projection(SIZE[0] / SIZE[1]).T
    ndc = clip[:, :3] / clip[:, 3:4]
    x = np.floor((ndc[:, 0] + 1) / 2 * SIZE[0]).astype(int)
    y = np.floor((1 - ndc[:, 1]) / 2 * SIZE[1]).astype(int)
    keep = (clip[:, 3] > 0) & (x >= 0) & (x < SIZE[0]) & (y >= 0) & (y < SIZE[1])
    return keep, np.stack([y, x], 1)


def coverage(images, kind: str) -> float:
    """The share of the frame where the render with the model differs from its reference without it."""
    return float(np.mean(np.max(np.abs(images[kind] - images[f"{kind}_ground"]), axis=2) > 8 / 255))


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_a_far_model_is_framed_on_the_ground_and_casts_its_shadow(kind, renders):
    models, images = renders
    _, bounds = models[kind]
    shown, ground = images[kind], images[f"{kind}_ground"]

    # the model (and its shadow) fill a good part of the frame, and leave the ground around them in view
    # (measured: the bunny 22%, the ball 24%, the tower 28%, the cube 53%, the glTF box 56%)
    share = coverage(images, kind)
    assert 0.2 < share < 0.6, f"{share:.1%} of the pixels show the model or its shadow"

    # where the light says the shadow falls, the ground the viewer sees past the model got darker
    _, _, viewer = fitted(bounds)
    light = np.array(json.loads(SHADOW.read_text())["nodes"]["light"]["params"]["position"], np.float64)
    camera = Camera.from_spec(viewer)
    eye = camera.eye
    gx, gz = np.meshgrid(np.linspace(-4, 4, 321), np.linspace(-5, 3, 321))
    points = np.stack([gx.ravel(), np.zeros(gx.size), gz.ravel()], 1)
    towards_light = np.broadcast_to(light, points.shape)
    # in the shadow of the model shrunk by a fifth (the shadow map's edges are soft); lit past it grown by a
    # third; seen past the model grown by a tenth
    shadowed = solids(kind, bounds, 0.8)(points, towards_light)
    lit = ~solids(kind, bounds, 4 / 3)(points, towards_light)
    seen = ~solids(kind, bounds, 1.1)(np.broadcast_to(eye, points.shape), points)
    on_screen, pixels = _to_pixels(points, camera)

    def brightness(image, chosen):
        rows, cols = np.unique(pixels[chosen & seen & on_screen], axis=0).T
        return image[rows, cols].mean(axis=1), len(rows)

    dark_with, count = brightness(shown, shadowed)
    dark_without, _ = brightness(ground, shadowed)
    assert count >= 15, f"only {count} shadow pixels in view"
    assert np.mean(dark_with) < 0.7 * np.mean(dark_without), (np.mean(dark_with), np.mean(dark_without))
    lit_with, lit_count = brightness(shown, lit)
    lit_without, _ = brightness(ground, lit)
    assert lit_count > 1000
    assert np.mean(np.abs(lit_with - lit_without)) < 0.02


def test_the_viewer_camera_looks_at_the_model_from_the_examples_direction(renders):
    models, _ = renders
    lo, hi, viewer = fitted(models["bunny"][1])
    example = _viewer_spec()
    np.testing.assert_allclose(viewer.target, (lo + hi) / 2)
    before = np.subtract(example.position, example.target)
    after = np.subtract(viewer.position, viewer.target)
    np.testing.assert_allclose(after / np.linalg.norm(after), before / np.linalg.norm(before), atol=1e-12)
    assert viewer.fov_deg == example.fov_deg


def test_an_obj_kept_at_its_own_size_is_framed_as_closely(renders):
    models, images = renders
    lo, hi, _ = fitted(models["obj"][1], 1.0)
    np.testing.assert_allclose(hi - lo, [0.01, 0.01, 0.01], rtol=1e-5)  # 0.01 units across, as written
    # the camera frames the tiny cube as it frames the fitted one: about the same share of the frame
    own, fit = coverage(images, "own_size"), coverage(images, "obj")
    assert 0.5 * fit < own < 1.5 * fit, (own, fit)
