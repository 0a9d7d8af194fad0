r"""Where Theorem F's bound can hold on a vehicle with rotors: a region derived from the actuator limits, proved in arb.

With bounded thrust no controller reaches a far point in a fixed time, so T_max of Theorem F
(:mod:`.settling_certificate`) can only hold where the law's demand stays inside what the rotors give.  This module
finds, for a scenario with rotors and a ``[practical]`` section, the largest r (on a geometric grid) such that the set

    R(r) = { |e_p,i| <= r,  |s_i| <= S_i(r) = beta_m sigma(r) }      (every axis i)

is invariant under (F1.20) with sign(s) (no boundary layer) and inside it the commanded acceleration u0 satisfies the
collective-thrust and tilt limits P4 (so P4 is the identity and u0 is realised as the theorem assumes).  Invariance:
|s_i| is nonincreasing (Theorem 2.1 a), and at |e| = r, d|e|/dt <= -beta_m sigma(r) + |s| <= 0.  Demand: with
|e| <= r <= min(1, error_linear) (P2 the identity), lambda_x1 >= 1/tanh 1 (c >= 0) and 0 < x < 1,

    tau(x) <= x/tanh 1,   phi(x) <= (1 + c x^2)/tanh 1,   sigma'(x) <= (1 + c x^2)/tanh 1 + kappa a max(x, floor)^(a-1),

(tanh(r)/r <= 1, |x|^(c tanh x^2) <= 1, tanh y <= y, ln x < 0), all increasing in x, so on R, with e' = s - beta sigma(e),

    |u0_i - g delta_i3 - a_d,i| <= A_i = k_s h(S) + beta_M k_s1 phibar(r) + beta_M (sigma'max S + beta_M (sigma' sigma)(r))
                                      + lambda_beta (beta_M - beta_m) sigma(r),    h(S) <= 1 for S <= 1,

and P4 is inactive if g - adz - A_z >= T_lo/m, g + adz + A_z <= T_hi/m and
sqrt((adx + A_x)^2 + (ady + A_y)^2) <= min((g - adz - A_z) tan(max_tilt), sqrt(u_max^2 - (g + adz + A_z)^2)),
ad_i = sup|a_d,i| over the horizon (arb enclosure).  Not derived here (assumptions, as in the paper and the practical
variant): the attitude tracked (I-bar = I, P5-P9 and the rotor wrench limit P8 inactive) and e_p' known.  With the
boundary layer P1 on (the flight-ready default), sign(s) is replaced near s = 0 and the exact T_max is lost: what holds
there is (24) to the layer and the ultimate bounds of :mod:`.practical_bounds`.
"""
from __future__ import annotations

import math

import sympy as sp
from flint import arb

from .checker import arb_precision

__all__ = ["fixed_time_region"]


def _down(x: arb) -> float:
    v = float(x.lower())
    return v if arb(v) <= x.lower() else math.nextafter(v, -math.inf)


def _demand(r: arb, S: arb, ks, pg, kappa, a, floor) -> arb:
    T1 = arb(1).tanh()
    c = arb(pg.lambda_x1) - 1 / T1
    bm, bM = arb(pg.beta_m), arb(pg.beta_M)
    sig = r / T1 + kappa * r ** a
    phib = (1 + c * r * r) / T1
    slope_max = phib + kappa * a * floor ** (a - 1)
    slope_r = phib + kappa * a * (r if r > floor else floor) ** (a - 1)
    return (arb(ks) + bM * arb(pg.k_s1) * phib + bM * (slope_max * S + bM * slope_r * sig)
            + arb(pg.lambda_beta) * (bM - bm) * sig)


def fixed_time_region(scn, bounds: dict | None = None, horizon: float | None = None) -> dict:
    """The region of the module docstring for a scenario with rotors and ``[practical]``, flown by the fixed-time variant.

    Parameters
    ----------
    scn : fxtsym.scenarios.model.Scenario
        A scenario with ``[vehicle.rotors]`` and ``[practical]`` (its [fixed_time] values or the defaults).
    bounds : dict, optional
        Unused but for the horizon (``bounds["horizon"]``) when ``horizon`` is None.
    horizon : float, optional
        The horizon of sup|a_d| (default: the bounds' or the scenario's duration).

    Returns
    -------
    dict
        ``r`` (m, 0.0 when no grid value works: the region is empty), ``S`` (m/s per axis), ``demand`` (A_i, m/s^2),
        ``a_d_sup``, the limits used, ``statement`` and ``assumptions``.
    """
    from ..quadrotor.fixed_time import DEFAULTS
    from ..quadrotor.practical import collective_range
    from ..scenarios import T
    from .bounds import sup_abs
    v, pg, pr = scn.vehicle, scn.position, scn.practical
    if v.rotors is None or pr is None:
        raise ValueError("fixed_time_region needs a scenario with [vehicle.rotors] and [practical]")
    ft = getattr(scn, "fixed_time", None)
    kappa, a, floor = ((ft.kappa_x1, ft.a_x1, ft.x1_floor) if ft is not None else
                       (DEFAULTS["kappa_x1"], DEFAULTS["a_x1"], DEFAULTS["x1_floor"]))
    H = horizon if horizon is not None else (bounds or {}).get("horizon", scn.simulation.duration)
    a_d = scn.reference()[2]
    ad = [sup_abs(sp.sympify(e), T, H).upper if sp.sympify(e).free_symbols else abs(float(e)) for e in a_d]
    import casadi as ca
    from ..quadrotor.controller import default_params
    vals = default_params(scn)
    lo, hi = (float(x) for x in collective_range({k: (ca.DM(x) if len(x) > 1 else x[0]) for k, x in vals.items()}))
    best = None
    with arb_precision(96):
        T1 = arb(1).tanh()
        g, m = arb(v.gravity), arb(v.mass)
        zmin, umax = arb(lo) / m, arb(hi) / m
        tilt = arb(math.radians(pr.max_tilt_deg)).tan()
        kap, aa, fl = arb(kappa), arb(a), arb(floor)
        premise = bool(arb(pg.lambda_x1) * T1 >= 1 and aa >= arb(0.5) and aa < 1 and kap > 0)
        grid = [1e-3 * 10 ** (k / 20) for k in range(61)]
        for r in grid:
            if not premise or r > min(1.0, pr.error_linear) or not arb(r) >= fl:
                break
            R = arb(r)
            S = arb(pg.beta_m) * (_tau_lower(R, pg.lambda_x1) + kap * R ** aa)
            if not S <= min(1.0, pr.s_cap):
                break
            A = [_demand(R, S, pg.K_s[i], pg, kap, aa, fl) for i in range(3)]
            zlo = g - arb(ad[2]) - A[2]
            zhi = g + arb(ad[2]) + A[2]
            hxy = ((arb(ad[0]) + A[0]) ** 2 + (arb(ad[1]) + A[1]) ** 2).sqrt()
            ok = bool(zlo >= zmin and zhi <= umax and zhi * zhi < umax * umax and hxy <= zlo * tilt
                      and hxy <= (umax * umax - zhi * zhi).sqrt())
            if not ok:
                break
            best = dict(r=r, S=_down(S), demand=[float(x.upper()) for x in A])
    out = {"r": best["r"] if best else 0.0, "S": best["S"] if best else 0.0,
           "demand": best["demand"] if best else None, "a_d_sup": ad,
           "limits": {"collective_N": [lo, hi], "max_tilt_deg": pr.max_tilt_deg},
           "kappa_x1": kappa, "a_x1": a, "x1_floor": floor}
    out["statement"] = (
        f"R = {{|e_p,i| <= {out['r']:.4g} m, |s_i| <= {out['S']:.4g} m/s}}: invariant, and P2-P4 inactive in it with "
        f"sign(s) (no boundary layer), so with the attitude tracked (I-bar = I) Theorem F's T_max holds from every "
        f"state in R" if best else
        "empty: on no |e_p,i| <= r (r >= 1 mm) does the demand bound fit the collective and tilt limits P4 "
        "(sup|a_d| of the reference and the bound of sigma' x1' through x1_floor take the margin)")
    out["assumptions"] = ("the attitude tracked (I-bar = I; P5-P9, the wrench limit P8 inactive), e_p' known, "
                          "position_boundary -> 0 (with the boundary layer P1 the exact bound is lost)")
    return out


def _tau_lower(R: arb, lam: float) -> arb:
    """A lower bound of tau(R, lambda) for 0 < R < 1 (arb, the formula of (5))."""
    T1 = arb(1).tanh()
    th = (R * R).tanh()
    expo = (1 - 2 * th / T1) / 2 + arb(lam) * th
    return (R.sqrt().tanh() / T1 * (expo * R.log()).exp()).lower()
