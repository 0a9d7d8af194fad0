"""The settling certificate of the fixed-time variant and its independent checker: the genuine certificate is
accepted and sound (its numbers bound the true ones, computed here by mpmath), and every tampered one is rejected."""
import copy
import json
import math

import mpmath as mp
import pytest

from fxtsym import scenarios as S
from fxtsym.verification.certificate import certify_phi
from fxtsym.verification.settling_certificate import certify_settling
from fxtsym.verification.settling_checker import check_settling_certificate, settling_failures

SCN = S.load(S.shipped("paper_section4_fixed_time"))


@pytest.fixture(scope="module")
def good():
    phi = certify_phi(SCN.position.lambda_x1, with_min=False)
    cert = certify_settling(SCN, phi_cert=phi)
    d = json.loads(json.dumps(cert.to_dict()))
    p = json.loads(json.dumps(phi.to_dict()))
    assert cert.proved and check_settling_certificate(d, p), settling_failures(d, p)
    return d, p


def _mu_true(lam):
    """min_{0 < s <= 1} s^(lam tanh(s^2)) by mpmath (the root of 2 s^2 ln s + tanh(s^2) cosh^2(s^2) = 0)."""
    mp.mp.dps = 40
    sm = mp.findroot(lambda s: 2 * s**2 * mp.log(s) + mp.tanh(s**2) * mp.cosh(s**2) ** 2, 0.58)
    return sm ** (lam * mp.tanh(sm**2))


def _T_true(a, mu):
    """T_max of Theorem F from an axis's inputs and a value of mu, in mpmath (theta_s, b at their suprema)."""
    T1 = mp.tanh(1)
    ks, ds = mp.mpf(a["k_s"]), mp.mpf(a["delta_s"])
    th, b = a["lambda_s"] * T1, a["lambda_x1"] * T1 - mp.mpf(1) / 2
    Ts = 1 / ((ks - ds) * (th - 1)) + 1 / (ks * mu - ds)
    bs = a["beta_m"] + (a["beta_M"] - a["beta_m"]) * (1 - mp.exp(-a["lambda_beta"] * Ts))
    return Ts + (1 / (b - 1) + 1 / (a["kappa_x1"] * (1 - a["a_x1"]))) / bs


def test_genuine_certificate_is_sound(good):
    d, _ = good
    mu = _mu_true(SCN.position.lambda_s)
    for a in d["axes"]:
        assert a["mu"]["mu_lo"] <= mu < a["mu"]["mu_lo"] * 1.05          # a lower bound, and a close one
        assert a["T_max"] >= _T_true(a, mu)
    assert d["T_max"] == max(a["T_max"] for a in d["axes"]) and math.isfinite(d["T_max"])


def _tamper(d, fn):
    e = copy.deepcopy(d)
    fn(e)
    return e


def _y(e):
    return e["axes"][1]


CASES = {
    "T_max below the y axis's": lambda e: e.__setitem__("T_max", _y(e)["T_max"] * 0.9),
    "axis T_max below T_s + T_slide": lambda e: _y(e).__setitem__("T_max", _y(e)["T_s_max"] + 0.5 * _y(e)["T_slide"]),
    "T_s,max below (24)": lambda e: _y(e).__setitem__("T_s_max", _y(e)["T_s_max"] * 0.8),
    "beta_s above beta(T_s,max)": lambda e: _y(e).__setitem__("beta_s", _y(e)["beta_M"]),
    "T_slide below the integrals": lambda e: _y(e).__setitem__("T_slide", _y(e)["T_slide"] * 0.7),
    "mu_lo above the true minimum": lambda e: _y(e)["mu"].__setitem__("mu_lo", float(_mu_true(3.0)) * 1.02),
    "a box's bound not a bound": lambda e: _y(e)["mu"]["boxes"][236].__setitem__(2, 0.99),
    "a box missing from the cover": lambda e: _y(e)["mu"]["boxes"].pop(37),
    "cover not reaching 1": lambda e: _y(e)["mu"]["boxes"].pop(),
    "near-0 bound too high": lambda e: _y(e)["mu"].__setitem__("near0_lower", 1.0),
    "eps0 beyond the lemma": lambda e: _y(e)["mu"].__setitem__("eps0", 0.7),
    "a = 1 (no finite-time term)": lambda e: _y(e).__setitem__("a_x1", 1.0),
    "a < 1/2": lambda e: _y(e).__setitem__("a_x1", 0.4),
    "kappa <= 0": lambda e: _y(e).__setitem__("kappa_x1", -0.3),
    "k_s mu_s <= delta_s": lambda e: _y(e).__setitem__("delta_s", 0.9),
    "lambda_x1 violates (17)": lambda e: [a.__setitem__("lambda_x1", 1.9) for a in e["axes"]]
    + [e.__setitem__("phi_lambda_x1", 1.9)],
    "beta_M <= beta_m": lambda e: _y(e).__setitem__("beta_M", 0.5),
    "not claimed proved": lambda e: e.__setitem__("proved", False),
    "other format": lambda e: e.__setitem__("format", "fxtsym-settling-0"),
    "an axis missing": lambda e: e["axes"].pop(),
    "NaN T_max": lambda e: e.__setitem__("T_max", float("nan")),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_tampered_certificate_is_rejected(good, name):
    d, p = good
    bad = _tamper(d, CASES[name])
    assert not check_settling_certificate(bad, p), name


def test_phi_premise_is_required(good):
    d, p = good
    assert not check_settling_certificate(d, None)
    other = certify_phi(4.0, with_min=False).to_dict()
    assert not check_settling_certificate(d, other)                       # a phi certificate for another lambda
    broken = copy.deepcopy(p)
    broken["regions"]["middle"]["box_list"].pop(3)
    assert not check_settling_certificate(d, broken)                      # a phi certificate its checker rejects


def test_violated_premises_give_no_bound():
    import dataclasses
    scn = dataclasses.replace(SCN, position=dataclasses.replace(SCN.position, K_s=(1.5, 0.3, 1.5)))
    c = certify_settling(scn, phi_cert=certify_phi(3.0, with_min=False))
    assert not c.proved and c.T_max is None
    assert not c.axes[1].premises["k_s mu_lo > delta_s (23)"]


def test_standalone_script_needs_only_flint(good, tmp_path):
    """verify/check_settling_certificate.py in isolated mode (no fxtsym on the path): 0 accepted, 1 tampered."""
    import subprocess
    import sys
    from pathlib import Path
    d, p = good
    script = Path(__file__).resolve().parents[2] / "verify" / "check_settling_certificate.py"
    (tmp_path / "s.json").write_text(json.dumps(d))
    (tmp_path / "p.json").write_text(json.dumps(p))
    (tmp_path / "bad.json").write_text(json.dumps(_tamper(d, CASES["T_s,max below (24)"])))
    run = [sys.executable, "-I", str(script)]
    ok = subprocess.run(run + [str(tmp_path / "s.json"), str(tmp_path / "p.json")], capture_output=True, text=True)
    assert ok.returncode == 0 and "accepted" in ok.stdout, ok.stderr
    bad = subprocess.run(run + [str(tmp_path / "bad.json"), str(tmp_path / "p.json")], capture_output=True, text=True)
    assert bad.returncode == 1 and "T_s,max" in bad.stderr


def test_rotor_region_is_derived_from_the_limits():
    """The region where T_max can hold on the rotor vehicle: nonempty, and it shrinks when the thrust range does."""
    import dataclasses
    import tomllib
    from fxtsym.verification.fixed_time_region import fixed_time_region
    d = tomllib.loads(S.shipped("paper_vehicle_practical").read_text())
    d["controller"] = {"variant": "fixed_time"}
    d["trajectory"]["p_d"] = ["0", "0", "1"]
    scn = S.from_dict(d)
    reg = fixed_time_region(scn)
    assert 1e-3 <= reg["r"] <= 0.1 and reg["S"] > 0 and "invariant" in reg["statement"]
    weak = dataclasses.replace(scn, practical=dataclasses.replace(scn.practical, max_tilt_deg=5.0))
    assert fixed_time_region(weak)["r"] < reg["r"]
    none = dataclasses.replace(scn, practical=dataclasses.replace(scn.practical, max_tilt_deg=0.5))
    assert fixed_time_region(none)["r"] == 0.0 and "empty" in fixed_time_region(none)["statement"]
