"""Every surface effect of the catalogue with every post effect, and larger sets, rendered combined.

For each pair (a lighting, shadow, occlusion or shading effect, then a post
effect) the combination must lose no effect, and both must show in the
frame, measured:

- the image the post effect reads inside the combination is the surface
  effect's own image, pixel for pixel (so its shadows, occlusion, lighting
  model all arrive; the catalogue's own tests say what that image holds);
- the post effect does to it what it does alone: antialiasing brings edges
  closer to a supersampled render of the surface effect than the unfiltered
  image is, depth of field keeps the focal region sharp and blurs the far
  one, bloom adds light around the brightest pixels and more near them
  than farther away;
- deferred shading under a post effect equals forward shading of the same
  lights under it (within 1/255 on average).

Larger sets also check shadow darkness where the shadow effect alone has
it, occlusion where the occlusion effect alone darkens, and that merging
gives the same image as running the effects one after another.

Rendered on llvmpipe at a small size; each image is rendered once per module.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from benchmarks.combine_matrix import LARGER, POST, SURFACE  # the benchmark times these very sets
from codegen.combine import combine_effects
from nodegraph.compiler import compile_document, compile_file
from nodegraph.fileformat import load

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SIZE = (160, 120)
LUMA = np.array([0.2126, 0.7152, 0.0722])

AA_GAIN = {"fxaa": 0.97, "mlaa": 0.995}
# already antialiased (MSAA, SSAA) or outlined one pixel wide at every resolution (toon): a
# supersampled render is no reference for them, so antialiasing is checked to act on edges only
NO_AA_REFERENCE = ("msaa", "ssaa", "toon")
# surface effects that follow the shared convention: combined with a post effect, a pass goes
CONVENTION = ("shadow_pcf", "shadow_vsm", "ssao", "hbao", "cook_torrance", "oren_nayar", "toon", "deferred")
# what the neutral variant of a hook effect replaces its hook with (the shared default)
HOOKS = {"shadow_mapping": "shadow_fn", "shadow_pcf": "shadow_fn", "shadow_vsm": "shadow_fn",
         "ssao": "occlusion_fn", "hbao": "occlusion_fn"}


def luma(img: np.ndarray) -> np.ndarray:
    return img[..., :3] @ LUMA


@cache
def effect(name: str):
    return compile_file(EXAMPLES / f"{name}.json").effect


@cache
def neutral(name: str):
    """The example with its hook returning 1.0: what it would show without its shadow or occlusion."""
    doc = load(EXAMPLES / f"{name}.json")
    node = HOOKS[name]
    fn = "shadow" if node == "shadow_fn" else "occlusion"
    doc.nodes[node].params["code"] = f"float {fn}()\n{{\n    return 1.0;\n}}"
    return compile_document(doc).effect


class Frames:
    """Renders effects headless and keeps every image (float RGBA, top row first)."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.cache: dict = {}

    def render(self, key, fx, textures=(None,), size=SIZE) -> dict:
        from renderer.effect_renderer import EffectRenderer

        if key in self.cache:
            return self.cache[key]
        r = EffectRenderer(self.ctx, fx, size=size, base_dir=EXAMPLES, aliasing=False)
        try:
            r.build()
            r.frame(0.0)
            out = {name: r.read_float(name) for name in textures}
        finally:
            r.release()
        self.cache[key] = out
        return out


@pytest.fixture(scope="module")
def frames(gl_ctx):
    return Frames(gl_ctx)


def combined(names):
    fx, _ = combine_effects([effect(n) for n in names])
    return fx


def box_down(img: np.ndarray, k: int) -> np.ndarray:
    h, w = img.shape[0] // k, img.shape[1] // k
    return img[:h * k, :w * k].reshape(h, k, w, k, -1).mean(axis=(1, 3))


def gradient_energy(lum: np.ndarray) -> np.ndarray:
    gx = lum[:-1, 1:] - lum[:-1, :-1]
    gy = lum[1:, :-1] - lum[:-1, :-1]
    return gx * gx + gy * gy


def edge_error(img: np.ndarray, ref: np.ndarray) -> float:
    """Mean difference from the reference on (a pixel around) the reference's edges."""
    edges = gradient_energy(luma(ref)) > 1e-2
    grown = edges.copy()
    grown[1:] |= edges[:-1]
    grown[:-1] |= edges[1:]
    grown[:, 1:] |= edges[:, :-1]
    grown[:, :-1] |= edges[:, 1:]
    d = np.abs(np.clip(img[..., :3], 0, 1) - np.clip(ref[..., :3], 0, 1))[:-1, :-1].mean(axis=2)
    return float(d[grown].mean())


def distance_to(mask: np.ndarray) -> np.ndarray:
    """Chessboard distance of every pixel to the nearest pixel of ``mask`` (a few dilations)."""
    dist = np.full(mask.shape, np.inf)
    cur = mask.copy()
    for d in range(0, 40):
        dist[cur & np.isinf(dist)] = d
        grown = cur.copy()
        grown[1:] |= cur[:-1]
        grown[:-1] |= cur[1:]
        grown[:, 1:] |= cur[:, :-1]
        grown[:, :-1] |= cur[:, 1:]
        cur = grown
    return dist


def check_post(post: str, fx, frames: Frames, key, surface_image: np.ndarray, reference: np.ndarray | None) -> None:
    """The post effect's own property, measured on the combination ``fx``."""
    if post in ("fxaa", "mlaa") and reference is None:
        final = frames.render(key, fx)[None]
        edges = gradient_energy(luma(surface_image)) > 1e-2
        d = np.abs(np.clip(final[..., :3], 0, 1) - np.clip(surface_image[..., :3], 0, 1))[:-1, :-1].mean(axis=2)
        far = distance_to(edges) > 2
        # (an image already antialiased may give an edge detector little to do)
        assert d[edges].mean() > 0.0005, f"{post} left the edges as they were"
        assert d[far].mean() < 0.2 * d[edges].mean(), f"{post} changed the image away from its edges"
    elif post in ("fxaa", "mlaa"):
        final = frames.render(key, fx)[None]
        before, after = edge_error(surface_image, reference), edge_error(final, reference)
        assert before > 0.01, "the unfiltered image should differ from the supersampled one along its edges"
        # at this size MLAA's runs are short, so it gains less than FXAA (the catalogue measures both larger)
        assert after < AA_GAIN[post] * before, f"{post}: edge error {after:.4f}, unfiltered {before:.4f}"
    elif post == "dof":
        depth_name = next(i.texture.name for p in fx.passes if "dof_coc_pass" in p.name.split("+")
                          for i in p.inputs if i.texture.semantic == "depth")
        out = frames.render(key, fx, (None, "dof_coc", depth_name))
        coc = out["dof_coc"][..., 0]
        sharp_e, dof_e = gradient_energy(luma(surface_image)), gradient_energy(luma(out[None]))
        crop = (slice(0, -1), slice(0, -1))
        focal, far = (coc <= 0.1)[crop], (coc > 0.5)[crop]
        assert focal.sum() > 100 and far.sum() > 100
        busy = sharp_e > 1e-4
        kept = dof_e[focal & busy].mean() / sharp_e[focal & busy].mean()
        blurred = dof_e[far & busy].mean() / sharp_e[far & busy].mean()
        assert kept > 0.85 and blurred < 0.6, f"focus ratio: kept {kept:.2f}, far {blurred:.2f}"
    elif post == "bloom":
        out = frames.render(key, fx, (None, "bloom"))
        added = out["bloom"][..., :3].max(axis=-1) - surface_image[..., :3].max(axis=-1)
        bright = surface_image[..., :3].max(axis=-1) > 1.0
        assert added.min() > -1e-3
        if bright.sum() < 3:
            # nothing above 1: only the soft threshold's ramp (from 0.8) adds a little
            assert added.mean() < 0.03
            return
        dist = distance_to(bright)
        near, mid = added[(dist >= 1) & (dist <= 3)].mean(), added[(dist >= 8) & (dist <= 14)].mean()
        assert near > 0.005 and mid < 0.6 * near, f"bloom spread: near {near:.3f}, farther {mid:.3f}"


# The tutorial keeps its own camera and, being the tutorial, publishes no depth: depth
# of field would read its own stand-in's depth, drawn through another camera, so the
# combination is refused (a pass mixing two views) instead of showing a wrong focus.
REFUSED = {("shadow_mapping", "dof")}


def _pairs():
    for s in SURFACE:
        for p in POST:
            yield pytest.param(s, p, id=f"{s}-{p}")


@pytest.mark.gl
@pytest.mark.parametrize("surface, post", list(_pairs()))
def test_surface_effect_and_post_effect_both_reach_the_frame(surface, post, frames):
    fx = combined((surface, post))
    if (surface, post) in REFUSED:
        assert len(fx.lost) == 1 and "mixes two views" in fx.lost[0]
        return
    assert fx.lost == ()
    total = len(effect(surface).passes) + len(effect(post).passes)
    assert len(fx.passes) < total if surface in CONVENTION else len(fx.passes) <= total
    s = effect(surface)
    alone = frames.render(("alone", surface), s, (None, s.screen) if s.screen else (None,))
    shown = s.screen
    key = ("pair", surface, post)
    got = frames.render(key + ("surface",), fx, (shown,))[shown]
    # the post effect reads the surface effect's own image, pixel for pixel
    assert np.abs(got[..., :3] - alone[shown][..., :3]).max() < 2.5 / 255
    reference = None
    if post in ("fxaa", "mlaa") and surface not in NO_AA_REFERENCE:
        big = frames.render(("big", surface), s, (None,), size=(SIZE[0] * 4, SIZE[1] * 4))[None]
        reference = box_down(big[..., :3], 4)
    check_post(post, fx, frames, key, got, reference)


@pytest.mark.gl
@pytest.mark.parametrize("post", POST)
def test_deferred_under_a_post_effect_equals_forward_shading_under_it(post, frames):
    a = frames.render(("final", "deferred", post), combined(("deferred", post)))[None]
    b = frames.render(("final", "zprepass", post), combined(("zprepass", post)))[None]
    diff = np.abs(np.clip(a[..., :3], 0, 1) - np.clip(b[..., :3], 0, 1))
    assert diff.mean() < 1.0 / 255 and np.quantile(diff, 0.99) < 4.0 / 255


def _mask(frames, name, fraction):
    """Where the hook effect alone darkens its neutral variant by more than ``fraction``."""
    e, n = effect(name), neutral(name)
    with_hook = luma(frames.render(("alone", name), e, (None, e.screen))[None])
    without = luma(frames.render(("neutral", name), n)[None])
    return (with_hook < (1.0 - fraction) * without) & (without > 0.05)


@pytest.mark.gl
@pytest.mark.parametrize("names", LARGER, ids="+".join)
def test_larger_sets_show_every_effect_and_merge_like_one_after_another(names, frames):
    fx = combined(names)
    assert fx.lost == ()
    assert len(fx.passes) < sum(len(effect(n).passes) for n in names)
    # the post passes one after another (the surface hooks only meet in a merged pass)
    unmerged_fx = combine_effects([replace(effect(n), passes=tuple(replace(p, mergeable=p.semantics != "post")
                                                                   for p in effect(n).passes)) for n in names])[0]
    merged = frames.render(("set",) + names, fx)[None]
    apart = frames.render(("apart",) + names, unmerged_fx)[None]
    # merging changes the passes, not the picture
    assert np.abs(merged[..., :3] - apart[..., :3]).max() < 2.5 / 255
    # the hook effects' darkening is in the frame: against the same set with the hook neutral
    for hooked in [n for n in names if n in HOOKS]:
        mask = _mask(frames, hooked, 0.25 if hooked.startswith("shadow") else 0.05)
        assert mask.sum() > 50, f"{hooked} alone should darken part of its frame"
        swapped = [neutral(n) if n == hooked else effect(n) for n in names]
        plain = frames.render(("set-neutral", hooked) + names, combine_effects(swapped)[0])[None]
        ratio = luma(merged)[mask].mean() / luma(plain)[mask].mean()
        limit = 0.85 if hooked.startswith("shadow") else 0.97
        assert ratio < limit, f"{hooked}: the combined frame is {ratio:.2f} of its brightness without it"
