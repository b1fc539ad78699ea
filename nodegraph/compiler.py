"""The compile driver: a graph document in, the pass IR and GLSL for every live pass out.

The road, each step in its own module: check the document against the
limits (``nodegraph.limits``) and the node
vocabulary (``nodegraph.checks``), expand macros on a copy
(``nodegraph.expand``), schedule (``nodegraph.schedule``), lower to the IR
(``nodegraph.lower``) and check its render targets' sizes and memory against
the limits, validate and generate GLSL (``codegen``). Bad input
ends in a :class:`codegen.diagnostics.PassgraphError` whose diagnostics name the
node and its type, and the node of the user's document it belongs to
(``Diagnostic.owner``: the macro node, for a node of a macro's expansion);
warnings come back in the result, which also answers that question for any
node id (:meth:`CompileResult.document_node`).

Headless: no OpenGL and no GUI here (the command line and the editor call
this; the renderer takes the result).
"""

from __future__ import annotations

import gc
from dataclasses import dataclass, field, replace
from pathlib import Path

import nodes  # noqa: F401  (registers the node types)
from codegen.code_cache import trim_code_caches
from codegen.diagnostics import Diagnostic, PassgraphError
from codegen.glsl import generate_effect
from codegen.ir import Effect
from codegen.linemap import PassSource
from codegen.targets import DEFAULT_TARGET
from codegen.validate import validate_effect
from nodegraph import limits
from nodegraph.checks import check_document, raise_for
from nodegraph.document import Document, with_node_types
from nodegraph.expand import ExpandedDocument, expand_document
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
    expansion : ExpandedDocument or None
        ``document`` with the origin of every node that macro expansion
        made (see :attr:`origins` and :meth:`document_node`).
    """

    effect: Effect
    sources: list[PassSource]
    schedule: Schedule
    diagnostics: list[Diagnostic] = field(default_factory=list)
    document: Document | None = None
    target: str = DEFAULT_TARGET
    expansion: ExpandedDocument | None = None

    @property
    def origins(self) -> dict[str, str]:
        """Each node macro expansion made -> the macro node of the compiled document it came from."""
        return self.expansion.origins if self.expansion is not None else {}

    def document_node(self, node_id: str | None) -> str | None:
        """The id of the compiled document's node that node ``node_id`` (of any IR element, line or diagnostic) belongs to.

        A node of the compiled document answers for itself; a node made by
        expanding a macro belongs to that macro node (``blur_h_fn`` to
        ``blur``), whatever its id; an id neither knows gives None.

        Example
        -------
        >>> result = compile_file("examples/blur.json")                        # doctest: +SKIP
        >>> result.document_node("blur_h_fn"), result.document_node("surface")  # doctest: +SKIP
        ('blur', 'surface')
        """
        if self.expansion is None:
            return node_id
        return self.expansion.document_node(node_id)


def _with_owners(diags, doc: Document, expansion: ExpandedDocument | None) -> list[Diagnostic]:
    """The diagnostics, each naming a node given the node of ``doc`` it belongs to (``owner``) where known."""
    out = []
    for d in diags:
        if d.node is not None and d.owner is None:
            owner = expansion.document_node(d.node) if expansion is not None else (
                d.node if d.node in doc.nodes else None)
            if owner is not None:
                d = replace(d, owner=owner)
        out.append(d)
    return out


def _touched(doc: Document, expansion: ExpandedDocument) -> set[str]:
    """Ids of the expanded document's nodes that expansion made (a macro's id may live on, as
    another type), or whose links it changed."""
    expanded = expansion.document
    changed = set(doc.links).symmetric_difference(expanded.links)
    ends = {nid for link in changed for nid in (link.src, link.dst)}
    return {nid for nid in expanded.nodes if nid in ends or nid in expansion.origins}


def compile_document(doc: Document, target: str | None = None) -> CompileResult:
    """Compile a graph document to the pass IR and GLSL.

    Parameters
    ----------
    doc : Document
        The graph; it is not changed.
    target : str, optional
        The name of one of :data:`codegen.targets.TARGETS`; None means the
        document's ``settings["glsl"]`` (by default
        :data:`codegen.targets.DEFAULT_TARGET`).

    Returns
    -------
    CompileResult

    Raises
    ------
    PassgraphError
        A subclass (``GraphFormatError``, ``PinTypeError``, ``GraphCycleError``,
        ``CodegenError``) whose diagnostics name each offending node, its type
        and the node of ``doc`` it belongs to (``owner``).

    Example
    -------
    >>> result = compile_document(load("examples/shadow_mapping.json"))   # doctest: +SKIP
    >>> [s.name for s in result.sources]                                  # doctest: +SKIP
    ['shadow_pass', 'surface']
    """
    # What the last compile read from its code is kept, up to a bound, for an editor's next
    # compile; nothing is dropped during this one (see codegen.code_cache).
    trim_code_caches()
    # The cycle collector is off for the compile: a compile allocates objects in proportion to
    # the graph and keeps most of them to the end, so each full collection walks a heap that
    # only grows, and finds little; at 100 000 nodes the collections cost a fifth of the
    # compile's time, growing faster than the graph. What a compile drops is freed by reference
    # counting; the few cycles it leaves are collected once the collector is back on.
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _compile(doc, target)
    finally:
        if collecting:
            gc.enable()


def _compile(doc: Document, target: str | None) -> CompileResult:
    """:func:`compile_document`'s work, with the code caches trimmed and the collector off."""
    expansion = expanded = None
    try:
        raise_for(limits.document_problems(doc))   # first: a graph past a limit costs no more than reading it
        found = check_document(doc)
        raise_for(found)
        warnings = [d for d in found if d.severity != "error"]
        expansion = expand_document(doc)
        expanded = expansion.document
        if set(expanded.nodes) != set(doc.nodes):
            # The expansion's own links are checked too: a macro wired to an
            # unfitting texture shows up here, on the inner node. Only what the
            # expansion touched: the rest was checked just above.
            inner = check_document(expanded, only=_touched(doc, expansion))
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
        exc.diagnostics = _with_owners(with_node_types(exc.diagnostics, expanded, doc), doc, expansion)
        raise
    for pid in sched.culled:
        warnings.append(Diagnostic(f"pass '{pid}' is culled: nothing shown or kept depends on it",
                                   node=pid, severity="warning"))
    return CompileResult(effect=effect, sources=sources, schedule=sched,
                         diagnostics=_with_owners(with_node_types(warnings, expanded, doc), doc, expansion),
                         document=expanded, target=target, expansion=expansion)


def compile_file(path, target: str | None = None) -> CompileResult:
    """Load a graph file (``nodegraph.fileformat.load``) and compile it.

    Paths inside the graph are resolved against the file's folder.
    """
    return compile_document(load(Path(path)), target)
