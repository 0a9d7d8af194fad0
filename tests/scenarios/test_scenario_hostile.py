"""Hostile scenario files: every value the loader accepts is one generate, verify and
simulate can use; everything else is a ScenarioError naming the file, the key and the rule, raised
quickly (no expression that never finishes, no file that never ends, no recursion overflow)."""
import os
import subprocess
import sys
import threading
import time

import pytest

from fxtsym import scenarios as scenario
from fxtsym.core.errors import ScenarioError
from fxtsym.scenarios import expressions as X
from fxtsym.scenarios import limits

DEFAULT = scenario.default_path().read_text()
PD0 = '"0.4*sin(2*pi*t/3)"'


def _load(tmp_path, old, new):
    assert old in DEFAULT, old
    p = tmp_path / "s.toml"
    p.write_text(DEFAULT.replace(old, new, 1))
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as ei:
        scenario.load(p)
    assert time.perf_counter() - t0 < 5.0, "the loader took too long to refuse"
    return str(ei.value)


CASES = [
    # (old, new, key, words in the rule)
    ("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [1e-320, 1e-320, 1e-320]", "vehicle.inertia[0]", "[1e-09, 1e+09]"),
    ("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [[1e-320, 0, 0], [0, 1e-320, 0], [0, 0, 1e-320]]",
     "vehicle.inertia", "principal moments"),
    ("mass = 4.34", "mass = 1e308", "vehicle.mass", "single precision"),
    ("mass = 4.34", "mass = " + "9" * 400, "vehicle.mass", "finite"),
    ("K0 = [67.5, 45.0, 45.0]", "K0 = [67.5, 1e300, 45.0]", "attitude.K0[1]", "single precision"),
    ("p = [0.4, 0.55, 0.0]", "p = [0.4, 1e300, 0.0]", "initial.p[1]", "at most"),
    ("duration = 10.0", "duration = 0.0004", "simulation.duration", "at least one control period"),
    ("duration = 10.0", "duration = 1e12", "simulation.duration", "at most"),
    ("integration_step = 1e-4", "integration_step = 1e-300", "simulation.integration_step", "at most 10000 RK4 steps"),
    ("control_rate = 1000.0", "control_rate = 1e9", "simulation.control_rate", "[1e-06, 1] s"),
    (PD0, '"t.exp"', "trajectory.p_d[0]", "attribute access"),
    (PD0, '"(t).exp()"', "trajectory.p_d[0]", "attribute access"),
    (PD0, '"1e999"', "trajectory.p_d[0]", "not finite"),
    (PD0, '"0x10"', "trajectory.p_d[0]", "decimal numbers"),
    (PD0, '"abs(t - 1)"', "trajectory.p_d[0]", "contains sign"),
    (PD0, '"(t - 1)*abs(t - 1)"', "trajectory.p_d[0]", "order 1 contains sign"),
    (PD0, '"' + "+".join(["t"] * 200_000) + '"', "trajectory.p_d[0]", "characters"),
    (PD0, '"' + "+".join(["t"] * 400) + '"', "trajectory.p_d[0]", "more than"),
    (PD0, '"' + "sin(" * 30 + "t" + ")" * 30 + '"', "trajectory.p_d[0]", "deeper"),
    (PD0, '"9**9**9**9"', "trajectory.p_d[0]", "powers nest"),
    (PD0, '"t**t"', "trajectory.p_d[0]", "constant number"),
    (PD0, '"2**1000"', "trajectory.p_d[0]", "exceeds"),
    (PD0, '"exp(exp(exp(t)))"', "trajectory.p_d[0]", "not real and finite"),
    (PD0, '"sqrt(t)"', "trajectory.p_d[0]", "v_d[0] is not real and finite"),
    (PD0, '"sin()"', "trajectory.p_d[0]", "exactly one argument"),
    (PD0, '"sin(t, t)"', "trajectory.p_d[0]", "characters outside"),
    ('"0.1*sin(t)"', '"1e7*sin(t)"', "disturbances.d1[0]", "at most 1e+06"),
    ('"0.1*sin(t)"', '"sin(1e7*t)"', "disturbances.d1[0]", "|d1'[0]|"),
    ('"0.1*sin(t)"', '"1/(t - t)"', "disturbances.d1[0]", "division by zero"),
    ('psi_d = "0"', 'psi_d = "abs(t - 1)"', "trajectory.psi_d", "contains sign"),
]


@pytest.mark.parametrize("old,new,key,rule", CASES, ids=[c[1][:30] for c in CASES])
def test_hostile_values_are_refused_naming_key_and_rule(tmp_path, old, new, key, rule):
    msg = _load(tmp_path, old, new)
    assert f"[{key}]" in msg and rule in msg, msg
    assert "\n" not in msg


def test_a_non_smooth_disturbance_that_needs_no_derivative_is_accepted(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(DEFAULT.replace('"-0.2 + sin(t)"', '"-0.2 + abs(sin(t))"', 1))
    s = scenario.load(p)                          # d2 is never differentiated
    assert s.disturbances.d2[1].has(__import__("sympy").Abs)


def test_special_files_are_refused_without_blocking(tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    for path, words in ((fifo, "not a regular file"), ("/dev/zero", "not a regular file"), (tmp_path, "is a folder")):
        res = {}
        th = threading.Thread(target=lambda: res.setdefault("e", _catch(path)), daemon=True)
        th.start()
        th.join(10)
        assert not th.is_alive(), f"loading {path} blocked"
        assert words in res["e"], res["e"]


def _catch(path):
    try:
        scenario.load(path)
    except ScenarioError as exc:
        return str(exc)
    return "accepted"


def test_large_and_deeply_nested_files_are_refused(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text(DEFAULT + "#" * (2 << 20))
    with pytest.raises(ScenarioError, match="bytes; rule: at most"):
        scenario.load(big)
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ScenarioError, match="too deeply"):
        scenario.load(deep)


def test_the_paper_expressions_parse_to_the_same_sympy_as_before():
    """The parser builds exact rationals, as sympify(..., rational=True) did (the shipped scenario)."""
    import sympy as sp
    from fxtsym.scenarios.model import T
    for text in ("0.4*sin(2*pi*t/3)", "0.4*(1 - exp(-0.75*t))", "-0.1*sin(1.5*t)", "0.15*(1 - exp(-t))*cos(2*t)",
                 "2**-3*t**2", "e**2 + pi"):
        ref = sp.sympify(text, locals={"t": T, "e": sp.E, "pi": sp.pi}, rational=True)
        assert X.parse(text) == ref, text


@pytest.mark.parametrize("kw,words", [({"duration": 0.0}, "positive"), ({"duration": 5e-4}, "at least one"),
                                      ({"integration_step": 3e-4}, "whole number"),
                                      ({"integration_step": 1e-300}, "at most 10000"),
                                      ({"duration": 1e9}, "control periods"), ({"control_rate": True}, "not a number")])
def test_timing_checks_every_derived_integer(kw, words):
    args = {"duration": 10.0, "control_rate": 1000.0, "integration_step": 1e-4, **kw}
    with pytest.raises(Exception, match=words):
        limits.timing(**args)
    t = limits.timing(10.0, 1000.0, 1e-4)
    assert (t.nsub, t.n) == (10, 10_000)


def test_cli_hostile_scenario_is_one_line_exit_2_nothing_written(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(DEFAULT.replace(PD0, '"abs(t - 1)"', 1))
    for cmd in (["simulate"], ["verify"], ["generate"], ["run"]):
        out = tmp_path / f"out_{cmd[0]}"
        r = subprocess.run([sys.executable, "-m", "fxtsym.cli", *cmd, "--scenario", str(p), "--out", str(out)],
                           capture_output=True, text=True)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-1500:]
        assert len(r.stderr.strip().splitlines()) == 1 and "trajectory.p_d[0]" in r.stderr
        assert not out.exists()
