"""The JSON text of graph files and plans: sorted keys, two-space indent, short containers on one line.

:func:`format_json` writes plain JSON data in that style, so that a position,
a size or a link diffs as one line; :func:`jsonable` turns parameter values
(tuples, numpy values) into that plain data first, refusing what JSON cannot hold.

This module never reads JSON, never knows the shape of a graph file
(``nodegraph.fileformat`` does) and never touches files.
"""

from __future__ import annotations

import json
import math

from nodes.errors import GraphFormatError

# Containers of scalars are written on one line when this short, so that
# positions, sizes and links diff as one line each.
_INLINE_WIDTH = 100


def format_json(data) -> str:
    """JSON text in the graph file's style: sorted keys, two-space indent,
    short lists and objects of plain values on one line, a trailing newline."""
    return _write(data, 0) + "\n"


def plain_number(value):
    """``value`` as a float, or as an int when it is a whole number that a float holds exactly."""
    value = float(value)
    return int(value) if value.is_integer() and abs(value) < 2**53 else value


def jsonable(value, node=None, key=""):
    """``value`` as plain JSON data: tuples and numpy values become lists and numbers.

    Raises
    ------
    GraphFormatError
        A value JSON cannot hold (NaN, a set, an object...), naming ``node``
        and the parameter ``key``.
    """
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise GraphFormatError(f"parameter '{key}' is {value}, which JSON cannot hold", node=node)
        return value
    if isinstance(value, (list, tuple)):
        return [jsonable(v, node, key) for v in value]
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise GraphFormatError(f"parameter '{key}' has the non-string key {k!r}", node=node)
            out[k] = jsonable(v, node, key)
        return out
    # numpy scalars and arrays: keep their values, not their types
    if callable(getattr(value, "tolist", None)):
        return jsonable(value.tolist(), node, key)
    raise GraphFormatError(f"parameter '{key}' holds {type(value).__name__}, which JSON cannot hold", node=node)


_encode_str = json.encoder.encode_basestring  # what json.dumps(..., ensure_ascii=False) writes for a str


def _scalar_text(value) -> str:
    """The JSON of a value that is not a list or an object, as ``json.dumps`` writes it (without its set-up)."""
    if isinstance(value, str):
        return _encode_str(value)
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if type(value) is int:
        return int.__repr__(value)
    if type(value) is float and math.isfinite(value):
        return float.__repr__(value)
    return json.dumps(value, ensure_ascii=False, allow_nan=False)  # NaN's error, subclasses, other types


def _write(value, level: int) -> str:
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = sorted(value.items())
        keys = [_encode_str(k) if isinstance(k, str) else json.dumps(k, ensure_ascii=False) for k, _ in items]
        if not any(isinstance(v, (list, dict)) for _, v in items):
            texts = [_scalar_text(v) for _, v in items]
            inline = "{" + ", ".join([f"{k}: {t}" for k, t in zip(keys, texts)]) + "}"
            if len(inline) <= _INLINE_WIDTH:
                return inline
        else:
            texts = [_write(v, level + 1) for _, v in items]
        pad = "  " * (level + 1)
        body = ",\n".join([f"{pad}{k}: {t}" for k, t in zip(keys, texts)])
        return "{\n" + body + "\n" + "  " * level + "}"
    if isinstance(value, list):
        if not value:
            return "[]"
        if not any(isinstance(v, (list, dict)) for v in value):
            texts = [_scalar_text(v) for v in value]
            inline = "[" + ", ".join(texts) + "]"
            if len(inline) <= _INLINE_WIDTH:
                return inline
        else:
            texts = [_write(v, level + 1) for v in value]
        pad = "  " * (level + 1)
        return "[\n" + ",\n".join([pad + t for t in texts]) + "\n" + "  " * level + "]"
    return _scalar_text(value)
