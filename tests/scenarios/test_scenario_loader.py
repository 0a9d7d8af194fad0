"""Scenario files: the shipped default loads; malformed files give the documented error (file, key, rule)."""
import subprocess
import sys

import pytest

from fxtsym import scenarios as scenario
from fxtsym.core.errors import ScenarioError

DEFAULT = scenario.default_path().read_text()


def test_default_scenario_matches_the_paper():
    s = scenario.load()
    assert s.vehicle.mass == 4.34
    assert s.vehicle.inertia[1][1] == 0.0845
    assert s.position.K_s == (1.5, 1.5, 1.5) and s.position.k_s1 == 0.1
    assert s.attitude.K0 == (67.5, 45.0, 45.0) and s.attitude.k_eps == 15.0 and s.attitude.gamma == 15.0
    assert s.initial.p == (0.4, 0.55, 0.0)
    p, v, a = s.reference()
    sig = s.signals()(0.0)
    assert sig["v_d"][0] == pytest.approx(0.4 * 2 * 3.141592653589793 / 3)
    assert sig["d2"][1] == pytest.approx(-0.2 / 4.34)          # N -> m/s^2
    assert sig["d3"][0] == pytest.approx((0.1) / 0.082)         # N m -> rad/s^2


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


CASES = [
    ("mass = 4.34", "mass = -1.0", "vehicle.mass", "> 0"),
    ("mass = 4.34", 'mass = "heavy"', "vehicle.mass", "must be a number"),
    ("k_s1 = 0.1 ", "k_s1 = nan ", "position.k_s1", "finite"),
    ("K_s = [1.5, 1.5, 1.5]", "K_s = [1.5, 1.5]", "position.K_s", "list of 3"),
    ("beta_M = 3.0", "beta_M = 0.5", "position.beta_M", "(16)"),
    ('law = "derived"', 'law = "mine"', "position.law", "one of"),
    ("gamma = 15.0", "gama = 15.0", "attitude.gama", "unknown key"),
    ('kind = "levant_velocity_aided"', 'kind = "euler"', "differentiator.kind", "one of"),
    ('"0.1*sin(t)"', '"0.1*sin(t) + __import__(1)"', "disturbances.d1[0]", "characters"),
    ('"0.1*sin(t)"', '"0.1*sinus(t)"', "disturbances.d1[0]", "unknown name 'sinus'"),
    ('"0.1*sin(t)"', '"0.1*sin(t"', "disturbances.d1[0]", "cannot parse"),
    ('"0.1*sin(t)"', '"log(t - 200)"', "disturbances.d1[0]", "real and finite"),
    ('d2_units = "N"', 'd2_units = "kg"', "disturbances.d2_units", "one of"),
    ("q = [1.0, 0.0, 0.0, 0.0]", "q = [1.0, 0.5, 0.0, 0.0]", "initial.q", "unit quaternion"),
    ("integration_step = 1e-4", "integration_step = 3e-4", "simulation.integration_step", "whole number"),
    ("integration_step = 1e-4", "integration_step = 1e-2", "simulation.integration_step", "must not exceed"),
    ("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [0.01, 0.01, 0.1]", "vehicle.inertia", "triangle"),
    ("[initial]", "[initials]", "initials", "unknown section"),
]


@pytest.mark.parametrize("old,new,key,rule", CASES)
def test_malformed_scenario_names_file_key_rule(tmp_path, old, new, key, rule):
    assert old in DEFAULT
    path = _write(tmp_path, DEFAULT.replace(old, new, 1))
    with pytest.raises(ScenarioError) as ei:
        scenario.load(path)
    msg = str(ei.value)
    assert str(path) in msg and f"[{key}]" in msg and rule in msg, msg


def test_missing_key_and_bad_toml(tmp_path):
    with pytest.raises(ScenarioError, match=r"\[vehicle.gravity\] missing key"):
        scenario.load(_write(tmp_path, DEFAULT.replace("gravity = 9.81", "")))
    with pytest.raises(ScenarioError, match="not valid TOML"):
        scenario.load(_write(tmp_path, "mass = = 3"))
    with pytest.raises(ScenarioError, match="cannot read"):
        scenario.load(tmp_path / "nope.toml")


def test_cli_reports_a_malformed_scenario_in_one_line(tmp_path):
    path = _write(tmp_path, DEFAULT.replace("mass = 4.34", "mass = 0"))
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "run", "--scenario", str(path), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "[vehicle.mass] must be > 0" in r.stderr


def test_cli_help_lists_subcommands():
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "run" in r.stdout


@pytest.mark.parametrize("scale,ok", [(1 + 1e-7, True), (1 - 5e-7, True), (1 + 2e-5, False), (1 - 2e-5, False),
                                      (1.001, False)])
def test_initial_quaternion_must_be_unit_to_1e_6(tmp_path, scale, ok):
    """|q| within 1e-6 of 1 is accepted and normalised; further off is refused (a tolerance loosened a
    thousandfold would accept 1 + 2e-5)."""
    q = [scale * c for c in (0.6, 0.0, 0.8, 0.0)]
    text = DEFAULT.replace("q = [1.0, 0.0, 0.0, 0.0]", "q = [%r, %r, %r, %r]" % tuple(q))
    p = _write(tmp_path, text)
    if ok:
        s = scenario.load(p)
        assert abs(sum(c * c for c in s.initial.q) - 1) < 1e-15
        assert s.initial.q == pytest.approx((0.6, 0.0, 0.8, 0.0), abs=1e-15)
    else:
        with pytest.raises(ScenarioError, match="initial.q") as e:
            scenario.load(p)
        assert "unit quaternion" in str(e.value)
