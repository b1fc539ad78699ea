"""``passgraph render --scene FILE``: a model file of any size and place stands on the built-in ground,
fills a fair share of the frame and casts its shadow where the light says.

Each test writes a tiny model far from the origin (the worst case for a
model shown at its own size) and renders the shadow-mapping example with it,
in its own process as a user runs it. "Model pixels" are those that differ
from the same render with the model shrunk to nothing (``--scene-scale``
1e-9): same ground, same cameras, same light. The shadow is found by
geometry: ground points whose way to the spot light passes through the
inner half of the fitted model's box are in its shadow; those the viewer
sees past the model must be clearly darker than without it, and lit ground
points away from the model must stay as they were.
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from renderer.camera import Camera
from renderer.fitting import builtin_stage, fit_placement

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
    return path, _box_bounds(pos)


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


def _box_bounds(points) -> np.ndarray:
    points = np.asarray(points, np.float64)
    return np.stack([points.min(axis=0), points.max(axis=0)])


WRITERS = {"obj": write_obj, "gltf": write_gltf, "ply": write_ply, "stl": write_stl}


# ---------------------------------------------------------------- rendering and looking

def _render_all(jobs: dict[str, list[str]], folder: Path) -> dict[str, np.ndarray]:
    """Render the example once per job (name -> extra arguments) in one process of its own, as a user runs it."""
    from PIL import Image

    argv = {name: ["render", str(SHADOW), "--size", f"{SIZE[0]}x{SIZE[1]}", "-o", str(folder / f"{name}.png"),
                   *extra] for name, extra in jobs.items()}
    # one process for all: starting Python and the renderer once keeps the test quick
    script = ("import json, sys\nfrom nodegraph import cli\n"
              "sys.exit(max(cli.main(a) for a in json.loads(sys.argv[1]).values()))")
    proc = subprocess.run([sys.executable, "-c", script, json.dumps(argv)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    images = {}
    for name in jobs:
        with Image.open(folder / f"{name}.png") as im:
            images[name] = np.asarray(im.convert("RGB"), np.float64) / 255.0
    return images


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """Each model file written to a folder of its own, and the renders: fitted, ground alone, OBJ at its own size."""
    root = tmp_path_factory.mktemp("framing")
    models, jobs = {}, {}
    for kind, write in WRITERS.items():
        folder = root / kind
        folder.mkdir()
        models[kind] = write(folder)
        jobs[kind] = ["--scene", str(models[kind][0])]
    jobs["ground"] = ["--scene", str(models["obj"][0]), "--scene-scale", "1e-9"]
    jobs["own_size"] = ["--scene", str(models["obj"][0]), "--scene-scale", "1"]
    return models, _render_all(jobs, root)


def _example_node(kind: str) -> dict:
    nodes = json.loads(SHADOW.read_text())["nodes"]
    (params,) = [n.get("params", {}) for n in nodes.values() if n["type"] == kind and
                 n.get("params", {}).get("mode", "viewer") == "viewer"]
    return params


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


def _to_pixels(points, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    clip = np.c_[points, np.ones(len(points))] @ camera.view_projection(SIZE[0] / SIZE[1]).T
    ndc = clip[:, :3] / clip[:, 3:4]
    x = np.floor((ndc[:, 0] + 1) / 2 * SIZE[0]).astype(int)
    y = np.floor((1 - ndc[:, 1]) / 2 * SIZE[1]).astype(int)
    keep = (clip[:, 3] > 0) & (x >= 0) & (x < SIZE[0]) & (y >= 0) & (y < SIZE[1])
    return keep, np.stack([y, x], 1)


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_a_far_tiny_model_is_framed_on_the_ground_and_casts_its_shadow(kind, renders):
    models, images = renders
    _, bounds = models[kind]
    shown, ground = images[kind], images["ground"]

    # the model covers a fair share of the frame
    differs = np.max(np.abs(shown - ground), axis=2) > 8 / 255
    # (the slender STL tower, 0.8 wide, is the smallest at about 3%; kept at its own size a model
    # covers under 0.5%, and a model too large for the frame would cover most of it)
    assert 0.02 < differs.mean() < 0.6, f"{differs.mean():.1%} of the pixels show the model or its shadow"

    # where the light says the shadow falls, the ground the viewer sees past the model got darker
    placement = fit_placement(bounds[0], bounds[1], builtin_stage())
    lo = bounds[0] * placement.scale + placement.translate
    hi = bounds[1] * placement.scale + placement.translate
    middle, half = (lo + hi) / 2, (hi - lo) / 2
    light = np.array(json.loads(SHADOW.read_text())["nodes"]["light"]["params"]["position"], np.float64)
    viewer = _example_node("camera")
    eye = np.array(viewer["position"], np.float64)
    camera = Camera(eye=eye, target=np.array(viewer.get("target", (0, 0, 0)), np.float64),
                    up=np.array([0.0, 1.0, 0.0]), fov_deg=viewer["fov_deg"], near=viewer["near"], far=viewer["far"])
    gx, gz = np.meshgrid(np.linspace(-4, 4, 321), np.linspace(-5, 3, 321))
    points = np.stack([gx.ravel(), np.zeros(gx.size), gz.ravel()], 1)
    towards_light = np.broadcast_to(light, points.shape)
    shadowed = _hits_box(points, towards_light, middle - half / 2, middle + half / 2)
    lit = ~_hits_box(points, towards_light, middle - half * 1.5, middle + half * 1.5)
    seen = ~_hits_box(np.broadcast_to(eye, points.shape), points, lo, hi)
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


def test_an_obj_kept_at_its_own_size_covers_next_to_nothing(renders):
    _, images = renders
    differs = np.max(np.abs(images["own_size"] - images["ground"]), axis=2) > 8 / 255
    assert differs.mean() < 0.005  # 0.01 units across, seen from 5 units away
