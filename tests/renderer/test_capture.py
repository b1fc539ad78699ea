"""Frame capture: textures read right after a pass (also when a later pass reuses their memory),
depth linearised with the pass camera's near and far, per-pass timing of one frame, and a GLSL
mistake shared by several passes reported with every pass it breaks."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.diagnostics import ShaderCompileError
from nodegraph.compiler import compile_document
from nodegraph.document import Document, Link, Node
from nodegraph.examples import example_path
from nodegraph.fileformat import load
from renderer.capture import capture, linear_depth, profile_frame, projection_range, writers, written_by
from renderer.effect_renderer import EffectRenderer

FIRST = (0.25, 0.5, 0.75, 1.0)


def _chain() -> Document:
    """Four 2D passes: a writes FIRST, b doubles a, c adds 1 to b's red, d copies c and is shown.

    ta is read last by b, so c's target tc (same format and size) can take its memory.
    """
    doc = Document("capture chain")
    doc.settings["size"] = [8, 8]
    doc.add_node(Node("fa", "function", {"code": "vec4 first_colour()\n{\n    return vec4(%s);\n}"
                                                 % ", ".join(map(str, FIRST))}))
    doc.add_node(Node("fb", "function", {"code": "vec4 doubled(sampler2D src, vec2 uv)\n{\n"
                                                 "    return 2.0 * texture(src, uv);\n}",
                                         "defaults": {"uv": "texcoord"}}))
    doc.add_node(Node("fc", "function", {"code": "vec4 plus_red(sampler2D src, vec2 uv)\n{\n"
                                                 "    return texture(src, uv) + vec4(1.0, 0.0, 0.0, 0.0);\n}",
                                         "defaults": {"uv": "texcoord"}}))
    doc.add_node(Node("fd", "function", {"code": "vec4 copied(sampler2D src, vec2 uv)\n{\n"
                                                 "    return texture(src, uv);\n}",
                                         "defaults": {"uv": "texcoord"}}))
    for name in "abcd":
        doc.add_node(Node(f"p{name}", "pass2d", {"semantics": "post"}))
        doc.add_node(Node(f"o{name}", "output", {}))
        doc.add_node(Node(f"t{name}", "texture", {"format": "rgba16f", "filter": "nearest"}))
        for a, b in ((f"p{name}.outputs", f"o{name}.pass"), (f"f{name}.result", f"o{name}.value"),
                     (f"o{name}.target", f"t{name}.write")):
            doc.add_link(Link.parse(a, b))
    doc.add_node(Node("screen", "screen", {}))
    for a, b in (("ta.read", "fb.src"), ("tb.read", "fc.src"), ("tc.read", "fd.src"), ("td.read", "screen.image")):
        doc.add_link(Link.parse(a, b))
    return doc


def _renderer(ctx, doc: Document, size) -> EffectRenderer:
    compiled = compile_document(doc)
    r = EffectRenderer(ctx, compiled.effect, size, base_dir=doc.path.parent if doc.path else None)
    r.build(sources=list(compiled.sources))
    return r


def test_each_pass_is_read_as_it_left_its_target_even_where_a_later_pass_reuses_the_memory(ctx):
    r = _renderer(ctx, _chain(), (8, 8))
    try:
        names = [p.name for p in r.effect.passes]
        assert names == ["pa", "pb", "pc", "pd"]
        assert [written_by(r.effect, i) for i in range(4)] == [["ta"], ["tb"], ["tc"], ["td"]]
        report = r.memory_report()
        assert report["gpu_textures"] < report["textures"], "the chain should alias ta and tc"
        r.frame(0.0)
        # after the whole frame ta's memory holds tc: what a plain readback would show
        assert np.allclose(r.read_float("ta"), np.array(FIRST) * 2 + [1, 0, 0, 0])
        expected = {0: FIRST, 1: tuple(2 * v for v in FIRST), 2: (1.5, 1.0, 1.5, 2.0), 3: (1.5, 1.0, 1.5, 2.0)}
        for index, value in expected.items():
            (cap,) = capture(r, index, time=0.0)
            assert cap.pass_index == index and cap.pass_name == names[index] and not cap.depth
            assert cap.data.shape == (8, 8, 4) and cap.hdr
            assert np.array_equal(cap.data, np.broadcast_to(np.float32(value), (8, 8, 4)))
        # a normal frame afterwards draws every pass again
        frame_index = r.frame_index
        r.frame(0.0)
        assert r.frame_index == frame_index + 1
        assert np.allclose(r.read_float(), (1.5, 1.0, 1.5, 2.0))
        with pytest.raises(IndexError, match="pass 4 is not a pass"):
            capture(r, 4)
    finally:
        r.release()


def test_shadow_map_depth_is_linearised_with_the_light_cameras_near_and_far(ctx):
    doc = load(example_path("shadow_mapping"))
    r = _renderer(ctx, doc, (160, 120))
    try:
        r.frame(0.0)
        assert writers(r.effect, "shadow_map") == [0]
        (cap,) = capture(r, 0, ["shadow_map"], time=0.0)
        assert cap.depth and cap.data.shape == (1024, 1024, 1) and cap.projection is not None
        near, far = doc.nodes["light_cam"].params["near"], doc.nodes["light_cam"].params["far"]
        assert projection_range(cap.projection) == pytest.approx((near, far))
        d = cap.data[..., 0].astype(np.float64)
        drawn = d < 1.0
        assert 1000 < drawn.sum() < d.size, "the shadow map should show the objects over the far plane"
        z = 2.0 * d - 1.0
        formula = 2.0 * near * far / (far + near - z * (far - near))
        assert np.allclose(linear_depth(d, cap.projection), formula, rtol=1e-5)
        lin = linear_depth(d[drawn], cap.projection)
        # the light stands at (10, 10, 10), about 17 from the objects around the origin
        assert near < lin.min() and lin.max() < far and 12.0 < float(np.median(lin)) < 22.0
    finally:
        r.release()


def test_orthographic_depth_is_linear_between_near_and_far():
    from renderer.camera import orthographic

    p = orthographic(-1, 1, -1, 1, 2.0, 12.0)
    assert np.allclose(linear_depth(np.array([0.0, 0.5, 1.0]), p), [2.0, 7.0, 12.0])
    assert projection_range(p) == pytest.approx((2.0, 12.0))


def test_one_profiled_frame_times_every_pass_and_leaves_normal_frames_untimed(ctx):
    r = _renderer(ctx, _chain(), (8, 8))
    try:
        timings = profile_frame(r, 0.0)
        assert [t.name for t in timings] == ["pa", "pb", "pc", "pd"]
        assert all(t.gpu_ms is not None and t.gpu_ms > 0 for t in timings)
        assert not r.timer.enabled
        r.frame(0.0)
        assert r.timings == []
    finally:
        r.release()


def test_a_mistake_in_a_function_two_passes_share_names_both_passes(ctx):
    doc = load(example_path("shadow_mapping"))
    doc.add_node(Node("helper", "function", {"code": "float helper(float x)\n{\n    return x * undefined_q;\n}"}))
    doc.add_link(Link.parse("helper.result", "shadow_pass.functions"))
    doc.add_link(Link.parse("helper.result", "surface.functions"))
    compiled = compile_document(doc)
    r = EffectRenderer(ctx, compiled.effect, (32, 24), base_dir=doc.path.parent)
    try:
        with pytest.raises(ShaderCompileError) as info:
            r.build(sources=list(compiled.sources))
        by_pass = info.value.by_pass
        assert [name for name, _ in by_pass] == ["shadow_pass", "surface"]
        assert all(any("undefined_q" in d.message and d.node == "helper" for d in ds) for _, ds in by_pass)
        assert "2 passes do not compile: shadow_pass, surface" in str(info.value)
    finally:
        r.release()
