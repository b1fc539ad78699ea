"""Fuzzed graph files through load, check and compile: accepted, or diagnosed in the documented form, never another exception.

Files are mutations of the shipped examples and files drawn from the shipped
JSON Schema (``strategies.py``). An accepted file must also save to text that
loads again as the same text, and compile to shaders and a plan that can be
written as UTF-8.
"""

from __future__ import annotations

from diagnostics import assert_well_formed
from hypothesis import event, given
from strategies import mutated_examples, schema_files
from tally import count

from codegen.diagnostics import PassgraphError
from nodegraph import fileformat
from nodegraph.checks import check_document
from nodegraph.compiler import compile_document
from nodegraph.json_text import format_json
from nodegraph.plan import build_plan


def _through_the_pipeline(text: str) -> str:
    """Load, check, compile and write ``text``; return how far it got."""
    try:
        doc = fileformat.loads(text)
    except PassgraphError as exc:
        assert_well_formed(exc.diagnostics)
        return "refused by the loader"
    saved = fileformat.dumps(doc)
    assert fileformat.dumps(fileformat.loads(saved)) == saved
    saved.encode("utf-8")
    assert_well_formed(check_document(doc))
    try:
        result = compile_document(doc)
    except PassgraphError as exc:
        assert_well_formed(exc.diagnostics)
        return "diagnosed"
    assert_well_formed(result.diagnostics)
    for source in result.sources:
        source.vertex.text.encode("utf-8")
        source.fragment.text.encode("utf-8")
    culled = list((result.schedule.culled if result.schedule else ()) or result.effect.culled)
    try:
        plan = build_plan(result.effect, result.sources, culled, None, result.target)
    except PassgraphError as exc:  # a model or image file the plan cannot read
        assert_well_formed(exc.diagnostics)
        return "compiled, plan refused"
    format_json(plan.data).encode("utf-8")
    return "compiled"


@given(mutated_examples())
def test_a_mutated_example_is_compiled_or_diagnosed_in_the_documented_form(text):
    outcome = _through_the_pipeline(text)
    event(outcome)
    count(f"mutated examples {outcome}")


@given(schema_files())
def test_a_file_drawn_from_the_schema_is_compiled_or_diagnosed_in_the_documented_form(text):
    outcome = _through_the_pipeline(text)
    event(outcome)
    count(f"schema files {outcome}")
