"""Parameter values against their specs: one judgement and one wording, for the graph's checks and a node's own."""

from __future__ import annotations

import pytest

from codegen.ir import Size
from nodes.errors import GraphFormatError, ParamValueError
from nodes.macros import Blur, spec_problems
from nodes.params import name_problems, param_message, param_problem, parse_size
from nodes.registry import ParamSpec


@pytest.mark.parametrize("spec, value, expected", [
    (ParamSpec("x", "float", 1.0, minimum=0.0), -1, "expects a number >= 0.0, got -1"),
    (ParamSpec("x", "float", 1.0), True, "expects a number, got true"),
    (ParamSpec("x", "int", 1), 1.5, "expects a whole number, got 1.5"),
    (ParamSpec("x", "vec3", [0, 0, 0]), [1, 2], "expects [x, y, z], got [1, 2]"),
    (ParamSpec("x", "color", [1, 1, 1]), [1, 1, "1"], "expects [r, g, b], got [1, 1, \"1\"]"),
    (ParamSpec("x", "str", ""), None, "expects a string, got null"),
    (ParamSpec("x", "size", "viewport"), [0, 10], "size [w, h] needs two whole numbers from 1 to 16384, got [0, 10]"),
    (ParamSpec("x", "value", None), {"a": 1}, "expects a number, a boolean or a list of them, got {\"a\": 1}"),
    (ParamSpec("x", "dict", None), [], "expects an object, got []"),
])
def test_param_problem_messages(spec, value, expected):
    assert param_problem(spec, value) == expected


@pytest.mark.parametrize("spec, value", [
    (ParamSpec("x", "float", None), None),
    (ParamSpec("x", "float", 1.0, minimum=0.0, maximum=2.0), 2),
    (ParamSpec("x", "size", "viewport"), {"scale": 0.5}),
    (ParamSpec("x", "enum", "a", choices=("a", "b")), "b"),
    (ParamSpec("x", "value", None), [[1, 0], [0, 1]]),
])
def test_param_problem_accepts_good_values(spec, value):
    assert param_problem(spec, value) is None


def test_param_message_names_the_parameter():
    spec = ParamSpec("radius", "int", 4, minimum=1, maximum=32)
    assert param_message(spec, 40) == "parameter 'radius' expects a whole number from 1 to 32, got 40"
    assert param_message(spec, 32) is None


def test_a_macros_own_check_words_a_limit_as_the_graph_checks_do():
    problems = spec_problems(Blur, {"radius": 40, "sigma": -1.0}, ("radius", "sigma"))
    assert problems == ["parameter 'radius' expects a whole number from 1 to 32, got 40",
                        "parameter 'sigma' expects a number >= 0.0, got -1.0"]
    assert problems[0] == param_message(Blur.param("radius"), 40)


def test_parse_size_reads_the_three_forms_and_refuses_others_with_a_project_error():
    assert parse_size("viewport") == Size()
    assert parse_size([64, 32]) == Size(64, 32)
    assert parse_size({"scale": 0.5}) == Size(scale=0.5)
    for bad, message in [
        ([0, 10], "size [w, h] needs two whole numbers from 1 to 16384, got [0, 10]"),
        ({"scale": 9}, "size {'scale': s} needs one number s with 0 < s <= 8, got {'scale': 9}"),
        ("big", "size must be [w, h], \"viewport\" or {\"scale\": s}, got 'big'"),
    ]:
        with pytest.raises(ParamValueError) as info:
            parse_size(bad)
        assert isinstance(info.value, GraphFormatError) and info.value.message == message


def test_name_problems_refuse_a_name_that_is_no_glsl_identifier():
    assert name_problems({"name": "blur_h"}) == [] and name_problems({}) == []
    assert name_problems({"name": "2x"}) == ["name '2x' is not a valid GLSL identifier"]
    assert name_problems({"name": 3}) == ["name 3 is not a valid GLSL identifier"]


# a number no graph can hold: a huge int, NaN or an infinity, alone or in a list
HUGE = 10**400


@pytest.mark.parametrize(("spec", "value", "expected"), [
    (ParamSpec("x", "float", 0.0), HUGE,
     "expects a number, got a 401-digit number, which is larger than any number a graph can hold (about 1.8e308)"),
    (ParamSpec("n", "int", 0, minimum=0), -HUGE,
     "expects a whole number >= 0, got a 401-digit number, which is larger than any number a graph can hold "
     "(about 1.8e308)"),
    (ParamSpec("x", "float", 0.0), float("nan"),
     "expects a number, got nan, which is nan (not a number), and a graph holds only finite numbers"),
    (ParamSpec("p", "vec3", [0, 0, 0]), [0, HUGE, 0],
     "expects [x, y, z], got [0, " + "1" + "0" * 52 + "..., where a 401-digit number is larger than any number "
     "a graph can hold (about 1.8e308)"),
    (ParamSpec("v", "value", 0.0), [1.0, [float("inf")]],
     "expects a number, a boolean or a list of them, got [1.0, [Infinity]], where inf is inf (infinite), "
     "and a graph holds only finite numbers"),
])
def test_param_problem_names_numbers_no_graph_can_hold(spec, value, expected):
    assert param_problem(spec, value) == expected
