"""Fault injection for the independent checker: every false certificate must be rejected.

Each case is a well-formed certificate (the JSON shape ``fxtsym verify`` writes) whose claim is false:
positivity for a lambda where phi_lambda is negative somewhere (lambda > lambda_hi = 8.13442...), a box
missing from the cover, a stated lower bound that is not a lower bound, a counterexample that is not one.
Truth is decided here by mpmath (tests/reference.py, 50 digits), not by the checker.
"""
import copy
import math

import mpmath as mp
import pytest

from reference import phi_ref  # noqa: E402

from fxtsym.verification import certificate as C
from fxtsym.verification.checker import check_certificate

LAM_HI = 8.13442268463123


@pytest.fixture(scope="module")
def good():
    """Valid positive certificates near the upper end (lambda = 8.134) and inside (lambda = 3), and a counterexample."""
    c8 = C.certify_phi(8.134, with_min=False).to_dict()
    c3 = C.certify_phi(3.0, with_min=False).to_dict()
    c9 = C.certify_phi(9.0, with_min=False).to_dict()
    assert check_certificate(c8) and check_certificate(c3) and check_certificate(c9)
    return {"8.134": c8, "3": c3, "9": c9}


def _uniform(lam, n, eps, R=2.0):
    """A hand-made positive certificate: n boxes of equal width covering [eps, R], bounds omitted."""
    w = (R - eps) / n
    edges = [eps + i * w for i in range(n)] + [R]
    boxes = [[a, b] for a, b in zip(edges[:-1], edges[1:])]
    return {"lambda": lam, "positive": True, "prec": 64,
            "regions": {"near0": {"eps": eps}, "tail": {"R": R},
                        "middle": {"eps": eps, "R": R, "box_list": boxes}}}


def _neg_min(lam):
    """Where phi_lambda < 0 (near x* = 0.364) by mpmath: the value there."""
    return phi_ref(0.36403211304746788, lam)


@pytest.mark.parametrize("lam", [8.1345, 8.14, 8.2, 8.5, 9.0, 12.0, 100.0])
def test_positivity_claimed_where_phi_is_negative(good, lam):
    assert _neg_min(lam) < 0                                     # the claim is false
    t = copy.deepcopy(good["8.134"])
    t["lambda"] = lam
    assert not check_certificate(t)
    # the same claim with a fine cover of its own (1024 boxes): still false, still rejected
    assert not check_certificate(_uniform(lam, 1024, 0.125))


def test_the_uniform_cover_is_a_valid_certificate_where_phi_is_positive():
    # so the rejections above come from the negative region, not from the form of the cover
    assert check_certificate(_uniform(8.0, 1024, 0.125))
    assert check_certificate(_uniform(3.0, 64, 0.25))


def test_just_below_the_upper_end_is_accepted():
    assert LAM_HI - 8.134 > 0 and check_certificate(_uniform(8.134, 4096, 0.125))


@pytest.mark.parametrize("which", ["8.134", "3"])
def test_every_missing_box_is_found(good, which):
    d = good[which]
    n = len(d["regions"]["middle"]["box_list"])
    for i in range(n):
        t = copy.deepcopy(d)
        del t["regions"]["middle"]["box_list"][i]
        assert not check_certificate(t), i
    t = copy.deepcopy(d)
    t["regions"]["middle"]["box_list"] = []
    assert not check_certificate(t)


def test_a_cover_with_a_hole_or_an_overlap_is_rejected(good):
    d = good["8.134"]
    boxes = d["regions"]["middle"]["box_list"]
    for i in range(len(boxes) - 1):
        for f in (1 - 1e-12, 1 + 1e-12):
            t = copy.deepcopy(d)
            t["regions"]["middle"]["box_list"][i][1] = boxes[i][1] * f
            assert not check_certificate(t), (i, f)
    t = copy.deepcopy(d)                                          # two boxes swapped
    b = t["regions"]["middle"]["box_list"]
    b[2], b[3] = b[3], b[2]
    assert not check_certificate(t)
    t = copy.deepcopy(d)                                          # a box repeated
    t["regions"]["middle"]["box_list"].insert(1, list(boxes[0]))
    assert not check_certificate(t)


def _true_min_on(lo, hi, lam, n=60):
    with mp.workdps(30):
        return min(phi_ref(lo + (hi - lo) * k / n, lam) for k in range(n + 1))


@pytest.mark.parametrize("which,lam", [("8.134", 8.134), ("3", 3.0)])
def test_a_stated_bound_that_is_not_a_bound_is_rejected(good, which, lam):
    d = good[which]
    boxes = d["regions"]["middle"]["box_list"]
    for i, (lo, hi, lb) in enumerate(boxes):
        m = _true_min_on(lo, hi, lam)
        assert 0 < lb <= m
        t = copy.deepcopy(d)
        t["regions"]["middle"]["box_list"][i][2] = float(m) * 1.001    # above the true minimum on the box
        assert not check_certificate(t), i
        t["regions"]["middle"]["box_list"][i][2] = 1e300
        assert not check_certificate(t), i
    # smaller bounds are still bounds
    t = copy.deepcopy(d)
    for b in t["regions"]["middle"]["box_list"]:
        b[2] = b[2] / 2
    t["regions"]["middle"]["min_lower_bound"] = min(b[2] for b in t["regions"]["middle"]["box_list"])
    assert check_certificate(t)


def test_stated_summary_bounds_must_be_bounds(good):
    d = good["8.134"]
    n0 = d["regions"]["near0"]
    with mp.workdps(30):
        m0 = min(phi_ref(n0["eps"] * k / 100, 8.134) for k in range(101))
    assert n0["phi_lower_bound"] <= m0
    t = copy.deepcopy(d)
    t["regions"]["near0"]["phi_lower_bound"] = float(m0) * 1.01
    assert not check_certificate(t)
    t = copy.deepcopy(d)
    t["regions"]["near0"]["psi_lower_bound"] = 2.0                # psi <= 1 on [0, eps] (psi(0) = 1)
    assert not check_certificate(t)
    t = copy.deepcopy(d)
    mid = t["regions"]["middle"]
    mid["min_lower_bound"] = min(b[2] for b in mid["box_list"]) * 1.5
    assert not check_certificate(t)


def test_false_counterexamples_are_rejected(good):
    c9 = good["9"]
    x = c9["counterexample"]
    assert phi_ref(x, 9.0) < 0
    t = copy.deepcopy(c9)
    t["lambda"] = 3.0                                             # phi_3 > 0 everywhere
    assert phi_ref(x, 3.0) > 0 and not check_certificate(t)
    for bad in (0.0, 2.0, 1e-9, -0.0, float("nan"), float("inf"), None, True):
        t = copy.deepcopy(c9)
        t["counterexample"] = bad
        assert not check_certificate(t), bad
    # the counterexample certificate turned into a positivity claim, and a positive one with its flag flipped
    t = copy.deepcopy(c9)
    t["positive"] = True
    assert not check_certificate(t)
    t = copy.deepcopy(good["3"])
    t["positive"] = False
    assert not check_certificate(t)


def test_malformed_numbers_are_rejected(good):
    d = good["8.134"]
    cases = []
    for key, val in (("lambda", -3.0), ("lambda", 0.0), ("lambda", float("nan")), ("lambda", True), ("lambda", "8.134")):
        t = copy.deepcopy(d)
        t[key] = val
        cases.append(t)
    for path, val in ((("near0", "eps"), 0.0), (("near0", "eps"), -0.125), (("near0", "eps"), 0.7),
                      (("tail", "R"), float("inf")), (("tail", "R"), 1.9)):
        t = copy.deepcopy(d)
        t["regions"][path[0]][path[1]] = val
        cases.append(t)
    t = copy.deepcopy(d)
    t["regions"]["middle"]["box_list"][0] = [float("nan"), d["regions"]["middle"]["box_list"][0][1], 0.1]
    cases.append(t)
    t = copy.deepcopy(d)
    b = t["regions"]["middle"]["box_list"]
    b[0] = [b[0][1], b[0][0], b[0][2]]                            # lo > hi
    cases.append(t)
    t = copy.deepcopy(d)
    t["regions"]["middle"]["box_list"][0][2] = float("nan")
    cases.append(t)
    for i, t in enumerate(cases):
        assert not check_certificate(t), i


def test_endpoint_certificate_cannot_be_moved():
    e = C.certify_lower_endpoint().to_dict()
    assert check_certificate(e)
    for c in (-0.5000001, -0.6, 0.0):
        t = copy.deepcopy(e)
        t["c"] = c
        assert not check_certificate(t), c
    t = copy.deepcopy(e)
    t["lambda"] = "1/tanh(1)-1/2 "
    assert not check_certificate(t)
    # just below the lower end phi < 0 at large x: the same boxes claimed there are refused (the tail lemma fails)
    t = copy.deepcopy(e)
    t["lambda"] = 1 / math.tanh(1) - 0.5 - 1e-6
    assert phi_ref(200.0, t["lambda"]) < 0 and not check_certificate(t)


def test_subdivision_depth_is_counted_per_bisection_level():
    """The checker may bisect a box up to ``depth`` times.  A one-box cover of [1/8, 2] at lambda = 8.134 needs 11
    levels (the dip of psi near x* = 0.364 is in the left half), four boxes at 8.13442 need 13: the default
    depth 12 accepts the first and refuses the second (a proof it cannot complete is not accepted)."""
    one = _uniform(8.134, 1, 0.125)
    assert check_certificate(one, depth=11) and not check_certificate(one, depth=10)
    assert check_certificate(one)
    four = _uniform(8.13442, 4, 0.125)
    assert check_certificate(four, depth=13) and not check_certificate(four, depth=12) and not check_certificate(four)


def test_the_near0_bound_is_the_documented_one():
    """psi >= LB = min((1 - eps/3) F, F) + (1 - eps)/2 on [0, eps], F = 1/2 - |c| (eps^2 + 2 eps^2 |ln eps|):
    a stated bound just below LB is accepted, just above is refused (the checker proves no more than LB)."""
    for lam in (3.0, 8.134, 0.82):
        d = C.certify_phi(lam, with_min=False).to_dict()
        eps = d["regions"]["near0"]["eps"]
        with mp.workdps(40):
            c = abs(mp.mpf(lam) - 1 / mp.tanh(1))
            F = mp.mpf(1) / 2 - c * (eps**2 + 2 * eps**2 * abs(mp.log(eps)))
            LB = min((1 - mp.mpf(eps) / 3) * F, F) + (1 - mp.mpf(eps)) / 2
            PHI = mp.exp(-c * eps**2 * abs(mp.log(eps))) * LB / mp.tanh(1)
        for key, v in (("psi_lower_bound", LB), ("phi_lower_bound", PHI)):
            t = copy.deepcopy(d)
            t["regions"]["near0"][key] = float(v * (1 - 1e-9))
            assert check_certificate(t), (lam, key)
            t["regions"]["near0"][key] = float(v * (1 + 1e-9))
            assert not check_certificate(t), (lam, key)


def test_region_parameters_must_agree(good):
    t = copy.deepcopy(good["8.134"])
    t["regions"]["middle"]["eps"] = t["regions"]["near0"]["eps"] / 2
    assert not check_certificate(t)
    t = copy.deepcopy(good["8.134"])
    t["regions"]["middle"]["R"] = 3.0
    assert not check_certificate(t)
    # a counterexample must be a number: True is not 1.0 (psi_0.1(1) < 0, so the claim would otherwise pass)
    assert phi_ref(1.0, 0.1) < 0
    assert check_certificate({"lambda": 0.1, "positive": False, "counterexample": 1.0})
    assert not check_certificate({"lambda": 0.1, "positive": False, "counterexample": True})


def test_a_near0_region_beyond_its_lemma_is_rejected():
    """The near-0 lemma (N1)-(N5) holds for 0 < eps <= e^(-1/2) = 0.6065 only: a certificate whose near-0 region
    reaches eps = 0.7, or whose eps is 0 or negative, is rejected, even for lambda = 3 where phi is positive."""
    assert check_certificate(_uniform(3.0, 64, 0.25))
    for eps in (0.7, 1.0, 0.0, -0.25):
        assert not check_certificate(_uniform(3.0, 64, eps)), eps
