"""The effect catalogue, part D: the cube map examples (environment reflection, point-light shadows).

Each is rendered headless at 160x120 and compared with its golden image
(``tests/golden_images.py``: llvmpipe only; ``--regen-golden`` rewrites
them). Each also gets a check measured on the image against what the
geometry says: every sky pixel shows the sky in the direction its ray looks
and the mirror sphere shows it in the direction the ray is reflected
(worked out on the CPU from the camera and the analytic sphere, with the
sky's own colour function from ``examples/assets/make_cube_assets.py``); the
point light's shadow falls on the ground where the line from the light
through the red sphere meets it, and not on the ground as far from the light
on the other side.
"""

from __future__ import annotations

import importlib.util
import math
from catalogue import EXAMPLES, assert_matches_golden, assert_saved_canonically, luminance, render
import numpy as np
import pytest

from nodegraph.fileformat import load

CATALOGUE = ("env_reflection", "shadow_point")
SIZE = (160, 120)


def _sky_module():
    spec = importlib.util.spec_from_file_location("make_cube_assets", EXAMPLES / "assets" / "make_cube_assets.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rays(doc, size=SIZE) -> tuple[np.ndarray, np.ndarray]:
    """The eye and the unit ray through each pixel's centre (top row first) of the graph's viewer camera."""
    cam = doc.nodes["viewer"].params
    eye, target = np.array(cam["position"], float), np.array(cam["target"], float)
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, [0.0, 1.0, 0.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    w, h = size
    half = math.tan(math.radians(cam["fov_deg"]) / 2)
    x = ((np.arange(w) + 0.5) / w * 2 - 1) * half * w / h
    y = (1 - (np.arange(h) + 0.5) / h * 2) * half
    d = f + x[None, :, None] * s + y[:, None, None] * u
    return eye, d / np.linalg.norm(d, axis=-1, keepdims=True)


def _project(doc, point, size=SIZE) -> tuple[int, int]:
    """The pixel (column, row from the top) the viewer camera sees ``point`` in."""
    from renderer.camera import look_at, perspective

    cam = doc.nodes["viewer"].params
    proj = perspective(cam["fov_deg"], size[0] / size[1], cam["near"], cam["far"])
    vp = proj @ look_at(cam["position"], cam["target"])
    clip = vp @ np.array([*point, 1.0])
    ndc = clip[:3] / clip[3]
    return int((ndc[0] + 1) / 2 * size[0]), int((1 - ndc[1]) / 2 * size[1])


@pytest.mark.gl
@pytest.mark.parametrize("name", CATALOGUE)
def test_cube_example_matches_its_golden_image(ctx, name, regen_golden, tmp_path):
    assert_matches_golden(ctx, name, tmp_path, regen_golden)


@pytest.mark.parametrize("name", CATALOGUE)
def test_cube_example_file_is_in_the_canonical_saved_form(name):
    assert_saved_canonically(name)


@pytest.mark.gl
def test_the_skybox_and_the_mirror_sphere_show_the_sky_in_the_right_directions(ctx):
    doc = load(EXAMPLES / "env_reflection.json")
    image, _ = render(ctx, doc)
    got = image[..., :3].astype(float)
    eye, rays = _rays(doc)
    model = doc.nodes["scene"].params["models"][0]
    centre, radius = np.array(model["translate"]), 0.5 * model["scale"][0]
    # the analytic sphere: where each ray first meets it
    oc = eye - centre
    b = rays @ oc
    disc = b * b - (oc @ oc - radius * radius)
    hit_t = -b - np.sqrt(np.maximum(disc, 0.0))
    normal = (eye + hit_t[..., None] * rays - centre) / radius
    reflected = rays - 2 * (rays * normal).sum(-1, keepdims=True) * normal
    sky = _sky_module().sky
    gain = doc.nodes["reflectivity"].params["value"]
    # well inside the sphere (its mesh is a 48-sided polygon) and well outside it
    inside, outside = disc > (1 - 0.9 ** 2) * radius ** 2, disc < -0.05
    want_sphere = 255 * gain * sky(reflected[inside])
    want_sky = 255 * sky(rays[outside])
    for what, want, have in (("sphere", want_sphere, got[inside]), ("sky", want_sky, got[outside])):
        error = np.abs(want - have).max(axis=-1)
        assert len(error) > 1000, what
        # 128-texel faces filtered bilinearly against exact colours: the checks' and discs' edges differ
        assert np.median(error) < 8, what
        assert (error > 40).mean() < 0.08, what
    # the centre of the frame looks at the sphere's centre, so it sees the sky straight behind the camera:
    # the green disc on +z
    mid = got[SIZE[1] // 2 - 1:SIZE[1] // 2 + 1, SIZE[0] // 2 - 1:SIZE[0] // 2 + 1].mean(axis=(0, 1))
    assert np.abs(mid - 255 * gain * np.array([0.15, 0.75, 0.20])).max() < 6


@pytest.mark.gl
def test_the_point_light_shadows_the_ground_behind_the_sphere_and_not_elsewhere(ctx):
    doc = load(EXAMPLES / "shadow_point.json")
    shadowed, _ = render(ctx, doc)
    doc.nodes["shadow_bias"].params["value"] = 1.0     # every point nearer than the stored distance: all lit
    doc.nodes["pcf_spread"].params["value"] = 0.0
    lit, _ = render(ctx, doc)
    ratio = (luminance(shadowed) + 1.0) / (luminance(lit) + 1.0)
    light = np.array(doc.nodes["light"].params["position"], float)
    sphere = np.array([-1.3, 0.6, 0.2])                 # builtin:default's red sphere, radius 0.6
    through = sphere - light
    behind = light + through * (light[1] / -through[1])  # where the line from the light meets the ground
    opposite = light - through * (light[1] / -through[1])
    opposite[1] = 0.0

    def around(point) -> np.ndarray:
        x, y = _project(doc, point)
        return ratio[y - 1:y + 2, x - 1:x + 2]

    assert around(behind).max() < 0.35             # the sphere's shadow: only the ambient light is left
    assert around(opposite).min() > 0.95           # as far from the light on the other side: fully lit
    assert (ratio <= 1.0 + 1e-6).all()             # shadows only take light away
    # the shadows are a part of the frame, not all of it (sphere, cube, torus, cylinder and cone cast them)
    assert 0.01 < (ratio < 0.5).mean() < 0.4
