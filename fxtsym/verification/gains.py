"""The gain conditions and settling-time bounds of a scenario, axis by axis.

Position axis i (x1 = e_pi): Theorem 2.1 with k_s = K_s[i], delta1_dot = sup|d1i'|, delta2 = sup|d2i|.
Attitude axis i (s_omega,i, eq. (53)): Lemma 2.2 with k = K0[i], delta = sup|d3i| (as an angular
acceleration, i.e. after the unit conversion of the scenario).

The disturbance bounds are computed from the scenario's signals over the horizon
[0, simulation.duration] (:func:`disturbance_bounds`): proved upper bounds by interval
(arb) branch and bound (:mod:`fxtsym.verification.bounds`), with a dense-sample estimate only as a flagged
fallback for expressions the interval evaluator cannot handle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.optimize import minimize_scalar

from . import conditions as C
from .bounds import UnsupportedExpression, sup_abs
from ..core.general import SlidingGains
from ..scenarios import T, Scenario

__all__ = ["disturbance_bounds", "scenario_conditions", "GainsReport"]


def _sup_abs(expr, t_end, n=20001):
    f = sp.lambdify(T, expr, "numpy")
    ts = np.linspace(0.0, t_end, n)
    vals = np.abs(np.broadcast_to(np.asarray(f(ts), dtype=float), ts.shape))
    best = float(vals.max())
    arg = float(ts[int(vals.argmax())])
    h = ts[1] - ts[0]
    for k in np.argsort(-vals)[:5]:
        lo, hi = max(0.0, ts[k] - h), min(t_end, ts[k] + h)
        if hi <= lo:
            continue
        r = minimize_scalar(lambda t: -abs(float(f(t))), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12})
        if -r.fun > best:
            best, arg = float(-r.fun), float(r.x)
    return best, arg


def disturbance_bounds(scn: Scenario, horizon: float | None = None, *, rigorous: bool = True) -> dict:
    """Upper bounds of sup over [0, horizon] of |d1|, |d1'|, |d2|, |d3| per axis (d2, d3 in the units of (32), (34)).

    With ``rigorous`` (the default) every bound is an arb branch-and-bound enclosure
    [lower, upper] of the supremum (:func:`fxtsym.verification.bounds.sup_abs`); the returned ``d1``,
    ``d1_dot``, ``d2``, ``d3`` are the proved upper ends (rounded up, so |d(t)| < bound strictly),
    ``<key>_lower`` the proved lower ends and ``<key>_argmax`` where the lower end is attained.
    ``d_s`` is the proved upper bound of sup |d1' + d2| itself (compare (27), which adds the two
    suprema).  A signal the arb compiler cannot handle falls back to the dense-sample estimate
    and is named in ``not_rigorous`` (then ``method`` says so).
    """
    t_end = scn.simulation.duration if horizon is None else float(horizon)
    d1 = scn.disturbances.d1
    d1_dot = tuple(sp.diff(e, T) for e in d1)
    d2 = scn.d2_accel()
    series = {
        "d1": d1,
        "d1_dot": d1_dot,
        "d2": d2,
        "d3": scn.d3_accel(),
        "d_s": tuple(a + b for a, b in zip(d1_dot, d2)),
    }
    out = {"horizon": t_end}
    fallback = []
    for k, exprs in series.items():
        up, low, arg, conv = [], [], [], []
        for i, e in enumerate(exprs):
            enc = None
            if rigorous:
                try:
                    enc = sup_abs(e, T, t_end)
                except UnsupportedExpression:
                    enc = None
            if enc is not None and math.isfinite(enc.upper):
                up.append(enc.upper)
                low.append(enc.lower)
                arg.append(enc.argmax)
                conv.append(enc.converged)
            else:
                v, a = _sup_abs(e, t_end)
                fallback.append(f"{k}[{i}]")
                up.append(v)
                low.append(v)
                arg.append(a)
                conv.append(False)
        out[k] = up
        out[k + "_lower"] = low
        out[k + "_argmax"] = arg
        out[k + "_converged"] = conv
    out["not_rigorous"] = fallback
    out["rigorous"] = rigorous and not fallback
    if out["rigorous"]:
        out["method"] = ("rigorous: arb ball arithmetic, branch and bound on [0, horizon] (natural and "
                         "mean-value enclosures); bounds are proved upper ends of sup|d|")
    elif rigorous:
        out["method"] = ("rigorous arb branch and bound, except " + ", ".join(fallback)
                         + " (dense-sample estimates, not proved)")
    else:
        out["method"] = "dense sample (20001 points) refined by bounded optimisation (estimate, not proved)"
    return out


@dataclass(frozen=True)
class GainsReport:
    bounds: dict
    conditions: list          # of (axis, Condition)
    settling: list            # of (axis, Bound)

    @property
    def violated(self):
        return [(a, c) for a, c in self.conditions if not c.held]

    def to_dict(self):
        return {
            "disturbance_bounds": self.bounds,
            "conditions": [dict(axis=a, **c.as_dict()) for a, c in self.conditions],
            "settling_times": [dict(axis=a, **b.as_dict()) for a, b in self.settling],
        }

    def markdown(self):
        lines = ["| axis | condition | value | | bound | status |", "|---|---|---|---|---|---|"]
        for a, c in self.conditions:
            lines.append(f"| {a} | {c.id} {c.statement} | {c.lhs:.6g} | {c.op} | {c.rhs:.6g} | "
                         f"{'held' if c.held else '**violated**'} |")
        lines += ["", "| axis | bound | seconds | note |", "|---|---|---|---|"]
        for a, b in self.settling:
            v = "inf" if not math.isfinite(b.value) else f"{b.value:.6g}"
            lines.append(f"| {a} | {b.id}: {b.statement} | {v} | {b.detail} |")
        return "\n".join(lines)


def scenario_conditions(scn: Scenario, bounds: dict | None = None, a: float = 0.01) -> GainsReport:
    """Evaluate Theorem 2.1 per position axis and Lemma 2.2 per attitude axis for a scenario."""
    if bounds is None:
        bounds = disturbance_bounds(scn)
    pg, ag = scn.position, scn.attitude
    conds, settle = [], []
    for i, ax in enumerate("xyz"):
        g = SlidingGains(k_s=pg.K_s[i], k_s1=pg.k_s1, lambda_s=pg.lambda_s, lambda_x1=pg.lambda_x1,
                         beta_m=pg.beta_m, beta_M=pg.beta_M, lambda_beta=pg.lambda_beta)
        c, b = C.theorem21(g, bounds["d1_dot"][i], bounds["d2"][i], a=a)
        conds += [(f"position {ax}", x) for x in c]
        settle += [(f"position {ax}", x) for x in b]
    for i, ax in enumerate("xyz"):
        c, b = C.lemma22(ag.lambda_omega, ag.K0[i], bounds["d3"][i], prefix="Lemma 2.2 on (53)")
        conds += [(f"attitude {ax}", x) for x in c]
        settle += [(f"attitude {ax}", x) for x in b]
    return GainsReport(bounds, conds, settle)
