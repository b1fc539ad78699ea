"""The JSON data a graph may hold, checked where it enters: a file, the clipboard, an edit.

Parameters and settings are free JSON data, and three kinds of it break code
far from where they came in:

* **nesting**: every recursive reader (a deep copy, the checks, the writer)
  ends in ``RecursionError`` below the JSON parser's own limit, so a value
  nests at most :data:`MAX_DEPTH` levels, counted from the outermost object of
  a graph file or clipboard text;
* **numbers**: NaN, infinities and whole numbers no float can hold (see
  :mod:`nodes.numbers`);
* **text**: a lone UTF-16 surrogate (``"\\ud800"``), which JSON reads but no
  UTF-8 writer can write, so every output holding it would fail.

:func:`problems` finds all three in one pass, without recursion, at any
depth; :func:`parse` reads JSON text so that a number too long for Python's
``int`` and the non-JSON words ``NaN`` and ``Infinity`` become problems too
rather than exceptions. The loader (``nodegraph.fileformat``), the clipboard
(``nodegraph.clipboard``) and the document's edits
(``nodegraph.document``) refuse what they report, so nothing past them
meets such a value.

No OpenGL, no GUI, no node types and no file access here.
"""

from __future__ import annotations

import json
from typing import NamedTuple

from codegen.diagnostics import Diagnostic
from nodes.errors import GraphFormatError
from nodes.numbers import LARGEST, number_problem

#: The deepest nesting of a graph file or clipboard text, its outermost object being level 1.
MAX_DEPTH = 64
#: The deepest nesting of one parameter value: it sits in the file's object, ``nodes``, its node and ``params``.
PARAM_MAX_DEPTH = MAX_DEPTH - 4
#: The deepest nesting of one settings value: it sits in the file's object and ``settings``.
SETTING_MAX_DEPTH = MAX_DEPTH - 2

# More digits than the largest float has: such a number is refused without
# being made into an int (Python refuses to read one of over 4300 digits).
_MOST_DIGITS = 309
_IDENT_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")


class Problem(NamedTuple):
    """One value that a graph cannot hold.

    ``path`` leads from the checked value to it (keys and list indices);
    ``message`` says what is wrong and reads after the name of the place
    ("is nested too deeply: ..."); ``too_deep`` marks the nesting
    problem, after which nothing below that place was looked at.
    """

    path: tuple
    message: str
    too_deep: bool = False


class _Refused:
    """A number from JSON text that was not made into a Python number (see :func:`parse`)."""

    __slots__ = ("shown", "message")

    def __init__(self, shown: str, message: str):
        self.shown = shown
        self.message = message

    def __repr__(self) -> str:
        return self.shown


def _parse_int(text: str):
    digits = len(text) - text.startswith("-")
    if digits > _MOST_DIGITS:
        return _Refused(f"a {digits}-digit number", f"is a whole number of {digits} digits, larger than any "
                                                   f"number a graph can hold (about 1.8e308)")
    return int(text)


def _parse_constant(text: str):
    return _Refused(text, f"is {text}, which is not JSON: a graph holds only finite numbers")


def parse(text: str, **hooks):
    """JSON text as data, with the numbers no graph can hold kept for :func:`problems` to report.

    Parameters
    ----------
    text : str
        The JSON text.
    **hooks
        Passed on to :func:`json.loads` (``object_pairs_hook``, say).

    Raises
    ------
    json.JSONDecodeError
        Malformed JSON.
    RecursionError
        Nesting beyond the parser's own limit (some thousand levels).
    """
    return json.loads(text, parse_int=_parse_int, parse_constant=_parse_constant, **hooks)


def text_problem(text: str) -> str | None:
    """Why ``text`` cannot be written as UTF-8 (a lone surrogate), or None when it can.

    Example
    -------
    >>> text_problem("caf\\u00e9"), text_problem("a\\ud800")
    (None, 'holds U+D800 (character 2), half of a UTF-16 surrogate pair and no Unicode text: it cannot be written as UTF-8')
    """
    if text.isascii():
        return None
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        return (f"holds U+{ord(text[exc.start]):04X} (character {exc.start + 1}), half of a UTF-16 surrogate pair "
                f"and no Unicode text: it cannot be written as UTF-8")
    return None


def problems(value, max_depth: int = MAX_DEPTH) -> list[Problem]:
    """Every part of ``value`` that a graph cannot hold, in document order.

    Lists, tuples, objects with string keys, strings, finite numbers,
    booleans and None are JSON data (numpy values count by their
    ``tolist()``); anything else, a container nested more than ``max_depth``
    levels (``value`` itself being level 1 when it is one), a number that is
    no graph number and a string or key that is no Unicode text is a problem.
    Nothing recurses, so any depth is safe to check.

    Example
    -------
    >>> problems({"a": [1, float("nan")], "b": [[[]]]}, max_depth=2)  # doctest: +NORMALIZE_WHITESPACE
    [Problem(path=('a', 1), message='is nan (not a number), and a graph holds only finite numbers', too_deep=False),
     Problem(path=('b', 0), message='is nested too deeply: it may nest at most 2 levels', too_deep=True)]
    """
    found: list[Problem] = []
    if not isinstance(value, _CONTAINERS):
        why = _leaf_problem(value)
        if why is _DESCEND:  # a numpy array or scalar
            return problems(value.tolist(), max_depth)
        return [Problem((), why)] if why else []
    if max_depth < 1:
        return [Problem((), f"is nested too deeply: {_depth_rule(max_depth)}", True)]
    # A stack of the containers being walked, each with an iterator over its
    # (key, child) pairs: depth first, in document order, only containers on
    # the stack. Plain values are checked inline; this runs over every value
    # of every file loaded, so the common cases cost no call.
    stack = [(_pairs(value, (), found), ())]
    while stack:
        pairs, path = stack[-1]
        for key, child in pairs:
            kind = type(child)
            if kind is str:
                if not child.isascii():
                    why = text_problem(child)
                    if why:
                        found.append(Problem((*path, key), why))
            elif kind is float:
                if child - child != 0:  # NaN or an infinity (x - x is NaN for both)
                    found.append(Problem((*path, key), number_problem(child)))
            elif kind is int:
                if not -LARGEST <= child <= LARGEST:
                    found.append(Problem((*path, key), number_problem(child)))
            elif child is None or kind is bool:
                pass
            elif isinstance(child, _CONTAINERS):
                if len(stack) >= max_depth:
                    found.append(Problem((*path, key), f"is nested too deeply: {_depth_rule(max_depth)}", True))
                    continue
                inner = (*path, key)
                stack.append((_pairs(child, inner, found), inner))
                break
            else:
                why = _leaf_problem(child)
                if why is _DESCEND:
                    found.extend(Problem((*path, key, *p.path), p.message, p.too_deep)
                                 for p in problems(child.tolist(), max_depth - len(stack)))
                elif why:
                    found.append(Problem((*path, key), why))
        else:
            stack.pop()
    return found


_CONTAINERS = (dict, list, tuple)
_DESCEND = object()


def _pairs(container, path: tuple, found: list):
    """The (key, child) pairs of a container; a dict's keys that are no JSON keys are reported and left out."""
    if not isinstance(container, dict):
        return iter(enumerate(container))
    keys_ok = True
    for key in container:
        if type(key) is not str or not key.isascii():
            keys_ok = False
            break
    if keys_ok:
        return iter(container.items())
    kept = []
    for key, child in container.items():
        if not isinstance(key, str):
            found.append(Problem(path, f"has the key {key!r}, and JSON keys are strings"))
            continue
        why = text_problem(key)
        if why:
            found.append(Problem(path, f"has the key {shown_key(key)}, which {why}"))
            continue
        kept.append((key, child))
    return iter(kept)


def _leaf_problem(value):
    """What is wrong with a value that is no list, tuple or dict: a message, None, or ``_DESCEND`` for numpy data."""
    if value is None or isinstance(value, bool):
        return None
    if isinstance(value, str):
        return text_problem(value)
    if isinstance(value, (int, float)):
        return number_problem(value)
    if isinstance(value, _Refused):
        return value.message
    if callable(getattr(value, "tolist", None)):  # numpy scalars and arrays: their values count
        return _DESCEND
    return f"holds {type(value).__name__}, which JSON cannot hold"


def _depth_rule(max_depth: int) -> str:
    if max_depth == MAX_DEPTH:
        return f"graph data nests at most {MAX_DEPTH} levels, counted from the outermost object"
    if max_depth == PARAM_MAX_DEPTH:
        return f"a parameter value nests at most {PARAM_MAX_DEPTH} levels ({MAX_DEPTH} in the whole file)"
    if max_depth == SETTING_MAX_DEPTH:
        return f"a settings value nests at most {SETTING_MAX_DEPTH} levels ({MAX_DEPTH} in the whole file)"
    return f"it may nest at most {max_depth} levels"


def shown_key(key: str) -> str:
    """A key or id as it can be printed on one line: as is when printable, else JSON-escaped, in quotes."""
    if key.isprintable() and "'" not in key:
        return f"'{key}'"
    return json.dumps(key)  # ASCII escapes: no newline, no surrogate reaches a terminal


def _suffix(path) -> str:
    """``[0].source`` for the path (0, "source") below a named place; long paths are cut short."""
    parts = []
    for step in path[:6]:
        if isinstance(step, int):
            parts.append(f"[{step}]")
        elif step and set(step) <= _IDENT_CHARS:
            parts.append(f".{step}")
        else:
            parts.append(f"[{json.dumps(step)}]")
    if len(path) > 6:
        parts.append("...")
    return "".join(parts)


def place(path: tuple) -> tuple[str | None, str]:
    """The node id (or None) and the name of the place at ``path`` in graph-shaped data.

    Graph files and clipboard text share the shape ``{"nodes": {id:
    {"params": {...}}}}``; the name reads as the subject of a message.

    Example
    -------
    >>> place(("nodes", "scene", "params", "models", 0, "source"))
    ('scene', "parameter 'models[0].source'")
    >>> place(("settings", "size", 1))
    (None, "settings 'size[1]'")
    """
    if len(path) >= 2 and path[0] == "nodes" and isinstance(path[1], str):
        node_id = path[1]
        named = node_id if set(node_id) <= _IDENT_CHARS and node_id and not node_id[0].isdigit() else None
        rest = path[2:]
        if named is None:
            return None, f"node {shown_key(node_id)}" + (f" at '{_dotted(rest)}'" if rest else "")
        if len(rest) >= 2 and rest[0] == "params" and isinstance(rest[1], str):
            return named, f"parameter '{_dotted(rest[1:])}'"
        if rest:
            return named, f"'{_dotted(rest)}'"
        return named, "the node"
    if len(path) >= 2 and path[0] == "settings" and isinstance(path[1], str):
        return None, f"settings '{_dotted(path[1:])}'"
    if len(path) >= 2 and path[0] == "links" and isinstance(path[1], int):
        return None, f"link {path[1]}" + (f" at '{_dotted(path[2:])}'" if len(path) > 2 else "")
    if path:
        return None, f"'{_dotted(path)}'"
    return None, "the data"


def _dotted(path: tuple) -> str:
    """``models[0].source`` for the path ("models", 0, "source"); ``[0][1]`` for (0, 1)."""
    first = path[0]
    head = _quoted_free(first) if isinstance(first, str) else f"[{first}]"
    return head + _suffix(path[1:])


def _quoted_free(key: str) -> str:
    return key if set(key) <= _IDENT_CHARS else json.dumps(key)[1:-1]


def error(found: list[Problem], what: str, lead: str = "") -> GraphFormatError:
    """A GraphFormatError with one diagnostic per problem of graph-shaped data.

    Parameters
    ----------
    found : list of Problem
        From :func:`problems` of a whole graph file or clipboard text.
    what : str
        What was read, for the summary of several problems ("the graph file").
    lead : str
        Put before each message ("clipboard ").
    """
    diags = []
    for problem in found:
        node, where = place(problem.path)
        diags.append(Diagnostic(f"{lead}{where} {problem.message}", node=node))
    summary = diags[0].message if len(diags) == 1 else f"{len(diags)} problems in {what}"
    return GraphFormatError(summary, diags)


def check_value(value, node: str | None, where: str, max_depth: int) -> None:
    """Raise GraphFormatError naming ``node`` and the place ``where`` unless ``value`` is data a graph can hold.

    Parameters
    ----------
    value
        A parameter or settings value being set.
    node : str or None
        The node it belongs to, for the diagnostic.
    where : str
        The name of the place, as the subject of the message: ``"parameter 'value'"``.
    max_depth : int
        :data:`PARAM_MAX_DEPTH` or :data:`SETTING_MAX_DEPTH`.
    """
    found = problems(value, max_depth)
    if found:
        first = found[0]
        inside = _suffix(first.path)
        if inside and where.endswith("'"):
            where = f"{where[:-1]}{inside}'"
        raise GraphFormatError(f"{where} {first.message}", node=node)
