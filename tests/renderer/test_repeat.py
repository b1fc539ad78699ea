"""The repeat node: N runs of one 2D pass, each reading what the run before wrote.

It must give exactly what N passes written out by hand give, pixel for
pixel; unroll deterministically into passes and lifetimes that let the
renderer put the N intermediate textures into two GPU textures (the
ping-pong pair); and refuse a function it cannot call, naming the node.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from renderer_helpers import render_graph_float

from nodegraph.compiler import compile_document
from nodegraph.fileformat import loads
from nodegraph.plan import build_plan
from nodes.errors import GraphFormatError

SIZE = (16, 8)
BLUR = """vec4 blur5(sampler2D src, vec2 uv, int iteration)
{
    // a 5-tap Gaussian, horizontal on even runs and vertical on odd ones
    vec2 d = (iteration % 2 == 0) ? tex_offset_hor : tex_offset_vert;
    return texture(src, uv) * 0.375 + (texture(src, uv + d) + texture(src, uv - d)) * 0.25
         + (texture(src, uv + 2.0 * d) + texture(src, uv - 2.0 * d)) * 0.0625;
}"""
FINAL = "shown = texture(result, texcoord) * gain;"


def _base() -> dict:
    """Noise as the first image, a gain uniform, and a last pass that reads the result (named 'result')."""
    return {"passgraph": 1, "name": "ping-pong", "settings": {"size": list(SIZE)},
            "nodes": {"noise": {"type": "data_texture", "params": {"data": "noise", "size": list(SIZE), "seed": 4,
                                                                   "filter": "nearest"}},
                      "gain": {"type": "uniform", "params": {"type": "float", "value": 2.0}},
                      "final": {"type": "pass2d"},
                      "final_out": {"type": "output", "params": {"code": FINAL}},
                      "shown": {"type": "texture", "params": {"format": "rgba32f", "size": list(SIZE)}},
                      "screen": {"type": "screen"}},
            "links": [{"from": "final.outputs", "to": "final_out.pass"}, {"from": "final_out.target", "to": "shown.write"},
                      {"from": "gain.value", "to": "final.uniforms"}, {"from": "shown.read", "to": "screen.image"}]}


def repeated(n: int) -> dict:
    g = _base()
    g["nodes"]["result"] = {"type": "repeat", "params": {"iterations": n, "code": BLUR, "format": "rgba32f",
                                                          "size": list(SIZE)}}
    g["links"] += [{"from": "noise.read", "to": "result.image"}, {"from": "result.read", "to": "final.textures"}]
    return g


def by_hand(n: int) -> dict:
    """The same N runs as N passes, N functions and N textures written out."""
    g = _base()
    previous = "noise"
    for i in range(n):
        tex = "result" if i == n - 1 else f"step{i}"
        g["nodes"][f"p{i}"] = {"type": "pass2d"}
        g["nodes"][f"f{i}"] = {"type": "function", "params": {"code": BLUR,
                                                              "defaults": {"uv": "texcoord", "iteration": str(i)}}}
        g["nodes"][f"o{i}"] = {"type": "output"}
        g["nodes"][tex] = {"type": "texture", "params": {"format": "rgba32f", "size": list(SIZE)}}
        g["links"] += [{"from": f"p{i}.outputs", "to": f"o{i}.pass"}, {"from": f"f{i}.result", "to": f"o{i}.value"},
                       {"from": f"o{i}.target", "to": f"{tex}.write"}, {"from": f"{previous}.read", "to": f"f{i}.src"}]
        previous = tex
    g["links"].append({"from": "result.read", "to": "final.textures"})
    return g


def _render(ctx, graph: dict):
    return render_graph_float(ctx, graph, SIZE)


@pytest.mark.gl
@pytest.mark.parametrize("n", [1, 2, 5, 10])
def test_n_runs_equal_n_passes_by_hand_pixel_for_pixel(ctx, n):
    got, _, result = _render(ctx, repeated(n))
    want, _, _ = _render(ctx, by_hand(n))
    assert [p.name for p in result.effect.passes] == [f"result_run{i}" for i in range(n)] + ["final"]
    assert got.std() > 0.01                    # the noise is still there (not a flat image)
    assert np.array_equal(got, want)


@pytest.mark.gl
def test_ten_runs_use_two_gpu_textures_in_turn(ctx):
    _, slots, result = _render(ctx, repeated(10))
    names = [f"result_{i}" for i in range(9)] + ["result"]
    assert len({slots[n] for n in names}) == 2
    # in turn: run i writes the texture run i - 2 wrote, never the one run i - 1 wrote (which it reads)
    assert all(slots[names[i]] == slots[names[i - 2]] != slots[names[i - 1]] for i in range(2, 10))
    assert result.effect.lifetimes["result_3"] == (3, 4) and result.effect.lifetimes["result"] == (9, 10)


def test_the_unrolled_plan_is_deterministic_and_lists_every_run(tmp_path):
    a = compile_document(loads(json.dumps(repeated(4))))
    b = compile_document(loads(json.dumps(repeated(4))))
    plan_a = build_plan(a.effect, a.sources, directory=tmp_path).data
    plan_b = build_plan(b.effect, b.sources, directory=tmp_path).data
    assert plan_a == plan_b
    assert plan_a["order"] == ["result_run0", "result_run1", "result_run2", "result_run3", "final"]
    assert plan_a["lifetimes"] == {"result_0": [0, 1], "result_1": [1, 2], "result_2": [2, 3], "result": [3, 4],
                                   "shown": [4, 4]}
    fragments = [s.fragment.text for s in a.sources]
    assert "result_1 = blur5(result_0, texcoord, 1);" in fragments[1]
    assert "result = blur5(result_2, texcoord, 3);" in fragments[3]


@pytest.mark.parametrize("code,message", [
    ("vec4 f(vec2 uv) { return vec4(uv, 0.0, 1.0); }", "needs a parameter 'sampler2D src'"),
    ("vec4 f(sampler2D src, vec2 uv, float k) { return texture(src, uv) * k; }", "'k' has no value"),
    ("vec4 f(sampler2D src, float iteration) { return texture(src, vec2(0.5)); }",
     "parameter 'iteration' must be an int"),
    ("not code", "code: "),
])
def test_a_function_the_node_cannot_call_is_refused_naming_the_node(code, message):
    g = repeated(3)
    g["nodes"]["result"]["params"]["code"] = code
    with pytest.raises(GraphFormatError) as caught:
        compile_document(loads(json.dumps(g)))
    assert "result" in str(caught.value) and message in str(caught.value)
