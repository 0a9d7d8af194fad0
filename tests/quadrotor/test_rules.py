"""The parameter rules (fxtsym.quadrotor.rules) against independent references, and the loader applying them.

References: mpmath for the lambda limits of (7)/(17) and (22), the arb certificate of phi > 0 for the upper
limit, NumPy eigenvalues for positive definiteness and the triangle inequality.  The C rendering of the same
rules is compared with this evaluation in tests/integrations/test_binding.py.
"""
from __future__ import annotations

import math
import subprocess
import sys
import warnings

import mpmath as mp
import numpy as np
import pytest

from fxtsym import scenarios as S
from fxtsym.core.errors import ScenarioError, ScenarioWarning
from fxtsym.quadrotor import controller as C
from fxtsym.quadrotor import rules as R

PAPER = S.default_path().read_text()
FIELDS = C.LAYOUT["params"]
RULES = R.for_layout(FIELDS)
DEFAULTS = C.default_params(S.load())


def test_lambda_limits_are_the_paper_s():
    with mp.workdps(30):
        assert R.LAMBDA_17 == pytest.approx(float(mp.mpf(3) / 2 / mp.tanh(1)), rel=1e-15)     # (7): theta > 1
        assert R.LAMBDA_22 == pytest.approx(float(1 / mp.tanh(1)), rel=1e-15)                 # (2)/(22)


def test_the_phi_limit_is_proved_and_tight():
    from fxtsym.verification.certificate import certify_phi
    assert certify_phi(R.LAMBDA_PHI_MAX, with_min=False).positive                # phi > 0 proved at 8.1344
    assert certify_phi(8.13443, with_min=False).status == "counterexample"        # and fails just above


def test_the_paper_s_parameters_pass_and_each_rule_can_fail():
    assert R.first_broken(RULES, DEFAULTS) is None
    for name, value, rid in [("mass", 0.0, "mass"), ("lambda_x1", 1.9, "lambda_x1_17"),
                             ("lambda_x1", 8.2, "lambda_x1_phi"), ("lambda_s", 1.3, "lambda_s_22"),
                             ("beta_M", 0.5, "beta_M_16"), ("lambda_omega", 1.5, "lambda_omega_7"),
                             ("gamma", 0.0, "gamma_positive"), ("omega_d_dot_cutoff", -1.0, "omega_d_dot_cutoff_nonneg")]:
        vals = dict(DEFAULTS, **{name: [value]})
        bad = R.first_broken(RULES, vals)
        assert bad is not None and bad.id == rid and bad.member == name, (name, bad)
    assert R.first_broken(RULES, dict(DEFAULTS, lambda_x1=[math.nan])).member == "lambda_x1"   # NaN breaks


def _vals(J):
    return dict(DEFAULTS, inertia=[float(x) for x in np.asarray(J).ravel()])


def test_inertia_rules_against_eigenvalues():
    rng = np.random.default_rng(0)
    n = {True: 0, False: 0}
    for _ in range(4000):
        Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        lam = np.exp(rng.normal(0, 0.7, 3)) * rng.choice([1, 1, 1, 1, -1], 3)
        J = Q @ np.diag(lam) @ Q.T
        J = (J + J.T) / 2
        ev = np.linalg.eigvalsh(J)
        slack = (1 + R.INERTIA_TRIANGLE_TOLERANCE) * (ev.sum() - ev) - ev
        if ev.min() > 0 and np.abs(slack).min() < 1e-9 * ev.max():
            continue                                                # too close to the boundary to call
        ok = ev.min() > 0 and slack.min() >= 0
        assert (R.first_broken(RULES, _vals(J)) is None) == ok, (ev, slack)
        exact = ev.sum() - 2 * ev
        if ok and np.abs(exact).min() > 1e-9 * ev.max():
            assert (R.first_broken(R.WARNINGS, _vals(J)) is None) == (exact.min() >= 0)
        n[ok] += 1
    assert min(n.values()) > 300


def test_crazyflie_inertia_is_accepted_with_a_warning_and_worse_is_refused():
    cf = [1.43e-5, 0, 0, 0, 1.43e-5, 0, 0, 0, 2.89e-5]          # RotorPy's stock Crazyflie: Izz 1.05% over
    assert R.first_broken(RULES, _vals(np.reshape(cf, (3, 3)))) is None
    assert R.first_broken(R.WARNINGS, _vals(np.reshape(cf, (3, 3)))) is not None
    worse = np.diag([1.43e-5, 1.43e-5, 2.86e-5 * 1.025])        # 2.5% over: refused
    assert R.first_broken(RULES, _vals(worse)).id.startswith("inertia_triangle")


def _load_text(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return S.load(p), p


def test_loader_warns_about_rounding_and_refuses_worse(tmp_path):
    text = PAPER.replace("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [1.43e-5, 1.43e-5, 2.89e-5]")
    with pytest.warns(ScenarioWarning, match=r"\[vehicle.inertia\].*1.05%.*tolerance 2%"):
        scn, _ = _load_text(tmp_path, text)
    assert scn.vehicle.inertia[2][2] == 2.89e-5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        S.load()                                                 # the paper's vehicle: no warning
    text = PAPER.replace("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [1.43e-5, 1.43e-5, 2.95e-5]")
    with pytest.raises(ScenarioError, match=r"\[vehicle.inertia\] the principal moments satisfy the triangle"):
        _load_text(tmp_path, text)


@pytest.mark.parametrize("old,new,key,words", [
    ("lambda_x1 = 3.0 ", "lambda_x1 = 1.5 ", "position.lambda_x1", "(17)"),
    ("lambda_x1 = 3.0 ", "lambda_x1 = 9.0 ", "position.lambda_x1", "Lemma 2.3 b)"),
    ("lambda_s = 3.0 ", "lambda_s = 1.2 ", "position.lambda_s", "(22)"),
    ("lambda_omega = 3.0 ", "lambda_omega = 1.9 ", "attitude.lambda_omega", "(7) on (53)"),
    ("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [[0.082, 0.01, 0], [0.0, 0.0845, 0], [0, 0, 0.1377]]",
     "vehicle.inertia", "symmetric"),
    ("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [[0.082, 0.1, 0], [0.1, 0.0845, 0], [0, 0, 0.1377]]",
     "vehicle.inertia", "positive definite"),
])
def test_loader_names_the_rule_and_the_key(tmp_path, old, new, key, words):
    assert old in PAPER
    with pytest.raises(ScenarioError) as ei:
        _load_text(tmp_path, PAPER.replace(old, new, 1))
    assert f"[{key}]" in str(ei.value) and words in str(ei.value), str(ei.value)


def test_verify_loads_gains_breaking_the_conditions_to_report_them(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(PAPER.replace("lambda_x1 = 3.0 ", "lambda_x1 = 9.0 "))
    assert S.load(p, check_gains=False).position.lambda_x1 == 9.0
    with pytest.raises(ScenarioError):
        S.load(p)
    p.write_text(PAPER.replace("mass = 4.34", "mass = 4.34").replace("inertia = [0.0820, 0.0845, 0.1377]",
                                                                     "inertia = [0.01, 0.01, 0.1]"))
    with pytest.raises(ScenarioError, match="triangle"):            # physics is refused even there
        S.load(p, check_gains=False)


def test_generate_accepts_the_crazyflie_inertia_with_a_one_line_warning(tmp_path):
    p = tmp_path / "cf.toml"
    p.write_text(PAPER.replace("inertia = [0.0820, 0.0845, 0.1377]", "inertia = [1.43e-5, 1.43e-5, 2.89e-5]")
                 .replace("mass = 4.34", "mass = 0.03"))
    r = subprocess.run([sys.executable, "-m", "fxtsym", "generate", "--scenario", str(p), "--out", str(tmp_path / "g")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fxtsym generate: warning:") and "triangle" in lines[0], r.stderr
    assert "Traceback" not in r.stderr
