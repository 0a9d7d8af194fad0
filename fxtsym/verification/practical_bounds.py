"""What the paper's guarantees become for the flight-ready variant (:mod:`fxtsym.quadrotor.practical`).

Region L: |e_p,i| <= error_linear (P2 is the identity), |s_i| <= s_cap (P3), the acceleration and
wrench limits P4 and P8 inactive, |k_eps eps| <= attitude_rate_linear (P7), |s_omega,i| <=
attitude_s_linear (P9), with the paper's own
assumptions (e_p' known exactly, the attitude tracked so that I-bar = I in (41); with P5 and P6 that
is z_b = z_bd, where m (u0 . z_b) z_b = m u0).  Inside L:

* **s, outside the boundary layer** (|s_i| >= eps = position_boundary): the law is (20) exactly, so
  (26) holds and Theorem 2.1 a) with (24) bounds the time to reach the layer.
* **s, inside the layer**: s' = -(k_s h(s) + k_s1 beta phi(e)) s/eps + d with |d| < delta_s (27).
  Since h >= mu_s, beta >= beta_m and phi > 0, s s' <= |s| (delta_s - k_s mu_s |s|/eps), so
  |s_i| <= b_s = eps delta_s/(k_s mu_s) is invariant and attracts (and b_s < eps by (23)).
* **e_p**: e' = -beta tau(e) + s with |s| <= b_s, and tau is increasing (phi > 0, Lemma 2.3 b),
  certified); hence |e_p,i| is ultimately at most tau^-1(b_s/beta) (beta_m for a bound valid at all
  times, beta_M as t -> infinity).
* **s_omega**: (53) still holds exactly under P7 (its exact derivative is used in (51)); under P9 it
  reads s' = -K0 tau(sat(s)) + d3 with sat the identity for |s| <= attitude_s_linear and increasing,
  so |s_omega,i| still decreases wherever K0 tau(|sat(s)|) > delta_3, and the ultimate bound is
  |s_omega,i| <= tau^-1(delta_3,i/K0_i) (lambda_omega) provided that bound is inside the linear region.

tau^-1 is bounded from above rigorously: the smallest binary64 x found with an arb lower bound of
tau(x) above the target (tau increasing, so tau^-1(target) < x).  No longer guaranteed: exact
convergence of s and e_p (replaced by the ultimate bounds), the fixed-time claims (which already
fail for the paper's law, see the audit), and anything outside L: with P4 or P8 active, the
convergence from large errors is measured by simulation (bench/bench_practical.py), not proved.
"""
from __future__ import annotations

import math

from flint import arb

from . import conditions as C
from .checker import arb_precision

__all__ = ["tau_arb", "tau_inverse_upper", "practical_guarantees"]


def tau_arb(x: float, lam: float) -> arb:
    """tau(x, lambda) of (5) for x > 0 in arb: tanh(sqrt x)/tanh 1 * x^(1/2 (1 - 2 tanh(x^2)/tanh 1) + lambda tanh(x^2))."""
    X, L = arb(x), arb(lam)
    T1 = arb(1).tanh()
    th = (X * X).tanh()
    expo = (1 - 2 * th / T1) / 2 + L * th
    return X.sqrt().tanh() / T1 * (expo * X.log()).exp()


def tau_inverse_upper(y: float, lam: float, prec: int = 128) -> float:
    """A binary64 x with tau(x, lambda) > y proved (arb), so tau^-1(y) < x; y > 0."""
    if not y > 0:
        return 0.0
    with arb_precision(prec):
        lo, hi = 0.0, 1.0
        while not tau_arb(hi, lam) > y:           # tau(x) -> infinity: double until above
            lo, hi = hi, 2 * hi
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if not lo < mid < hi:
                break
            if tau_arb(mid, lam) > y:
                hi = mid
            else:
                lo = mid
        return hi


def practical_guarantees(scn, bounds: dict, phi_positive: bool) -> dict:
    """The statements of the module docstring for a scenario of the practical variant, with numbers."""
    pr, pg, ag = scn.practical, scn.position, scn.attitude
    mu_s = C.mu(pg.lambda_s)
    eps = pr.position_boundary
    rows = []
    for i, ax in enumerate("xyz"):
        ds = bounds["d1_dot"][i] + bounds["d2"][i]
        ks = pg.K_s[i]
        ok = ks * mu_s > ds
        b_s = eps * ds / (ks * mu_s) if ok else math.inf
        e_m = tau_inverse_upper(b_s / pg.beta_m, pg.lambda_x1) if ok and phi_positive else math.inf
        e_M = tau_inverse_upper(b_s / pg.beta_M, pg.lambda_x1) if ok and phi_positive else math.inf
        d3 = bounds["d3"][i]
        k0 = ag.K0[i]
        so = tau_inverse_upper(d3 / k0, ag.lambda_omega) if phi_positive else math.inf
        rows.append(dict(axis=ax, delta_s=ds, k_s=ks, mu_s=mu_s, s_bound=b_s, e_p_bound_beta_m=e_m,
                         e_p_bound_beta_M=e_M, s_omega_bound=so, delta_3=d3, K0=k0,
                         consistent=bool(ok and e_m <= pr.error_linear and b_s <= pr.s_cap
                                         and so <= pr.attitude_s_linear)))
    holds = [
        "Theorem 2.1 a) outside the boundary layer: (26) holds where |s_i| >= position_boundary, so (24) bounds "
        "the time to reach the layer",
        "the ultimate bound |s_i| <= position_boundary * delta_s/(k_s mu_s) inside the layer",
        "Lemma 2.2 on (53) for s_omega, exactly (P7 keeps (53)); ultimate bound tau^-1(delta_3/K0)",
        "boundedness of e_p with the ultimate bound tau^-1(b_s/beta)",
    ]
    lost = [
        "s -> 0 and e_p -> 0 exactly (replaced by the ultimate bounds above)",
        "fixed-time convergence ((24)/(25) as fixed-time claims; already false for the paper's law: see the audit)",
        "any guarantee where P4 (acceleration/tilt limit) or P8 (rotor wrench limit) is active, or |e_p,i| > "
        "error_linear, or |s_i| > s_cap: convergence from large errors is measured by simulation, not proved",
        "I-bar = I (41) remains an assumption, as in the paper (P5, P6 change (38)/(39) but not that)",
    ]
    return {"region": (f"|e_p,i| <= {pr.error_linear:g} m, |s_i| <= {pr.s_cap:g} m/s, P4 and P8 inactive, "
                       f"|k_eps eps| <= {pr.attitude_rate_linear:g} rad/s, |s_omega,i| <= {pr.attitude_s_linear:g} "
                       f"rad/s; e_p' exact and I-bar = I as in the paper"),
            "position_boundary": eps, "axes": rows, "hold": holds, "no_longer_apply": lost,
            "consistent": all(r["consistent"] for r in rows)}
