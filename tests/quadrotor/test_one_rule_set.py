"""One rule set: the C check ``fxt_quav_params_check``, the binding's step and the scenario loader
decide every parameter value identically, at every rule's boundary.

For each parameter member that a scenario key gives one to one, values are drawn across each of its rules'
thresholds (the constants it is compared with, the other member it is compared with, the range [1e-9, 1e9] of
the loader, 0, the smallest subnormal, one ulp either side of each) and decided three ways: the compiled C's
check, the binding's step (status PARAMS or NONFINITE: refused), and :func:`fxtsym.scenarios.loader.from_dict`
on the shipped scenario with that key changed.  The switches (0/1 members no scenario key can set to anything
else) must be refused by the C and the step at every other value, as the loader cannot produce one.  The
reference is agreement of three independent deciders (two paths through the C, one through Python on the
scenario's own data) plus the loader's documented ranges.
"""
from __future__ import annotations

import copy
import math
import tomllib
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import REPO, require_tool
from fuzz import FUZZ

from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.core.errors import ScenarioError
from fxtsym.integrations import Status, load
from fxtsym.quadrotor import rules as R
from fxtsym.scenarios.loader import from_dict

#: parameter member -> scenario key path (an index for a vector entry is added per entry)
KEYS = {
    "mass": ("vehicle", "mass"), "gravity": ("vehicle", "gravity"),
    "lambda_x1": ("position", "lambda_x1"), "lambda_s": ("position", "lambda_s"), "k_s1": ("position", "k_s1"),
    "K_s": ("position", "K_s"), "beta_m": ("position", "beta_m"), "beta_M": ("position", "beta_M"),
    "lambda_beta": ("position", "lambda_beta"), "lambda_omega": ("attitude", "lambda_omega"),
    "k_eps": ("attitude", "k_eps"), "gamma": ("attitude", "gamma"), "K0": ("attitude", "K0"),
    "omega_d_dot_cutoff": ("attitude", "omega_d_dot_cutoff"), "diff_L": ("differentiator", "L"),
    "diff_lambda0": ("differentiator", "lambda0"), "diff_lambda1": ("differentiator", "lambda1"),
    "position_boundary": ("practical", "position_boundary"), "error_linear": ("practical", "error_linear"),
    "error_margin": ("practical", "error_margin"), "s_cap": ("practical", "s_cap"),
    "thrust_headroom": ("practical", "thrust_headroom"), "attitude_rate_linear": ("practical", "attitude_rate_linear"),
    "attitude_rate_margin": ("practical", "attitude_rate_margin"),
    "attitude_s_linear": ("practical", "attitude_s_linear"), "attitude_s_margin": ("practical", "attitude_s_margin"),
    "rotor_thrust_min": ("vehicle", "rotors", "thrust_min"), "rotor_thrust_max": ("vehicle", "rotors", "thrust_max"),
    "rotor_k_f": ("vehicle", "rotors", "k_f"),
    "k_x_per_mass": ("geometric", "k_x_per_mass"), "k_v_per_mass": ("geometric", "k_v_per_mass"),
    "k_R": ("geometric", "k_R"), "k_Omega": ("geometric", "k_Omega"),
    "reference_derivative_cutoff": ("geometric", "reference_derivative_cutoff"),
}
SCENARIOS = ("paper_vehicle_practical", "paper_vehicle_geometric")
#: the loader's documented range of every number of a scenario (README, fxtsym.scenarios.loader)
LOADER_RANGE = (1e-9, 1e9)
#: the 0/1 switches of the parameter structs (the law reads them as > 0.5)
SWITCHES = ("diff_velocity_aided", "use_eq39", "thrust_norm", "desired_rates_model")
EXTRA = (-0.0, 5e-324, -5e-324, 1e-300, -1.0, math.inf, math.nan)


@pytest.fixture(scope="module")
def deciders(tmp_path_factory):
    """{scenario name: (controller of its generated C in double, its TOML data, the same in float)}.

    The loader accepts a scenario only when both builds of the C accept its parameters (a rule is evaluated in
    double and in the float C's single precision), so the C's decision compared with it is both builds'."""
    require_tool("gcc", "gcc")
    out = {}
    for name in SCENARIOS:
        folder = tmp_path_factory.mktemp(name) / "generated"
        generate(folder, S.shipped(name))
        out[name] = (load(folder), tomllib.loads(S.shipped(name).read_text()), load(folder, "float"))
    return out


def _thresholds(member, i, defaults, rules):
    """The values each rule of ``member`` (entry i) compares it with, at the scenario's other values."""
    out = {0.0, *LOADER_RANGE}
    for r in rules:
        lhs, _, rhs = r.test
        for a, b in ((lhs, rhs), (rhs, lhs)):
            if a.op == "p" and a.args == (member, i) and (member, i) not in _entries(b):
                out.add(float(b.value(defaults, False)))
    return sorted(x for x in out if math.isfinite(x))


def _entries(e):
    if e.op == "p":
        return {e.args}
    if e.op == "c":
        return set()
    return set().union(*(_entries(a) for a in e.args))


def _around(t):
    return [t, float(np.nextafter(t, math.inf)), float(np.nextafter(t, -math.inf))]


def _c_decides(ctl, member, i, x):
    """(the C check accepts, the step accepts) with params[member][i] = x, in the build of ``ctl``."""
    ctl.default_params()
    off = ctl._layouts["params"].members[member][0]
    ctl.params.array[off + i] = x
    rule, _ = ctl.broken_rule()
    c_ok = rule is None and all(math.isfinite(float(v)) for v in ctl.params.array)
    ctl.state.array[:] = 0.0
    st_ = ctl.step_status(ctl.setpoint, ctl.new("meas").update(q=[1, 0, 0, 0]), ctl.dt)
    ctl.default_params()
    return c_ok, st_ not in (Status.PARAMS, Status.NONFINITE)


def _decide(ctl, data, member, i, x, ctl_float=None):
    """(C check accepts, step accepts, loader accepts) with params[member][i] = x; with ``ctl_float``, the C's
    decisions are those of both builds (the loader's promise: a scenario it accepts runs in double and float)."""
    c_ok, step_ok = _c_decides(ctl, member, i, x)
    if ctl_float is not None:
        cf, sf = _c_decides(ctl_float, member, i, x)
        c_ok, step_ok = c_ok and cf, step_ok and sf
    d = copy.deepcopy(data)
    sec = d
    path = KEYS[member]
    for k in path[:-1]:
        sec = sec[k]
    if member == "rotor_k_f" and x == 0:
        del sec[path[-1]]                                   # k_f = 0 in the C means: not given
    elif isinstance(sec[path[-1]], list):
        sec[path[-1]][i] = x
    else:
        sec[path[-1]] = x
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from_dict(d, "<test>")
        loader_ok = True
    except ScenarioError:
        loader_ok = False
    ctl.default_params()
    return c_ok, step_ok, loader_ok


def _cases(deciders):
    for name, (ctl, data, _) in deciders.items():
        fields = list(ctl._layouts["params"].fields)
        rules = R.for_layout(fields)
        defaults = R.values_of(fields, ctl.params.array.astype(float))
        for member, n in fields:
            if member not in KEYS:
                continue
            for i in range(n):
                for t in _thresholds(member, i, defaults, rules):
                    for x in _around(t):
                        yield name, member, i, x
                for x in EXTRA + (defaults[member][i],):
                    yield name, member, i, x


@pytest.mark.slow
def test_c_check_binding_and_loader_decide_every_boundary_identically(deciders):
    """Slow (about a minute): some 700 scenarios through the loader, 0.1 s each (its numeric check of the
    trajectory and disturbance expressions), to call each member at every threshold of its rules."""
    seen, bad = {True: 0, False: 0}, []
    members = set()
    for name, member, i, x in _cases(deciders):
        ctl, data, ctl_float = deciders[name]
        c_ok, step_ok, loader_ok = _decide(ctl, data, member, i, x, ctl_float)
        if not c_ok == step_ok == loader_ok:
            bad.append((name, member, i, x, c_ok, step_ok, loader_ok))
        seen[c_ok] += 1
        members.add(member)
    assert not bad, bad[:10]
    assert members == set(KEYS) and min(seen.values()) > 100


@pytest.mark.parametrize("name", SCENARIOS)
def test_switches_are_exactly_0_or_1_in_the_c(deciders, name):
    ctl, _, _ = deciders[name]
    flags = [f for f in SWITCHES if f in ctl._layouts["params"].members]
    assert flags
    for f in flags:
        off = ctl._layouts["params"].members[f][0]
        for x in (0.5, 2.0, -1.0, 1e-300, 5e-324, 1 - 2 ** -53, 1 + 2 ** -52, math.nan, 0.0, 1.0):
            ctl.default_params()
            ctl.params.array[off] = x
            rule, member = ctl.broken_rule()
            ok = x in (0.0, 1.0)
            assert (rule is None and math.isfinite(x)) == ok, (f, x, rule)     # NaN: NONFINITE, no rule
            if not ok and not math.isnan(x):
                assert member == f and "0 or 1" in rule["text"]
    ctl.default_params()


def test_the_c_refuses_a_mass_the_loader_refuses(deciders):
    """mass = 5e-324: the loader refuses it (below 1e-9), so the C check and the step refuse it too."""
    ctl, data, _ = deciders["paper_vehicle_practical"]
    assert _decide(ctl, data, "mass", 0, 5e-324) == (False, False, False)


@FUZZ
@given(member=st.sampled_from(sorted(KEYS)), x=st.floats(allow_nan=True, allow_infinity=True), entry=st.integers(0, 2))
def test_fuzz_any_value_is_decided_identically(deciders, member, x, entry):
    name = SCENARIOS[1] if KEYS[member][0] == "geometric" else SCENARIOS[0]
    ctl, data, ctl_float = deciders[name]
    n = ctl._layouts["params"].members[member][1]
    c_ok, step_ok, loader_ok = _decide(ctl, data, member, entry % n, x, ctl_float)
    assert c_ok == step_ok == loader_ok, (member, x, c_ok, step_ok, loader_ok)
