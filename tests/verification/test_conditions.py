"""Lemma 2.1-2.2 and Theorem 2.1: computed constants, violated conditions named, bounds."""
import math

import mpmath as mp
import pytest

from fxtsym.verification import conditions as C
from fxtsym.core.errors import InputError
from fxtsym.core.general import SlidingGains

G = SlidingGains(k_s=1.5, k_s1=0.1, lambda_s=3.0, lambda_x1=3.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)


def test_s_m_is_the_root_not_the_printed_value():
    sm = C.s_m()
    with mp.workdps(40):
        assert abs(2 * sm**2 * mp.log(sm) + mp.tanh(sm**2) * mp.cosh(sm**2) ** 2) < 1e-15
    # and it is the minimiser of |x|^(lambda tanh x^2) for any lambda
    with mp.workdps(30):
        d = mp.diff(lambda x: x ** (3 * mp.tanh(x**2)), mp.mpf(sm))
    assert abs(d) < 1e-14
    assert sm == pytest.approx(0.5830805, abs=1e-7)
    assert abs(sm - 0.5829) > 1e-4          # the paper's 0.5829 is off in the 4th digit


def test_mu():
    m = C.mu(3.0)
    assert 0 < m < 1
    assert m == pytest.approx(C.s_m() ** (3 * math.tanh(C.s_m() ** 2)), rel=1e-15)


def test_g_terms_tend_to_ln2_so_g_inf_diverges():
    assert C.g_term(60) == pytest.approx(math.log(2), rel=1e-12)
    assert C.g_infinity() == math.inf


def test_violated_k_s_is_detected_and_named():
    weak = SlidingGains(**{**G.__dict__, "k_s": 0.5})
    conds, bounds = C.theorem21(weak, delta1_dot=0.15, delta2=0.3)
    bad = [c for c in conds if not c.held]
    assert [c.id for c in bad] == ["(23)"]
    assert "k_s > delta_s/mu_s" in bad[0].statement
    assert bad[0].rhs == pytest.approx(0.45 / C.mu(3.0))
    assert "VIOLATED" in bad[0].line()
    assert math.isinf(bounds[0].value)


def test_violated_lambda_is_detected():
    conds, _ = C.lemma22(1.5, 10.0, 0.1)          # 1.5 < 1.5/tanh(1)
    assert not conds[0].held and "(7)" in conds[0].id
    conds, _ = C.lemma21(1.0, 10.0, 0.1)          # 1 < 1/tanh(1)
    assert not conds[0].held and "(2)" in conds[0].id


def test_bounds_values():
    conds, bounds = C.lemma21(3.0, 2.0, 0.5)
    th = 3 * math.tanh(1)
    m = C.mu(3.0)
    assert all(c.held for c in conds)
    assert bounds[0].value == pytest.approx(1 / (1.5 * (th - 1)) + 1 / (2 * m - 0.5))
    conds, bounds = C.theorem21(G, 0.15, 0.28, a=0.01)
    assert all(c.held for c in conds)
    Ts = bounds[0].value
    th_s = 3 * math.tanh(1)
    assert Ts == pytest.approx(1 / ((1.5 - 0.43) * (th_s - 1)) + 1 / (1.5 * m - 0.43))
    te = {b.id: b.value for b in bounds}
    assert math.isinf(te["(25)"])
    assert math.isfinite(te["(25) practical"]) and te["(25) practical"] > Ts


@pytest.mark.parametrize("bad", [0, -2, float("nan"), "x"])
def test_bad_numbers_refused(bad):
    with pytest.raises(InputError):
        C.lemma21(bad, 1.0, 0.1)


# ------------------------------------------------------------------------------------------------
# independent references: s_m as the minimiser of ln h, mu, and every bound, by mpmath from the
# printed formulas (nothing here calls the function under test to get an expected value)
# ------------------------------------------------------------------------------------------------

def _sm_ref():
    """s_m as the zero of d/dx ln |x|^(lambda tanh x^2) / lambda = 2x sech^2(x^2) ln x + tanh(x^2)/x (50 digits)."""
    with mp.workdps(50):
        d = lambda x: 2 * x * mp.sech(x**2) ** 2 * mp.log(x) + mp.tanh(x**2) / x
        return mp.findroot(d, mp.mpf("0.58"))


def _mu_ref(lam):
    """min over x > 0 of x^(lambda tanh x^2), by golden-section search on [0.3, 0.9] (50 digits)."""
    with mp.workdps(50):
        f = lambda x: x ** (lam * mp.tanh(x**2))
        a, b = mp.mpf("0.3"), mp.mpf("0.9")
        g = (mp.sqrt(5) - 1) / 2
        for _ in range(200):
            c, d = b - g * (b - a), a + g * (b - a)
            if f(c) < f(d):
                b = d
            else:
                a = c
        return f((a + b) / 2)


def _beta_ref(t, bm, bM, lb):
    return (bM - bm) * (1 - mp.exp(-lb * t)) + bm


def test_s_m_and_mu_against_mpmath_minimisation():
    sm = _sm_ref()
    assert C.s_m() == pytest.approx(float(sm), rel=1e-15)
    for lam in (0.7, 2.0, 3.0, 4.5, 7.9, 30.0):
        assert C.mu(lam) == pytest.approx(float(_mu_ref(lam)), rel=1e-13), lam


@pytest.mark.parametrize("lam,k,delta", [(3.0, 2.0, 0.5), (2.2, 5.0, 1.3), (6.5, 0.9, 0.2), (1.7, 3.0, 0.0)])
def test_lemma21_bound_against_mpmath(lam, k, delta):
    conds, bounds = C.lemma21(lam, k, delta)
    with mp.workdps(40):
        th = lam * mp.tanh(1)
        mu = _mu_ref(lam)
        T = 1 / ((k - delta) * (th - 1)) + 1 / (k * mu - delta)
    assert [c.held for c in conds] == [True, True]
    assert conds[0].lhs == pytest.approx(float(th), rel=1e-15)
    assert conds[1].rhs == pytest.approx(float(delta / mu), rel=1e-13, abs=0)
    assert bounds[0].value == pytest.approx(float(T), rel=1e-13)


@pytest.mark.parametrize("lam,k,delta", [(3.0, 2.0, 0.5), (2.5, 45.0, 3.55), (7.0, 1.2, 0.1)])
def test_lemma22_bounds_against_mpmath(lam, k, delta):
    conds, bounds = C.lemma22(lam, k, delta)
    b = {x.id.split()[-1]: x.value for x in bounds}
    with mp.workdps(40):
        th = 2 * (lam * mp.tanh(1) - 1)
        mu = _mu_ref(lam)
        T1 = 2 / ((k - delta) * (th - 1))
        a = 2 * delta / (k * mu)
        T2 = 2 * abs(mp.log(a)) / (k * mu)
    assert [c.held for c in conds] == [True, True]
    assert conds[0].lhs == pytest.approx(float(th), rel=1e-15)
    assert conds[1].rhs == pytest.approx(float(2 * delta / mu), rel=1e-13)
    assert b["T1"] == pytest.approx(float(T1), rel=1e-13)
    assert b["T2"] == pytest.approx(float(T2), rel=1e-13)
    assert math.isinf(b["(9)"])
    # an explicit ultimate bound a
    _, bounds = C.lemma22(lam, k, delta, a=0.01)
    T2a = next(x.value for x in bounds if x.id.endswith("T2"))
    with mp.workdps(40):
        assert T2a == pytest.approx(float(2 * abs(mp.log(mp.mpf("0.01"))) / (k * mu)), rel=1e-13)


def test_lemma22_violations_are_the_printed_conditions():
    lo = 1.5 / math.tanh(1)                       # (7) needs lambda > 1.5/tanh(1)
    assert not C.lemma22(lo * (1 - 1e-9), 10.0, 0.1)[0][0].held
    assert C.lemma22(lo * (1 + 1e-9), 10.0, 0.1)[0][0].held
    lam, delta = 3.0, 0.4
    kcrit = float(2 * delta / _mu_ref(lam))       # (8): k > 2 delta/mu
    assert not C.lemma22(lam, kcrit * (1 - 1e-9), delta)[0][1].held
    assert C.lemma22(lam, kcrit * (1 + 1e-9), delta)[0][1].held
    kcrit1 = float(delta / _mu_ref(lam))          # (3): k > delta/mu
    assert not C.lemma21(lam, kcrit1 * (1 - 1e-9), delta)[0][1].held
    assert C.lemma21(lam, kcrit1 * (1 + 1e-9), delta)[0][1].held
    assert not C.lemma21(1 / math.tanh(1) * (1 - 1e-9), 10.0, 0.1)[0][0].held
    assert C.lemma21(1 / math.tanh(1) * (1 + 1e-9), 10.0, 0.1)[0][0].held
    _, b = C.lemma22(lam, kcrit * (1 - 1e-9), delta)
    assert all(math.isinf(x.value) for x in b if not x.id.endswith("T2"))


@pytest.mark.parametrize("gains,d1dot,d2,a", [
    (dict(k_s=1.5, k_s1=0.1, lambda_s=2.4, lambda_x1=4.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0), 0.15, 0.07, 0.01),
    (dict(k_s=6.0, k_s1=0.3, lambda_s=5.0, lambda_x1=2.5, beta_m=0.5, beta_M=4.0, lambda_beta=0.7), 0.4, 1.1, 0.05),
    (dict(k_s=2.0, k_s1=1.0, lambda_s=3.0, lambda_x1=7.5, beta_m=2.0, beta_M=2.5, lambda_beta=5.0), 0.05, 0.2, 0.2),
])
def test_theorem21_against_mpmath_with_distinct_lambdas(gains, d1dot, d2, a):
    g = SlidingGains(**gains)
    conds, bounds = C.theorem21(g, d1dot, d2, a=a)
    b = {x.id: x.value for x in bounds}
    with mp.workdps(40):
        ds = mp.mpf(d1dot) + d2
        mu_s, mu_x1 = _mu_ref(g.lambda_s), _mu_ref(g.lambda_x1)
        th_s = g.lambda_s * mp.tanh(1)
        th_x1 = 2 * (g.lambda_x1 * mp.tanh(1) - 1)
        Ts = 1 / ((g.k_s - ds) * (th_s - 1)) + 1 / (g.k_s * mu_s - ds)
        bs = _beta_ref(Ts, g.beta_m, g.beta_M, g.lambda_beta)
        Te1 = 2 / (bs * (th_x1 - 1))
        be = _beta_ref(Ts + Te1, g.beta_m, g.beta_M, g.lambda_beta)
        prac = Ts + Te1 + 2 * abs(mp.log(a)) / (be * mu_x1)
    assert all(c.held for c in conds), [c.line() for c in conds]
    by = {(c.id, c.statement): c for c in conds}
    k23 = next(c for c in conds if "delta_s/mu_s" in c.statement)
    assert k23.lhs == g.k_s and k23.rhs == pytest.approx(float(ds / mu_s), rel=1e-13)
    c17 = next(c for c in conds if c.id == "(17)")
    c22 = next(c for c in conds if c.id == "(22)")
    assert c17.lhs == pytest.approx(float(th_x1), rel=1e-15) and c22.lhs == pytest.approx(float(th_s), rel=1e-15)
    assert len(by) == 6
    assert b["(24)"] == pytest.approx(float(Ts), rel=1e-13)
    assert b["(25) T_e1"] == pytest.approx(float(Te1), rel=1e-13)
    assert math.isinf(b["(25)"])
    assert b["(25) practical"] == pytest.approx(float(prac), rel=1e-13)


def test_theorem21_each_condition_can_fail_alone():
    base = dict(k_s=3.0, k_s1=0.1, lambda_s=2.4, lambda_x1=4.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)

    def failing(**kw):
        conds, bounds = C.theorem21(SlidingGains(**{**base, **kw}), 0.1, 0.2)
        return [(c.id, c.statement) for c in conds if not c.held], bounds

    assert failing() == ([], failing()[1])
    bad, bounds = failing(beta_M=0.9)
    assert bad == [("(16)", "beta_M > beta_m")] and math.isinf(bounds[0].value)
    bad, _ = failing(lambda_x1=1.9)               # 2(1.9 tanh 1 - 1) = 0.894 < 1, lambda_s untouched
    assert [i for i, _ in bad] == ["(17)"]
    bad, _ = failing(lambda_s=1.25)               # 1.25 tanh 1 = 0.952 < 1, lambda_x1 untouched
    assert [i for i, _ in bad] == ["(22)"]
    kcrit = float(mp.mpf("0.3") / _mu_ref(2.4))
    bad, _ = failing(k_s=kcrit * (1 - 1e-9))
    assert [s for _, s in bad] == ["k_s > delta_s/mu_s"]
    assert failing(k_s=kcrit * (1 + 1e-9))[0] == []


def test_g_term_values():
    with mp.workdps(40):
        for i in (0, 1, 3, 10, 40):
            ref = (2 ** (1 / mp.mpf(2) ** (i + 1)) - 1) * 2 ** (i + 1) / 2 ** (i / mp.mpf(2) ** (i + 1))
            assert C.g_term(i) == pytest.approx(float(ref), rel=1e-14), i


def test_the_printed_conditions_and_bounds_are_reported_with_their_statements():
    """The report shows each condition as its printed statement and each bound with its formula; these are the
    lines of `fxtsym verify` (report.md) and must name the right condition."""
    conds, bounds = C.lemma21(3.0, 2.0, 0.5)
    assert [(c.id, c.statement, c.op) for c in conds] == [
        ("Lemma 2.1 (2)", "theta_max = lambda*tanh(1) > 1 (an admissible theta > 1 exists)", ">"),
        ("Lemma 2.1 (3)", "k > delta/mu", ">")]
    assert conds[0].detail == "lambda=3" and conds[1].detail == f"delta=0.5, mu={C.mu(3.0):.6g}"
    assert [(b.id, b.statement) for b in bounds] == [("Lemma 2.1 (4)", "T <= 1/((k-delta)(theta-1)) + 1/(k mu - delta)")]
    assert bounds[0].detail == f"theta -> {3 * math.tanh(1):.6g} (sup of admissible theta)"
    assert C.lemma21(3.0, 2.0, 0.5, prefix="Attitude x")[0][0].id == "Attitude x (2)"
    conds, bounds = C.lemma22(3.0, 2.0, 0.5)
    assert [(c.id, c.statement) for c in conds] == [
        ("Lemma 2.2 (7)", "theta_max = 2(lambda tanh(1) - 1) > 1 (an admissible theta > 1 exists)"),
        ("Lemma 2.2 (8)", "k > 2 delta/mu")]
    assert conds[0].detail == f"lambda=3; needs lambda > 1.5/tanh(1) = {1.5 / math.tanh(1):.6g}"
    assert [b.id for b in bounds] == ["Lemma 2.2 T1", "Lemma 2.2 T2", "Lemma 2.2 (9)"]
    assert bounds[0].statement == "time to |x| <= 1: T1 <= 2/((k-delta)(theta-1))"
    assert bounds[1].statement == "time from |x| <= 1 to |x| <= a: T2 <= 2|ln a|/(k mu)"
    assert bounds[2].statement == "T_max <= 2/((k-delta)(theta-1)) + g_inf/(2 k mu), if d = 0 after T1"
    assert "g_inf of (10) diverges" in bounds[2].detail
    g = SlidingGains(k_s=1.5, k_s1=0.1, lambda_s=2.4, lambda_x1=4.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)
    conds, bounds = C.theorem21(g, 0.15, 0.07, a=0.01)
    assert [(c.id, c.statement) for c in conds] == [
        ("(16)", "beta_M > beta_m"), ("(16)", "beta_m > 0"), ("(17)", "theta_x1,max = 2(lambda_x1 tanh(1) - 1) > 1"),
        ("(22)", "theta_s,max = lambda_s tanh(1) > 1"), ("(23)", "k_s1 > 0"), ("(23)", "k_s > delta_s/mu_s")]
    assert conds[2].detail == "lambda_x1=4" and conds[3].detail == "lambda_s=2.4"
    assert conds[5].detail == f"delta_s = 0.15 + 0.07 = 0.22 (27), mu_s={C.mu(2.4):.6g}"
    assert [b.id for b in bounds] == ["(24)", "(25) T_e1", "(25)", "(25) practical"]
    assert bounds[1].detail.startswith("beta_s=") and "theta_x1 -> " in bounds[1].detail
    # (24) is reported at the supremum theta_s -> lambda_s tanh(1) (written out here, not from the module)
    assert bounds[0].detail == f"theta_s -> {2.4 * math.tanh(1.0):.6g}"
    assert bounds[3].statement == "time to |x1| <= 0.01: T_s,max + T_e1 + 2|ln a|/(beta_e mu_x1)"
    assert conds[0].line() == "(16) beta_M > beta_m: 3 > 1 -> held"
    assert bounds[0].as_dict()["value"] == bounds[0].value and C.Bound("x", "y", math.inf).as_dict()["value"] is None
    assert conds[0].as_dict() == {"id": "(16)", "statement": "beta_M > beta_m", "lhs": 3.0, "op": ">", "rhs": 1.0,
                                  "held": True, "detail": ""}


def test_edge_cases_of_the_ultimate_bound():
    # delta = 0: no default ultimate bound a, so no T2 (and no error)
    conds, bounds = C.lemma22(3.0, 2.0, 0.0)
    assert [b.id for b in bounds] == ["Lemma 2.2 T1", "Lemma 2.2 (9)"]
    # a >= 1 is not an ultimate bound: reported as such, with no finite time
    _, bounds = C.lemma22(3.0, 2.0, 0.5, a=1.0)
    t2 = next(b for b in bounds if b.id.endswith("T2"))
    assert math.isinf(t2.value) and t2.detail == "a=1 >= 1"
    g = SlidingGains(k_s=1.5, k_s1=0.1, lambda_s=3.0, lambda_x1=3.0, beta_m=1.0, beta_M=3.0, lambda_beta=2.0)
    for a in (1.0, 1.5):
        assert "(25) practical" not in [b.id for b in C.theorem21(g, 0.1, 0.1, a=a)[1]]
    # violated conditions: every bound infinite and the T_e1 detail says why
    weak = SlidingGains(**{**g.as_dict(), "k_s": 0.1})
    _, bounds = C.theorem21(weak, 0.1, 0.1, a=0.01)
    assert [b.id for b in bounds] == ["(24)", "(25) T_e1", "(25)"]
    assert all(math.isinf(b.value) for b in bounds) and bounds[1].detail == "conditions violated"
    _, bounds = C.lemma21(3.0, 0.1, 0.5)
    assert math.isinf(bounds[0].value) and bounds[0].detail == "conditions violated: no bound"


@pytest.mark.parametrize("call,name", [
    (lambda: C.lemma21(-1.0, 1.0, 0.1), "lambda"), (lambda: C.lemma21(3.0, 0.0, 0.1), "k"),
    (lambda: C.lemma21(3.0, 1.0, -0.1), "delta"), (lambda: C.lemma22(-3.0, 1.0, 0.1), "lambda"),
    (lambda: C.lemma22(3.0, -1.0, 0.1), "k"), (lambda: C.lemma22(3.0, 1.0, float("nan")), "delta"),
    (lambda: C.lemma22(3.0, 1.0, 0.1, a=-0.5), "a"), (lambda: C.mu(0.0), "lambda"),
    (lambda: C.theorem21(G, -0.1, 0.1), "delta1_dot"), (lambda: C.theorem21(G, 0.1, float("inf")), "delta2"),
    (lambda: C.theorem21(G, 0.1, 0.1, a=0.0), "a"), (lambda: C.lemma21(3.0, 1.0, "x"), "delta"),
])
def test_bad_inputs_name_the_parameter(call, name):
    with pytest.raises(InputError) as e:
        call()
    assert str(e.value).startswith(f"{name}=")
