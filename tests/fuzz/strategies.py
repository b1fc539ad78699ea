"""Hypothesis strategies for the fuzz tests: graph files, clipboard text and editing operations.

Two sources of graph files:

* :func:`mutated_examples`: a shipped example (``examples/*.json``) with a
  few mutations: values replaced (numbers at their extremes, strings with
  odd characters, other JSON types, deep nesting), keys deleted, added,
  renamed and repeated, nodes and links deleted, duplicated and rewired,
  node types swapped, the format version changed, the text cut short;
* :func:`schema_files`: files drawn from the shipped JSON Schema
  (``nodegraph/schema.json``) by :func:`from_schema`, a small recursive
  builder of strategies for the keywords that schema uses, with node types,
  parameter names and pin references biased towards the registered
  vocabulary so that the checks and the compiler get past "unknown type".

What the JSON module cannot write (NaN literals aside) travels as
:class:`Raw` text: integers of hundreds of digits, nesting thousands of
levels deep, objects with a repeated key. :func:`to_text` writes data with
those in place.

This module only makes data; the properties are in the test modules beside it.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

from hypothesis import strategies as st

import nodes  # noqa: F401  (registers the node types)
from nodegraph import fileformat
from nodes import registry

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.json"))
EXAMPLE_DATA = {p.name: json.loads(p.read_text(encoding="utf-8")) for p in EXAMPLES}
SCHEMA = fileformat.schema()


class Raw:
    """JSON text put into data as it is (what ``json.dumps`` cannot write)."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return f"Raw({self.text[:40]!r}{'...' if len(self.text) > 40 else ''})"


class Repeated:
    """An object whose ``pairs`` may repeat a key (a duplicate key in the text)."""

    def __init__(self, pairs: list):
        self.pairs = pairs

    def __repr__(self) -> str:
        return f"Repeated({self.pairs!r})"


def to_text(data, ensure_ascii: bool = True, indent: bool = False) -> str:
    """``data`` as JSON text, :class:`Raw` and :class:`Repeated` written as they are (NaN as ``NaN``)."""
    if isinstance(data, Raw):
        return data.text
    sep = "\n" if indent else ""
    if isinstance(data, (dict, Repeated)):
        pairs = data.pairs if isinstance(data, Repeated) else data.items()
        body = f",{sep} ".join(f"{json.dumps(k, ensure_ascii=ensure_ascii)}: {to_text(v, ensure_ascii, indent)}"
                               for k, v in pairs)
        return "{" + body + "}"
    if isinstance(data, list):
        return "[" + f",{sep} ".join(to_text(v, ensure_ascii, indent) for v in data) + "]"
    return json.dumps(data, ensure_ascii=ensure_ascii)


# ---------------------------------------------------------------------------
# the vocabulary, so that mutations reach past the file format

TYPES = sorted(registry.all_types())
PARAMS = {name: [p.name for p in cls.params] for name, cls in registry.all_types().items()}


def _pins() -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    ins, outs = {}, {}
    for name, cls in registry.all_types().items():
        view = cls.params_view({})
        ins[name] = [p.name for p in cls.inputs(view)]
        outs[name] = [p.name for p in cls.outputs(view)]
    for data in EXAMPLE_DATA.values():  # pins that only exist for some parameters (a function's)
        kinds = {nid: n.get("type") for nid, n in data.get("nodes", {}).items()}
        for link in data.get("links", []):
            src, src_pin = link["from"].split(".")
            dst, dst_pin = link["to"].split(".")
            outs.setdefault(kinds[src], []).append(src_pin)
            ins.setdefault(kinds[dst], []).append(dst_pin)
    return ({k: sorted(set(v)) for k, v in ins.items()}, {k: sorted(set(v)) for k, v in outs.items()})


INPUT_PINS, OUTPUT_PINS = _pins()
PIN_NAMES = sorted({p for pins in (*INPUT_PINS.values(), *OUTPUT_PINS.values()) for p in pins})

# ---------------------------------------------------------------------------
# values

EXTREME_NUMBERS = [
    0, -0.0, 1, -1, 0.5, 3, 16, 17, 16384, 16385, 1e308, -1e308, 1.7976931348623157e308, 5e-324, 1e-300,
    3.4028234663852886e38, -3.4028234663852886e38, 3.5e38, 1e38, 1e39, 10**38,
    2**31, 2**31 - 1, -(2**31), 2**32, 2**53 + 1, 2**63, 2**64, 10**308, -(10**308),
    float("nan"), float("inf"), float("-inf"),
]
RAW_NUMBERS = [
    "1" + "0" * 400, "-" + "9" * 5000, "1" + "0" * 308, "17976931348623159" + "0" * 292, "1e400", "-1e400",
    "340282346638528859811704183484516925440", "340282346638528859811704183484516925441", "1" + "0" * 39,
    "1e-400", "NaN", "Infinity", "-Infinity", "0.1e1", "-0", "1E+2",
]
ODD_STRINGS = [
    "", " ", "\ud800", "a\udfffb", "\ud83d", "a\x00b", "\x00", "line\nbreak", "tab\t", "\r", "é", "\U0001F600",
    "\u202e", "\ufeff", "'", '"', "\\", "a.b", "1x", "x y", "gl_Position", "main", "void", "texture", "out",
    "builtin:../..", "builtin:", "builtin:cube", "builtin:default", "../outside.png", "/etc/passwd",
    "http://example.com/a.png", "C:\\x.png", ".", "..", "models/", "x" * 300, "viewport", "scale",
    "vec4 f() { return vec4(1.0); }", "float f(float x) { return x; }", "vec4 f(vec2 uv) { return vec4(uv, 0.0, 1.0); }",
    "// comment\nvoid main() {}", "rgba8", "depth", "post", "pre", "surface", "back", "less",
]
IDENTIFIERS = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True)

numbers = st.one_of(st.sampled_from(EXTREME_NUMBERS), st.integers(-10, 100),
                    st.floats(allow_nan=True, allow_infinity=True), st.integers())
texts = st.one_of(st.sampled_from(ODD_STRINGS), st.text(max_size=12), IDENTIFIERS)
scalars = st.one_of(st.none(), st.booleans(), numbers, texts)
keys = st.one_of(IDENTIFIERS, st.sampled_from(ODD_STRINGS[:20]), st.sampled_from(sorted({*PIN_NAMES, "source", "scale"})))


def json_values(max_leaves: int = 8) -> st.SearchStrategy:
    """Any JSON value (with NaN and infinities), small, nested a few levels."""
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=4),
                        max_leaves=max_leaves)


def _deep(depth: int, opening: str = "[") -> Raw:
    closing = {"[": "]", "{": "}"}[opening]
    if opening == "{":
        return Raw('{"a": ' * depth + "1" + "}" * depth)
    return Raw(opening * depth + closing * depth)


raw_values = st.one_of(
    st.sampled_from(RAW_NUMBERS).map(Raw),
    st.sampled_from([58, 59, 60, 61, 62, 64, 65, 100, 900, 5000]).map(_deep),
    st.sampled_from([60, 61, 900]).map(lambda d: _deep(d, "{")),
    st.just(Raw('{"a": 1, "a": 2}')),
    st.sampled_from(['"\\ud800"', '"\\udc00x"', '"\\u0000"', '"\\ud83d\\ude00"']).map(Raw),
)

# What a parameter plausibly holds (so that a mutated file often gets past the
# loader to the checks and the compiler), and sometimes anything at all.
plausible = st.one_of(
    st.integers(-4, 64), st.floats(-10, 10), st.booleans(), st.none(), IDENTIFIERS,
    st.lists(st.floats(-2, 2) | st.integers(0, 4), min_size=2, max_size=4),
    st.sampled_from(["viewport", "rgba8", "rgba16f", "depth", "post", "surface", "back", "less", "add", "linear",
                     "builtin:cube", "texcoord", "vec3", "float", "vec4"]),
    st.builds(lambda s_: {"scale": s_}, st.sampled_from([0.5, 0, -1, 9, 2])),
)
hostile = st.one_of(json_values(), raw_values, scalars)
values = st.one_of(plausible, plausible, plausible, hostile)


# ---------------------------------------------------------------------------
# mutations of examples

_NUMBERS_OR_RAW = st.one_of(numbers, st.sampled_from(RAW_NUMBERS).map(Raw))
_NEW_KEYS = keys | st.sampled_from(["pos", "params", "type", "from", "to", "edges", "links", "size"])
_TYPE_NAMES = st.sampled_from(TYPES) | texts
_SETTING_VALUES = st.one_of(values, st.lists(numbers, min_size=2, max_size=2),
                            st.sampled_from(["330", "410", "420", "450", "300es", "460", 330]))
_POSITIONS = st.lists(numbers, min_size=0, max_size=3) | values

def _places(data) -> list[tuple[object, object]]:
    """Every (container, key) in ``data``: a place a mutation may change."""
    found = []
    pending = [data]
    while pending:
        item = pending.pop()
        if isinstance(item, dict):
            for k, v in item.items():
                found.append((item, k))
                pending.append(v)
        elif isinstance(item, list):
            for i, v in enumerate(item):
                found.append((item, i))
                pending.append(v)
    return found


def _nodes(data) -> dict:
    nodes_ = data.get("nodes") if isinstance(data, dict) else None
    return nodes_ if isinstance(nodes_, dict) else {}


def _links(data) -> list:
    links = data.get("links") if isinstance(data, dict) else None
    return links if isinstance(links, list) else []


def _pick(draw, items):
    """One of ``items``, drawn by index (cheaper than a new ``sampled_from`` of a long list each time)."""
    return items[draw(st.integers(0, len(items) - 1))]


@st.composite
def _mutate(draw, data):
    """Apply one mutation to ``data`` in place."""
    kind = draw(st.sampled_from([
        "value", "value", "number", "string", "delete_key", "add_key", "rename_key", "repeat_key", "wrap",
        "param", "param", "node_type", "delete_node", "duplicate_node", "delete_link", "duplicate_link",
        "rewire", "version", "settings", "pos",
    ]))
    places = _places(data)
    graph_nodes, links = _nodes(data), _links(data)
    if kind in ("value", "number", "string", "wrap") and places:
        if kind == "number":
            places = [p for p in places if isinstance(p[0][p[1]], (int, float)) and not isinstance(p[0][p[1]], bool)] or places
        elif kind == "string":
            places = [p for p in places if isinstance(p[0][p[1]], str)] or places
        container, key = _pick(draw, places)
        if kind == "number":
            container[key] = draw(_NUMBERS_OR_RAW)
        elif kind == "string":
            container[key] = draw(texts)
        elif kind == "wrap":
            container[key] = _pick(draw, [[container[key]], {"x": container[key]}, [[container[key]]]])
        else:
            container[key] = draw(values)
    elif kind in ("delete_key", "add_key", "rename_key", "repeat_key"):
        dicts = [data] + [c[k] for c, k in places if isinstance(c[k], dict)]
        target = _pick(draw, dicts)
        if kind == "add_key" or not target:
            target[draw(_NEW_KEYS)] = draw(values)
        elif kind == "delete_key":
            del target[_pick(draw, sorted(target))]
        elif kind == "rename_key":
            old = _pick(draw, sorted(target))
            target[draw(keys)] = target.pop(old)
        else:
            key = _pick(draw, sorted(target))
            pairs = list(target.items()) + [(key, draw(values))]
            parents = [(c, k) for c, k in places if c[k] is target]
            if parents:
                container, where = parents[0]
                container[where] = Repeated(pairs)
    elif kind == "param" and graph_nodes:
        node = graph_nodes[_pick(draw, sorted(graph_nodes))]
        if isinstance(node, dict):
            params = node.setdefault("params", {})
            if isinstance(params, dict):
                names = PARAMS.get(node.get("type"), []) if isinstance(node.get("type"), str) else []
                params[_pick(draw, names) if names and draw(st.integers(0, 5)) else draw(keys)] = draw(values)
    elif kind == "node_type" and graph_nodes:
        node = graph_nodes[_pick(draw, sorted(graph_nodes))]
        if isinstance(node, dict):
            node["type"] = draw(_TYPE_NAMES)
    elif kind == "delete_node" and graph_nodes:
        del graph_nodes[_pick(draw, sorted(graph_nodes))]
    elif kind == "duplicate_node" and graph_nodes:
        source = _pick(draw, sorted(graph_nodes))
        new_id = _pick(draw, sorted(graph_nodes)) if draw(st.integers(0, 3)) == 0 else draw(keys)
        graph_nodes[new_id] = copy.deepcopy(graph_nodes[source])
    elif kind == "delete_link" and links:
        del links[draw(st.integers(0, len(links) - 1))]
    elif kind == "duplicate_link" and links:
        links.append(copy.deepcopy(links[draw(st.integers(0, len(links) - 1))]))
    elif kind == "rewire" and graph_nodes:
        ids = sorted(graph_nodes)
        end = draw(st.sampled_from(["from", "to"]))
        node_id = _pick(draw, ids) if draw(st.integers(0, 5)) else draw(IDENTIFIERS)
        node = graph_nodes.get(node_id)
        node_type = node.get("type") if isinstance(node, dict) else None
        pins = (OUTPUT_PINS if end == "from" else INPUT_PINS).get(node_type if isinstance(node_type, str) else "", [])
        pin = _pick(draw, pins or PIN_NAMES)
        ref = f"{node_id}.{pin}"
        if links and draw(st.booleans()):
            link = links[draw(st.integers(0, len(links) - 1))]
            if isinstance(link, dict):
                link[end] = ref
        elif isinstance(data.get("links"), list):
            other = _pick(draw, ids)
            other_type = graph_nodes[other].get("type") if isinstance(graph_nodes[other], dict) else None
            other_pins = (INPUT_PINS if end == "from" else OUTPUT_PINS).get(other_type if isinstance(other_type, str) else "", [])
            other_ref = f"{other}.{_pick(draw, other_pins or PIN_NAMES)}"
            data["links"].append({"from": ref, "to": other_ref} if end == "from" else {"from": other_ref, "to": ref})
    elif kind == "version":
        data["passgraph"] = _pick(draw, [0, 0, 2, -1, "1", True, None, 1.0])
        if data["passgraph"] == 0 and isinstance(data.get("links"), list) and draw(st.booleans()):
            data["edges"] = [{"source": k.get("from"), "target": k.get("to")} if isinstance(k, dict) else k
                             for k in data.pop("links")]
    elif kind == "settings":
        settings = data.setdefault("settings", {})
        if isinstance(settings, dict):
            settings[_pick(draw, ["size", "glsl", "allow_outside_paths", "colour"])] = draw(_SETTING_VALUES)
    elif kind == "pos" and graph_nodes:
        node = graph_nodes[_pick(draw, sorted(graph_nodes))]
        if isinstance(node, dict):
            node["pos"] = draw(_POSITIONS)


@st.composite
def mutated_examples(draw, max_mutations: int = 4) -> str:
    """The text of a shipped example after 1 to ``max_mutations`` mutations (sometimes cut short)."""
    name = _pick(draw, sorted(EXAMPLE_DATA))
    data = copy.deepcopy(EXAMPLE_DATA[name])
    for _ in range(draw(st.integers(1, max_mutations))):
        if not isinstance(data, dict):
            break
        draw(_mutate(data))
    text = to_text(data, ensure_ascii=draw(st.booleans()), indent=draw(st.booleans()))
    cut = _pick(draw, ["none"] * 12 + ["truncate", "byte"])
    if cut == "truncate":
        text = text[: draw(st.integers(0, len(text)))]
    elif cut == "byte":
        at = draw(st.integers(0, max(len(text) - 1, 0)))
        text = text[:at] + _pick(draw, ["{", "]", ",", '"', "\\", "\x00", "\ud800", "é"]) + text[at + 1:]
    return text


# ---------------------------------------------------------------------------
# strategies from the JSON Schema

def _resolve(pointer: str):
    node = SCHEMA
    for part in pointer.lstrip("#/").split("/"):
        if part:
            node = node[part]
    return node


def from_schema(pointer: str = "#", hints: dict | None = None) -> st.SearchStrategy:
    """A strategy for the JSON values the schema at ``pointer`` describes.

    Handles the keywords ``nodegraph/schema.json`` uses: ``$ref``, ``const``,
    ``enum``, ``type`` (object, array, string, integer, number, boolean),
    ``properties``, ``required``, ``additionalProperties``,
    ``propertyNames``, ``items``, ``minItems``, ``maxItems``, ``minimum`` and
    ``pattern``. An object with no ``additionalProperties`` takes any JSON
    value under any of its ``propertyNames``. ``hints`` maps a schema
    pointer to a strategy to use there instead (the registered node types for
    ``#/$defs/node/properties/type``, say).
    """
    hints = hints or {}
    return st.deferred(lambda: _build(pointer, hints))


def _build(pointer: str, hints: dict) -> st.SearchStrategy:
    if pointer in hints:
        return hints[pointer]
    schema = _resolve(pointer)
    if "$ref" in schema:
        return from_schema(schema["$ref"], hints)
    if "const" in schema:
        return st.just(schema["const"])
    if "enum" in schema:
        return st.sampled_from(schema["enum"])
    kind = schema.get("type")
    if kind == "object":
        return _object(pointer, schema, hints)
    if kind == "array":
        items = from_schema(f"{pointer}/items", hints) if "items" in schema else json_values()
        return st.lists(items, min_size=schema.get("minItems", 0), max_size=schema.get("maxItems", 4))
    if kind == "string":
        return st.from_regex(schema["pattern"], fullmatch=True) if "pattern" in schema else st.text(max_size=20)
    if kind == "integer":
        return st.integers(min_value=schema.get("minimum"), max_value=(schema.get("minimum") or 0) + 5000)
    if kind == "number":
        return st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6) | st.integers(-1000, 1000)
    if kind == "boolean":
        return st.booleans()
    return json_values()


def _object(pointer: str, schema: dict, hints: dict) -> st.SearchStrategy:
    props = schema.get("properties", {})
    required = set(schema.get("required", ()))
    fixed = {k: from_schema(f"{pointer}/properties/{k}", hints) for k in props if k in required}
    optional = {k: from_schema(f"{pointer}/properties/{k}", hints) for k in props if k not in required}
    extra = schema.get("additionalProperties")
    names = from_schema(f"{pointer}/propertyNames", hints) if "propertyNames" in schema else IDENTIFIERS
    if extra is False:
        more = st.just({})
    else:
        inner = from_schema(f"{pointer}/additionalProperties", hints) if isinstance(extra, dict) else json_values()
        more = st.dictionaries(names, inner, max_size=4)

    @st.composite
    def build(draw):
        out = draw(more)
        out.update(draw(st.fixed_dictionaries(fixed, optional=optional)))
        return out

    return build()


def _params_for_type() -> st.SearchStrategy:
    return st.dictionaries(st.sampled_from(sorted({p for ps in PARAMS.values() for p in ps})) | IDENTIFIERS,
                           st.one_of(json_values(), scalars), max_size=4)


SCHEMA_HINTS = {
    "#/$defs/node/properties/type": st.sampled_from(TYPES) | IDENTIFIERS,
    "#/$defs/node/properties/params": _params_for_type(),
    "#/$defs/pinRef": st.builds(lambda n, p: f"{n}.{p}", IDENTIFIERS, st.sampled_from(PIN_NAMES) | IDENTIFIERS),
}


@st.composite
def schema_files(draw) -> str:
    """The text of a file drawn from the JSON Schema; links are then mostly rewired to real nodes and pins."""
    data = draw(from_schema("#", SCHEMA_HINTS))
    graph_nodes = data.get("nodes", {})
    if graph_nodes and data.get("links"):
        ids = sorted(graph_nodes)
        for link in data["links"]:
            for end, pins in (("from", OUTPUT_PINS), ("to", INPUT_PINS)):
                if draw(st.integers(0, 9)) < 8:
                    node_id = _pick(draw, ids)
                    link[end] = f"{node_id}.{_pick(draw, pins.get(graph_nodes[node_id]['type']) or PIN_NAMES)}"
    if draw(st.integers(0, 4)) == 0:  # now and then one step off the schema
        draw(_mutate(data))
    return to_text(data, ensure_ascii=draw(st.booleans()))


# ---------------------------------------------------------------------------
# clipboard text

@st.composite
def clipboard_texts(draw, doc_nodes: dict) -> str:
    """Clipboard text: a copy of some of ``doc_nodes`` (id -> node data) mutated, or any JSON at all."""
    choice = _pick(draw, ["copy", "copy", "mutated", "json", "raw"])
    if choice == "json":
        return to_text(draw(json_values()))
    if choice == "raw":
        return _pick(draw, ["", "not json", "{", "[" * 5000 + "]" * 5000,
                            '{"passgraph_clipboard": 1, "nodes": ' + "[" * 900 + "]" * 900 + "}"])
    ids = sorted(doc_nodes)
    chosen = sorted({_pick(draw, ids) for _ in range(draw(st.integers(0, 4)))}) if ids else []
    data = {"passgraph_clipboard": 1, "nodes": {k: copy.deepcopy(doc_nodes[k]) for k in chosen}, "links": []}
    if choice == "mutated":
        for _ in range(draw(st.integers(1, 3))):
            draw(_mutate(data))
    return to_text(data, ensure_ascii=draw(st.booleans()))


# ---------------------------------------------------------------------------
# values an edit may set (Python data, not text)

def _nested_list(depth: int) -> list:
    value: list = []
    for _ in range(depth - 1):
        value = [value]
    return value


edit_values = st.one_of(
    plausible, plausible, json_values(),
    st.sampled_from([58, 59, 60, 61, 62, 1000, 5000]).map(_nested_list),
    st.tuples(numbers, numbers),
    st.sampled_from([10**400, -(10**400), {1: 2}, {"a", "b"}, b"bytes", ("t", 1)]),
)
positions = st.one_of(st.tuples(st.floats(-2000, 2000), st.floats(-2000, 2000)),
                      st.tuples(numbers, numbers), st.lists(numbers, max_size=3))
