"""The frozen records made by the thousand in every compile write their fields in an ``__init__`` of
their own (the generated one sets each field through ``object.__setattr__``): each takes exactly the
dataclass's fields, in order, with their defaults, and stays frozen, hashable and comparable."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from codegen.ir import FunctionSpec, Param
from codegen.linemap import LineOrigin
from codegen.validate import Snippet
from nodes.registry import PinSpec

_RECORDS = [PinSpec, Param, FunctionSpec, LineOrigin, Snippet]


@pytest.mark.parametrize("cls", _RECORDS, ids=lambda c: c.__name__)
def test_the_init_takes_the_fields_in_order_with_their_defaults(cls):
    fields = dataclasses.fields(cls)
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    assert [p.name for p in params] == [f.name for f in fields]
    assert [p.default for p in params] == [
        inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default for f in fields]


@pytest.mark.parametrize("cls", _RECORDS, ids=lambda c: c.__name__)
def test_a_record_holds_what_it_was_given_and_stays_frozen(cls):
    fields = dataclasses.fields(cls)
    values = [f"{f.name}_value" for f in fields]
    by_position, by_name = cls(*values), cls(**{f.name: v for f, v in zip(fields, values)})
    assert by_position == by_name and hash(by_position) == hash(by_name)
    assert [getattr(by_position, f.name) for f in fields] == values
    assert dataclasses.astuple(by_position) == tuple(values)
    assert dataclasses.replace(by_position, **{fields[0].name: "other"}) != by_position
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(by_position, fields[0].name, "changed")
    required = [f for f in fields if f.default is dataclasses.MISSING]
    short = cls(*values[:len(required)])
    assert [getattr(short, f.name) for f in fields[len(required):]] == [f.default for f in fields[len(required):]]
