"""Writes the cube map images the environment examples load (run from anywhere).

* ``sky_px.png`` ... ``sky_nz.png``: the six 128 x 128 faces of a sky, in
  the order +x, -x, +y, -y, +z, -z and GL's cube map layout
  (``renderer.cube_images``): a blue gradient above the horizon, a brown
  checkered ground below it, and a coloured disc 14 degrees across on each
  horizontal axis (+x red, -x magenta, +z green, -z yellow) and a pale sun
  straight up, so that which face shows where can be read off an image;
* ``sky_equirect.png``: the same sky as one 256 x 128 equirectangular image
  (its centre column looks along -z).

Every texel is computed from its direction alone, so the faces meet without
seams and the two forms show the same sky. No randomness: re-running it
changes nothing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from renderer.cube_images import face_directions  # noqa: E402  (the layout the renderer reads)

FACE_FILES = ("sky_px.png", "sky_nx.png", "sky_py.png", "sky_ny.png", "sky_pz.png", "sky_nz.png")
#: the markers: direction, colour (linear 0..1)
MARKERS = (((1.0, 0.0, 0.0), (0.90, 0.15, 0.10)), ((-1.0, 0.0, 0.0), (0.80, 0.20, 0.80)),
           ((0.0, 0.0, 1.0), (0.15, 0.75, 0.20)), ((0.0, 0.0, -1.0), (0.95, 0.80, 0.10)),
           ((0.0, 1.0, 0.0), (1.00, 0.97, 0.80)))
MARKER_DEG = 7.0   # the discs' angular radius


def sky(d: np.ndarray) -> np.ndarray:
    """The sky's colour (0..1 RGB) in the unit directions ``d`` (``(..., 3)``)."""
    y = d[..., 1:2]
    horizon, zenith = np.array([0.85, 0.90, 1.00]), np.array([0.20, 0.45, 0.90])
    up = np.clip(y, 0.0, 1.0) ** 0.6
    color = horizon * (1 - up) + zenith * up
    # the ground: a checker of 1-unit squares on the plane one unit below the eye
    with np.errstate(divide="ignore", invalid="ignore"):
        gx, gz = d[..., 0] / -d[..., 1], d[..., 2] / -d[..., 1]
    checker = ((np.floor(np.nan_to_num(gx)) + np.floor(np.nan_to_num(gz))) % 2)[..., None]
    ground = np.array([0.45, 0.36, 0.25]) * (1 - checker) + np.array([0.30, 0.24, 0.17]) * checker
    fade = np.clip(-y * 4.0, 0.0, 1.0)   # blend into the horizon colour near it
    ground = np.array([0.60, 0.56, 0.50]) * (1 - fade) + ground * fade
    color = np.where(y < 0.0, ground, color)
    for axis, rgb in MARKERS:
        inside = (d @ np.array(axis)) > np.cos(np.radians(MARKER_DEG))
        color = np.where(inside[..., None], np.array(rgb), color)
    return color


def to_png(color: np.ndarray) -> Image.Image:
    return Image.fromarray(np.clip(np.rint(color * 255.0), 0, 255).astype(np.uint8), "RGB")


def main() -> None:
    for face, name in enumerate(FACE_FILES):
        to_png(sky(face_directions(face, 128))).save(HERE / name)
    h, w = 128, 256
    lon = ((np.arange(w) + 0.5) / w - 0.5) * 2 * np.pi
    lat = (0.5 - (np.arange(h) + 0.5) / h) * np.pi
    lat, lon = np.meshgrid(lat, lon, indexing="ij")
    d = np.stack([np.cos(lat) * np.sin(lon), np.sin(lat), -np.cos(lat) * np.cos(lon)], axis=-1)
    to_png(sky(d)).save(HERE / "sky_equirect.png")


if __name__ == "__main__":
    main()
