"""Writes the small model and texture files the effect examples load (run from anywhere).

* ``brick.png`` / ``brick_spec.png``: a running-bond brick texture and its
  specular map (mortar is matt), 128 x 128;
* ``brick_cube.obj`` / ``.mtl``: a unit cube with one brick face per side,
  using both maps (a textured material for the lighting examples);
* ``lamp.obj`` / ``.mtl``: a small sphere with an emissive material, the
  light source that glow and bloom make shine.

The output is deterministic (seeded), so re-running it changes nothing.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent


def brick_textures(size: int = 128, seed: int = 4) -> tuple[Image.Image, Image.Image]:
    """The brick colour map and its specular map."""
    rng = np.random.default_rng(seed)
    rows, cols, mortar = 4, 2, 3
    h, w = size // rows, size // cols
    y, x = np.mgrid[0:size, 0:size]
    row = y // h
    shifted = (x + (row % 2) * (w // 2)) % size
    col = shifted // w
    in_mortar = ((y % h) < mortar) | ((shifted % w) < mortar)
    # one tint per brick, a little grain per texel
    tint = rng.uniform(0.8, 1.15, size=(rows, cols + 1))[row, col]
    grain = rng.normal(1.0, 0.06, size=(size, size))
    base = np.array([0.62, 0.25, 0.17])
    color = base[None, None, :] * (tint * grain)[..., None]
    color[in_mortar] = np.array([0.72, 0.70, 0.66]) * rng.normal(1.0, 0.04, size=(int(in_mortar.sum()), 1))
    spec = np.where(in_mortar, 0.08, 0.45 * grain)
    rgb = (np.clip(color, 0, 1) * 255 + 0.5).astype(np.uint8)
    s = (np.clip(spec, 0, 1) * 255 + 0.5).astype(np.uint8)
    return Image.fromarray(rgb, "RGB"), Image.fromarray(np.dstack([s, s, s]), "RGB")


def cube_obj(material: str, mtllib: str) -> str:
    """A unit cube centred at the origin, 24 vertices, full [0, 1] texture on each face."""
    faces = [  # normal, u axis, v axis
        ((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
        ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ]
    v, vt, vn, f = [], [], [], []
    for n, u, w in faces:
        n, u, w = (np.array(a, float) for a in (n, u, w))
        base = len(v)
        for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
            p = 0.5 * n + (du - 0.5) * u + (dv - 0.5) * w
            v.append(p)
            vt.append((du, dv))
            vn.append(n)
        f.append((base, base + 1, base + 2))
        f.append((base, base + 2, base + 3))
    return _obj(material, mtllib, v, vt, vn, f)


def sphere_obj(material: str, mtllib: str, radius: float = 0.5, rings: int = 12, segments: int = 24) -> str:
    """A UV sphere centred at the origin."""
    v, vt, vn, f = [], [], [], []
    for i in range(rings + 1):
        theta = math.pi * i / rings
        for j in range(segments + 1):
            phi = 2 * math.pi * j / segments
            n = np.array([math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi)])
            v.append(radius * n)
            vn.append(n)
            vt.append((j / segments, 1 - i / rings))
    for i in range(rings):
        for j in range(segments):
            a = i * (segments + 1) + j
            b = a + segments + 1
            if i > 0:
                f.append((a, a + 1, b))
            if i < rings - 1:
                f.append((a + 1, b + 1, b))
    return _obj(material, mtllib, v, vt, vn, f)


def _obj(material, mtllib, v, vt, vn, f) -> str:
    lines = ["# written by make_assets.py", f"mtllib {mtllib}", f"o {material}"]
    lines += [f"v {p[0]:.4f} {p[1]:.4f} {p[2]:.4f}" for p in v]
    lines += [f"vt {t[0]:.4f} {t[1]:.4f}" for t in vt]
    lines += [f"vn {n[0]:.4f} {n[1]:.4f} {n[2]:.4f}" for n in vn]
    lines.append(f"usemtl {material}")
    lines += [f"f {a + 1}/{a + 1}/{a + 1} {b + 1}/{b + 1}/{b + 1} {c + 1}/{c + 1}/{c + 1}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def main() -> None:
    color, spec = brick_textures()
    color.save(HERE / "brick.png", optimize=True)
    spec.save(HERE / "brick_spec.png", optimize=True)
    (HERE / "brick_cube.mtl").write_text(
        "newmtl brick\nKa 0.25 0.25 0.25\nKd 1.0 1.0 1.0\nKs 1.0 1.0 1.0\nNs 24\n"
        "map_Kd brick.png\nmap_Ks brick_spec.png\n")
    (HERE / "brick_cube.obj").write_text(cube_obj("brick", "brick_cube.mtl"))
    # emissive colours stay at or below 1 (MTL colours); shaders scale them for HDR
    (HERE / "lamp.mtl").write_text("newmtl lamp\nKa 0.0 0.0 0.0\nKd 0.3 0.3 0.3\nKs 0.6 0.6 0.6\nNs 64\nKe 1.0 0.75 0.35\n")
    (HERE / "lamp.obj").write_text(sphere_obj("lamp", "lamp.mtl"))


if __name__ == "__main__":
    main()
