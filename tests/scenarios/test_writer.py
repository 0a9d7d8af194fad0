"""Scenario.to_toml: the shipped scenarios and a designed one read back equal (the loader is the reference), the
comments sit beside their values, hostile values are refused by name."""
from __future__ import annotations

import dataclasses
import tomllib

import pytest
import sympy as sp

from fxtsym.core.errors import InputError
from fxtsym.scenarios import from_dict, load, replace, shipped
from fxtsym.scenarios.writer import expression_text


@pytest.mark.parametrize("name", ["paper_section4", "paper_vehicle_practical", "paper_section4_geometric",
                                  "paper_vehicle_geometric"])
def test_shipped_scenarios_round_trip(name, tmp_path):
    s = load(shipped(name))
    f = tmp_path / "s.toml"
    f.write_text(s.to_toml())
    back = load(f)
    assert back == dataclasses.replace(s, source=str(f))


def test_comments_beside_values_and_under_headers():
    s = load(shipped("paper_vehicle_practical"))
    text = s.to_toml({("practical", "s_cap"): "a rule\nover two lines", ("vehicle.rotors", ""): "the rotors"},
                     header="first\nsecond")
    lines = text.splitlines()
    assert lines[:2] == ["# first", "# second"]
    cap = next(line for line in lines if line.startswith("s_cap = "))
    assert cap.endswith("# a rule over two lines")
    i = lines.index("[vehicle.rotors]")
    assert lines[i + 1] == "# the rotors"
    # the comments change nothing read back
    assert tomllib.loads(text) == tomllib.loads(s.to_toml())


def test_expressions_in_the_loader_language():
    t = sp.Symbol("t", real=True)
    for e in (sp.E ** t, sp.Abs(sp.sin(t)), sp.Rational(1, 3) * sp.cos(2 * sp.pi * t)):
        from fxtsym.scenarios.expressions import parse
        assert parse(expression_text(e)) == e


def test_a_value_the_loader_cannot_hold_is_refused():
    s = load(shipped("paper_vehicle_practical"))
    bad = replace(s, position={"beta_M": float("inf")})
    with pytest.raises(InputError, match="finite"):
        bad.to_toml()


def test_writing_twice_is_byte_identical():
    s = load(shipped("paper_vehicle_practical"))
    assert s.to_toml({("a", "b"): "c"}) == s.to_toml({("a", "b"): "c"})
    assert from_dict(tomllib.loads(s.to_toml()), s.source) == s
