"""The compile driver: a graph document in, the pass IR and GLSL for every live pass out.

The road, each step in its own module: check the document against the
limits (``nodegraph.limits``) and the node
vocabulary (``nodegraph.checks``), expand macros on a copy
(``nodegraph.expand``), schedule (``nodegraph.schedule``), lower to the IR
(``nodegraph.lower``) and check its render targets' sizes and memory against
the limits, validate and generate GLSL (``codegen``). Bad input
ends in a :class:`codegen.errors.PassgraphError` whose diagnostics name the
node and its type; warnings come back in the result.

Headless: no OpenGL and no GUI here (the command line and the editor call
this; the renderer takes the result).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import nodes  # noqa: F401  (registers the node types)
from codegen.errors import Diagnostic, PassgraphError
from codegen.glsl import generate_effect
from codegen.ir import Effect
from codegen.linemap import PassSource
from codegen.validate import validate_effect
from nodegraph import limits
from nodegraph.checks import check_document, raise_for
from nodegraph.document import Document
from nodegraph.expand import expand_macros
from nodegraph.fileformat import load
from nodegraph.lower import lower
from nodegraph.schedule import Schedule, schedule


@dataclass
class CompileResult:
    """Everything one compilation produced.

    Attributes
    ----------
    effect : Effect
        The pass IR.
    sources : list of PassSource
        Vertex and fragment shader (with line maps) of each live pass, in order.
    schedule : Schedule
        Pass order, culled passes, lifetimes.
    diagnostics : list of Diagnostic
        Warnings (errors raise instead).
    document : Document
        The document that was lowered: a copy with macros expanded.
    target : str
        The GLSL target the sources were written for.
    """

    effect: Effect
    sources: list[PassSource]
    schedule: Schedule
    diagnostics: list[Diagnostic] = field(default_factory=list)
    document: Document | None = None
    target: str = "330"


def _with_types(diags, *docs: Document) -> list[Diagnostic]:
    out = []
    for d in diags:
        if d.node is not None and not d.node_type:
            for doc in docs:
                if doc is not None and d.node in doc.nodes:
                    d = dataclasses.replace(d, node_type=doc.nodes[d.node].type)
                    break
        out.append(d)
    return out


def _touched(doc: Document, expanded: Document) -> set[str]:
    """Ids of the expanded document's nodes that expansion made (a macro's id may live on, as
    another type), or whose links it changed."""
    changed = set(doc.links).symmetric_difference(expanded.links)
    ends = {nid for link in changed for nid in (link.src, link.dst)}
    return {nid for nid, node in expanded.nodes.items()
            if nid in ends or nid not in doc.nodes or doc.nodes[nid].type != node.type}


def compile_document(doc: Document, target: str | None = None) -> CompileResult:
    """Compile a graph document to the pass IR and GLSL.

    Parameters
    ----------
    doc : Document
        The graph; it is not changed.
    target : str, optional
        ``"330"``, ``"410"``, ``"420"``, ``"450"`` or ``"300es"``; None means
        the document's ``settings["glsl"]`` (default ``"330"``).

    Returns
    -------
    CompileResult

    Raises
    ------
    PassgraphError
        A subclass (``GraphFormatError``, ``PinTypeError``, ``GraphCycleError``,
        ``CodegenError``) whose diagnostics name each offending node and its type.

    Example
    -------
    >>> result = compile_document(load("examples/shadow_mapping.json"))   # doctest: +SKIP
    >>> [s.name for s in result.sources]                                  # doctest: +SKIP
    ['shadow_pass', 'surface']
    """
    expanded = None
    try:
        raise_for(limits.document_problems(doc))   # first: a graph past a limit costs no more than reading it
        found = check_document(doc)
        raise_for(found)
        warnings = [d for d in found if d.severity != "error"]
        expanded = expand_macros(doc)
        if set(expanded.nodes) != set(doc.nodes):
            # The expansion's own links are checked too: a macro wired to an
            # unfitting texture shows up here, on the inner node. Only what the
            # expansion touched: the rest was checked just above.
            inner = check_document(expanded, only=_touched(doc, expanded))
            raise_for(inner)
            seen = {(d.node, d.message) for d in warnings}
            warnings += [d for d in inner if d.severity != "error" and (d.node, d.message) not in seen]
        sched = schedule(expanded)
        effect = lower(expanded, sched)
        raise_for(limits.effect_problems(effect, settings=doc.settings))
        found = validate_effect(effect)
        warnings += [d for d in found if d.severity != "error"]
        target = effect.glsl if target is None else target
        sources = generate_effect(effect, target, diagnostics=found)  # validated once, just above
    except PassgraphError as exc:
        exc.diagnostics = _with_types(exc.diagnostics, expanded, doc)
        raise
    for pid in sched.culled:
        warnings.append(Diagnostic(f"pass '{pid}' is culled: nothing shown or kept depends on it",
                                   node=pid, severity="warning"))
    return CompileResult(effect=effect, sources=sources, schedule=sched,
                         diagnostics=_with_types(warnings, expanded, doc), document=expanded, target=target)


def compile_file(path, target: str | None = None) -> CompileResult:
    """Load a graph file (``nodegraph.fileformat.load``) and compile it.

    Paths inside the graph are resolved against the file's folder.
    """
    return compile_document(load(Path(path)), target)
