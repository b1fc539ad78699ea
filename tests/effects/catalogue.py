"""What the catalogue tests share: rendering an example headless and measuring occlusion.

Imported by the tests in this folder (pytest puts the folder on the path).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nodegraph.compiler import compile_document
from nodegraph.document import Document

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SIZE = (160, 120)


def render(ctx, doc: Document, size=SIZE, textures: tuple[str, ...] = ()):
    """The screen image (uint8 RGBA, top row first) and float copies of ``textures``."""
    from renderer.effect_renderer import EffectRenderer

    result = compile_document(doc)
    r = EffectRenderer(ctx, result.effect, size=size, base_dir=doc.path.parent if doc.path else EXAMPLES)
    try:
        r.build()
        r.frame(0.0)
        image = r.read()
        extra = {name: r.read_float(name) for name in textures}
    finally:
        r.release()
    return image, extra


def luminance(image: np.ndarray) -> np.ndarray:
    return image[..., :3].astype(np.float64).mean(axis=-1)


def nearest_distance(points: np.ndarray, to: np.ndarray) -> np.ndarray:
    """For each of ``points``, the distance to the nearest of ``to`` (in chunks, to bound memory)."""
    out = np.empty(len(points))
    for i in range(0, len(points), 1024):
        chunk = points[i:i + 1024]
        out[i:i + 1024] = np.sqrt(((chunk[:, None, :] - to[None, :, :]) ** 2).sum(axis=-1)).min(axis=1)
    return out


@dataclass
class Occlusion:
    """Ambient-occlusion values (1 = open) sorted by where they lie on the ground."""

    wall_foot: np.ndarray    # the feet of vertical faces: the other side of the concave corner
    corner: np.ndarray       # ground within 0.15 of a wall foot
    near: np.ndarray         # ground 0.2-0.4 away
    open_ground: np.ndarray  # ground more than 1.0 away
    wall_foot_pixels: int


def occlusion_regions(tex: dict) -> Occlusion:
    """Sort the ``ao`` texture by distance from the walls' feet, from the view-space G-buffer.

    ``tex`` holds float reads of ``ao``, ``view_position`` (w = 1 on geometry)
    and ``view_normal``.
    """
    ao = tex["ao"][..., 0]
    pos = tex["view_position"][..., :3]
    nrm = tex["view_normal"][..., :3]
    geometry = tex["view_position"][..., 3] > 0.5
    up = np.median(nrm[geometry], axis=0)           # most pixels are ground: its normal is "up"
    up /= np.linalg.norm(up)
    ground = geometry & (nrm @ up > 0.98)
    height = pos @ up - np.median(pos[ground] @ up)
    wall_foot = geometry & (np.abs(nrm @ up) < 0.2) & (height < 0.25)
    d = nearest_distance(pos[ground], pos[wall_foot]) if wall_foot.any() else np.full(int(ground.sum()), np.inf)
    on_ground = ao[ground]
    return Occlusion(wall_foot=ao[wall_foot], corner=on_ground[d < 0.15], near=on_ground[(d >= 0.2) & (d < 0.4)],
                     open_ground=on_ground[d > 1.0], wall_foot_pixels=int(wall_foot.sum()))
