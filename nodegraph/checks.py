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

import difflib
import json
from collections.abc import Iterable

import nodes  # noqa: F401  (registers the built-in node types)
from codegen.errors import Diagnostic, GraphFormatError, PassgraphError, PinTypeError
from nodegraph.document import Document, Link, Node
from nodes import pins, registry
from nodes.numbers import is_number, number_problem, shown_number
from nodes.registry import NodeType, ParamSpec
from nodes.textures import parse_size

_VECTOR_SIZES = {"vec2": 2, "vec3": 3, "vec4": 4, "color": 3}


def _shown(value, limit: int = 60) -> str:
    if isinstance(value, (int, float)) and not isinstance(value, bool) and not is_number(value):
        return shown_number(value)  # json.dumps would write NaN, or refuse an integer of 4300 digits
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _close(word: str, choices) -> list[str]:
    return difflib.get_close_matches(word, list(choices), n=3, cutoff=0.6)


def param_problem(spec: ParamSpec, value) -> str | None:
    """Why ``value`` does not fit parameter ``spec``, or None when it does.

    Checks the JSON shape for the spec's ``kind``, ``choices`` and
    ``minimum``/``maximum``; what only the node type knows (a value that
    fits a GLSL type, say) is left to ``NodeType.check``.

    Example
    -------
    >>> param_problem(ParamSpec("near", "float", 0.1, minimum=0.0), -1)
    'expects a number >= 0.0, got -1'
    """
    kind = spec.kind
    if value is None:
        return None if spec.default is None else f"expects {_expected(spec)}, got null"
    if kind in ("float", "int"):
        whole = kind == "int"
        why = number_problem(value)
        if why:
            return f"expects {_expected(spec)}, got {_shown(value)}, which {why}"
        if not is_number(value) or (whole and not isinstance(value, int)):
            return f"expects {_expected(spec)}, got {_shown(value)}"
        if spec.minimum is not None and value < spec.minimum or spec.maximum is not None and value > spec.maximum:
            return f"expects {_expected(spec)}, got {_shown(value)}"
        return None
    if kind == "bool":
        return None if isinstance(value, bool) else f"expects true or false, got {_shown(value)}"
    if kind in ("str", "glsl", "path"):
        if not isinstance(value, str):
            return f"expects {_expected(spec)}, got {_shown(value)}"
        if kind == "path" and "\0" in value:
            # resolving it would raise ValueError ("embedded null byte") deep in the lowering
            return f"expects {_expected(spec)}, got {_shown(value)}, which holds a NUL character no file name can hold"
        return None
    if kind == "enum":
        if value in spec.choices:
            return None
        hint = _close(value, [str(c) for c in spec.choices]) if isinstance(value, str) else []
        guess = f"; did you mean {_shown(hint[0])}?" if hint else ""
        return f"expects one of {', '.join(_shown(c) for c in spec.choices)}, got {_shown(value)}{guess}"
    if kind in _VECTOR_SIZES:
        n = _VECTOR_SIZES[kind]
        if isinstance(value, list) and len(value) == n and all(is_number(v) for v in value):
            return None
        return f"expects {_expected(spec)}, got {_shown(value)}{_number_reason(value)}"
    if kind == "size":
        try:
            parse_size(value)
        except ValueError as exc:
            return str(exc)
        return None
    if kind == "list":
        return None if isinstance(value, list) else f"expects a list, got {_shown(value)}"
    if kind == "dict":
        return None if isinstance(value, dict) else f"expects an object, got {_shown(value)}"
    if kind == "value":
        if _plain_value(value):
            return None
        return f"expects a number, a boolean or a list of them, got {_shown(value)}{_number_reason(value)}"
    return None  # a kind this layer does not know: the node type checks it


def _plain_value(value) -> bool:
    if isinstance(value, bool) or is_number(value):
        return True
    return isinstance(value, list) and all(_plain_value(v) for v in value)


def _number_reason(value) -> str:
    """", where N is NaN ..." for the first number of ``value`` (a number or list) that is no graph number."""
    pending = [value]
    while pending:
        item = pending.pop()
        if isinstance(item, list):
            pending.extend(reversed(item))
            continue
        why = number_problem(item)
        if why:
            return f", where {shown_number(item)} {why}"
    return ""


def _expected(spec: ParamSpec) -> str:
    kind = spec.kind
    if kind in ("float", "int"):
        what = "a whole number" if kind == "int" else "a number"
        if spec.minimum is not None and spec.maximum is not None:
            return f"{what} from {spec.minimum} to {spec.maximum}"
        if spec.minimum is not None:
            return f"{what} >= {spec.minimum}"
        if spec.maximum is not None:
            return f"{what} <= {spec.maximum}"
        return what
    return {
        "bool": "true or false", "str": "a string", "glsl": "a string of GLSL", "path": "a file path (a string)",
        "vec2": "[x, y]", "vec3": "[x, y, z]", "vec4": "[x, y, z, w]", "color": "[r, g, b]",
        "size": "[w, h], \"viewport\" or {\"scale\": s}", "list": "a list", "dict": "an object",
        "enum": f"one of {', '.join(_shown(c) for c in spec.choices)}",
        "value": "a number, a boolean or a list of them",
    }.get(kind, kind)


def node_type_of(node: Node) -> type[NodeType] | None:
    """The registered type of a node (aliases resolved), or None when unknown."""
    try:
        return registry.get_type(node.type, node=node.id)
    except GraphFormatError:
        return None


def unknown_type_message(type_name: str) -> str:
    """"unknown node type 'pas3d'; did you mean pass3d?" (or the list of known types)."""
    known = sorted(registry.all_types())
    close = _close(type_name, known)
    if close:
        return f"unknown node type '{type_name}'; did you mean {', '.join(close)}?"
    return f"unknown node type '{type_name}' (known types: {', '.join(known)})"


def check_params(node: Node) -> list[Diagnostic]:
    """Problems with one node's type and parameters.

    Unknown parameter names, values of the wrong kind or out of range, then
    (when those are fine) the type's own :meth:`NodeType.check`.
    """
    return _check_params(node, node_type_of(node))


def _check_params(node: Node, cls: type[NodeType] | None) -> list[Diagnostic]:
    if cls is None:
        return [Diagnostic(unknown_type_message(node.type), node=node.id, node_type=node.type)]

    def diag(message):
        return Diagnostic(message, node=node.id, node_type=node.type)

    found = []
    specs = _param_specs(cls)
    for key, value in node.params.items():
        spec = specs.get(key)
        if spec is None:
            known = list(specs)
            hint = _close(key, known)
            guess = f"; did you mean '{hint[0]}'?" if hint else ""
            listed = ", ".join(known) if known else "none"
            found.append(diag(f"unknown parameter '{key}'{guess} (parameters of {cls.type_name}: {listed})"))
            continue
        why = param_problem(spec, value)
        if why:
            found.append(diag(f"parameter '{key}' {why}"))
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
            found = (cls, ins, outs, {p.name: p for p in ins}, {p.name: p for p in outs})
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
