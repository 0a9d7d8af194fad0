"""Wrong verdicts: a proved claim is the output of the interval computation, never a formatted float.

Across the whole lambda range, extremes included, every certificate's claim is re-verified by
check_certificate, and every number the claim states is checked against 50-digit mpmath
references written from the paper's (11) (tests/reference.py) and from (P) of the certificate
module: a stated upper bound of phi is >= phi and < 0.  fxtsym 0.1.0 printed, for lambda = 1e300,
"phi(0.5) <= 4.82e-3485689... < 0 (proved)": a positive number claimed to be negative.
"""
import json
import re
import subprocess
import sys

import mpmath as mp
import pytest

from reference import phi_ref

from fxtsym.verification import certificate as C
from fxtsym.verification.checker import check_certificate, claim_text

LAMBDAS = [5e-324, 1e-300, 1e-3, 0.5, 0.8130352854993312, 0.8130352854993314, 1.0, 3.0, 8.134, 8.1345, 9.0, 1e3,
           1e10, 1e100, 1e300, 1.7976931348623157e308]


def psi_ref(x, lam):
    """(P): psi = tc (1/2 + c G) + s2/2, sign(phi) = sign(psi) (phi = (p/tanh 1) psi, p > 0)."""
    with mp.workdps(60):
        a = mp.mpf(abs(x))
        c = mp.mpf(lam) - 1 / mp.tanh(1)
        r = mp.sqrt(a)
        y = a * a
        G = mp.tanh(y) + 2 * y * mp.log(a) * mp.sech(y) ** 2
        return mp.tanh(r) / r * (mp.mpf(1) / 2 + c * G) + mp.sech(r) ** 2 / 2


@pytest.fixture(scope="module")
def certs():
    return {lam: C.certify_phi(lam, with_min=False) for lam in LAMBDAS}


@pytest.mark.parametrize("lam", LAMBDAS)
def test_every_stated_claim_is_proved_and_true(certs, lam):
    c = certs[lam]
    d = c.to_dict()
    assert c.status in ("proved", "counterexample")
    assert check_certificate(d), f"lambda={lam}: the checker does not confirm the claim"
    text = claim_text(d)
    assert text == c.claim()
    if c.positive:
        assert text == "phi_lambda > 0 on R (proved)"
        return
    x = c.counterexample
    assert phi_ref(x, lam) < 0 and psi_ref(x, lam) < 0
    # every number after "<=" in the claim is a true upper bound, and negative
    for num in re.findall(r"<= (\S+?) < 0", text):
        b = float(num)
        assert b < 0, text
        ref = phi_ref(x, lam) if text.startswith(f"phi({x!r}) <= ") and num == d["phi_counterexample_upper_str"] \
            else psi_ref(x, lam)
        assert ref <= b, (text, ref)
    if d["phi_counterexample_upper"] is not None:
        assert phi_ref(x, lam) <= d["phi_counterexample_upper"] < 0
    else:
        assert d["phi_counterexample_upper_str"] is None and "psi(" in text
    assert psi_ref(x, lam) <= d["psi_counterexample_upper"] < 0


def test_the_huge_lambda_claim_states_no_positive_bound(certs):
    c = certs[1e300]
    assert c.phi_counterexample_upper is None and c.phi_counterexample_upper_str is None
    assert "4.8" not in c.claim() and c.claim().startswith("phi(0.5) < 0 (proved: ")


@pytest.mark.parametrize("field,value", [("phi_counterexample_upper_str", "4.821336467e-348568921210326179298657157"),
                                         ("psi_counterexample_upper", 1.0),
                                         ("psi_counterexample_upper", -1e300)])
def test_the_checker_refuses_a_false_stated_bound(certs, field, value):
    d = certs[1e300].to_dict()
    d[field] = value
    assert not check_certificate(d)


def test_the_checker_refuses_a_phi_bound_below_phi(certs):
    d = certs[9.0].to_dict()
    assert check_certificate(d)
    d["phi_counterexample_upper"] = d["phi_counterexample_upper"] * 1.0000001       # a little below phi(x)
    d["phi_counterexample_upper_str"] = repr(d["phi_counterexample_upper"])
    assert not check_certificate(d)


def test_cli_verify_lambda_1e300_prints_only_proved_claims(tmp_path):
    out = tmp_path / "v"
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "verify", "--lambda", "1e300", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    md = (out / "report.md").read_text()
    text = r.stderr + md + json.dumps(json.loads((out / "report.json").read_text())["phi"]["claim"])
    for num in re.findall(r"<= ([-+0-9.eE]+) < 0 \(proved", text):
        assert float(num) < 0, num
    assert "4.821336467e-3" not in text
    assert check_certificate(json.loads((out / "phi_certificate.json").read_text()))


def test_claim_text_of_each_kind_of_certificate():
    """The statement for each kind of certificate, as the format specifies it (values taken from the dict only)."""
    assert claim_text({"positive": True}) == "phi_lambda > 0 on R (proved)"
    assert claim_text({"positive": False, "counterexample": None}) == "phi_lambda > 0 on R is not decided (inconclusive)"
    assert claim_text({"positive": False, "counterexample": 0.5, "phi_counterexample_upper_str": "-1.5e-3"}) == \
        "phi(0.5) <= -1.5e-3 < 0 (proved)"
    assert claim_text({"positive": False, "counterexample": 0.5, "psi_counterexample_upper": -7e298}) == \
        ("phi(0.5) < 0 (proved: phi = (p/tanh 1) psi with p > 0, and psi(0.5) <= -7e+298 < 0; |phi(0.5)| is below "
         "the binary64 range)")
    assert claim_text({"positive": False, "counterexample": 0.25}) == \
        "phi(0.25) < 0 (proved: phi = (p/tanh 1) psi with p > 0 and psi(0.25) < 0)"
