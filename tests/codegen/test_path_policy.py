"""The path policy: names that can be no file, files outside the root (links followed), built-in names."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from codegen.paths import (
    ANYWHERE, BUILTIN_MODELS, PathPolicy, PathRefused, builtin_problem, file_problem, name_problem, shown,
)


@pytest.mark.parametrize(("name", "reason"), [
    ("", "is empty"),
    ("   ", "is empty"),
    ("wood\0.png", "holds a NUL character (no file name can)"),
    ("http://example.com/wood.png", "is a URL ('http://'); name a file by its path"),
    ("https://example.com/wood.png", "is a URL ('https://'); name a file by its path"),
    ("file:///etc/passwd", "is a URL ('file://'); name a file by its path"),
    ("file:wood.png", "is a URL ('file:'); name a file by its path"),
    ("data:image/png;base64,AAAA", "is a URL ('data:'); name a file by its path"),
    ("s3://bucket/wood.png", "is a URL ('s3://'); name a file by its path"),
])
def test_names_that_can_be_no_file_are_refused_with_the_reason(name, reason):
    assert name_problem(name) == reason
    with pytest.raises(PathRefused) as info:
        ANYWHERE.resolve(name, "/")
    assert info.value.reason == reason


@pytest.mark.parametrize("name", ["wood.png", "maps/wood.png", "C:/maps/wood.png", "../wood.png", "a:b.png",
                                  "builtin:plane"])
def test_ordinary_names_are_file_names(name):
    assert name_problem(name) is None


def test_names_inside_the_root_resolve_to_absolute_files(tmp_path):
    policy = PathPolicy(str(tmp_path))
    assert policy.resolve("maps/wood.png", tmp_path) == tmp_path.resolve() / "maps" / "wood.png"
    assert policy.resolve("maps/../wood.png", tmp_path) == tmp_path.resolve() / "wood.png"
    assert policy.resolve(str(tmp_path / "wood.png"), "/elsewhere") == tmp_path.resolve() / "wood.png"


@pytest.mark.parametrize("name", ["../secret.png", "maps/../../secret.png", "/etc/passwd"])
def test_names_outside_the_root_are_refused_naming_the_root_and_the_setting(tmp_path, name):
    root = tmp_path / "graph"
    root.mkdir()
    with pytest.raises(PathRefused) as info:
        PathPolicy(str(root)).resolve(name, root)
    assert info.value.reason == (f"leaves the graph's folder ({root.resolve()}); keep it inside, "
                                 f"or set settings 'allow_outside_paths' to true")
    assert info.value.describe("image path 'x' of node 'pic'").startswith("image path 'x' of node 'pic' leaves ")


def test_a_link_inside_the_root_that_points_outside_counts_as_outside(tmp_path):
    root = tmp_path / "graph"
    root.mkdir()
    (tmp_path / "secret.png").write_bytes(b"x")
    os.symlink(tmp_path / "secret.png", root / "innocent.png")
    os.symlink(tmp_path, root / "up")
    for name in ("innocent.png", "up/secret.png"):
        with pytest.raises(PathRefused) as info:
            PathPolicy(str(root)).resolve(name, root)
        assert f"through a symbolic link (to {(tmp_path / 'secret.png').resolve()})" in info.value.reason
    os.symlink(root / "innocent.png", root / "again.png")      # a link to a link inside: still outside
    with pytest.raises(PathRefused):
        PathPolicy(str(root)).resolve("again.png", root)


def test_a_link_that_stays_inside_the_root_is_followed(tmp_path):
    (tmp_path / "real.png").write_bytes(b"x")
    os.symlink(tmp_path / "real.png", tmp_path / "alias.png")
    assert PathPolicy(str(tmp_path)).existing_file("alias.png", tmp_path) == (tmp_path / "real.png").resolve()


def test_a_loop_of_links_is_refused_not_raised(tmp_path):
    os.symlink(tmp_path / "b", tmp_path / "a")
    os.symlink(tmp_path / "a", tmp_path / "b")
    try:
        path = PathPolicy(str(tmp_path)).resolve("a", tmp_path)
    except PathRefused as exc:
        assert exc.reason.startswith("cannot be followed to a file")
    else:                                  # Python 3.13 leaves a loop unresolved instead of raising
        assert file_problem(path) is not None


def test_without_a_root_every_file_name_resolves(tmp_path):
    policy = PathPolicy.for_graph(tmp_path, allow_outside=True)
    assert policy.root is None
    assert policy.resolve("../../x.png", tmp_path) == (tmp_path / "../../x.png").resolve()
    with pytest.raises(PathRefused, match="NUL"):
        policy.resolve("x\0.png", tmp_path)


def test_the_graph_policy_keeps_files_in_the_graph_folder(tmp_path):
    assert PathPolicy.for_graph(tmp_path, allow_outside=False).root == str(tmp_path.resolve())


def test_existing_file_refuses_folders_and_missing_files(tmp_path):
    (tmp_path / "maps").mkdir()
    policy = PathPolicy(str(tmp_path))
    with pytest.raises(PathRefused, match="^is a folder, not a file$"):
        policy.existing_file("maps", tmp_path)
    with pytest.raises(PathRefused, match="^does not exist$"):
        policy.existing_file("ghost.png", tmp_path)
    assert file_problem(Path("/dev/null")) == "is not a plain file"


def test_builtin_names_are_the_built_in_models_only():
    assert all(builtin_problem(f"builtin:{name}") is None for name in BUILTIN_MODELS)
    for source in ("builtin:../..", "builtin:teapot", "builtin:"):
        assert builtin_problem(source).startswith("is not a built-in model; expected one of builtin:default, ")


def test_messages_show_control_characters_as_escapes():
    assert shown("a\0b\nc d") == "a\\x00b\\nc d"
