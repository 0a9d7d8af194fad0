"""Gain conditions and settling-time bounds of Lemmas 2.1-2.2 and Theorem 2.1.

Every constant is computed, not copied from the text:

* ``s_m``  the positive root of d/dx |x|^(lambda tanh(x^2)) = 0, i.e. of
  2 x^2 ln x + tanh(x^2) cosh^2(x^2) = 0 (independent of lambda); the paper prints 0.5829,
  the root is 0.58308...
* ``mu(lambda) = s_m^(lambda tanh(s_m^2))`` of (3), the minimum of |x|^(lambda tanh(x^2)).
* ``g_inf`` of (10): the series sum g(i) as printed diverges (g(i) -> ln 2), so it is +inf;
  see :func:`g_infinity`.

The free analysis parameter theta of (2), (7), (17), (22) enters the bounds only through
1/(theta - 1), which decreases in theta; each bound is therefore reported at the supremum of
the admissible theta (the infimum over admissible theta of the bound), with that theta named.
"""
from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import mpmath as mp

from ..core import scalar as S
from ..core.errors import InputError, positive_finite

TANH1 = math.tanh(1.0)

__all__ = ["Condition", "Bound", "s_m", "mu", "g_term", "g_infinity", "lemma21", "lemma22", "theorem21"]


@dataclass(frozen=True)
class Condition:
    """One condition of a lemma or of the theorem, evaluated: ``held`` is lhs <op> rhs."""

    id: str
    statement: str
    lhs: float
    op: str
    rhs: float
    held: bool
    detail: str = ""

    def as_dict(self):
        return asdict(self)

    def line(self):
        mark = "held" if self.held else "VIOLATED"
        return f"{self.id} {self.statement}: {self.lhs:.6g} {self.op} {self.rhs:.6g} -> {mark}" + (
            f" ({self.detail})" if self.detail else "")


@dataclass(frozen=True)
class Bound:
    """A settling-time bound in seconds (math.inf when the bound does not exist)."""

    id: str
    statement: str
    value: float
    detail: str = ""

    def as_dict(self):
        d = asdict(self)
        d["value"] = None if not math.isfinite(self.value) else self.value
        return d


def _cmp(lhs, op, rhs):
    return {">": lhs > rhs, ">=": lhs >= rhs, "<": lhs < rhs}[op]


def _cond(id_, statement, lhs, op, rhs, detail=""):
    return Condition(id_, statement, float(lhs), op, float(rhs), bool(_cmp(lhs, op, rhs)), detail)


def _pos(name, v):
    return positive_finite(name, v)


def _nonneg(name, v):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{name}={v!r} is not a number; it must be a finite number >= 0") from None
    if not math.isfinite(v) or v < 0:
        raise InputError(f"{name}={v!r} breaks the rule: must be a finite number >= 0")
    return v


@functools.lru_cache(maxsize=None)
def s_m(digits: int = 30) -> float:
    """The root s_m of 2 x^2 ln x + tanh(x^2) cosh^2(x^2) = 0 on (0, 1), by mpmath at ``digits`` digits."""
    with mp.workdps(digits + 10):
        F = lambda x: 2 * x**2 * mp.log(x) + mp.tanh(x**2) * mp.cosh(x**2) ** 2
        root = mp.findroot(F, (mp.mpf("0.3"), mp.mpf("0.9")), solver="anderson")
        return float(root)


def _q(a, b) -> float:
    """a/b for a denominator that is positive in exact arithmetic: inf (or 0 for a = 0) when b
    underflowed to 0 in binary64 (mu of a large lambda, e.g. lambda = 1e9 gives mu < 1e-308)."""
    if b == 0:
        return 0.0 if a == 0 else math.copysign(math.inf, a)
    return a / b


def mu(lam) -> float:
    """mu = s_m^(lambda tanh(s_m^2)) of (3): the minimum over x of |x|^(lambda tanh(x^2)); 0 < mu < 1."""
    lam = _pos("lambda", lam)
    sm = s_m()
    return sm ** (lam * math.tanh(sm * sm))


def g_term(i: int) -> float:
    """g(i) = (2^(1/2^(i+1)) - 1) 2^(i+1) / 2^(i/2^(i+1)) of (10), evaluated stably (expm1)."""
    e = 2.0 ** -(i + 1)
    return math.expm1(math.log(2) * e) * 2.0 ** (i + 1) / 2.0 ** (i * e)


def g_infinity() -> float:
    """g_inf of (10) as printed.  g(i) -> ln 2 != 0 (proved in verify/), so the series diverges: +inf."""
    return math.inf


def _theta_sup_21(lam):
    """(2): lambda > theta/tanh(1), theta > 1  =>  theta < lambda tanh(1)."""
    return lam * TANH1


def _theta_sup_22(lam):
    """(7): lambda >= (theta/2 + 1)/tanh(1), theta > 1  =>  theta <= 2 (lambda tanh(1) - 1)."""
    return 2 * (lam * TANH1 - 1)


def lemma21(lam, k, delta, prefix="Lemma 2.1"):
    """Conditions (2), (3) and the bound (4) for xdot = -k sign(x)|x|^(lambda tanh x^2) + d, |d| < delta."""
    lam, k, delta = _pos("lambda", lam), _pos("k", k), _nonneg("delta", delta)
    th = _theta_sup_21(lam)
    m = mu(lam)
    conds = [
        _cond(f"{prefix} (2)", "theta_max = lambda*tanh(1) > 1 (an admissible theta > 1 exists)", th, ">", 1,
              f"lambda={lam:g}"),
        _cond(f"{prefix} (3)", "k > delta/mu", k, ">", _q(delta, m), f"delta={delta:g}, mu={m:.6g}"),
    ]
    ok = all(c.held for c in conds)
    T = _q(1, (k - delta) * (th - 1)) + _q(1, k * m - delta) if ok else math.inf
    bounds = [Bound(f"{prefix} (4)", "T <= 1/((k-delta)(theta-1)) + 1/(k mu - delta)", T,
                    f"theta -> {th:.6g} (sup of admissible theta)" if ok else "conditions violated: no bound")]
    return conds, bounds


def lemma22(lam, k, delta, a=None, prefix="Lemma 2.2"):
    """Conditions (7), (8) and the times T1, T2 and (9) for xdot = -k tau(x, lambda) + d, |d| < delta.

    ``a`` is the ultimate bound of Lemma 2.2 (default: 2 delta/(k mu) when delta > 0).
    """
    lam, k, delta = _pos("lambda", lam), _pos("k", k), _nonneg("delta", delta)
    th = _theta_sup_22(lam)
    m = mu(lam)
    conds = [
        _cond(f"{prefix} (7)", "theta_max = 2(lambda tanh(1) - 1) > 1 (an admissible theta > 1 exists)", th, ">", 1,
              f"lambda={lam:g}; needs lambda > 1.5/tanh(1) = {1.5 / TANH1:.6g}"),
        _cond(f"{prefix} (8)", "k > 2 delta/mu", k, ">", _q(2 * delta, m), f"delta={delta:g}, mu={m:.6g}"),
    ]
    ok = all(c.held for c in conds)
    bounds = []
    T1 = 2 / ((k - delta) * (th - 1)) if ok else math.inf
    bounds.append(Bound(f"{prefix} T1", "time to |x| <= 1: T1 <= 2/((k-delta)(theta-1))", T1,
                        f"theta -> {th:.6g}"))
    if a is None:
        a = _q(2 * delta, k * m) if delta > 0 else None
        if a == 0:          # delta of a signal that is 0 (its bound rounded up to the least double) underflows
            a = None
    if a is not None:
        a = _pos("a", a)
        if a >= 1:
            bounds.append(Bound(f"{prefix} T2", "ultimate bound a < 1 required", math.inf, f"a={a:g} >= 1"))
        else:
            T2 = _q(2 * abs(math.log(a)), k * m) if ok else math.inf
            bounds.append(Bound(f"{prefix} T2", "time from |x| <= 1 to |x| <= a: T2 <= 2|ln a|/(k mu)", T2,
                                f"a={a:.6g} (2 delta/(k mu) = {_q(2 * delta, k * m):.6g})"))
    g_inf = g_infinity()
    bounds.append(Bound(f"{prefix} (9)", "T_max <= 2/((k-delta)(theta-1)) + g_inf/(2 k mu), if d = 0 after T1",
                        T1 + _q(g_inf, 2 * k * m) if ok else math.inf,
                        "g_inf of (10) diverges, so (9) gives no finite time; tau is linear at 0 "
                        "(tau(x)/x -> 1/tanh(1)), so convergence to 0 is exponential, not in finite time"))
    return conds, bounds


def _beta(t, bm, bM, lb):
    """beta(t) of (15), evaluated from its one definition in :mod:`fxtsym.core.scalar`."""
    return float(S.beta(t, bm, bM, lb))


def theorem21(gains, delta1_dot, delta2, a=None):
    """Conditions (16), (17), (22), (23) and the bounds (24), (25) of Theorem 2.1.

    ``gains`` is a :class:`fxtsym.core.general.SlidingGains`; ``delta1_dot`` bounds |d1'| and
    ``delta2`` bounds |d2| (both strict bounds, as in Section II.B), so delta_s of (27) is their sum.
    ``a`` (optional) is a target ultimate bound on |x1| for a finite practical settling time
    from Lemma 2.2's T2 (since (25) is infinite with g_inf = inf).
    """
    g = gains
    delta1_dot, delta2 = _nonneg("delta1_dot", delta1_dot), _nonneg("delta2", delta2)
    delta_s = delta1_dot + delta2
    th_x1 = _theta_sup_22(g.lambda_x1)
    th_s = _theta_sup_21(g.lambda_s)
    mu_s = mu(g.lambda_s)
    mu_x1 = mu(g.lambda_x1)
    conds = [
        _cond("(16)", "beta_M > beta_m", g.beta_M, ">", g.beta_m),
        _cond("(16)", "beta_m > 0", g.beta_m, ">", 0),
        _cond("(17)", "theta_x1,max = 2(lambda_x1 tanh(1) - 1) > 1", th_x1, ">", 1, f"lambda_x1={g.lambda_x1:g}"),
        _cond("(22)", "theta_s,max = lambda_s tanh(1) > 1", th_s, ">", 1, f"lambda_s={g.lambda_s:g}"),
        _cond("(23)", "k_s1 > 0", g.k_s1, ">", 0),
        _cond("(23)", "k_s > delta_s/mu_s", g.k_s, ">", _q(delta_s, mu_s),
              f"delta_s = {delta1_dot:.6g} + {delta2:.6g} = {delta_s:.6g} (27), mu_s={mu_s:.6g}"),
    ]
    ok = all(c.held for c in conds)
    bounds = []
    if ok:
        Ts = _q(1, (g.k_s - delta_s) * (th_s - 1)) + _q(1, g.k_s * mu_s - delta_s)
    else:
        Ts = math.inf
    bounds.append(Bound("(24)", "T_s,max = 1/((k_s-delta_s)(theta_s-1)) + 1/(k_s mu_s - delta_s)", Ts,
                        f"theta_s -> {th_s:.6g}"))
    if ok:
        beta_s = _beta(Ts, g.beta_m, g.beta_M, g.lambda_beta)
        Te1 = 2 / (beta_s * (th_x1 - 1))
        beta_e = _beta(Ts + Te1, g.beta_m, g.beta_M, g.lambda_beta)
        Te = Ts + Te1 + _q(g_infinity(), 2 * beta_e * mu_x1)
    else:
        beta_s = beta_e = Te1 = math.nan
        Te = math.inf
    bounds.append(Bound("(25) T_e1", "T_e1 = 2/(beta_s (theta_x1 - 1)), beta_s = beta(T_s,max)", Te1 if ok else math.inf,
                        f"beta_s={beta_s:.6g}, theta_x1 -> {th_x1:.6g}" if ok else "conditions violated"))
    bounds.append(Bound("(25)", "T_e <= T_s,max + T_e1 + g_inf/(2 beta_e mu_x1)", Te,
                        "infinite: g_inf of (10) diverges (x1 converges exponentially after |x1| <= 1)"))
    if ok and a is not None:
        a = _pos("a", a)
        if a < 1:
            T2 = _q(2 * abs(math.log(a)), beta_e * mu_x1)
            bounds.append(Bound("(25) practical", f"time to |x1| <= {a:g}: T_s,max + T_e1 + 2|ln a|/(beta_e mu_x1)",
                                Ts + Te1 + T2, f"Lemma 2.2's T2 with k = beta_e = {beta_e:.6g}"))
    return conds, bounds
