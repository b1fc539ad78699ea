"""Golden-image comparison for the tests that render whole effects.

A render is compared with its reference PNG, made on Mesa llvmpipe (the
reference software rasteriser), within tolerances the caller gives: other
GPUs round differently, so the comparison is skipped on them. Running
pytest with ``--regen-golden`` rewrites the references instead. A failure
writes ``NAME.png`` -- rendered | golden | difference x8, side by side --
into the test's own temporary folder and names it in the message.

Test support only: nothing in the packages imports this.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

# A difference is amplified this much in the failure image, so that small ones show.
_AMPLIFY = 8


def skip_unless_llvmpipe(ctx) -> None:
    """Skip the calling test unless ``ctx`` runs on Mesa llvmpipe, where the references were made."""
    renderer = ctx.info.get("GL_RENDERER", "")
    if "llvmpipe" not in renderer.lower():
        pytest.skip(f"golden images are made with Mesa llvmpipe, this is '{renderer}'")


def compare(image: np.ndarray, golden: Path, out_dir: Path, *, regen: bool,
            mean_limit: float, pixel_limit: int, share_limit: float) -> None:
    """Fail the calling test unless ``image`` matches the reference ``golden``.

    The colour (RGB) of the two is compared: the test fails when the mean
    absolute difference (0..255) is above ``mean_limit``, or when more than
    ``share_limit`` of the pixels have a channel off by more than
    ``pixel_limit``.

    Parameters
    ----------
    image : numpy.ndarray
        The render, uint8 RGBA, top row first.
    golden : Path
        The reference PNG.
    out_dir : Path
        Where a failure writes its side-by-side image (the test's ``tmp_path``).
    regen : bool
        Rewrite ``golden`` from ``image`` and skip the comparison.
    mean_limit, pixel_limit, share_limit : float, int, float
        The tolerances above.
    """
    if regen:
        golden.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(image, "RGBA").save(golden)
        pytest.skip(f"rewrote {golden}")
    rendered = image[..., :3]
    if not golden.is_file():
        out = out_dir / f"{golden.stem}.rendered.png"
        Image.fromarray(rendered, "RGB").save(out)
        pytest.fail(f"no golden image {golden} (render written to {out}): "
                    f"run pytest with --regen-golden on llvmpipe, look at it, then commit it")
    with Image.open(golden) as img:
        expected = np.asarray(img.convert("RGB"))
    assert expected.shape == rendered.shape, \
        f"golden {golden.name} is {expected.shape[1]}x{expected.shape[0]}, the render {rendered.shape[1]}x{rendered.shape[0]}"
    diff = np.abs(rendered.astype(np.int16) - expected.astype(np.int16))
    mean = float(diff.mean())
    share = float((diff.max(axis=-1) > pixel_limit).mean())
    if mean > mean_limit or share > share_limit:
        out = out_dir / f"{golden.stem}.png"
        amplified = np.clip(diff * _AMPLIFY, 0, 255).astype(np.uint8)
        Image.fromarray(np.concatenate([rendered, expected, amplified], axis=1), "RGB").save(out)
        pytest.fail(f"{golden.stem} differs from {golden.name}: mean difference {mean:.2f} (limit {mean_limit}), "
                    f"{share:.2%} of pixels off by more than {pixel_limit} (limit {share_limit:.2%}); "
                    f"rendered | golden | difference x{_AMPLIFY} written to {out}")
