"""The golden-image helper fails, passes and regenerates as the whole-effect tests rely on."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import golden_images

LIMITS = {"mean_limit": 1.0, "pixel_limit": 24, "share_limit": 0.01}


def _image(value=100):
    img = np.full((10, 20, 4), value, np.uint8)
    img[..., 3] = 255
    return img


def _golden(tmp_path, img):
    path = tmp_path / "ref" / "thing.png"
    path.parent.mkdir()
    Image.fromarray(img, "RGBA").save(path)
    return path


def test_a_render_within_the_limits_passes(tmp_path):
    ref = _image()
    near = ref.copy()
    near[0, 0, :3] = 200  # one pixel of 200 is 0.5% of the pixels: under the share limit
    golden_images.compare(near, _golden(tmp_path, ref), tmp_path, regen=False, **LIMITS)
    assert not (tmp_path / "thing.png").exists()


def test_too_many_bad_pixels_fail_and_write_rendered_golden_and_difference(tmp_path):
    ref = _image()
    off = ref.copy()
    off[0, :3, 0] = 200  # three pixels: 1.5% of them off by 100
    with pytest.raises(pytest.fail.Exception, match=r"1\.50% of pixels off by more than 24 \(limit 1\.00%\)"):
        golden_images.compare(off, _golden(tmp_path, ref), tmp_path, regen=False, **LIMITS)
    written = np.asarray(Image.open(tmp_path / "thing.png"))
    assert written.shape == (10, 60, 3)
    assert written[0, 0, 0] == 200 and written[0, 20, 0] == 100 and written[0, 40, 0] == 255  # x8, clipped
    assert written[5, 45].tolist() == [0, 0, 0]


def test_a_small_change_everywhere_fails_on_the_mean(tmp_path):
    ref = _image()
    with pytest.raises(pytest.fail.Exception, match=r"mean difference 2\.00 \(limit 1\.0\)"):
        golden_images.compare(ref + np.array([2, 2, 2, 0], np.uint8), _golden(tmp_path, ref), tmp_path,
                              regen=False, **LIMITS)


def test_a_missing_golden_fails_and_regen_writes_it(tmp_path):
    path = tmp_path / "ref" / "thing.png"
    with pytest.raises(pytest.fail.Exception, match="--regen-golden"):
        golden_images.compare(_image(), path, tmp_path, regen=False, **LIMITS)
    assert not path.exists()
    with pytest.raises(pytest.skip.Exception, match="rewrote"):
        golden_images.compare(_image(7), path, tmp_path, regen=True, **LIMITS)
    assert np.asarray(Image.open(path))[0, 0].tolist() == [7, 7, 7, 255]
