"""How much work compiling does, counted rather than timed: each function's code is read once
however many there are, and many passes blending onto one texture cost the scheduler no more
walks of the graph than a few do. (How long it takes is the compile benchmark's to say.)"""

from __future__ import annotations

from collections import Counter

import networkx as nx

from benchmarks.compile import big_graph, blending_graph
from codegen import code_cache, functions
from codegen.code_cache import trim_code_caches
from nodegraph.compiler import compile_document
from nodegraph.document import Document
from nodegraph.schedule import schedule


def test_compiling_a_2000_node_chain_reads_each_function_code_once(monkeypatch):
    doc = big_graph(200, tag="counted_")  # 2000 nodes, 200 passes, 797 functions of their own
    # a limit far below the graph's code: it bounds what is kept between compiles, never during one
    monkeypatch.setattr(code_cache, "CODE_CACHE_LIMIT", 100)
    codes = [n.params["code"] for n in doc.nodes.values() if n.type == "function"]
    read: Counter[str] = Counter()
    parse = functions._parse

    def counted(code, *args):
        read[code] += 1
        return parse(code, *args)

    trim_code_caches(limit=0)  # nothing known from earlier tests
    monkeypatch.setattr(functions, "_parse", counted)
    result = compile_document(doc)
    assert len(result.sources) == 200 and len(set(codes)) == 797
    # checks, composition, lowering, validation and generation all ask; the code is read once
    assert read == Counter(set(codes))
    trim_code_caches()
    assert functions._parse_code.cache_info().currsize == 0  # more than the limit: emptied for the next compile


def _walks(monkeypatch, doc: Document) -> tuple[list[str], int]:
    """The pass order, and how many times the scheduler walked a graph to find what leads where."""
    walks = []
    for name in ("ancestors", "descendants", "has_path"):
        real = getattr(nx, name)
        monkeypatch.setattr(nx, name, lambda *a, real=real, name=name: walks.append(name) or real(*a))
    order = schedule(doc).passes
    monkeypatch.undo()
    return order, len(walks)


def test_many_passes_blending_onto_one_texture_cost_no_more_walks_than_a_few(monkeypatch):
    few_order, few = _walks(monkeypatch, blending_graph(5))
    many_order, many = _walks(monkeypatch, blending_graph(300))
    assert few_order == ["base", *(f"light{i}" for i in range(5)), "tone"]
    assert many_order[0] == "base" and many_order[-1] == "tone"
    assert sorted(many_order[1:-1]) == sorted(f"light{i}" for i in range(300))
    # the replacing pass before every blending one, the reader after all of them:
    # found by a fixed number of walks, not one per blending pass or per pair of them
    assert many == few
