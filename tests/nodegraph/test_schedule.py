"""Scheduling: culling from the screen, the deterministic order and its tie-break, after links,
reads through value nodes, texture lifetimes, and the errors for cycles and conflicting writes."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from nodegraph.document import Document, Link, Node
from nodegraph.fileformat import load
from nodegraph.schedule import schedule
from nodes.errors import GraphCycleError, GraphFormatError

ROOT = Path(__file__).resolve().parents[2]


class G:
    """Terse graph building: 2D passes that read and write textures through output nodes."""

    def __init__(self):
        self.doc = Document("sched")

    def texture(self, tid, **params):
        if tid not in self.doc.nodes:
            self.doc.add_node(Node(tid, "texture", params))
        return self

    def link(self, a, b):
        self.doc.add_link(Link.parse(a, b))
        return self

    def pass_(self, pid, reads=(), writes=(), semantics=None, blend=False):
        params = {} if semantics is None else {"semantics": semantics}
        self.doc.add_node(Node(pid, "pass2d", params))
        for t in reads:
            self.texture(t).link(f"{t}.read", f"{pid}.textures")
        for t in writes:
            out = f"{pid}_to_{t}"
            oparams = {"blend": {"src": "one", "dst": "one"}} if blend else {}
            self.doc.add_node(Node(out, "output", oparams))
            self.texture(t)
            self.link(f"{pid}.outputs", f"{out}.pass").link(f"{out}.target", f"{t}.write")
        return self

    def screen(self, tid):
        self.doc.add_node(Node("screen", "screen"))
        return self.link(f"{tid}.read", "screen.image")


def test_passes_nothing_shown_depends_on_are_culled():
    g = (G().pass_("a", writes=["t1"]).pass_("b", reads=["t1"], writes=["t2"])
         .pass_("unused", reads=["t1"], writes=["junk"]).pass_("also_unused", writes=["junk2"]).screen("t2"))
    s = schedule(g.doc)
    assert s.passes == ["a", "b"]
    assert s.culled == ["also_unused", "unused"]
    assert s.screen == "t2"
    assert s.reads["unused"] == ["t1"] and s.writes["unused"] == ["junk"]  # culled passes are still described
    assert "junk" not in s.lifetimes


def test_ties_are_broken_by_semantics_then_node_id():
    g = G()
    g.pass_("z_pre", writes=["t_z"], semantics="pre")
    g.pass_("a_post", writes=["t_a"], semantics="post")
    g.pass_("c_surface", writes=["t_c"], semantics="surface")
    g.pass_("b_surface", writes=["t_b"], semantics="surface")
    g.pass_("final", reads=["t_z", "t_a", "t_c", "t_b"], writes=["out"], semantics="post").screen("out")
    assert schedule(g.doc).passes == ["z_pre", "b_surface", "c_surface", "a_post", "final"]


def test_dependencies_win_over_the_tie_break():
    g = G().pass_("a_post", writes=["t1"], semantics="post").pass_("b_pre", reads=["t1"], writes=["t2"], semantics="pre")
    assert schedule(g.screen("t2").doc).passes == ["a_post", "b_pre"]


def test_after_links_order_passes_without_data_between_them():
    g = G().pass_("a", writes=["t_a"]).pass_("b", writes=["t_b"])
    g.pass_("final", reads=["t_a", "t_b"], writes=["out"]).screen("out")
    assert schedule(g.doc).passes == ["a", "b", "final"]
    g.link("b.done", "a.after")
    s = schedule(g.doc)
    assert s.passes == ["b", "a", "final"]
    assert s.graph.edges["b", "a"]["kind"] == "after"


def test_an_after_link_keeps_the_pass_it_follows_alive():
    g = G().pass_("prepass", writes=["scratch"]).pass_("main", writes=["out"]).screen("out")
    assert schedule(g.doc).culled == ["prepass"]
    g.link("prepass.done", "main.after")
    assert schedule(g.doc).passes == ["prepass", "main"]


def test_lifetimes_run_from_first_writer_to_last_reader():
    g = (G().pass_("a", writes=["t1", "long"]).pass_("b", reads=["t1"], writes=["t2"])
         .pass_("c", reads=["t2", "long"], writes=["final"]).screen("final"))
    s = schedule(g.doc)
    assert s.passes == ["a", "b", "c"]
    assert s.lifetimes == {"t1": (0, 1), "long": (0, 2), "t2": (1, 2), "final": (2, 2)}


def test_shown_and_kept_textures_live_to_the_end():
    g = G().pass_("a", writes=["shown"]).pass_("b", writes=["kept_one"])
    g.doc.nodes["kept_one"].params["keep"] = True
    s = schedule(g.screen("shown").doc)
    assert s.passes == ["a", "b"] and s.kept == ["kept_one"]
    assert s.lifetimes == {"shown": (0, 1), "kept_one": (1, 1)}


def test_a_kept_texture_replaces_the_screen():
    g = G().pass_("a", writes=["result"]).pass_("b", writes=["other"])
    g.doc.nodes["result"].params["keep"] = True
    s = schedule(g.doc)
    assert (s.passes, s.culled, s.screen) == (["a"], ["b"], None)


def test_schedule_is_deterministic_whatever_the_insertion_order():
    def build(order_seed):
        g = (G().pass_("shadow", writes=["smap"], semantics="pre").pass_("ao", writes=["ao_tex"], semantics="pre")
             .pass_("surface", reads=["smap", "ao_tex"], writes=["color"])
             .pass_("bloom", reads=["color"], writes=["glow"]).pass_("fxaa", reads=["color"], writes=["aa"])
             .pass_("mix", reads=["glow", "aa"], writes=["final"]).screen("final"))
        rng = random.Random(order_seed)
        doc = Document("shuffled")
        items = list(g.doc.nodes.values())
        rng.shuffle(items)
        for n in items:
            doc.add_node(n.copy())
        links = list(g.doc.links)
        rng.shuffle(links)
        for k in links:
            doc.add_link(k)
        return schedule(doc)

    first = build(0)
    assert first.passes == ["ao", "shadow", "surface", "bloom", "fxaa", "mix"]
    for seed in range(1, 6):
        other = build(seed)
        assert (other.passes, other.lifetimes, other.culled) == (first.passes, first.lifetimes, first.culled)


def test_a_cycle_is_printed_node_by_node():
    g = G().pass_("blur_h", reads=["tmp2"], writes=["tmp"]).pass_("blur_v", reads=["tmp"], writes=["tmp2"])
    g.screen("tmp2")
    with pytest.raises(GraphCycleError) as info:
        schedule(g.doc)
    assert info.value.message == "cycle: blur_h -> tmp -> blur_v -> tmp2 -> blur_h"
    assert info.value.cycle == ["blur_h", "tmp", "blur_v", "tmp2"]
    assert info.value.diagnostics[0].node == "blur_h" and info.value.diagnostics[0].node_type == "pass2d"


def test_a_cycle_of_after_links():
    g = G().pass_("b", writes=["t1"]).pass_("a", reads=["t1"], writes=["t2"]).screen("t2")
    g.link("a.done", "b.after")
    with pytest.raises(GraphCycleError, match=r"^cycle: a -> b -> t1 -> a$"):
        schedule(g.doc)


def test_a_pass_reading_and_writing_one_texture_names_both():
    g = G().pass_("blur", reads=["tmp"], writes=["tmp"]).screen("tmp")
    with pytest.raises(GraphCycleError) as info:
        schedule(g.doc)
    assert info.value.message == ("pass 'blur' reads and writes texture 'tmp': a pass cannot sample its own "
                                  "target; render into another texture and read that one")
    assert info.value.cycle == ["blur", "tmp"]


def test_no_screen_is_an_error():
    g = G().pass_("a", writes=["t"])
    with pytest.raises(GraphFormatError) as info:
        schedule(g.doc)
    assert info.value.message == "the graph has no 'screen' node: nothing is shown"


def test_two_screens_and_an_empty_screen_are_errors():
    g = G().pass_("a", writes=["t"]).screen("t")
    g.doc.add_node(Node("screen2", "screen"))
    with pytest.raises(GraphFormatError, match=r"has 2 'screen' nodes \('screen', 'screen2'\)"):
        schedule(g.doc)
    g.doc.remove_node("screen")
    with pytest.raises(GraphFormatError, match="the screen shows nothing") as info:
        schedule(g.doc)
    assert (info.value.diagnostics[0].node, info.value.diagnostics[0].pin) == ("screen2", "image")


def test_two_writers_of_one_texture_need_an_order():
    g = G().pass_("a", writes=["color"]).pass_("b", writes=["color"]).screen("color")
    with pytest.raises(GraphFormatError) as info:
        schedule(g.doc)
    assert info.value.message == ("texture 'color' is written by passes 'a' and 'b' with no order between them: "
                                  "link 'a.done' to 'b.after' (or the reverse), or let one of them blend into it")
    g.link("b.done", "a.after")
    assert schedule(g.doc).passes == ["b", "a"]


def test_a_blending_writer_goes_after_the_one_that_replaces():
    g = G().pass_("a_glow", writes=["color"], blend=True).pass_("b_base", writes=["color"]).screen("color")
    s = schedule(g.doc)
    assert s.passes == ["b_base", "a_glow"]
    assert s.lifetimes["color"] == (0, 1)


def test_reads_through_value_nodes_count_as_reads():
    g = G().pass_("scene_pass", writes=["color"]).pass_("lib_pass", writes=["lut"])
    g.doc.add_node(Node("post", "pass2d"))
    g.doc.add_node(Node("tone", "function", {"code": "vec4 tone(sampler2D src, vec2 uv) { return grade(texture(src, uv)); }"}))
    g.doc.add_node(Node("grade", "function", {"code": "vec4 grade(vec4 c) { return c; }"}))
    g.doc.add_node(Node("lutf", "function", {"code": "vec4 lutf(sampler2D t) { return texture(t, vec2(0.5)); }"}))
    g.doc.add_node(Node("post_out", "output"))
    g.texture("final")
    for a, b in [("color.read", "tone.src"), ("tone.result", "post_out.value"), ("post.outputs", "post_out.pass"),
                 ("post_out.target", "final.write"), ("grade.result", "post.functions"), ("lut.read", "lutf.t"),
                 ("lutf.result", "post.functions")]:
        g.link(a, b)
    s = schedule(g.screen("final").doc)
    assert s.reads["post"] == ["lut", "color"]  # the library function's sampler first: pins before outputs
    assert s.passes == ["lib_pass", "scene_pass", "post"]
    assert s.graph.edges["color", "post"]["kind"] == "read"


def test_depth_targets_are_writes():
    doc = Document("depth")
    for nid, t, p in [("scene", "scene", {}), ("cam", "camera", {}), ("shadow", "pass3d", {"semantics": "pre"}),
                      ("smap", "texture", {"kind": "depth", "format": "depth32f"}), ("post", "pass2d", {}),
                      ("o", "output", {}), ("final", "texture", {}), ("screen", "screen", {})]:
        doc.add_node(Node(nid, t, p))
    for a, b in [("scene.scene", "shadow.scene"), ("cam.camera", "shadow.camera"), ("shadow.depth", "smap.write"),
                 ("smap.read", "post.textures"), ("post.outputs", "o.pass"), ("o.target", "final.write"),
                 ("final.read", "screen.image")]:
        doc.add_link(Link.parse(a, b))
    s = schedule(doc)
    assert s.writes["shadow"] == ["smap"] and s.outputs["post"] == ["o"]
    assert s.passes == ["shadow", "post"] and s.lifetimes["smap"] == (0, 1)
    assert sorted(s.graph.nodes) == ["final", "post", "screen", "shadow", "smap"]


def test_schedule_never_changes_the_document():
    g = G().pass_("a", writes=["t1"]).pass_("b", reads=["t1"], writes=["t2"]).screen("t2")
    before = g.doc.snapshot()
    schedule(g.doc)
    assert g.doc.snapshot() == before


def test_macros_are_expanded_before_scheduling():
    doc = load(ROOT / "examples" / "blur.json")
    s = schedule(doc)
    assert s.passes == ["surface", "blur_h", "blur_v"]
    assert "blur" in doc.nodes and doc.nodes["blur"].type == "blur"  # the user's graph keeps its macro


def test_shadow_mapping_example_schedule():
    s = schedule(load(ROOT / "examples" / "shadow_mapping.json"))
    assert s.passes == ["shadow_pass", "surface"]
    assert s.culled == []
    assert s.lifetimes["shadow_map"] == (0, 1)


def test_a_glow_reads_the_frame_and_blends_back_onto_it():
    g = (G().pass_("surface", writes=["frame"]).pass_("bright", reads=["frame"], writes=["small"])
         .pass_("blur", reads=["small"], writes=["glow"]).pass_("add", reads=["glow"], writes=["frame"], blend=True)
         .pass_("later", reads=["frame"], writes=["final"]).screen("final"))
    s = schedule(g.doc)
    # 'bright' reads the frame before the glow is added; 'later' reads it after
    assert s.passes == ["surface", "bright", "blur", "add", "later"]
    assert s.graph.edges["add", "frame"]["kind"] == "blend"
    assert s.lifetimes["frame"] == (0, 4)


def test_a_loop_without_blending_is_still_a_cycle():
    g = (G().pass_("surface", writes=["frame"]).pass_("bright", reads=["frame"], writes=["small"])
         .pass_("add", reads=["small"], writes=["frame"]).screen("frame"))
    with pytest.raises(GraphCycleError, match=r"^cycle: add -> frame -> bright -> small -> add$"):
        schedule(g.doc)
