"""What the catalogue tests share: rendering an example headless, its golden image, measuring occlusion.

Imported by the tests in this folder (pytest puts the folder on the path).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import golden_images
import numpy as np

from nodegraph.compiler import compile_document
from nodegraph.document import Document
from nodegraph.fileformat import dumps, load

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
GOLDEN = Path(__file__).resolve().parent / "golden"
SIZE = (160, 120)

# Golden comparison: mean absolute difference (0..255, RGB) and the share of
# pixels whose largest channel difference exceeds PIXEL_TOLERANCE.
MEAN_TOLERANCE = 1.0
PIXEL_TOLERANCE = 24
BAD_SHARE = 0.005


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


def assert_matches_golden(ctx, name: str, out_dir: Path, regen: bool) -> None:
    """Render example ``name`` and compare it with ``golden/NAME.png`` (skipped off llvmpipe; ``regen`` rewrites it)."""
    golden_images.skip_unless_llvmpipe(ctx)
    image, _ = render(ctx, load(EXAMPLES / f"{name}.json"))
    assert image[..., :3].max() > 100, f"{name} renders almost black"
    golden_images.compare(image, GOLDEN / f"{name}.png", out_dir, regen=regen,
                          mean_limit=MEAN_TOLERANCE, pixel_limit=PIXEL_TOLERANCE, share_limit=BAD_SHARE)


def assert_saved_canonically(name: str) -> None:
    """Example ``name``'s file is exactly the text a save of it writes."""
    path = EXAMPLES / f"{name}.json"
    assert dumps(load(path)) == path.read_text()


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
