"""The graph file, format 1: JSON text <-> :class:`nodegraph.document.Document`.

Loading checks the *shape* of the file (keys, JSON types, identifiers, the
format version) and migrates older formats; it never looks at the node
vocabulary (``nodegraph.checks`` does that) and never runs code from the file.
Right after parsing, every value is checked for what no graph can hold
(``nodegraph.jsondata``: nesting deeper than ``MAX_DEPTH`` levels, numbers
that are not finite or too large, text that is not Unicode), before anything
recursive reads it.
Saving writes sorted keys with a two-space indent and a trailing newline,
atomically (``nodegraph.atomic_write``, text by ``nodegraph.json_text``).

A little over 500 lines, on purpose: every key and value of the format is
checked here, each with the message a user sees, and the reading and the
writing of one key stay side by side so they cannot drift apart. Params are kept exactly as the user gave them: no defaults are
written, and paths stay relative to the graph file as written.

No OpenGL, no GUI and no jsonschema here: ``schema.json`` beside this module
describes the same format for other tools and is checked against this loader
by the tests.

Example
-------
>>> from nodegraph.document import Document, Node
>>> doc = Document("Tiny")
>>> _ = doc.add_node(Node("screen", "screen"))
>>> print(dumps(doc), end="")
{
  "description": "",
  "links": [],
  "name": "Tiny",
  "nodes": {
    "screen": {"type": "screen"}
  },
  "passgraph": 1,
  "settings": {
    "glsl": "330",
    "size": [800, 600]
  }
}
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

from codegen.diagnostics import Diagnostic
from codegen.names import is_identifier
from codegen.targets import target_names
from nodegraph import jsondata, migrations
from nodegraph.atomic_write import checked_path, write_atomic
from nodegraph.document import DEFAULT_SETTINGS, Document, Link, Node
from nodegraph.json_text import format_json, jsonable, plain_number
from nodes.errors import GraphFormatError
from nodes.numbers import is_number

FORMAT_VERSION = migrations.FORMAT_VERSION
SCHEMA_PATH = Path(__file__).with_name("schema.json")

TOP_KEYS = ("passgraph", "name", "description", "settings", "nodes", "links")
NODE_KEYS = ("type", "pos", "params")
LINK_KEYS = ("from", "to")
SETTINGS_KEYS = ("size", "glsl", "allow_outside_paths", "memory_budget_mb")

# ---------------------------------------------------------------------------
# loading

def load(path) -> Document:
    """Read a graph file.

    Parameters
    ----------
    path : str or os.PathLike
        The graph file.

    Returns
    -------
    Document
        The graph, with ``path`` set to the file's absolute path.

    Raises
    ------
    GraphFormatError
        The file is not UTF-8 text, not valid JSON or not a format-1 (or
        older) graph.
    OSError
        The file cannot be read.
    """
    path = checked_path(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GraphFormatError(f"not a graph file: byte {exc.start} (0x{data[exc.start]:02X}) is not UTF-8 text, "
                               f"and graph files are UTF-8 JSON") from None
    # universal newlines, as reading the file as text would give
    doc = loads(text.replace("\r\n", "\n").replace("\r", "\n"))
    doc.path = path.resolve()
    return doc


def loads(text: str) -> Document:
    """Parse graph JSON text into a Document.

    Parameters
    ----------
    text : str
        The JSON text.

    Returns
    -------
    Document
        The graph; ``path`` is left None.

    Raises
    ------
    GraphFormatError
        Malformed JSON (with line and column), a duplicate key (with its
        place), nesting deeper than ``jsondata.MAX_DEPTH``, a number or text
        no graph can hold (naming the node and parameter), a newer format
        version, unknown keys or values of the wrong JSON type.
    """
    duplicates: list[str] = []

    def note_duplicates(pairs):
        found = dict(pairs)
        if len(found) != len(pairs) and not duplicates:
            seen = set()
            for key, _ in pairs:
                if key in seen:
                    duplicates.append(key)
                    break
                seen.add(key)
        return found

    try:
        data = jsondata.parse(text, object_pairs_hook=note_duplicates)
    except json.JSONDecodeError as exc:
        raise GraphFormatError(f"malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise GraphFormatError(f"malformed JSON: nested too deeply (a graph file nests at most "
                               f"{jsondata.MAX_DEPTH} levels)") from None
    _check_values(data)  # first: finding the duplicate's place reads the text recursively
    if duplicates:
        raise _duplicate_error(text, duplicates[0])
    return _from_checked(data)


def from_data(data) -> Document:
    """Make a Document from already parsed JSON data, migrating older formats.

    Raises
    ------
    GraphFormatError
        As :func:`loads`, with every shape problem found as one diagnostic.
    """
    _check_values(data)
    return _from_checked(data)


def _check_values(data) -> None:
    found = jsondata.problems(data)
    if found:
        raise jsondata.error(found, "the graph file")


def _from_checked(data) -> Document:
    if not isinstance(data, dict):
        raise GraphFormatError(f"a graph file holds a JSON object, not {_json_kind(data)}")
    if "passgraph" not in data:
        raise GraphFormatError("not a passgraph graph: the format version key 'passgraph' is missing")
    version = data["passgraph"]
    if not isinstance(version, int) or isinstance(version, bool):
        raise GraphFormatError(f"the format version 'passgraph' must be an integer, got {json.dumps(version)}")
    if version > FORMAT_VERSION:
        raise GraphFormatError(
            f"graph format {version} is newer than this passgraph understands ({FORMAT_VERSION}); upgrade passgraph")
    if version < FORMAT_VERSION:
        data = migrations.migrate(data, version)

    problems: list[Diagnostic] = []

    def bad(message, node=None, pin=None):
        problems.append(Diagnostic(message, node=node, pin=pin))

    for key in data:
        if key not in TOP_KEYS:
            bad(f"unknown top-level key {_key(key)} (known keys: {', '.join(TOP_KEYS)})")

    name = data.get("name", "untitled")
    if not isinstance(name, str):
        bad(f"'name' must be a string, got {_json_kind(name)}")
        name = "untitled"
    description = data.get("description", "")
    if not isinstance(description, str):
        bad(f"'description' must be a string, got {_json_kind(description)}")
        description = ""
    settings = _read_settings(data.get("settings", {}), bad)

    doc = Document(name, description, settings)

    nodes = data.get("nodes", {})
    if not isinstance(nodes, dict):
        bad(f"'nodes' must be an object mapping node ids to nodes, got {_json_kind(nodes)}")
        nodes = {}
    for node_id, entry in nodes.items():
        node = _read_node(node_id, entry, bad)
        if node is not None:
            doc.nodes[node.id] = node

    links = data.get("links", [])
    if not isinstance(links, list):
        bad(f"'links' must be a list of {{\"from\": \"node.pin\", \"to\": \"node.pin\"}}, got {_json_kind(links)}")
        links = []
    read: dict[Link, None] = {}  # a scan of the links for each link made loading quadratic
    for index, entry in enumerate(links):
        link = _read_link(index, entry, doc, bad)
        if link is not None:
            if link in read:
                bad(f"link {index}: duplicate link {link}", node=link.dst, pin=link.dst_pin)
            else:
                read[link] = None
    doc.links = read  # in one go, in the file's order

    if problems:
        first = problems[0].message if len(problems) == 1 else f"{len(problems)} problems in the graph file"
        raise GraphFormatError(first, problems)
    return doc


def _read_settings(settings, bad) -> dict:
    out = copy.deepcopy(DEFAULT_SETTINGS)
    if not isinstance(settings, dict):
        bad(f"'settings' must be an object, got {_json_kind(settings)}")
        return out
    for key, value in settings.items():
        why = setting_problem(key, value)
        if why:
            bad(why)
        else:
            out[key] = list(value) if key == "size" else value
    return out


def setting_problem(key: str, value) -> str | None:
    """Why ``value`` cannot be the setting ``key`` of a graph file, or None when it can.

    The loader refuses these files, and the editing commands
    (``nodegraph.commands.SetMeta``) refuse these edits, so what is saved loads.
    """
    if key not in SETTINGS_KEYS:
        return f"unknown settings key {_key(key)} (known keys: {', '.join(SETTINGS_KEYS)})"
    if key == "size":
        if (isinstance(value, (list, tuple)) and len(value) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value)):
            return None
        return f"settings 'size' must be [width, height] in whole pixels above 0, got {_dumped(value)}"
    if key == "glsl":
        if isinstance(value, str) and value in target_names():
            return None
        return f"settings 'glsl' must be one of {', '.join(target_names())}, got {_dumped(value)}"
    if key == "memory_budget_mb":
        if isinstance(value, int) and not isinstance(value, bool) and value >= 1:
            return None
        return f"settings 'memory_budget_mb' must be a whole number of MiB, at least 1, got {_dumped(value)}"
    if isinstance(value, bool):  # allow_outside_paths
        return None
    return f"settings 'allow_outside_paths' must be true or false, got {_dumped(value)}"


def _dumped(value) -> str:
    """``value`` as JSON text for a message (checked data: it always can be), cut short when long."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 100 else text[:97] + "..."


def _read_node(node_id, entry, bad) -> Node | None:
    # A node with a usable type is kept even when other parts are wrong, so
    # that links to it do not add a second, misleading "missing node" error.
    if not is_identifier(node_id):
        bad(f"node id {_key(node_id)} is not a valid identifier (letters, digits and '_', not starting with a digit)")
        return None
    if not isinstance(entry, dict):
        bad(f"a node is an object with 'type', 'params' and 'pos', got {_json_kind(entry)}", node=node_id)
        return None
    for key in entry:
        if key not in NODE_KEYS:
            bad(f"unknown node key {_key(key)} (known keys: {', '.join(NODE_KEYS)})", node=node_id)
    pos = entry.get("pos", [0, 0])
    if not (isinstance(pos, list) and len(pos) == 2 and all(is_number(v) for v in pos)):
        bad(f"'pos' must be [x, y], got {json.dumps(pos)}", node=node_id)
        pos = [0, 0]
    params = entry.get("params", {})
    if not isinstance(params, dict):
        bad(f"'params' must be an object, got {_json_kind(params)}", node=node_id)
        params = {}
    for key in params:
        if not is_identifier(key):
            bad(f"parameter name {_key(key)} is not a valid identifier", node=node_id)
    node_type = entry.get("type")
    if not isinstance(node_type, str) or not is_identifier(node_type):
        bad("the node has no 'type' (a node type name such as 'pass3d')" if node_type is None
            else f"'type' must be a node type name, got {json.dumps(node_type)}", node=node_id)
        return None
    return Node(node_id, node_type, params, (float(pos[0]), float(pos[1])))


def _read_link(index, entry, doc: Document, bad) -> Link | None:
    if not isinstance(entry, dict):
        bad(f"link {index}: a link is {{\"from\": \"node.pin\", \"to\": \"node.pin\"}}, got {_json_kind(entry)}")
        return None
    ok = True
    for key in entry:
        if key not in LINK_KEYS:
            bad(f"link {index}: unknown link key {_key(key)} (known keys: from, to)")
            ok = False
    refs = []
    for key in LINK_KEYS:
        ref = entry.get(key)
        if ref is None:
            bad(f"link {index}: missing '{key}' (a 'node.pin' reference)")
            ok = False
            continue
        split = _split(ref)
        if split is None:
            bad(f"link {index}: '{key}' must be a 'node.pin' reference of identifiers, got {json.dumps(ref)}")
            ok = False
            continue
        refs.append(split)
    if not ok:
        return None
    link = Link(refs[0][0], refs[0][1], refs[1][0], refs[1][1])
    for node_id in (link.src, link.dst):
        if node_id not in doc.nodes:
            bad(f"link {link} names missing node '{node_id}'", node=node_id)
            ok = False
    return link if ok else None


def _split(ref) -> tuple[str, str] | None:
    if not isinstance(ref, str) or ref.count(".") != 1:
        return None
    node, pin = ref.split(".")
    if not is_identifier(node) or not is_identifier(pin):
        return None
    return node, pin


def _json_kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"the boolean {json.dumps(value)}"
    if isinstance(value, (int, float)):
        return f"the number {json.dumps(value)}"
    if isinstance(value, str):
        return f"the string {json.dumps(value)}"
    if isinstance(value, list):
        return "a list"
    return "an object"


# ---------------------------------------------------------------------------
# duplicate keys: find where the second one is, on the error path only

def _duplicate_error(text: str, key: str) -> GraphFormatError:
    found = _find_duplicate(text)
    if found is None:  # cannot happen for text json accepted, but never hide the key
        return GraphFormatError(f"duplicate key {_key(key)} in the JSON")
    path, key, pos = found
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    at = f"(line {line}, column {col})"
    if path == ():
        return GraphFormatError(f"duplicate top-level key {_key(key)} {at}")
    if path == ("nodes",):
        return GraphFormatError(f"duplicate node id {_key(key)} {at}", node=_node_or_none(key))
    if len(path) == 2 and path[0] == "nodes":
        return GraphFormatError(f"duplicate key {_key(key)} in the node {at}", node=_node_or_none(path[1]))
    if len(path) >= 3 and path[0] == "nodes" and path[2] == "params":
        if len(path) == 3:
            return GraphFormatError(f"duplicate parameter {_key(key)} {at}", node=_node_or_none(path[1]))
        return GraphFormatError(f"duplicate key {_key(key)} in parameter {_key(str(path[3]))} {at}",
                                node=_node_or_none(path[1]))
    dotted = ".".join(str(p) for p in path)
    return GraphFormatError(f"duplicate key {_key(key)} in {_key(dotted)} {at}")


def _node_or_none(node_id) -> str | None:
    # a diagnostic names only a node id that is one: any other would not print on one line
    return node_id if is_identifier(node_id) else None


def _key(key: str) -> str:
    return jsondata.shown_key(key)


def _find_duplicate(text: str):
    """Walk the JSON text and return (path, key, offset) of the first repeated key."""
    decoder = json.JSONDecoder()
    ws = " \t\n\r"

    def skip(i):
        while i < len(text) and text[i] in ws:
            i += 1
        return i

    def value(i, path):
        i = skip(i)
        ch = text[i]
        if ch == "{":
            i = skip(i + 1)
            seen = set()
            if text[i] == "}":
                return i + 1
            while True:
                i = skip(i)
                key, end = json.decoder.scanstring(text, i + 1)
                if key in seen:
                    raise _Found(path, key, i)
                seen.add(key)
                i = skip(end)
                i = value(i + 1, (*path, key))  # past ':'
                i = skip(i)
                if text[i] == "}":
                    return i + 1
                i += 1  # ','
        if ch == "[":
            i = skip(i + 1)
            if text[i] == "]":
                return i + 1
            index = 0
            while True:
                i = skip(value(i, (*path, index)))
                index += 1
                if text[i] == "]":
                    return i + 1
                i += 1
        _, end = decoder.raw_decode(text, i)
        return end

    try:
        value(0, ())
    except _Found as found:
        return found.path, found.key, found.pos
    except (ValueError, IndexError):
        return None
    return None


class _Found(Exception):
    def __init__(self, path, key, pos):
        super().__init__(key)
        self.path, self.key, self.pos = path, key, pos


# ---------------------------------------------------------------------------
# saving

def to_data(doc: Document) -> dict:
    """The JSON data of a document (format 1), ready for :func:`json.dumps`.

    Tuples become lists; ``pos`` is left out at the origin and ``params``
    when empty. Parameters are written exactly as set, defaults are not added.

    Raises
    ------
    GraphFormatError
        A value that a graph file cannot hold (a set, NaN, a lone surrogate,
        nesting deeper than ``jsondata.MAX_DEPTH``...), naming the node and
        parameter: a document changed only through its edits has none.
    """
    # the same check as loading, so that what is written always loads again
    found = jsondata.problems({
        "name": doc.name, "description": doc.description, "settings": doc.settings,
        "nodes": {node_id: {"params": node.params, "pos": node.pos} for node_id, node in doc.nodes.items()},
    })
    if found:
        raise jsondata.error(found, "the document")
    nodes = {}
    for node_id, node in doc.nodes.items():
        entry: dict = {"type": node.type}
        if node.params:
            entry["params"] = {k: jsonable(v, node_id, k) for k, v in node.params.items()}
        if tuple(node.pos) != (0.0, 0.0):
            entry["pos"] = [plain_number(v) for v in node.pos]
        nodes[node_id] = entry
    return {
        "passgraph": FORMAT_VERSION,
        "name": doc.name,
        "description": doc.description,
        "settings": {k: jsonable(v, None, f"settings.{k}") for k, v in doc.settings.items()},
        "nodes": nodes,
        "links": [{"from": k.src_ref, "to": k.dst_ref} for k in doc.links],
    }


def dumps(doc: Document) -> str:
    """The text of a graph file: sorted keys, two-space indent, trailing newline.

    Lists and objects of plain values are written on one line when short.
    ``dumps(loads(dumps(doc))) == dumps(doc)`` holds for every document.
    """
    return format_json(to_data(doc))


def save(doc: Document, path=None) -> Path:
    """Write a graph file atomically (:func:`nodegraph.atomic_write.write_atomic`) and set ``doc.path``.

    A failure leaves the old file untouched.

    Parameters
    ----------
    doc : Document
        The graph.
    path : str or os.PathLike, optional
        Where to write; defaults to ``doc.path``.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    GraphFormatError
        No path was given and the document has none, the path holds a NUL
        character, or a value cannot be written as JSON.
    OSError
        The file cannot be written.
    """
    if path is None:
        if doc.path is None:
            raise GraphFormatError("the document has no file yet: give a path to save it to")
        path = doc.path
    path = checked_path(path).resolve()
    write_atomic(path, dumps(doc))
    doc.path = path
    return path


def schema() -> dict:
    """The JSON Schema of format 1 shipped with the package (``schema.json``)."""
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
