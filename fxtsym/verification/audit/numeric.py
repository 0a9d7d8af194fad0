r"""High-precision numerics for the audit: worst-case settling times of the scalar systems (mpmath).

For a scalar system x' = -k F(x) + d(t) with F odd, x F(x) > 0 and |d| < delta, the comparison
lemma gives |x(t)| <= y(t), where y' = -k F(y) + delta (the worst case d = delta sign(x)), as
long as k F(y) > delta on the range considered.  The time the worst case needs from y0 to y1 is

    T(y0 -> y1) = integral_{y1}^{y0} dy / (k F(y) - delta),

so the settling-time bounds of Lemmas 2.1, 2.2 and Theorem 2.1 can be compared with these
integrals.  They are computed with mpmath's tanh-sinh quadrature at 30 and at 45 significant
digits; :func:`two_precisions` accepts a value only if both runs agree to 1e-20 (relative), and
the quadrature's own error estimate is below 1e-20 too.  These are numerical evidence for the
sampled parameters, not proofs; the proofs are the inequality chains in the audit details.

The ODE cross-check :func:`ode_settling_time` integrates the worst-case system with SciPy
(DOP853, rtol 1e-12) with event detection at x = 0, to confirm the quadrature formula.
"""
from __future__ import annotations

import math

import mpmath as mp
import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["ConvergenceError", "two_precisions", "h_mp", "tau_mp", "s_m_mp", "mu_mp",
           "worst_lemma21", "worst_lemma22_T1", "worst_lemma22_T2", "inv_tau_integral",
           "equilibrium_22", "ode_settling_time", "g_term_mp"]


class ConvergenceError(RuntimeError):
    """Two precisions (or the quadrature error estimate) disagree: the value is not accepted."""


def two_precisions(fn, dps=(30, 45), rtol=1e-20):
    """Evaluate ``fn()`` (returning an mpf, or (mpf, error estimate)) at two precisions.

    Returns (value at the higher precision, relative difference of the two runs, error estimate).
    Raises ConvergenceError if they differ by more than ``rtol`` (relative) or the quadrature
    error estimate exceeds ``rtol`` times the value.
    """
    vals = []
    errs = []
    for d in dps:
        with mp.workdps(d):
            out = fn()
            if isinstance(out, tuple):
                v, e = out
            else:
                v, e = out, mp.mpf(0)
            vals.append(+v)
            errs.append(abs(e))
    with mp.workdps(max(dps)):
        a, b = vals
        if mp.isinf(a) or mp.isinf(b):
            if a != b:
                raise ConvergenceError(f"precisions disagree: {a} vs {b}")
            return float(b), 0.0, 0.0
        scale = max(abs(b), mp.mpf(10) ** -30)
        rel = abs(a - b) / scale
        err = errs[-1] / scale
        if rel > rtol or err > rtol:
            raise ConvergenceError(f"not converged: {mp.nstr(a, 20)} vs {mp.nstr(b, 20)} "
                                   f"(relative difference {mp.nstr(rel, 3)}, error estimate {mp.nstr(err, 3)})")
        return float(b), float(rel), float(err)


def T1_mp():
    return mp.tanh(1)


def _tanh_sq(x):
    """tanh(x^2); for x > 1e6 it is 1 to within 2 exp(-2e12), far below every precision used here
    (and mpmath's tanh of such huge arguments is needlessly expensive)."""
    return mp.mpf(1) if x > 10**6 else mp.tanh(x * x)


def h_mp(x, lam):
    """|x|^(lambda tanh(x^2)) for x > 0 (eq. (21) / Lemma 2.1)."""
    x = mp.mpf(x)
    return mp.exp(lam * _tanh_sq(x) * mp.log(x))


def tau_mp(x, lam):
    """tau(x, lambda) of (5) as reconstructed, x > 0: tanh(sqrt x)/tanh(1) x^(1/2 + c tanh x^2)."""
    x = mp.mpf(x)
    c = lam - 1 / T1_mp()
    return mp.tanh(mp.sqrt(x)) / T1_mp() * mp.exp((mp.mpf(1) / 2 + c * _tanh_sq(x)) * mp.log(x))


def s_m_mp():
    """The root of 2 ln x + sinh(2x^2)/(2x^2) = 0 (same sign as 2x^2 ln x + tanh(x^2)cosh^2(x^2))."""
    G = lambda x: 2 * mp.log(x) + mp.sinh(2 * x * x) / (2 * x * x)
    return mp.findroot(G, (mp.mpf("0.5"), mp.mpf("0.7")), solver="anderson")


def mu_mp(lam):
    sm = s_m_mp()
    return sm ** (lam * mp.tanh(sm * sm))


def _quad_to(f, a, b, p):
    """integral_a^b f for 1 <= a < b <= oo, where f(x) ~ C x^(-p) (p > 1) at infinity.

    Finite ranges: geometric breakpoints.  The part of an infinite range beyond X = max(100, a) is
    mapped to (0, X^(-1/m)] by x = t^(-m), m = ceil(2/(p-1)) + 1, so that the new integrand
    m t^(-m-1) f(t^(-m)) ~ t^(m(p-1)-1) is bounded at t = 0 (tanh-sinh is then accurate).
    """
    if mp.isinf(b):
        X = max(mp.mpf(100), mp.mpf(a))
        v1, e1 = _quad_to(f, a, X, p) if X > a else (mp.mpf(0), mp.mpf(0))
        m = int(mp.ceil(2 / (mp.mpf(p) - 1))) + 1
        g = lambda t: f(t ** (-m)) * m * t ** (-m - 1) if t > 0 else mp.mpf(0)
        v2, e2 = mp.quad(g, [mp.mpf(0), X ** (-mp.mpf(1) / m)], error=True)
        return v1 + v2, e1 + e2
    return mp.quad(f, _geo_points(a, b), error=True)


def _geo_points(a, b):
    """Breakpoints from a to b (1 <= a < b < oo) growing geometrically, for the quadrature."""
    pts = [mp.mpf(a)]
    p = mp.mpf(a) * 10 if a > 0 else mp.mpf(10)
    b = mp.mpf(b)
    while p < b:
        pts.append(p)
        p = p * p if p > 100 else p * 10
    pts.append(b)
    return pts


def worst_lemma21(lam, k, delta, x0):
    """(value, error) of integral_0^x0 dx/(k |x|^(lambda tanh x^2) - delta); x0 may be mp.inf."""
    lam, k, delta = mp.mpf(lam), mp.mpf(k), mp.mpf(delta)
    f = lambda x: 1 / (k * h_mp(x, lam) - delta)
    x0 = mp.mpf(x0)
    sm = s_m_mp()
    pts = [mp.mpf(0)] + [p for p in (sm, mp.mpf(1)) if p < x0]
    if x0 <= 1:
        return mp.quad(f, pts + [x0], error=True)
    v0, e0 = mp.quad(f, pts, error=True)
    v1, e1 = _quad_to(f, mp.mpf(1), x0, lam)
    return v0 + v1, e0 + e1


def worst_lemma22_T1(lam, k, delta, x0):
    """Worst-case time from |x| = x0 down to |x| = 1 for x' = -k tau(x) + d: integral_1^x0 dx/(k tau - delta)."""
    lam, k, delta = mp.mpf(lam), mp.mpf(k), mp.mpf(delta)
    f = lambda x: 1 / (k * tau_mp(x, lam) - delta)
    return _quad_to(f, mp.mpf(1), mp.mpf(x0), mp.mpf(1) / 2 + lam - 1 / T1_mp())


def worst_lemma22_T2(lam, k, delta, a):
    """Worst-case time from |x| = 1 down to |x| = a: integral_a^1 dx/(k tau - delta) (needs k tau(a) > delta)."""
    lam, k, delta = mp.mpf(lam), mp.mpf(k), mp.mpf(delta)
    f = lambda x: 1 / (k * tau_mp(x, lam) - delta)
    return mp.quad(f, [mp.mpf(a), mp.mpf(1)], error=True)


def inv_tau_integral(lam, eps):
    """integral_eps^1 dx / tau(x, lambda): the time x' = -tau(x) needs from 1 to eps."""
    lam = mp.mpf(lam)
    f = lambda x: 1 / tau_mp(x, lam)
    eps = mp.mpf(eps)
    pts = [eps]
    p = eps
    while p < mp.mpf("0.1"):
        p = p * 1000
        if p < 1:
            pts.append(p)
    pts.append(mp.mpf(1))
    return mp.quad(f, pts, error=True)


def equilibrium_22(lam, k, delta):
    """x* in (0, 1) with k tau(x*) = delta: the worst-case equilibrium of x' = -k tau(x) + delta sign(x)."""
    lam, k, delta = mp.mpf(lam), mp.mpf(k), mp.mpf(delta)
    g = lambda x: k * tau_mp(x, lam) - delta
    lo, hi = mp.mpf(10) ** -30, mp.mpf(1)
    if not (g(lo) < 0 < g(hi)):
        raise ValueError("no sign change of k tau - delta on (0, 1)")
    return mp.findroot(g, (lo, hi), solver="illinois")


def g_term_mp(i):
    """g(i) of (10) as printed."""
    i = mp.mpf(i)
    return (mp.power(2, 1 / mp.power(2, i + 1)) - 1) * mp.power(2, i + 1) / mp.power(2, i / mp.power(2, i + 1))


def ode_settling_time(lam, k, delta, x0, rtol=1e-12):
    """Settling time of the worst-case system x' = sign(x)(-k |x|^(lambda tanh x^2) + delta) from x0 > 0,
    by SciPy's DOP853 with event detection at x = 0 (float64; a cross-check of the quadrature)."""
    def rhs(t, y):
        x = y[0]
        a = abs(x)
        hx = math.exp(lam * math.tanh(a * a) * math.log(a)) if a > 0 else 1.0
        return [math.copysign(1.0, x) * (-k * hx + delta)]

    def hit(t, y):
        return y[0]
    hit.terminal = True
    hit.direction = -1
    t_end = 10.0 * (1.0 / (k - delta) + 1.0 / max(k * 1e-3, 1e-12))
    sol = solve_ivp(rhs, (0.0, t_end), [float(x0)], method="DOP853", rtol=rtol, atol=1e-14, events=hit,
                    max_step=np.inf)
    if not sol.t_events[0].size:
        return math.inf
    return float(sol.t_events[0][0])
