"""The blur macro's ``iterations``: N blurs through one repeat node, two GPU textures.

A blur of ``iterations`` N must give what N blur nodes in a chain give,
pixel for pixel; unroll into one run per direction per blur whose textures
share two GPU textures; widen the blur as N Gaussians do (the variances
add); and refuse an iteration count it cannot run, naming the node. One
blur (the default) keeps its two-pass expansion.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from renderer_helpers import render_graph_float

from nodegraph.compiler import compile_document
from nodegraph.fileformat import loads
from nodes.errors import GraphFormatError
from nodes.macros import gaussian_weights

SIZE = (24, 16)
FINAL = "shown = texture(soft, texcoord);"


def _graph(blurs: dict, fmt: str = "rgba32f") -> dict:
    """Noise -> ``blurs`` (node id -> params, chained in order, the last called 'soft') -> a pass -> screen."""
    g = {"passgraph": 1, "name": "blurred noise", "settings": {"size": list(SIZE)},
         "nodes": {"noise": {"type": "data_texture", "params": {"data": "noise", "size": list(SIZE), "seed": 7,
                                                                "filter": "nearest"}},
                   "final": {"type": "pass2d"},
                   "final_out": {"type": "output", "params": {"code": FINAL}},
                   "shown": {"type": "texture", "params": {"format": "rgba32f", "size": list(SIZE)}},
                   "screen": {"type": "screen"}},
         "links": [{"from": "final.outputs", "to": "final_out.pass"},
                   {"from": "final_out.target", "to": "shown.write"},
                   {"from": "soft.read", "to": "final.textures"}, {"from": "shown.read", "to": "screen.image"}]}
    previous = "noise"
    for node_id, params in blurs.items():
        g["nodes"][node_id] = {"type": "blur", "params": {"format": fmt, "size": list(SIZE), **params}}
        g["links"].append({"from": f"{previous}.read", "to": f"{node_id}.image"})
        previous = node_id
    assert previous == "soft"
    return g


def iterated(n: int, fmt: str = "rgba32f", **params) -> dict:
    return _graph({"soft": {"iterations": n, **params}}, fmt)


def chained(n: int, fmt: str = "rgba32f", **params) -> dict:
    ids = [f"b{i}" for i in range(n - 1)] + ["soft"]
    return _graph({i: dict(params) for i in ids}, fmt)


def _render(ctx, graph: dict):
    return render_graph_float(ctx, graph, SIZE)


@pytest.mark.gl
@pytest.mark.parametrize("fmt,params", [("rgba32f", {"radius": 3}), ("rgba8", {"radius": 4}),
                                        ("rgba16f", {"radius": 2, "sigma": 2.5, "direction": "horizontal"}),
                                        ("r32f", {"radius": 5, "direction": "vertical"})])
def test_three_iterations_equal_three_blurs_chained_pixel_for_pixel(ctx, fmt, params):
    got, _, result = _render(ctx, iterated(3, fmt, **params))
    want, _, _ = _render(ctx, chained(3, fmt, **params))
    runs = 6 if params.get("direction", "both") == "both" else 3
    assert [p.name for p in result.effect.passes] == [f"soft_run{i}" for i in range(runs)] + ["final"]
    assert got[..., 0].std() > 0.005             # still noise, not a flat image
    assert np.array_equal(got, want)


@pytest.mark.gl
def test_the_runs_of_an_iterated_blur_share_two_gpu_textures(ctx):
    _, slots, result = _render(ctx, iterated(3))
    names = [f"soft_{i}" for i in range(5)] + ["soft"]
    assert set(names) <= set(result.effect.lifetimes)
    assert len({slots[n] for n in names}) == 2
    assert all(slots[names[i]] == slots[names[i - 2]] != slots[names[i - 1]] for i in range(2, 6))
    # as many as three blur nodes chained take, each with its intermediate texture
    _, chained_slots, _ = _render(ctx, chained(3))
    assert len({chained_slots[n] for n in ("b0_tmp", "b0", "b1_tmp", "b1", "soft_tmp", "soft")}) == 2


IMPULSE = "impulse = all(lessThan(abs(gl_FragCoord.xy - vec2(32.5, 32.5)), vec2(0.25))) ? 1.0 : 0.0;"


@pytest.mark.gl
@pytest.mark.parametrize("n", [1, 4])
def test_the_variance_of_n_blurs_is_n_times_that_of_one(ctx, n):
    """Convolving N times adds the kernel's variance N times: sigma grows with sqrt(N)."""
    size = [65, 65]
    g = {"passgraph": 1, "name": "impulse response", "settings": {"size": size},
         "nodes": {"dot": {"type": "pass2d"}, "dot_out": {"type": "output", "params": {"code": IMPULSE}},
                   "impulse": {"type": "texture", "params": {"format": "r32f", "size": size}},
                   "soft": {"type": "blur", "params": {"iterations": n, "radius": 6, "sigma": 2.0,
                                                       "format": "r32f", "size": size}},
                   "final": {"type": "pass2d"},
                   "final_out": {"type": "output", "params": {"code": FINAL}},
                   "shown": {"type": "texture", "params": {"format": "rgba32f", "size": size}},
                   "screen": {"type": "screen"}},
         "links": [{"from": "dot.outputs", "to": "dot_out.pass"}, {"from": "dot_out.target", "to": "impulse.write"},
                   {"from": "impulse.read", "to": "soft.image"}, {"from": "final.outputs", "to": "final_out.pass"},
                   {"from": "final_out.target", "to": "shown.write"}, {"from": "soft.read", "to": "final.textures"},
                   {"from": "shown.read", "to": "screen.image"}]}
    from renderer.effect_renderer import EffectRenderer

    r = EffectRenderer(ctx, compile_document(loads(json.dumps(g))).effect, size=tuple(size))
    try:
        r.build()
        r.frame(0.0)
        image = r.read_float("shown")[..., 0].astype(np.float64)
    finally:
        r.release()
    w = gaussian_weights(6, 2.0)
    one = 2.0 * sum(i * i * w[i] for i in range(1, 7))   # the variance of one pass's kernel, in texels²
    assert image.sum() == pytest.approx(1.0, abs=1e-4)    # the weights sum to 1: no light lost
    x = np.arange(65) - 32.0
    assert (image.sum(axis=0) * x * x).sum() == pytest.approx(n * one, rel=1e-3)
    assert (image.sum(axis=1) * x * x).sum() == pytest.approx(n * one, rel=1e-3)


def test_one_iteration_keeps_the_two_pass_expansion():
    result = compile_document(loads(json.dumps(iterated(1))))
    assert [p.name for p in result.effect.passes] == ["soft_h", "soft_v", "final"]
    assert "soft_tmp" in result.effect.lifetimes


@pytest.mark.parametrize("value,expected", [(0, "from 1 to 64, got 0"), (1000, "from 1 to 64, got 1000"),
                                            (2.5, "a whole number from 1 to 64, got 2.5"),
                                            ("3", 'a whole number from 1 to 64, got "3"')])
def test_an_iteration_count_it_cannot_run_is_refused_naming_the_node(value, expected):
    with pytest.raises(GraphFormatError) as caught:
        compile_document(loads(json.dumps(iterated(value))))
    assert str(caught.value).startswith("node 'soft' (blur): error: parameter 'iterations'")
    assert expected in str(caught.value)
