"""Tests of fxtsym.verification.certificate: arb certificates that phi_lambda > 0 (Lemma 2.3 b)) and their limits."""
import copy
import json
import math
import os
import sys
import types

import mpmath as mp
import pytest

from reference import phi_ref  # noqa: E402

from fxtsym.verification import certificate as C  # noqa: E402
from fxtsym.verification import phi_minimum as M  # noqa: E402
from fxtsym.verification import positivity_brackets as PB  # noqa: E402
from fxtsym.verification import psi as psi_terms  # noqa: E402
from fxtsym.core.errors import InputError  # noqa: E402


@pytest.fixture(scope="module")
def cert3():
    return C.certify_phi(3.0)


def test_certificate_lambda3_positive_and_rechecked(cert3):
    assert cert3.positive and cert3.status == "proved"
    d = cert3.to_dict()
    assert d["lambda"] == 3.0 and d["counterexample"] is None
    assert set(d["regions"]) == {"near0", "middle", "tail"}
    mid = d["regions"]["middle"]
    assert mid["boxes"] == len(mid["box_list"]) > 0 and mid["min_lower_bound"] > 0
    assert d["regions"]["near0"]["proved"] and d["regions"]["tail"]["proved"]
    assert cert3.seconds < 10
    # JSON round trip, then the independent checker
    d2 = json.loads(json.dumps(d))
    assert C.check_certificate(d2)
    assert C.check_certificate(cert3)


def test_certificate_lower_bounds_are_below_phi(cert3):
    d = cert3.to_dict()
    for lo, hi, lb in d["regions"]["middle"]["box_list"]:
        for t in (0.0, 0.25, 0.5, 0.75, 1.0):
            x = lo + t * (hi - lo)
            assert phi_ref(x, 3.0) >= lb
    n0 = d["regions"]["near0"]
    for x in (0.0, n0["eps"] / 7, n0["eps"] / 2, n0["eps"]):
        assert phi_ref(x, 3.0) >= n0["phi_lower_bound"] > 0


def _tampered(d):
    return copy.deepcopy(d)


def test_tampered_certificates_rejected(cert3):
    d = cert3.to_dict()
    boxes = d["regions"]["middle"]["box_list"]
    assert len(boxes) >= 3
    # a box removed -> gap
    t = _tampered(d)
    del t["regions"]["middle"]["box_list"][1]
    assert not C.check_certificate(t)
    # a box endpoint moved -> gap / overlap
    t = _tampered(d)
    t["regions"]["middle"]["box_list"][1][1] = boxes[1][1] * (1 + 1e-9)
    assert not C.check_certificate(t)
    t = _tampered(d)
    t["regions"]["middle"]["box_list"][0][0] = boxes[0][0] * 2
    assert not C.check_certificate(t)
    # the last box does not reach R
    t = _tampered(d)
    t["regions"]["middle"]["box_list"].pop()
    assert not C.check_certificate(t)
    # stored lower bounds are not trusted: lambda changed to one outside the range
    t = _tampered(d)
    t["lambda"] = 9.0
    assert not C.check_certificate(t)
    # eps or R moved
    t = _tampered(d)
    t["regions"]["near0"]["eps"] = 0.5
    assert not C.check_certificate(t)
    t = _tampered(d)
    t["regions"]["tail"]["R"] = 1.5
    t["regions"]["middle"]["R"] = 1.5
    assert not C.check_certificate(t)
    # garbage never raises
    assert not C.check_certificate({"lambda": "abc"})
    assert not C.check_certificate({})


@pytest.mark.parametrize("lam", [9.0, 20.0, 0.5, 0.1, 0.8130352854993312])
def test_counterexample_outside_range(lam):
    c = C.certify_phi(lam)
    assert not c.positive and c.status == "counterexample"
    x = c.counterexample
    assert x is not None and x > 0
    assert c.phi_counterexample_upper is not None and c.phi_counterexample_upper < 0
    assert phi_ref(x, lam) < 0
    assert phi_ref(x, lam) <= c.phi_counterexample_upper
    assert C.check_certificate(c.to_dict())          # the counterexample claim re-verified
    assert c.min < 0 and phi_ref(c.argmin, lam) < 0  # reported global minimum is negative too


def test_huge_lambda_does_not_crash():
    c = C.certify_phi(1e100)
    assert c.status == "counterexample" and not c.positive
    assert C.check_certificate(c.to_dict())


@pytest.mark.parametrize("bad", [0, -1, -1e-300, float("nan"), float("inf"), "abc", None])
def test_bad_lambda_raises(bad):
    with pytest.raises(InputError) as e:
        C.certify_phi(bad)
    assert "must be a positive finite number" in str(e.value)
    with pytest.raises(InputError):
        M.phi_min(bad)


def test_bad_R_raises():
    with pytest.raises(InputError):
        C.certify_phi(3.0, R=1.0)
    c = C.certify_phi(3.0, R=6.0, with_min=False)
    assert c.positive and c.regions["middle"]["box_list"][-1][1] == 6.0
    assert C.check_certificate(c.to_dict())


def test_dpsi_closed_form_matches_mpmath():
    with mp.workdps(40):
        for c in (mp.mpf(-0.5), mp.mpf("1.7"), mp.mpf(7)):
            for a in (mp.mpf("0.05"), mp.mpf("0.364"), mp.mpf("0.9"), mp.mpf("1.7")):
                num = mp.diff(lambda t: psi_terms.parts(t, c, psi_terms.MPMATH)[-1], a)
                tc, s2, G, T, sy, L, y, psi = psi_terms.parts(a, c, psi_terms.MPMATH)
                dG = 4 * a * sy * (1 + L - 2 * y * L * T)
                closed = (s2 - tc) / (2 * a) * (mp.mpf(1) / 2 + c * G) + c * tc * dG - s2 * tc / 2
                assert abs(num - closed) < mp.mpf(10) ** -15
                # and phi' = (p/T1)(psi' + c G psi/a); the mpmath phi is the reference phi
                lam = c + 1 / mp.tanh(1)
                assert abs(M.phi_mp(a, c) - phi_ref(a, lam)) < mp.mpf(10) ** -30
                assert abs(mp.diff(lambda t: M.phi_mp(t, c), a) - M.dphi_mp(a, c)) < mp.mpf(10) ** -15


def test_phi_min_lambda3_against_dense_scan():
    m, x = M.phi_min(3.0)
    assert 0.44 < x < 0.45 and 0.6 < m < 0.61
    with mp.workdps(30):
        assert abs(phi_ref(x, 3.0) - m) < 1e-15
        scan = min(phi_ref(mp.mpf(i) / 10000, 3.0) for i in range(0, 30001, 7))   # [0, 3]
        fine = min(phi_ref(mp.mpf(x) + mp.mpf(k) / 10**6, 3.0) for k in range(-500, 501, 10))
        assert scan >= m - 1e-15 and fine >= m - 1e-15
        assert scan - m < 1e-6
        # phi grows beyond the scan (c > 1/2): values at large x are far above the minimum
        assert all(phi_ref(xx, 3.0) > 1 for xx in (3, 10, 100))


def test_phi_min_infimum_at_infinity():
    # -1/2 < c < 1/2: phi > 0 but phi -> 0 as x -> oo
    m, x = M.phi_min(1.0)
    assert m == 0.0 and x == math.inf
    assert 0 < phi_ref(1000, 1.0) < 1e-2


def test_positivity_range_brackets():
    lo_b, hi_b = PB.positivity_range(6)
    with mp.workdps(40):
        lam_lo = 1 / mp.tanh(1) - mp.mpf(1) / 2
    for b in (lo_b, hi_b):
        lo, hi = b
        assert lo < hi and (hi - lo) <= 1e-6 * abs(float(mp.mpf(b.lam_star)))
        assert b.rel_width <= 1e-6
    assert lo_b.lo < float(lam_lo) < lo_b.hi
    assert 8.1344 < hi_b.lo < 8.1344227 < hi_b.hi < 8.1345
    # inside ends proved, outside ends refuted (phi < 0 per the mpmath reference too)
    for lam_in in (lo_b.hi, hi_b.lo):
        c = C.certify_phi(lam_in, with_min=False)
        assert c.positive and C.check_certificate(c.to_dict())
    assert phi_ref(lo_b.counterexample_x, lo_b.lo) < 0
    assert phi_ref(hi_b.counterexample_x, hi_b.hi) < 0
    assert lo_b.phi_upper < 0 and hi_b.phi_upper < 0


def test_lower_endpoint_exact_certificate():
    c = C.certify_lower_endpoint()
    assert c.positive
    d = c.to_dict()
    assert d["lambda"] == C.LAMBDA_LO_STR and C.check_certificate(d)


def test_convexity_sweep():
    """Positive inside [lambda_lo, lambda_hi), counterexample outside, on a sample of lambda."""
    for lam in (0.82, 1.0, 1.5, 1.9696, 2.5, 4.0, 6.0, 8.0, 8.134):
        c = C.certify_phi(lam, with_min=False)
        assert c.positive, lam
    for lam in (0.81, 8.1345, 8.5):
        assert C.certify_phi(lam, with_min=False).status == "counterexample", lam


def test_admissible_design_range():
    r = PB.admissible_design_range(6)
    assert abs(r["condition_7_lower_exclusive"] - 1.5 / math.tanh(1)) < 1e-15
    lo, hi = r["upper_exclusive_bracket"]
    assert r["proved_inside"] == [r["condition_7_lower_exclusive"], lo]
    assert 8.1344 < lo < hi < 8.1345


def test_inconclusive_path_and_precisions():
    c = C.certify_phi(8.0, max_boxes=1, with_min=False)
    assert c.status == "inconclusive" and not c.positive and c.counterexample is None
    assert not C.check_certificate(c.to_dict())
    for prec in (53, 80):
        c = C.certify_phi("3", prec=prec, with_min=False)
        assert c.positive and C.check_certificate(c.to_dict())


def test_phi_min_finds_the_narrow_dip_of_large_lambda():
    # for lambda = 1e6 the negative dip of phi sits near x ~ 4.5e-4, far below a uniform grid's step
    m, x = M.phi_min(1e6)
    assert m < 0 and 1e-4 < x < 1e-2
    assert float(phi_ref(x, 1e6)) < 0


@pytest.mark.parametrize("fail_first,frac", [(0, 1 / 4), (1, 1 / 16), (2, 1 / 64), (3, None)])
def test_bracket_falls_back_to_narrower_brackets(monkeypatch, fail_first, frac):
    """_bracket_end tries the fractions 1/4, 1/16, 1/64 of the 10^-digits width; an attempt whose two
    certificates do not come out (here: forced inconclusive) is followed by the next, narrower one."""
    orig = C.certify_phi
    calls = []

    def flaky(lam, **kw):
        calls.append(lam)
        if len(calls) <= 2 * fail_first:
            return types.SimpleNamespace(positive=False, status="inconclusive", seconds=0.0, counterexample=None,
                                         phi_counterexample_upper=None)
        return orig(lam, **kw)
    monkeypatch.setattr(PB, "certify_phi", flaky)
    lam_hi, _ = PB.lambda_hi_estimate(40)
    if frac is None:
        with pytest.raises(RuntimeError, match="could not bracket"):
            PB._bracket_end(lam_hi, 6, "lo", "hi end")
        return
    b = PB._bracket_end(lam_hi, 6, "lo", "hi end")
    assert b.lo < float(lam_hi) < b.hi and b.inside == "lo" and b.exact == "hi end"
    assert b.rel_width == pytest.approx(2 * frac * 1e-6, rel=1e-6)
    assert b.phi_upper < 0 and phi_ref(b.counterexample_x, b.hi) < 0
    assert len(calls) == 2 * fail_first + 2


def test_region_records_have_their_fields(cert3):
    d = cert3.to_dict()
    assert list(d) == ["lambda", "c", "positive", "status", "regions", "min", "argmin", "counterexample",
                       "phi_counterexample_upper", "phi_counterexample_upper_str", "phi_counterexample_mp", "seconds",
                       "prec", "notes", "psi_counterexample_upper"]
    assert d["argmin"] == cert3.argmin and d["min"] == cert3.min and d["notes"] == list(cert3.notes)
    r = d["regions"]
    assert set(r["near0"]) == {"eps", "eps_le_exp_minus_half", "eta", "F", "psi_lower_bound", "phi_lower_bound", "proved"}
    assert set(r["tail"]) == {"R", "R_ge_2", "k_R_lower", "k_R_positive", "c_plus_half_lower", "c_ge_minus_half",
                              "c_lt_minus_half", "case", "proved"}
    assert set(r["middle"]) == {"eps", "R", "boxes", "evaluations", "methods", "complete", "min_lower_bound", "box_list"}
    eps = r["near0"]["eps"]
    with mp.workdps(30):
        assert r["near0"]["eta"] >= float(eps**2 * -mp.log(eps)) and r["near0"]["eta"] == pytest.approx(
            float(eps**2 * -mp.log(eps)), rel=1e-15)
    assert r["tail"]["case"] == "c>=0" and r["tail"]["k_R_lower"] == pytest.approx(
        8 - 2 * math.sqrt(2) - math.log(2) - 1.5 * math.log(2) - math.log(math.log(2)), rel=1e-14)


def test_tail_premises_cases_and_soundness():
    from flint import arb
    assert C.tail_premises(2.0, arb(-0.25))["case"] == "-1/2<=c<0"
    t = C.tail_premises(2.0, arb(-0.6))
    assert t["case"] == "c<-1/2" and not t["proved"] and t["c_lt_minus_half"]
    t = C.tail_premises(2.0, arb(-0.5, 1e-9))                        # straddles -1/2: not decided
    assert t["case"] == "undecided" and not t["proved"]
    assert not C.tail_premises(1.5, arb(1.0))["proved"] and C.tail_premises(3.0, arb(1.0))["proved"]


def test_choose_eps_is_the_largest_dyadic_eps_with_psi_at_least_a_quarter():
    from flint import arb
    for lam in (0.82, 1.0, 3.0, 8.0, 8.134):
        c = arb(lam) - 1 / arb(1).tanh()
        eps, nb = C._choose_eps(c)
        assert nb["proved"] and nb["_lbpsi"] >= 0.25 and math.log2(eps) == round(math.log2(eps)) and eps <= 0.5
        wider = C.near0_bound(2 * eps, c)
        assert eps == 0.5 or not (wider["proved"] and wider["_lbpsi"] >= 0.25), lam
    # when no eps >= 2^-399 reaches 1/4, the first proved one is taken (c ~ 2.6e237: eps = 2^-399, psi >= 0.13)
    eps, nb = C._choose_eps(arb(2.6e237))
    assert eps == 2.0 ** -399 and nb["proved"] and 0 < nb["_lbpsi"] < 0.25
    eps, nb = C._choose_eps(arb(1e300))                               # none at all: 2^-60, not proved
    assert eps == 2.0 ** -60 and not nb["proved"]


def test_min_width_stops_the_refinement():
    c = C.certify_phi(3.0, R=64.0, min_width=4.0, with_min=False)
    assert c.status == "inconclusive" and not c.positive
    assert c.notes == ("box [0.25, 64.0] neither proved nor refuted at width 63.8",)
    c = C.certify_phi(3.0, R=6.0, min_width=1.0, with_min=False)
    assert c.status == "inconclusive" and "box [0.25, 0.96875]" in c.notes[0]


def test_phi_min_bisection_fallback(monkeypatch):
    """If the secant root search fails, phi_min falls back to bisection on the bracketing interval."""
    orig = mp.findroot

    def no_anderson(*a, **k):
        if k.get("solver") == "anderson":
            raise ValueError("anderson refused")
        return orig(*a, **k)
    want = M.phi_min(3.0)
    monkeypatch.setattr(M.mp, "findroot", no_anderson)
    got = M.phi_min(3.0)
    assert got[0] == pytest.approx(want[0], rel=1e-14) and got[1] == pytest.approx(want[1], rel=1e-12)


def test_phi_min_bisects_when_the_secant_root_leaves_the_bracket(monkeypatch):
    """If Anderson's method returns a root outside the grid bracket (a root of phi' elsewhere), phi_min bisects
    in the bracket instead; the default secant solver would not be confined to it.  Here every non-bisect call
    returns a point far outside, so only bisection gives the right minimum (against the unpatched result)."""
    orig = mp.findroot
    solvers = []

    def outside(f, x0, **k):
        solvers.append(k.get("solver"))
        if k.get("solver") != "bisect":
            return mp.mpf(1e6)
        return orig(f, x0, **k)
    want = M.phi_min(3.0)
    monkeypatch.setattr(M.mp, "findroot", outside)
    got = M.phi_min(3.0)
    assert got[0] == pytest.approx(want[0], rel=1e-14) and got[1] == pytest.approx(want[1], rel=1e-12)
    assert "anderson" in solvers and "bisect" in solvers


def test_admissible_design_range_default_is_six_digits():
    r = PB.admissible_design_range()
    lo, hi = r["upper_exclusive_bracket"]
    assert 1e-7 < (hi - lo) / hi <= 1e-6


def _golden_min(f, lo, hi, n=120):
    """Minimum of a unimodal f on [lo, hi] by golden-section search (mpmath)."""
    g = (mp.sqrt(5) - 1) / 2
    a, b = mp.mpf(lo), mp.mpf(hi)
    for _ in range(n):
        c, d = b - g * (b - a), a + g * (b - a)
        if f(c) < f(d):
            b = d
        else:
            a = c
    x = (a + b) / 2
    return f(x), x


@pytest.mark.parametrize("lam", [1e12, 1e22])
def test_phi_min_for_huge_lambda_finds_the_dip_near_zero(lam):
    """For large lambda the minimum of phi sits near 0.3 (lambda - 1/tanh 1)^(-1/2) (3e-7, 2.4e-12): phi_min
    agrees with a golden-section search of the 50-digit reference phi over log x around it."""
    m, x = M.phi_min(lam)
    c = lam - 1 / math.tanh(1)
    with mp.workdps(50):
        ref_m, ref_u = _golden_min(lambda u: phi_ref(mp.exp(u), lam), mp.log(0.01 / math.sqrt(c)),
                                   mp.log(3 / math.sqrt(c)))
    assert m == pytest.approx(float(ref_m), rel=1e-12)
    assert x == pytest.approx(float(mp.exp(ref_u)), rel=1e-6)
    assert m < 0


def test_phi_min_refuses_a_lambda_whose_dip_is_below_its_grid():
    """lambda = 1e23: the dip of phi (~ 7e-13) lies below the grid's 1e-12; phi_min used to return phi(0) =
    1/tanh(1) > 0 there.  It now refuses by name, and the certificate reports no min (with a note)."""
    from fxtsym.core.errors import InputError
    with pytest.raises(InputError, match=r"lam=1e\+23: phi_min is computed for lambda - 1/tanh\(1\) <= 1e\+22"):
        M.phi_min(1e23)
    with mp.workdps(50):
        assert phi_ref(7.35e-13, 1e23) < -0.5          # the true minimum is negative there
    cert = C.certify_phi(1e23)
    assert not cert.positive and math.isnan(cert.min) and cert.argmin is None
    assert any("min/argmin not computed" in n for n in cert.notes)


def test_near0_bound_premise_needs_a_positive_eps():
    """The premise 0 < eps <= e^(-1/2) of (N1)-(N5): eps = 0 and eps < 0 are refused, 0.5 and e^(-1/2) - 1e-9 held,
    0.61 (> e^(-1/2) = 0.6065) refused."""
    from flint import arb
    c = arb(1.2)
    for eps, ok in ((0.0, False), (-0.1, False), (0.5, True), (math.exp(-0.5) - 1e-9, True), (0.61, False)):
        d = C.near0_bound(eps, c)
        assert d["eps_le_exp_minus_half"] is ok, eps
        if not ok:
            assert d["proved"] is False, eps


def test_bracket_to_dict_is_every_field():
    """Bracket.to_dict (public, for JSON) holds every field with its value (against dataclasses.asdict)."""
    import dataclasses
    b = PB.Bracket(lo=8.1, hi=8.2, inside="lo", lam_star="8.13", counterexample_x=0.4, phi_upper=-1e-3,
                  rel_width=1e-6, certificate_seconds=0.5, exact="hi end")
    assert b.to_dict() == dataclasses.asdict(b) and list(b.to_dict()) == [f.name for f in dataclasses.fields(b)]
    assert tuple(b) == (8.1, 8.2)
