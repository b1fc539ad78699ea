"""The graph file format 1: round trips, the written layout, atomic saves, and every kind of bad file."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from codegen.names import IDENTIFIER_PATTERN
from codegen.targets import target_names
from nodegraph import atomic_write, fileformat, jsondata, migrations
from nodegraph.atomic_write import write_atomic
from nodegraph.document import Document, Link, Node
from nodegraph.fileformat import dumps, load, loads, save
from nodegraph.json_text import jsonable
from nodes.errors import GraphFormatError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.json"))


def _doc() -> Document:
    doc = Document("Odd values", "unicode: é ✓, quotes \" and a\nnewline", {"size": [640, 480], "glsl": "410"})
    doc.add_node(Node("scene", "scene", {"models": [{"source": "models/teapot.obj", "scale": 0.5}]}, (12.5, -3.25)))
    doc.add_node(Node("fn", "function", {"code": "vec3 f(vec3 c)\n{\n    return c * 0.5;\n}", "priority": 2}))
    doc.add_node(Node("tex", "texture", {"size": {"scale": 0.5}, "format": "rgba16f", "keep": True}, (300, 40)))
    doc.add_node(Node("screen", "screen"))
    doc.add_link(Link.parse("tex.read", "screen.image"))
    return doc


def _error(text: str) -> GraphFormatError:
    with pytest.raises(GraphFormatError) as info:
        loads(text)
    return info.value


def _graph(**top) -> str:
    data = {"passgraph": 1, "name": "g", "nodes": {"screen": {"type": "screen"}}, "links": []}
    data.update(top)
    return json.dumps(data)


# ---- round trips ----------------------------------------------------------

@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_every_example_survives_load_save_load(path, tmp_path):
    doc = load(path)
    copy = tmp_path / path.name
    save(doc, copy)
    again = load(copy)
    assert again == doc
    assert copy.read_text(encoding="utf-8") == dumps(again)


def test_examples_exist_to_round_trip():
    assert {p.stem for p in EXAMPLES} >= {"shadow_mapping"}


def test_dumps_of_loaded_text_is_byte_identical():
    text = dumps(_doc())
    assert dumps(loads(text)) == text


def test_load_save_load_keeps_odd_values_exactly(tmp_path):
    doc = _doc()
    path = save(doc, tmp_path / "odd.json")
    again = load(path)
    assert again == doc
    assert again.description == "unicode: é ✓, quotes \" and a\nnewline"
    assert again.nodes["scene"].pos == (12.5, -3.25)
    assert again.nodes["fn"].params["code"].splitlines()[0] == "vec3 f(vec3 c)"
    assert again.settings == {"size": [640, 480], "glsl": "410"}


def test_output_has_sorted_keys_two_space_indent_and_trailing_newline():
    text = dumps(_doc())
    assert text.endswith("}\n") and not text.endswith("\n\n")
    top = [line.split('"')[1] for line in text.splitlines() if line.startswith('  "')]
    assert top == sorted(top) == ["description", "links", "name", "nodes", "passgraph", "settings"]
    assert '\n  "nodes": {\n    "fn": {\n      "params": {' in text
    # short lists of numbers and links stay on one line, so they diff as one line
    assert '"pos": [12.5, -3.25]' in text
    assert '{"from": "tex.read", "to": "screen.image"}' in text


def test_params_are_stored_as_given_without_defaults():
    data = json.loads(dumps(_doc()))
    assert data["nodes"]["tex"]["params"] == {"format": "rgba16f", "keep": True, "size": {"scale": 0.5}}
    assert data["nodes"]["screen"] == {"type": "screen"}  # no params, no pos at the origin


def test_paths_inside_a_graph_are_kept_as_written(tmp_path):
    (tmp_path / "sub").mkdir()
    path = save(_doc(), tmp_path / "sub" / "g.json")
    assert load(path).nodes["scene"].params["models"][0]["source"] == "models/teapot.obj"


def test_tuples_are_written_as_lists():
    doc = Document("t")
    doc.add_node(Node("light", "light", {"position": (10, 10.5, 10), "attenuation": [1, (0, 0)]}))
    assert json.loads(dumps(doc))["nodes"]["light"]["params"] == {"position": [10, 10.5, 10], "attenuation": [1, [0, 0]]}
    assert jsonable((1, (2.5, 3))) == [1, [2.5, 3]]


def test_values_json_cannot_hold_are_refused_naming_the_node():
    doc = Document("t")
    doc.nodes["u"] = Node("u", "uniform", {"value": float("nan")})  # past the edits, which refuse it
    with pytest.raises(GraphFormatError, match="parameter 'value' is nan") as info:
        dumps(doc)
    assert info.value.diagnostics[0].node == "u"


# ---- saving ---------------------------------------------------------------

def test_save_sets_path_and_load_sets_path(tmp_path):
    doc = _doc()
    written = save(doc, tmp_path / "a.json")
    assert doc.path == written == (tmp_path / "a.json").resolve()
    assert load(tmp_path / "a.json").path == written
    doc.name = "renamed"
    save(doc)  # to its own path
    assert load(written).name == "renamed"


def test_save_without_a_path_is_refused():
    with pytest.raises(GraphFormatError, match="give a path"):
        save(Document("t"))


def test_failed_save_leaves_the_old_file_untouched(tmp_path, monkeypatch):
    target = tmp_path / "g.json"
    target.write_text("old content\n", encoding="utf-8")

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="No space left"):
        save(_doc(), target)
    assert target.read_text(encoding="utf-8") == "old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]  # no temporary file left behind


def test_save_keeps_the_files_permissions(tmp_path):
    target = tmp_path / "g.json"
    target.write_text("{}", encoding="utf-8")
    target.chmod(0o640)
    save(_doc(), target)
    assert target.stat().st_mode & 0o777 == 0o640


def test_write_atomic_makes_missing_folders_only_when_asked(tmp_path):
    target = tmp_path / "a" / "b" / "list.json"
    with pytest.raises(FileNotFoundError):
        write_atomic(target, "x\n")
    assert not (tmp_path / "a").exists()
    write_atomic(target, "x\n", make_folder=True)
    assert target.read_bytes() == b"x\n"
    assert [p.name for p in target.parent.iterdir()] == ["list.json"]


def test_write_atomic_gives_a_new_file_the_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "new.json", "{}\n")
    finally:
        os.umask(old)
    assert (tmp_path / "new.json").stat().st_mode & 0o777 == 0o644


# ---- bad files ------------------------------------------------------------

def test_a_file_that_is_not_utf8_is_a_format_error_naming_the_byte(tmp_path):
    path = tmp_path / "g.json"
    path.write_bytes(b'{"passgraph": 1, "name": "caf\xe9"}')
    with pytest.raises(GraphFormatError) as info:
        load(path)
    assert info.value.message == ("not a graph file: byte 29 (0xE9) is not UTF-8 text, "
                                  "and graph files are UTF-8 JSON")


def test_old_mac_line_endings_still_give_the_right_line(tmp_path):
    path = tmp_path / "g.json"
    path.write_bytes(b'{\r  "passgraph": 1,\r  "nodes": {,}\r}')
    with pytest.raises(GraphFormatError, match="at line 3, column 13"):
        load(path)


def test_malformed_json_gives_line_and_column():
    err = _error('{\n  "passgraph": 1,\n  "nodes": {,}\n}')
    assert err.message == "malformed JSON at line 3, column 13: Expecting property name enclosed in double quotes"


def test_duplicate_node_id_names_the_id_and_its_line():
    err = _error('{"passgraph": 1,\n "nodes": {\n  "blur": {"type": "pass2d"},\n  "blur": {"type": "pass3d"}\n }\n}')
    assert err.message == "duplicate node id 'blur' (line 4, column 3)"
    assert err.diagnostics[0].node == "blur"


def test_duplicate_keys_are_named_at_every_level():
    assert _error('{"passgraph": 1, "name": "a", "name": "b"}').message == \
        "duplicate top-level key 'name' (line 1, column 31)"
    err = _error('{"passgraph": 1, "nodes": {"t": {"type": "texture", "params": {"size": [1, 1], "size": [2, 2]}}}}')
    assert err.message.startswith("duplicate parameter 'size' (line 1, column")
    assert err.diagnostics[0].node == "t"
    assert _error('{"passgraph": 1, "nodes": {"t": {"type": "a", "type": "b"}}}').message.startswith(
        "duplicate key 'type' in the node")
    assert _error('{"passgraph": 1, "links": [{"from": "a.b", "from": "c.d"}]}').message.startswith(
        "duplicate key 'from' in 'links.0'")


def test_a_newer_format_is_refused_with_upgrade_advice():
    assert _error(_graph(passgraph=2)).message == \
        "graph format 2 is newer than this passgraph understands (1); upgrade passgraph"


def test_the_version_field_is_required_and_an_integer():
    assert "format version key 'passgraph' is missing" in _error('{"nodes": {}}').message
    assert _error(_graph(passgraph="1")).message == "the format version 'passgraph' must be an integer, got \"1\""
    assert "holds a JSON object, not a list" in _error("[]").message


def test_unknown_keys_are_errors_at_every_level():
    text = json.dumps({
        "passgraph": 1, "extra": 1,
        "settings": {"size": [8, 8], "vsync": True},
        "nodes": {"screen": {"type": "screen", "colour": "red"}, "tex": {"type": "texture"}},
        "links": [{"from": "tex.read", "to": "screen.image", "label": "x"}],
    })
    messages = [d.message for d in _error(text).diagnostics]
    assert messages == [
        "unknown top-level key 'extra' (known keys: passgraph, name, description, settings, nodes, links)",
        "unknown settings key 'vsync' (known keys: size, glsl, allow_outside_paths, memory_budget_mb)",
        "unknown node key 'colour' (known keys: type, pos, params)",
        "link 0: unknown link key 'label' (known keys: from, to)",
    ]


def test_identifiers_and_pin_references_are_checked():
    err = _error(json.dumps({"passgraph": 1, "nodes": {"2d": {"type": "pass2d"}, "ok": {"type": "screen"}},
                             "links": [{"from": "ok.a.b", "to": "ok.image"}, {"from": "ok.x"}]}))
    assert [d.message for d in err.diagnostics] == [
        "node id '2d' is not a valid identifier (letters, digits and '_', not starting with a digit)",
        "link 0: 'from' must be a 'node.pin' reference of identifiers, got \"ok.a.b\"",
        "link 1: missing 'to' (a 'node.pin' reference)",
    ]


def test_links_to_missing_nodes_and_duplicate_links_are_errors():
    err = _error(_graph(links=[{"from": "tex.read", "to": "screen.image"},
                               {"from": "screen.x", "to": "screen.y"}, {"from": "screen.x", "to": "screen.y"}]))
    assert [d.message for d in err.diagnostics] == [
        "link tex.read -> screen.image names missing node 'tex'",
        "link 2: duplicate link screen.x -> screen.y",
    ]


def test_json_types_of_fields_are_checked():
    err = _error(json.dumps({"passgraph": 1, "name": 3, "settings": {"size": [0, 10], "glsl": "460"},
                             "nodes": {"a": {"type": "screen", "pos": [1], "params": []}}}))
    assert [d.message for d in err.diagnostics] == [
        "'name' must be a string, got the number 3",
        "settings 'size' must be [width, height] in whole pixels above 0, got [0, 10]",
        "settings 'glsl' must be one of 330, 410, 420, 450, 300es, vulkan, got \"460\"",
        "'pos' must be [x, y], got [1]",
        "'params' must be an object, got a list",
    ]


def test_settings_default_and_allow_outside_paths():
    doc = loads('{"passgraph": 1, "settings": {"allow_outside_paths": true}}')
    assert doc.settings == {"size": [800, 600], "glsl": "330", "allow_outside_paths": True}
    assert loads('{"passgraph": 1}').settings == {"size": [800, 600], "glsl": "330"}


# ---- migrations -----------------------------------------------------------

FORMAT0 = {
    "passgraph": 0, "name": "old",
    "nodes": {"tex": {"type": "texture"}, "screen": {"type": "screen"}},
    "edges": [{"source": "tex.read", "target": "screen.image"}],
}


def test_format_0_edges_become_links():
    doc = loads(json.dumps(FORMAT0))
    assert doc.links == [Link("tex", "read", "screen", "image")]
    assert json.loads(dumps(doc))["passgraph"] == 1


def test_format0_to_1_leaves_its_input_alone_and_is_registered():
    data = json.loads(json.dumps(FORMAT0))
    out = migrations.format0_to_1(data)
    assert data == FORMAT0
    assert out["links"] == [{"from": "tex.read", "to": "screen.image"}] and "edges" not in out
    assert migrations.MIGRATIONS[0] is migrations.format0_to_1


def test_format_0_with_a_bad_edge_is_an_error():
    bad = dict(FORMAT0, edges=[{"source": "tex.read"}])
    assert _error(json.dumps(bad)).message == "format 0: edge 0 must be an object with exactly 'source' and 'target'"


def test_migrations_chain_one_step_per_version(monkeypatch):
    seen = []

    def step(n):
        def run(data):
            seen.append(n)
            return {**data, "passgraph": n + 1, f"step{n}": True}
        return run

    monkeypatch.setattr(migrations, "MIGRATIONS", {0: step(0), 1: step(1), 2: step(2)})
    out = migrations.migrate({"passgraph": 0}, 0, target=3)
    assert seen == [0, 1, 2]
    assert out == {"passgraph": 3, "step0": True, "step1": True, "step2": True}


def test_a_format_older_than_every_migration_is_refused():
    assert _error(_graph(passgraph=-1)).message == \
        "graph format -1 is too old: this passgraph reads formats 0 to 1"


# ---- the JSON Schema ------------------------------------------------------

def _validator():
    jsonschema = pytest.importorskip("jsonschema")
    schema = fileformat.schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_examples_follow_the_schema(path):
    errors = list(_validator().iter_errors(json.loads(path.read_text(encoding="utf-8"))))
    assert errors == []


def test_written_files_follow_the_schema():
    assert list(_validator().iter_errors(json.loads(dumps(_doc())))) == []


@pytest.mark.parametrize("text", [
    _graph(extra=1),
    _graph(passgraph=2),
    _graph(nodes={"1x": {"type": "screen"}}),
    _graph(nodes={"a": {"type": "screen", "colour": 1}}),
    _graph(nodes={"a": {"pos": [0, 0]}}),
    _graph(links=[{"from": "a.b.c", "to": "d.e"}]),
    _graph(links=[{"from": "a.b", "to": "d.e", "x": 1}]),
    _graph(settings={"glsl": "460"}),
    _graph(settings={"size": [0, 600]}),
], ids=["top key", "version", "node id", "node key", "no type", "pin ref", "link key", "glsl", "size"])
def test_schema_and_loader_refuse_the_same_files(text):
    assert list(_validator().iter_errors(json.loads(text))) != []
    with pytest.raises(GraphFormatError):
        loads(text)


def test_schema_takes_its_targets_and_identifiers_from_their_one_home():
    schema = fileformat.schema()
    assert schema["properties"]["settings"]["properties"]["glsl"]["enum"] == list(target_names())
    assert schema["$defs"]["identifier"]["pattern"] == f"^{IDENTIFIER_PATTERN}$"
    assert schema["$defs"]["pinRef"]["pattern"] == f"^{IDENTIFIER_PATTERN}\\.{IDENTIFIER_PATTERN}$"


def test_the_format_page_lists_the_targets_and_the_identifier_form():
    page = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    (row,) = [line for line in page.splitlines() if line.startswith("| `glsl` |")]
    assert row.split("|")[2].strip() == ", ".join(f'`"{name}"`' for name in target_names())
    assert f"match `{IDENTIFIER_PATTERN}`" in page


def test_schema_is_shipped_as_package_data():
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert '"*.json"' in pyproject
    assert fileformat.SCHEMA_PATH.parent.name == "nodegraph" and fileformat.SCHEMA_PATH.is_file()


# ---- docs/format.md, the reference ----------------------------------------

def _node_tables():
    import importlib.util

    spec = importlib.util.spec_from_file_location("node_tables", ROOT / "docs" / "node_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_format_doc_node_tables_match_the_registry():
    tables = _node_tables()
    page = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    current = page[page.index(tables.BEGIN):page.index(tables.END) + len(tables.END)]
    assert current == tables.node_tables(), "docs/format.md is out of date: run python docs/node_tables.py"


def test_format_doc_lists_every_registered_type_and_parameter():
    from nodes.registry import all_types

    page = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    for name, cls in all_types().items():
        section = page.split(f"#### `{name}`\n", 1)
        assert len(section) == 2, f"type {name} missing from docs/format.md"
        body = section[1].split("\n#### ", 1)[0]
        for p in cls.params:
            assert f"| `{p.name}` |" in body, f"parameter {name}.{p.name} missing from docs/format.md"


def test_format_doc_example_file_loads_checks_and_round_trips():
    from nodegraph.checks import check_document

    page = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    text = page.split("```json\n", 1)[1].split("```", 1)[0]
    doc = loads(text)
    assert [d for d in check_document(doc) if d.severity == "error"] == []
    assert dumps(doc) == text  # the example is written exactly as dumps writes



# ---- values no graph can hold: numbers, nesting, text, paths --------------

def _with_param(raw_value: str, node_type: str = "uniform", key: str = "value") -> str:
    """A minimal graph file whose one node has the parameter ``key`` written as ``raw_value`` (JSON text)."""
    return '{"passgraph": 1, "nodes": {"u": {"type": "%s", "params": {"%s": %s}}}}' % (node_type, key, raw_value)


def _only_diagnostic(text: str):
    error = _error(text)
    assert len(error.diagnostics) == 1, [d.format() for d in error.diagnostics]
    return error.diagnostics[0]


@pytest.mark.parametrize("digits", [401, 5001])
def test_an_integer_no_float_can_hold_is_refused_naming_node_and_parameter(digits):
    diag = _only_diagnostic(_with_param("1" + "0" * (digits - 1)))
    assert diag.node == "u"
    assert diag.message == (f"parameter 'value' is a whole number of {digits} digits, larger than any number "
                            f"a graph can hold (about 1.8e308)")


def test_the_largest_integer_a_float_holds_loads_and_one_beyond_it_is_refused():
    largest = int(1.7976931348623157e308)
    assert loads(_with_param(str(largest))).nodes["u"].params["value"] == largest
    diag = _only_diagnostic(_with_param(str(largest * 2)))
    assert diag.message == "parameter 'value' is larger than any number a graph can hold (about 1.8e308)"


@pytest.mark.parametrize(("raw", "message"), [
    ("NaN", "parameter 'value' is NaN, which is not JSON: a graph holds only finite numbers"),
    ("Infinity", "parameter 'value' is Infinity, which is not JSON: a graph holds only finite numbers"),
    ("-Infinity", "parameter 'value' is -Infinity, which is not JSON: a graph holds only finite numbers"),
    ("1e999", "parameter 'value' is inf (infinite), and a graph holds only finite numbers"),
    ("[1, [2, NaN]]", "parameter 'value[1][1]' is NaN, which is not JSON: a graph holds only finite numbers"),
])
def test_nan_and_infinite_numbers_are_refused_at_load(raw, message):
    diag = _only_diagnostic(_with_param(raw))
    assert (diag.node, diag.message) == ("u", message)


def test_an_infinite_position_and_setting_are_refused_with_their_place():
    text = '{"passgraph": 1, "settings": {"size": [1e999, 1]}, "nodes": {"u": {"type": "screen", "pos": [0, NaN]}}}'
    error = _error(text)
    assert [(d.node, d.message) for d in error.diagnostics] == [
        (None, "settings 'size[0]' is inf (infinite), and a graph holds only finite numbers"),
        ("u", "'pos[1]' is NaN, which is not JSON: a graph holds only finite numbers"),
    ]
    assert error.message == "2 problems in the graph file"


def _nested(depth: int) -> str:
    return "[" * depth + "]" * depth


def test_values_nested_deeper_than_the_limit_are_refused_naming_node_and_parameter():
    # 900 levels: below the JSON parser's limit, beyond what the checks and the deep copies could recurse
    diag = _only_diagnostic(_with_param(_nested(900)))
    assert diag.node == "u"
    assert diag.message == ("parameter 'value[0][0][0][0][0][0]...' is nested too deeply: graph data nests at "
                            "most 64 levels, counted from the outermost object")


def test_nesting_up_to_the_limit_loads_and_round_trips():
    # the file's object, nodes, the node and params are 4 levels: the value may nest 60 more
    text = _with_param(_nested(jsondata.MAX_DEPTH - 4))
    doc = loads(text)
    assert loads(dumps(doc)) == doc
    with pytest.raises(GraphFormatError, match="nested too deeply"):
        loads(_with_param(_nested(jsondata.MAX_DEPTH - 3)))


def test_deep_nesting_in_a_format_0_file_is_refused_before_the_migration_copies_it():
    text = '{"passgraph": 0, "edges": [], "nodes": {"u": {"type": "uniform", "params": {"value": %s}}}}' % _nested(900)
    assert "nested too deeply" in _only_diagnostic(text).message


def test_deep_nesting_with_a_duplicate_key_reports_the_nesting():
    text = '{"passgraph": 1, "nodes": {"u": {"type": "uniform", "params": {"x": {"a": 1, "a": %s}}}}}' % _nested(900)
    diag = _only_diagnostic(text)
    assert diag.message.startswith("parameter 'x.a[0][0][0][0][0]...' is nested too deeply")


def test_nesting_beyond_the_json_parser_is_malformed_json():
    error = _error(_with_param(_nested(100_000)))
    assert error.message == "malformed JSON: nested too deeply (a graph file nests at most 64 levels)"


@pytest.mark.parametrize(("text", "node", "message"), [
    (_with_param('"a\\ud800"', key="name"), "u",
     "parameter 'name' holds U+D800 (character 2), half of a UTF-16 surrogate pair and no Unicode text: "
     "it cannot be written as UTF-8"),
    ('{"passgraph": 1, "name": "\\udfff"}', None,
     "'name' holds U+DFFF (character 1), half of a UTF-16 surrogate pair and no Unicode text: "
     "it cannot be written as UTF-8"),
    (_with_param('{"\\ud800": 1}', key="models", node_type="scene"), "u",
     "parameter 'models' has the key \"\\ud800\", which holds U+D800 (character 1), half of a UTF-16 surrogate "
     "pair and no Unicode text: it cannot be written as UTF-8"),
])
def test_a_lone_surrogate_is_refused_at_load_naming_node_and_field(text, node, message):
    diag = _only_diagnostic(text)
    assert (diag.node, diag.message) == (node, message)


def test_a_surrogate_pair_escape_is_one_character_and_loads():
    doc = loads('{"passgraph": 1, "name": "\\ud83d\\ude00"}')
    assert doc.name == "\U0001F600"


def test_odd_keys_and_ids_are_escaped_so_every_diagnostic_is_one_line():
    text = '{"passgraph": 1, "x\\ny": 1, "nodes": {"a\\nb": {"type": "screen"}, "s": {"type": "screen", "p\\rq": 1}}}'
    lines = [d.format("g.json") for d in _error(text).diagnostics]
    assert lines == [
        'g.json: error: unknown top-level key "x\\ny" (known keys: passgraph, name, description, settings, nodes, links)',
        "g.json: error: node id \"a\\nb\" is not a valid identifier (letters, digits and '_', not starting with a digit)",
        "g.json: node 's': error: unknown node key \"p\\rq\" (known keys: type, pos, params)",
    ]


def test_a_graph_path_holding_a_nul_character_is_a_format_error(tmp_path):
    with pytest.raises(GraphFormatError, match="holds a NUL character"):
        load(str(tmp_path / "a\0b.json"))
    with pytest.raises(GraphFormatError, match="holds a NUL character"):
        save(_doc(), str(tmp_path / "a\0b.json"))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("node", "message"), [
    (Node("u", "uniform", {"value": 10**400}), "parameter 'value' is larger than any number a graph can hold"),
    (Node("u", "uniform", {"name": "\ud800"}), "parameter 'name' holds U+D800"),
    (Node("u", "uniform", {}, (float("inf"), 0.0)), "'pos[0]' is inf"),
    (Node("u", "uniform", {"value": json.loads(_nested(200))}), "parameter 'value[0][0][0][0][0][0]...' is nested"),
])
def test_saving_a_value_no_file_can_hold_is_a_format_error_never_a_value_error(node, message, tmp_path):
    doc = Document("t")
    doc.nodes[node.id] = node  # past the document's edits, which refuse all of these
    with pytest.raises(GraphFormatError, match=re.escape(message)) as info:
        save(doc, tmp_path / "g.json")
    assert info.value.diagnostics[0].node == "u"
    assert list(tmp_path.iterdir()) == []


# ---- temporary files of interrupted saves ----------------------------------

def _leftover(folder: Path, target: str, pid: int | None, age: float = 0.0) -> Path:
    """A temporary file as an interrupted write of ``target`` by process ``pid`` leaves it, ``age`` seconds old."""
    middle = f"{pid}.{os.urandom(6).hex()}" if pid is not None else os.urandom(6).hex()
    path = folder / f".{target}.{middle}.tmp"
    path.write_text("half a graph", encoding="utf-8")
    if age:
        then = time.time() - age
        os.utime(path, (then, then))
    return path


def _dead_pid() -> int:
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True)
    return int(proc.stdout)


def test_the_temporary_file_of_a_save_names_the_target_and_the_writer(tmp_path, monkeypatch):
    seen = []
    real_replace = os.replace

    def watching_replace(src, dst):
        seen.append(Path(src).name)
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", watching_replace)
    save(_doc(), tmp_path / "g.json")
    assert len(seen) == 1
    assert re.fullmatch(rf"\.g\.json\.{os.getpid()}\.[0-9a-f]{{12}}\.tmp", seen[0])


def test_a_save_removes_the_leftovers_of_dead_writers_and_old_ones_but_not_a_live_writers(tmp_path):
    dead = _leftover(tmp_path, "g.json", _dead_pid())
    old = _leftover(tmp_path, "g.json", os.getpid(), age=atomic_write.STALE_TEMP_SECONDS + 60)
    old_unnumbered = _leftover(tmp_path, "g.json", None, age=atomic_write.STALE_TEMP_SECONDS + 60)
    live = _leftover(tmp_path, "g.json", os.getppid())            # a concurrent writer, still at work
    fresh_unnumbered = _leftover(tmp_path, "g.json", None)        # no pid to ask: only its age counts
    other_file = _leftover(tmp_path, "h.json", _dead_pid(), age=3600)  # another file's: not this save's business
    save(_doc(), tmp_path / "g.json")
    assert not dead.exists() and not old.exists() and not old_unnumbered.exists()
    assert live.exists() and fresh_unnumbered.exists() and other_file.exists()
    assert load(tmp_path / "g.json") == _doc()


def test_a_save_killed_before_its_rename_leaves_a_file_the_next_save_removes(tmp_path):
    target = tmp_path / "g.json"
    save(_doc(), target)
    # a writer that dies (SIGKILL: no cleanup runs) after writing its temporary file
    script = (
        "import os, signal, sys\n"
        "from nodegraph import atomic_write\n"
        "os.replace = lambda src, dst: os.kill(os.getpid(), signal.SIGKILL)\n"
        "atomic_write.write_atomic(sys.argv[1], 'half written')\n"
    )
    proc = subprocess.run([sys.executable, "-c", script, str(target)], cwd=ROOT, capture_output=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == -signal.SIGKILL
    leftovers = [p.name for p in tmp_path.iterdir() if p.name != "g.json"]
    assert len(leftovers) == 1 and leftovers[0].startswith(".g.json.")
    assert load(target) == _doc()  # the old file is whole
    doc = _doc()
    doc.name = "saved again"
    save(doc, target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]
    assert load(target).name == "saved again"


def test_deep_nesting_where_params_should_be_names_the_place():
    # found by fuzzing: the place of a problem below "params" that is a list, not an object
    text = '{"passgraph": 1, "nodes": {"b": {"type": "bloom", "params": %s}}}' % _nested(900)
    diag = _only_diagnostic(text)
    assert (diag.node, diag.message) == ("b", "'params[0][0][0][0][0][0]...' is nested too deeply: graph data nests "
                                              "at most 64 levels, counted from the outermost object")
