"""The paper audit (fxtsym.verification.audit*) and the rigorous disturbance bounds (fxtsym.verification.bounds, gains.disturbance_bounds)."""
import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from fxtsym import scenarios as scenario
from fxtsym.verification import bounds, gains
from fxtsym.verification.audit import numeric as audit_numeric, section2a as audit_scalar
from fxtsym.verification.audit import AuditContext, CLAIM_IDS, EQUATION_IDS, STATUSES, run_audit, zero
from fxtsym.scenarios import T


@pytest.fixture(scope="module")
def entries():
    return run_audit(AuditContext())


@pytest.fixture(scope="module")
def by_id(entries):
    return {e["id"]: e for e in entries}


def test_every_equation_and_claim_has_one_entry(entries, by_id):
    ids = [e["id"] for e in entries]
    assert len(ids) == len(set(ids))
    for i in EQUATION_IDS + CLAIM_IDS:
        assert i in by_id, i
    assert [i for i in ids if i in EQUATION_IDS] == list(EQUATION_IDS)          # printed order
    for e in entries:
        assert set(e) == {"id", "status", "detail"}
        assert e["status"] in STATUSES
        assert len(e["detail"]) > 40, e["id"]
        assert "the check raised" not in e["detail"], (e["id"], e["detail"])


#: the status of every entry: the audit's findings (README "What was reconstructed, chosen or changed",
#: verify/README.md).  A change of any of them is a change of a finding and must be deliberate.
_FAILS = {"9", "10", "25", "g_inf", "lemma2.2_fixed_time", "thm2.1b"}
_CORRECTED = {"5", "44", "s_m", "lemma2.2_T2", "sec4_units"}
_UNVERIFIABLE = {"ibar_approx"}
EXPECTED = {i: ("fails" if i in _FAILS else "corrected" if i in _CORRECTED else
                "unverifiable" if i in _UNVERIFIABLE else "holds") for i in EQUATION_IDS + CLAIM_IDS}


@pytest.mark.parametrize("eid", list(EXPECTED))
def test_key_findings(by_id, eid):
    assert by_id[eid]["status"] == EXPECTED[eid], by_id[eid]["detail"]


def test_details_carry_the_computed_values(by_id):
    assert "0.58308049651" in by_id["s_m"]["detail"]
    assert "log(2)" in by_id["10"]["detail"] or "ln 2" in by_id["10"]["detail"]
    assert "8.1344226846" in by_id["lemma2.3b"]["detail"]
    assert "tau(1) = -1" in by_id["5"]["detail"]
    assert "a_di + (beta - beta') tau" in by_id["44"]["detail"]
    assert "1/tanh(1)" in by_id["lemma2.3a"]["detail"]
    # the caveat on (17): no upper bound, but phi > 0 needs lambda_x1 < lambda_hi
    assert "lambda_hi" in by_id["17"]["detail"]


def test_a_raising_check_is_unverifiable_not_holds(monkeypatch):
    def boom(ctx):
        raise ZeroDivisionError("boom")
    monkeypatch.setattr(audit_scalar, "CHECKS", [(("1", "2"), boom)])
    out = {e["id"]: e for e in run_audit(AuditContext(), only={"1", "2"})}
    assert out["1"]["status"] == out["2"]["status"] == "unverifiable"
    assert "ZeroDivisionError" in out["1"]["detail"]


def test_a_missing_id_is_unverifiable(monkeypatch):
    monkeypatch.setattr(audit_scalar, "CHECKS", [(("1", "2"), lambda ctx: {"1": ("holds", "x" * 50)})])
    out = {e["id"]: e for e in run_audit(AuditContext(), only={"1"})}
    assert out["2"]["status"] == "unverifiable"


def test_the_44_check_notices_a_wrong_implementation(monkeypatch):
    from fxtsym.verification.audit import section3 as audit_quad
    from fxtsym.quadrotor import position
    monkeypatch.setattr(position, "position_law", position.position_law_paper44)
    status, detail = audit_quad.check_44(AuditContext())["44"]
    assert status == "unverifiable" and "max rel. diff" in detail


def test_zero_is_never_fooled():
    x = sp.Symbol("x", positive=True)
    assert zero(sp.tanh(x) * sp.cosh(x) ** 2 - sp.sinh(2 * x) / 2)
    assert zero(1 / sp.cosh(x) ** 2 + sp.tanh(x) ** 2 - 1)
    assert not zero(sp.tanh(x) - x)
    assert not zero(1 / sp.cosh(x) ** 2 - 1 + sp.tanh(x) ** 2 + sp.Rational(1, 10**30))


def test_two_precisions_rejects_unconverged_values():
    def fake():
        return mp.mpf(1) + mp.mpf(10) ** (-mp.mp.dps + 15)     # depends on the precision
    with pytest.raises(audit_numeric.ConvergenceError):
        audit_numeric.two_precisions(fake)
    v, rel, _ = audit_numeric.two_precisions(lambda: mp.quad(mp.exp, [0, 1], error=True))
    assert v == pytest.approx(math.e - 1, rel=1e-15) and rel < 1e-25


def test_worst_case_quadrature_matches_closed_form():
    # the helper (breakpoints, x = t^-m map of the tail) against a plain mpmath quadrature, and against SciPy
    l, k, d = 3.0, 1.5, 0.3
    v, _, _ = audit_numeric.two_precisions(lambda: audit_numeric.worst_lemma21(l, k, d, mp.inf))
    with mp.workdps(30):
        f = lambda x: 1 / (k * mp.power(x, l * mp.tanh(x * x)) - d)
        ref = mp.quad(f, [0, 0.5, 1, 2, 10]) + mp.quad(f, [10, mp.inf])
    assert v == pytest.approx(float(ref), rel=1e-12)
    t = audit_numeric.ode_settling_time(l, k, d, 2.0)
    v2, _, _ = audit_numeric.two_precisions(lambda: audit_numeric.worst_lemma21(l, k, d, 2.0))
    assert t == pytest.approx(v2, rel=1e-7)


# ------------------------------------------------------------------------------------------ bounds

@pytest.mark.parametrize("expr,true_sup", [
    (sp.sin(T) / 10, 0.1),
    (sp.exp(-T) * T ** sp.Rational(3, 2), float(1.5**1.5 * math.exp(-1.5))),
    (sp.Abs(sp.sin(T) - sp.Rational(1, 2)), 1.5),
    (sp.Rational(-600, 169) + 0 * T, 600 / 169),
    (sp.sqrt(T) * sp.cos(T), None),
])
def test_sup_abs_encloses_the_supremum(expr, true_sup):
    enc = bounds.sup_abs(expr, T, 10.0)
    assert enc.converged and enc.lower <= enc.upper
    assert enc.upper - enc.lower <= 1e-8 * max(1.0, enc.upper)
    ts = np.linspace(0, 10, 200001)
    f = sp.lambdify(T, expr, "numpy")
    dense = float(np.max(np.abs(np.broadcast_to(f(ts), ts.shape))))
    assert dense <= enc.upper
    if true_sup is not None:
        assert enc.lower <= true_sup <= enc.upper


def test_enclosure_reports_its_fields():
    enc = bounds.sup_abs(sp.sin(T) / 10, T, 10.0)
    d = enc.as_dict()
    assert d == {"lower": enc.lower, "upper": enc.upper, "argmax": enc.argmax, "boxes": enc.boxes,
                 "evaluations": enc.evaluations, "converged": enc.converged}
    assert abs(d["argmax"] - 3 * math.pi / 2) < 1e-3 or abs(d["argmax"] - math.pi / 2) < 1e-3
    assert d["evaluations"] >= 64 and d["converged"] is True


def test_sup_abs_refuses_unknown_operations():
    with pytest.raises(bounds.UnsupportedExpression):
        bounds.sup_abs(sp.gamma(T + 1), T, 1.0)


def test_disturbance_bounds_are_rigorous_upper_bounds():
    scn = scenario.load()
    b = gains.disturbance_bounds(scn)
    assert b["rigorous"] and b["horizon"] == scn.simulation.duration and "rigorous" in b["method"]
    sig = scn.signals()(np.linspace(0, scn.simulation.duration, 100001))
    for k in ("d1", "d1_dot", "d2", "d3"):
        assert len(b[k]) == 3 and all(isinstance(v, float) for v in b[k])
        for i in range(3):
            assert b[k + "_lower"][i] <= b[k][i] <= b[k + "_lower"][i] * (1 + 1e-8) + 1e-14
            assert float(np.max(np.abs(sig[k][i]))) <= b[k][i]
    # (27) is the triangle inequality: the joint sup is below the sum of the sups
    for i in range(3):
        assert b["d_s"][i] <= b["d1_dot"][i] + b["d2"][i]
    # the estimate of the old method is below the proved upper bound
    est = gains.disturbance_bounds(scn, rigorous=False)
    assert not est["rigorous"]
    for k in ("d1_dot", "d2", "d3"):
        for i in range(3):
            assert est[k][i] <= b[k][i]


def test_sup_abs_reports_an_unconverged_search_as_such():
    enc = bounds.sup_abs(sp.sin(7 * T) * sp.exp(-T / 5) + sp.cos(3 * T) / 2, T, 10.0, max_evals=70, rtol=1e-14)
    assert not enc.converged and enc.evaluations >= 70
    ts = np.linspace(0, 10, 200001)
    dense = float(np.max(np.abs(np.sin(7 * ts) * np.exp(-ts / 5) + np.cos(3 * ts) / 2)))
    assert enc.lower <= dense <= enc.upper          # still a valid (wider) enclosure
    with pytest.raises(ValueError, match="horizon"):
        bounds.sup_abs(sp.sin(T), T, 0.0)
