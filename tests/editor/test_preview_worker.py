"""The preview worker on its own thread, with a stand-in compiler and renderer (no OpenGL, no window)."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import numpy as np

from codegen.diagnostics import Diagnostic, ShaderCompileError
from nodegraph.document import Document, Node
from nodegraph.editor.preview import PreviewWorker
from nodegraph.expand import copy_document
from nodes.errors import GraphFormatError


class FakeRenderer:
    def __init__(self, ctx, effect, size, base_dir=None):
        self.size = size
        self.base_dir = base_dir
        self.effect = effect
        self.built = False
        self.updates = []
        self.rotations = []
        self.camera_controller = SimpleNamespace(rotate=lambda dx, dy: self.rotations.append((dx, dy)),
                                                 zoom=lambda d: None, pan=lambda dx, dy: None)

    def build(self, log=None, sources=None):
        log("pass 'p': compiling fragment shader ... OK")
        self.built = True

    def update(self, effect, log=None, sources=None):
        if effect == "broken":
            raise ShaderCompileError("fragment shader failed",
                                     [Diagnostic("'x' undeclared", node="fn", line=2)])
        self.updates.append(effect)
        self.effect = effect
        return ["p"]

    def frame(self, t):
        pass

    def read_float(self):
        w, h = self.size
        value = 0.25 if self.effect == "first" else 0.75
        return np.full((h, w, 4), value, np.float32)

    def release(self):
        pass


def fake_compile(doc):
    if "bad" in doc.nodes:
        raise GraphFormatError("node 'bad': no such type", node="bad")
    effect = doc.nodes["fx"].params["effect"]
    src = SimpleNamespace(name="p", vertex=SimpleNamespace(text="#version 330 core\n// vs"),
                          fragment=SimpleNamespace(text="#version 330 core\n// fs"))
    return SimpleNamespace(effect=effect, sources=[src], diagnostics=[])


def doc_with(effect, bad=False):
    d = Document()
    d.add_node(Node("fx", "pass2d", {"effect": effect}))
    if bad:
        d.add_node(Node("bad", "nonsense"))
    return d


def wait_results(worker, n=1, timeout=10.0):
    out = []
    end = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < end:
        out += worker.results()
        time.sleep(0.01)
    return out


def make_worker():
    return PreviewWorker(size=(8, 6), compile_fn=fake_compile, context_fn=lambda: "ctx",
                         renderer_fn=FakeRenderer)


def test_build_renders_and_reports_sources_phases_and_frame_off_the_calling_thread():
    w = make_worker()
    try:
        w.submit(doc_with("first"), 1)
        (res,) = wait_results(w)
        assert res.serial == 1 and res.compiled and res.rendered
        assert [s.name for s in res.sources] == ["p"] and res.sources[0].fragment.endswith("// fs")
        assert "compiling fragment shader ... OK" in res.log
        assert w._thread is not threading.current_thread()
        out = np.zeros((6, 8, 4), np.float32)
        for _ in range(200):
            if w.take_frame(out):
                break
            time.sleep(0.01)
        assert float(out[0, 0, 0]) == 0.25
        assert not w.take_frame(out)  # taken once
    finally:
        w.stop()


def test_a_driver_error_names_the_node_and_the_last_good_image_stays():
    w = make_worker()
    try:
        w.submit(doc_with("first"), 1)
        wait_results(w)
        w.submit(doc_with("broken"), 2)
        (res,) = wait_results(w)
        assert [(d.node, d.line) for d in res.diagnostics] == [("fn", 2)]
        assert "building programs ... FAILED" in res.log and not res.rendered
        assert w.status == "shader error: see problems"
        w.camera("rotate", 5, 0)  # the last good effect still renders and follows the camera
        time.sleep(0.2)
        assert w._renderer.rotations == [(5.0, 0.0)]
    finally:
        w.stop()


def test_a_graph_error_is_reported_without_touching_the_renderer():
    w = make_worker()
    try:
        w.submit(doc_with("first", bad=True), 1)
        (res,) = wait_results(w)
        assert not res.compiled and [d.node for d in res.diagnostics] == ["bad"]
        assert "generating GLSL ... FAILED" in res.log
        assert w._renderer is None and w.status == "no image until the problems are fixed"
    finally:
        w.stop()


def test_a_compiler_bug_is_reported_as_a_problem_and_the_worker_keeps_building():
    def buggy_compile(doc):
        if "bad" in doc.nodes:
            raise KeyError("lost pin")
        return fake_compile(doc)

    w = PreviewWorker(size=(8, 6), compile_fn=buggy_compile, context_fn=lambda: "ctx", renderer_fn=FakeRenderer)
    try:
        w.submit(doc_with("first", bad=True), 1)
        (res,) = wait_results(w)
        assert not res.compiled and not res.rendered
        assert [d.message for d in res.diagnostics] == ["internal error while compiling: KeyError: 'lost pin'"]
        assert "generating GLSL ... FAILED (KeyError: 'lost pin')" in res.log
        w.submit(doc_with("first"), 2)
        (res,) = wait_results(w)
        assert res.serial == 2 and res.rendered
    finally:
        w.stop()


def test_newer_submits_replace_older_ones_not_yet_started():
    gate = threading.Event()

    def slow_compile(doc):
        gate.wait(5)
        return fake_compile(doc)

    w = PreviewWorker(size=(8, 6), compile_fn=slow_compile, context_fn=lambda: "ctx", renderer_fn=FakeRenderer)
    try:
        w.submit(doc_with("first"), 1)
        time.sleep(0.1)  # the worker is now inside build 1
        for serial in (2, 3, 4):
            w.submit(doc_with("second"), serial)
        gate.set()
        results = wait_results(w, n=2)
        assert [r.serial for r in results] == [1, 4]
    finally:
        w.stop()


def test_copy_document_is_equal_and_independent():
    d = doc_with("first")
    seen = []
    d.node_added.connect(seen.append)
    c = copy_document(d)
    assert c == d
    c.nodes["fx"].params["effect"] = "other"
    c.add_node(Node("n", "screen"))
    assert d.nodes["fx"].params["effect"] == "first" and seen == []
