"""Checks of a document against the node vocabulary: types, parameters, pins and links.

:func:`check_document` lists every problem it finds as a
:class:`codegen.errors.Diagnostic` (it raises nothing for bad input), so the
command line can print them all and the editor can colour the nodes;
:func:`check_link` lets the editor refuse one link, with the reason, before
adding it.

Messages about one node do not repeat its id (the diagnostic carries
``node``, ``node_type`` and ``pin`` and the printed form names the node);
messages about a link name both ends. What a graph means as a whole (a
screen, cycles, passes writing one texture) is ``nodegraph.schedule``'s to
check. No OpenGL, no GUI and no changes to the document here.
"""

from __future__ import annotations

from collections.abc import Iterable

import nodes  # noqa: F401  (registers the built-in node types)
from codegen.errors import Diagnostic, GraphFormatError, PassgraphError, PinTypeError
from nodegraph.document import Document, Link, Node
from nodes import pins, registry
from nodes.params import close_matches, param_message
from nodes.registry import NodeType, ParamSpec


def node_type_of(node: Node) -> type[NodeType] | None:
    """The registered type of a node (aliases resolved), or None when unknown."""
    try:
        return registry.get_type(node.type, node=node.id)
    except GraphFormatError:
        return None


def unknown_type_message(type_name: str) -> str:
    """"unknown node type 'pas3d'; did you mean pass3d?" (or the list of known types)."""
    known = sorted(registry.all_types())
    close = close_matches(type_name, known)
    if close:
        return f"unknown node type '{type_name}'; did you mean {', '.join(close)}?"
    return f"unknown node type '{type_name}' (known types: {', '.join(known)})"


def hook_message(cls: type[NodeType], missing) -> str:
    """Why nodes of a type that lacks a hook its role needs cannot be compiled.

    Example
    -------
    >>> hook_message(Half, ["a value_expression() hook (what GLSL its value pins stand for)"])  # doctest: +SKIP
    "node type 'half' (role 'value') has no value_expression() hook (what GLSL its value pins stand for), so its nodes cannot be compiled"
    """
    lacking = " and ".join(m.removeprefix("a ") for m in missing)
    return f"node type '{cls.type_name}' (role '{cls.role}') has no {lacking}, so its nodes cannot be compiled"


def check_params(node: Node) -> list[Diagnostic]:
    """Problems with one node's type and parameters.

    A type that lacks a hook its role needs (``nodes.registry.missing_hooks``),
    unknown parameter names, values of the wrong kind or out of range
    (:func:`nodes.params.param_message`, the wording a type's own checks of
    its limits use too), then (when those are fine) the type's own
    :meth:`NodeType.check`.
    """
    return _check_params(node, node_type_of(node))


def _check_params(node: Node, cls: type[NodeType] | None) -> list[Diagnostic]:
    if cls is None:
        return [Diagnostic(unknown_type_message(node.type), node=node.id, node_type=node.type)]

    def diag(message):
        return Diagnostic(message, node=node.id, node_type=node.type)

    missing = registry.missing_hooks(cls)
    if missing:
        # refused here, with the reason, rather than failing later inside composition or lowering
        return [diag(hook_message(cls, missing))]
    found = []
    specs = _param_specs(cls)
    for key, value in node.params.items():
        spec = specs.get(key)
        if spec is None:
            known = list(specs)
            hint = close_matches(key, known)
            guess = f"; did you mean '{hint[0]}'?" if hint else ""
            listed = ", ".join(known) if known else "none"
            found.append(diag(f"unknown parameter '{key}'{guess} (parameters of {cls.type_name}: {listed})"))
            continue
        message = param_message(spec, value)
        if message:
            found.append(diag(message))
    if not found:
        # a view, not a copy: the checks only read, and copying every node's parameters was most of their cost
        for message in cls.check(cls.params_view(node.params)):
            found.append(diag(message))
    return found


_SPECS: dict[type, dict[str, ParamSpec]] = {}


def _param_specs(cls: type[NodeType]) -> dict[str, ParamSpec]:
    """A type's parameter specs by name, in declaration order (built once per type)."""
    specs = _SPECS.get(cls)
    if specs is None:
        specs = _SPECS[cls] = {p.name: p for p in cls.params}
    return specs


def _pin_names(specs) -> str:
    return ", ".join(p.name for p in specs) or "none"


class _Pins:
    """Each node's type and pins, looked up once for all the links of a graph."""

    _MISSING = object()

    def __init__(self) -> None:
        self.known: dict[str, tuple | None] = {}
        # One entry for each (type, pins) a graph has, shared by its nodes: types hand out the
        # same pin tuples for equal parameters, and 100 000 nodes each with their own two
        # dicts kept the collector busy. An entry holds the tuples its key names by id, so
        # those ids cannot be taken by other tuples while the table lives.
        self._shared: dict[tuple, tuple] = {}

    def of(self, node: Node):
        """(type, input pins, output pins, inputs by name, outputs by name), or None for an unknown type."""
        found = self.known.get(node.id, self._MISSING)
        if found is not self._MISSING:
            return found
        cls = node_type_of(node)
        if cls is None:
            found = None
        else:
            ins, outs = cls.inputs(node.params), cls.outputs(node.params)
            key = (cls, id(ins), id(outs))
            found = self._shared.get(key)
            if found is None:
                found = self._shared[key] = (cls, ins, outs, {p.name: p for p in ins}, {p.name: p for p in outs})
        self.known[node.id] = found
        return found


def _link_problem(doc: Document, link: Link, table: _Pins | None = None) -> Diagnostic | None:
    """What is wrong with one link on its own (not counting other links)."""
    found = _link_problem_kind(doc, link, table)
    return None if found is None else found[0]


def _link_problem_kind(doc: Document, link: Link,
                       table: _Pins | None = None) -> tuple[Diagnostic, type[PassgraphError]] | None:
    for nid in (link.src, link.dst):
        if nid not in doc.nodes:
            return Diagnostic(f"link {link} names missing node '{nid}'", node=nid), GraphFormatError
    src, dst = doc.nodes[link.src], doc.nodes[link.dst]
    table = table if table is not None else _Pins()
    src_info, dst_info = table.of(src), table.of(dst)
    if src_info is None or dst_info is None:
        return None  # the node itself is reported as having an unknown type
    if link.src == link.dst:
        return Diagnostic(f"link {link} joins node '{src.id}' to itself", node=src.id, node_type=src.type,
                          pin=link.dst_pin), GraphFormatError

    src_t, src_inputs, src_outputs, src_in_names, src_out_names = src_info
    sp = src_out_names.get(link.src_pin)
    if sp is None:
        if link.src_pin in src_in_names:
            message = (f"link {link} starts at '{link.src_ref}', an input pin: a link goes from an output pin "
                       f"to an input pin (output pins of '{src.id}' ({src.type}): {_pin_names(src_outputs)})")
        else:
            message = (f"node '{src.id}' ({src.type}) has no output pin '{link.src_pin}'; "
                       f"its output pins are: {_pin_names(src_outputs)}")
        return Diagnostic(message, node=src.id, node_type=src.type, pin=link.src_pin), GraphFormatError

    _, dst_inputs, dst_outputs, dst_in_names, dst_out_names = dst_info
    dp = dst_in_names.get(link.dst_pin)
    if dp is None:
        if link.dst_pin in dst_out_names:
            message = (f"link {link} ends at '{link.dst_ref}', an output pin: a link goes into an input pin "
                       f"(input pins of '{dst.id}' ({dst.type}): {_pin_names(dst_inputs)})")
        else:
            message = (f"node '{dst.id}' ({dst.type}) has no input pin '{link.dst_pin}'; "
                       f"its input pins are: {_pin_names(dst_inputs)}")
        return Diagnostic(message, node=dst.id, node_type=dst.type, pin=link.dst_pin), GraphFormatError

    why = pins.pins_problem(src_t.type_name, src.id, link.src_pin, sp.type, dst.id, link.dst_pin, dp.type)
    if why:
        return Diagnostic(why, node=dst.id, node_type=dst.type, pin=link.dst_pin), PinTypeError
    return None


def check_link(doc: Document, link: Link, ignore: Iterable[Link] = ()) -> Diagnostic | None:
    """Why ``link`` cannot be added to ``doc``, or None when it can.

    Refused: a missing node or pin, a node of an unknown type, a link from
    an input pin or into an output pin, pin types that do not fit (only ``float -> vecN`` and
    ``vec3 -> vec4`` convert implicitly), a second link into a pin that takes
    one, a link already present, and a node linked to itself.

    Parameters
    ----------
    doc : Document
        The graph the link would join.
    link : Link
        The candidate link.
    ignore : iterable of Link
        Links of ``doc`` to judge as if they were gone: the link that a new
        one into a one-link pin would replace.

    Returns
    -------
    Diagnostic or None
        The reason, pointing at the node and pin at fault.

    Example
    -------
    >>> why = check_link(doc, Link.parse("noise.result", "blur_h.uv"))  # doctest: +SKIP
    >>> why.message                                                   # doctest: +SKIP
    "pin 'uv' of node 'blur_h' expects vec2, got vec3 from 'noise.result'"
    """
    found = _check_link(doc, link, ignore)
    return None if found is None else found[0]


def _check_link(doc: Document, link: Link, ignore: Iterable[Link] = ()) -> tuple[Diagnostic, type[PassgraphError]] | None:
    table = _Pins()
    found = _link_problem_kind(doc, link, table)
    if found is not None:
        return found
    for end in (doc.nodes[link.src], doc.nodes[link.dst]):
        if table.of(end) is None:  # no pins to check against: refuse rather than guess
            return Diagnostic(unknown_type_message(end.type), node=end.id, node_type=end.type), GraphFormatError
    dst = doc.nodes[link.dst]
    ignored = set(ignore)
    if link in doc.links and link not in ignored:
        return Diagnostic(f"link {link} is already there", node=dst.id, node_type=dst.type,
                          pin=link.dst_pin), GraphFormatError
    spec = table.of(dst)[3][link.dst_pin]  # the pin exists: _link_problem_kind looked for it
    if not spec.multi:
        existing = [k for k in doc.links_into(dst.id, link.dst_pin) if k not in ignored]
        if existing:
            return Diagnostic(f"pin '{link.dst_pin}' of node '{dst.id}' takes one link and already has one "
                              f"from '{existing[0].src_ref}'", node=dst.id, node_type=dst.type,
                              pin=link.dst_pin), GraphFormatError
    return None


def link_error(doc: Document, link: Link) -> PassgraphError | None:
    """:func:`check_link`'s reason as an exception to raise, or None.

    :class:`codegen.errors.PinTypeError` when the pin types do not fit,
    :class:`codegen.errors.GraphFormatError` for every other reason.
    """
    found = _check_link(doc, link)
    if found is None:
        return None
    diag, cls = found
    return cls(diag.format(), [diag])


def check_document(doc: Document, only: Iterable[str] | None = None) -> list[Diagnostic]:
    """Every problem of a document against the node vocabulary.

    Parameters
    ----------
    doc : Document
    only : iterable of str, optional
        Check only what concerns these node ids: their types and parameters,
        the links to or from them, and their pins' link counts. The result is
        exactly the part of the whole check's result about them. None checks
        everything. (The compiler checks again, after expanding macros, only
        what the expansion touched.)

    Returns
    -------
    list of Diagnostic
        In document order: each node's type and parameters, then each link,
        then pins taking too many links and required pins left unlinked.
        Empty when all is well.
    """
    only = None if only is None else set(only)
    chosen = [n for n in doc.nodes.values() if only is None or n.id in only]
    links = doc.links if only is None else [k for k in doc.links if k.src in only or k.dst in only]
    found: list[Diagnostic] = []
    table = _Pins()
    for node in chosen:
        info = table.of(node)
        found.extend(_check_params(node, info[0] if info is not None else None))

    # Only links that are fine on their own count towards a pin's links, so
    # one bad link is not reported a second time as "too many links".
    counts: dict[tuple[str, str], list[Link]] = {}
    for link in links:
        problem = _link_problem(doc, link, table)
        if problem is not None:
            found.append(problem)
        else:
            counts.setdefault((link.dst, link.dst_pin), []).append(link)
    for node in chosen:
        info = table.of(node)
        if info is None:
            continue
        for spec in info[1]:
            linked = counts.get((node.id, spec.name), [])
            if not spec.multi and len(linked) > 1:
                sources = ", ".join(f"'{k.src_ref}'" for k in linked)
                found.append(Diagnostic(f"pin '{spec.name}' takes one link, but has {len(linked)}: from {sources}",
                                        node=node.id, node_type=node.type, pin=spec.name))
            if not spec.optional and not linked:
                found.append(Diagnostic(f"required input pin '{spec.name}' ({spec.type}) is not linked",
                                        node=node.id, node_type=node.type, pin=spec.name))
    return found


def raise_for(diagnostics: list[Diagnostic]) -> None:
    """Raise GraphFormatError holding every error among ``diagnostics`` (warnings pass).

    The summary is the only error's message, or how many there are.
    """
    errors = [d for d in diagnostics if d.severity == "error"]
    if errors:
        summary = errors[0].format() if len(errors) == 1 else f"{len(errors)} problems in the graph"
        raise GraphFormatError(summary, errors)
