"""Copy, paste and duplicate of a selection of nodes, as JSON-able data.

A copied selection is plain data in the shape of the graph file's
``nodes`` and ``links`` (``{"passgraph_clipboard": 1, "nodes": {...},
"links": [{"from": "a.pin", "to": "b.pin"}]}``), so it can travel through
the system clipboard as text. Only links between copied nodes are kept.
Pasting gives every node a fresh id and keeps the links between them.

Clipboard text is checked as a graph file's values are
(``nodegraph.jsondata``: nesting, numbers, text), since it may hold anything.
Pasting returns a command (``nodegraph.commands``) for the undo stack; this
module never changes a document itself, and has no GUI and no OpenGL.
"""

from __future__ import annotations

import copy
import json

from codegen.names import is_identifier
from nodegraph import jsondata
from nodegraph.commands import AddLink, AddNode, Macro
from nodegraph.document import Document, Link, Node, check_position
from nodes.errors import GraphFormatError
from nodes.numbers import is_number

CLIPBOARD_VERSION = 1
_KEY = "passgraph_clipboard"


def copy_nodes(doc: Document, node_ids) -> dict:
    """The selection ``node_ids`` of ``doc`` as JSON-able clipboard data.

    Parameters
    ----------
    doc : Document
    node_ids : iterable of str
        Ids of the selected nodes; unknown ids raise GraphFormatError.

    Returns
    -------
    dict
        ``{"passgraph_clipboard": 1, "nodes": {id: {"type", "params",
        "pos"}}, "links": [{"from", "to"}]}`` with the links whose both ends
        are selected, in document order.
    """
    ids = list(dict.fromkeys(node_ids))
    nodes = {}
    for nid in ids:
        n = doc.node(nid)
        nodes[nid] = {"type": n.type, "params": copy.deepcopy(n.params), "pos": [float(n.pos[0]), float(n.pos[1])]}
    chosen = set(ids)
    links = [{"from": k.src_ref, "to": k.dst_ref} for k in doc.links if k.src in chosen and k.dst in chosen]
    return {_KEY: CLIPBOARD_VERSION, "nodes": nodes, "links": links}


def to_text(data: dict) -> str:
    """Clipboard data as text for the system clipboard (sorted keys, like graph files)."""
    return json.dumps(data, sort_keys=True, indent=2)


def from_text(text: str) -> dict:
    """Parse clipboard text made by :func:`to_text`.

    Raises
    ------
    GraphFormatError
        When the text is not passgraph clipboard data, saying what was expected.
    """
    try:
        data = jsondata.parse(text)
    except (TypeError, ValueError) as exc:
        raise GraphFormatError(f"the clipboard does not hold passgraph nodes (not JSON: {exc})") from None
    except RecursionError:
        raise GraphFormatError(f"the clipboard does not hold passgraph nodes (JSON nested more than "
                               f"{jsondata.MAX_DEPTH} levels deep)") from None
    validate(data)
    return data


def validate(data) -> None:
    """Raise GraphFormatError unless ``data`` has the clipboard shape and holds only what a graph can.

    Nesting is checked first (everything after it may recurse), then the
    shape, then the numbers and text of every value (as in a graph file).
    """
    found = jsondata.problems(data)
    deep = [p for p in found if p.too_deep]
    if deep:
        raise jsondata.error(deep, "the clipboard", lead="clipboard ")
    _validate_shape(data)
    if found:
        raise jsondata.error(found, "the clipboard", lead="clipboard ")


def _validate_shape(data) -> None:
    if not isinstance(data, dict) or data.get(_KEY) != CLIPBOARD_VERSION:
        raise GraphFormatError(f"the clipboard does not hold passgraph nodes (expected an object with \"{_KEY}\": {CLIPBOARD_VERSION})")
    extra = set(data) - {_KEY, "nodes", "links"}
    if extra:
        raise GraphFormatError(f"clipboard data has unknown keys {sorted(extra)}")
    nodes = data.get("nodes")
    if not isinstance(nodes, dict):
        raise GraphFormatError("clipboard data needs \"nodes\": an object of node id to node")
    for nid, n in nodes.items():
        if not is_identifier(nid):
            raise GraphFormatError(f"clipboard node id {nid!r} is not a valid identifier")
        if not isinstance(n, dict) or not isinstance(n.get("type"), str):
            raise GraphFormatError(f"clipboard node '{nid}' needs a \"type\" string", node=nid)
        if not isinstance(n.get("params", {}), dict):
            raise GraphFormatError(f"clipboard node '{nid}' has \"params\" that is not an object", node=nid)
        pos = n.get("pos", [0, 0])
        if not (isinstance(pos, (list, tuple)) and len(pos) == 2 and all(_is_coordinate(v) for v in pos)):
            raise GraphFormatError(f"clipboard node '{nid}' has \"pos\" {pos!r}, expected [x, y]", node=nid)
    links = data.get("links", [])
    if not isinstance(links, list):
        raise GraphFormatError("clipboard data has \"links\" that is not a list")
    for k in links:
        if not isinstance(k, dict) or set(k) != {"from", "to"}:
            raise GraphFormatError(f"clipboard link {k!r} is not {{\"from\": \"node.pin\", \"to\": \"node.pin\"}}")
        link = Link.parse(k["from"], k["to"])
        for end in (link.src, link.dst):
            if end not in nodes:
                raise GraphFormatError(f"clipboard link {link} names node '{end}', which is not in the clipboard", node=end)


def _is_coordinate(v) -> bool:
    # JSON text may hold 1e999 (infinity), which no canvas can place
    return is_number(v)


def paste_command(doc: Document, data: dict, offset=(40.0, 40.0), at=None) -> tuple[Macro, dict[str, str]]:
    """The command that pastes clipboard ``data`` into ``doc``.

    Parameters
    ----------
    doc : Document
        The document pasted into (ids are made unique against it).
    data : dict
        Clipboard data from :func:`copy_nodes` or :func:`from_text`.
    offset : (float, float)
        Added to every position when ``at`` is None, so a paste next to the
        original does not hide it.
    at : (float, float) or None
        Where the top-left corner of the pasted group goes (grid space).

    Returns
    -------
    (Macro, dict)
        The command (not yet done) and the map from copied id to new id.

    Notes
    -----
    A ``name`` parameter (the GLSL identifier) that would collide with a name
    already in the document or in the paste is given a suffix too; one equal
    to the old id is dropped so that it keeps following the node's id.
    """
    validate(data)
    nodes = data["nodes"]
    names = {str(n.params.get("name", n.id)) for n in doc.nodes.values()}
    id_map: dict[str, str] = {}
    for old in nodes:
        id_map[old] = doc.unique_id(old, id_map.values())
    if at is not None and nodes:
        at = check_position(at)  # a place off every canvas (NaN, infinite) is refused, not pasted at
        x0 = min(float(n.get("pos", [0, 0])[0]) for n in nodes.values())
        y0 = min(float(n.get("pos", [0, 0])[1]) for n in nodes.values())
        shift = (at[0] - x0, at[1] - y0)
    else:
        shift = check_position(offset)
    cmds = []
    for old, n in nodes.items():
        params = copy.deepcopy(n.get("params", {}))
        if params.get("name") == old:
            del params["name"]
        # a name that is no identifier is left for the checks to report, not replaced by "node"
        if is_identifier(params.get("name")):
            params["name"] = doc.unique_id(params["name"], names.union(id_map.values()))
        names.add(str(params.get("name", id_map[old])))
        pos = n.get("pos", [0, 0])
        node = Node(id_map[old], n["type"], params, (float(pos[0]) + shift[0], float(pos[1]) + shift[1]))
        cmds.append(AddNode(node))
    for k in data.get("links", []):
        link = Link.parse(k["from"], k["to"])
        cmds.append(AddLink(Link(id_map[link.src], link.src_pin, id_map[link.dst], link.dst_pin)))
    n = len(nodes)
    label = f"paste '{next(iter(id_map.values()))}'" if n == 1 else f"paste {n} nodes"
    return Macro(label, cmds), id_map


def duplicate_command(doc: Document, node_ids, offset=(40.0, 40.0)) -> tuple[Macro, dict[str, str]]:
    """Copy and paste in one: the command that duplicates ``node_ids`` beside themselves."""
    macro, id_map = paste_command(doc, copy_nodes(doc, node_ids), offset=offset)
    macro.label = macro.label.replace("paste", "duplicate", 1)
    return macro, id_map

