"""The fixed-time variant: the smallest change to the paper's law (20) that makes its title claim true.

Named deviation F1 (not in the paper).  Why: on the sliding surface s = 0 of (14) the position error
obeys (30), x1' = -beta(t) tau(x1, lambda_x1), and tau of (5) is linear at 0 (tau(x)/x -> 1/tanh(1)),
so once |x1| <= 1 the error decays only exponentially: g_inf of (10) diverges and (25) is infinite
(``fxtsym verify``'s audit).  No choice of gains fixes that; the surface must change.

What changes (F1).  tau(x1, lambda_x1) in (14) and (20) is replaced by

    sigma(x1) = tau(x1, lambda_x1) + kappa_x1 sign(x1) |x1|^a,         0 < a < 1, kappa_x1 > 0   (F1.14)

and, so that (20) still cancels the derivative of the new s, phi_lambda(x1) x1' by sigma'(x1) x1' with

    sigma'(x1) = phi_lambda(x1) + kappa_x1 a |x1|^(a - 1)                                        (F1.11)

The term k_s1 sign(s) keeps its factor beta phi_lambda(x1) of (20) (it only has to be >= 0, Lemma 2.3):

    u = -g^-1 [ f + k_s sign(s) h(s) + beta (sigma'(x1) x1' + phi_lambda(x1) k_s1 sign(s)) + beta' sigma(x1) ]   (F1.20)

Nothing else changes: the reaching law (21) (already fixed-time, Lemma 2.1), beta of (15), the attitude
loop (50)-(53).  With a [practical] section on a scenario with rotors (``[fixed_time] limits =
"practical"``, the default there) the flight-ready limits P1-P9 of :mod:`.practical` apply on top:
e_p -> ebar (P2) inside sigma, sign -> boundary layer (P1), h capped (P3), and P4-P9 unchanged.

Theorem F (per axis, system (12)-(13) in closed loop with (F1.20), x1' available as Remark 2.1,
|d1'| <= delta1bar, |d2| <= delta2, delta_s = delta1bar + delta2 of (27)).  If (16), (17), (22),
k_s mu_s > delta_s (23), phi_lambda_x1 > 0 (Lemma 2.3), kappa_x1 > 0 and 1/2 <= a < 1, then
(a) s = 0 for all t >= T_s,max of (24) (unchanged: the proof of Theorem 2.1 a), and
(b) x1 = 0 for all t >= T_max, with

    T_max = T_s,max + (1/beta_s) [ 1/(b - 1) + 1/(kappa_x1 (1 - a)) ],
    b = lambda_x1 tanh(1) - 1/2 (> 1 by (17)),   beta_s = beta(T_s,max)  (15),

independent of the initial condition.  Proof (docs/fixed-time.md): after T_s,max, (28) is
x1' = -beta sigma(x1), beta >= beta_s; for |x1| >= 1, |sigma| >= |tau| >= |x1|^b (tanh(|x|^(1/2)) >=
tanh(1), tanh(x^2) >= tanh(1)), so |x1| reaches 1 within int_1^inf dx/(beta_s x^b) = 1/(beta_s (b - 1));
for |x1| <= 1, |sigma| >= kappa_x1 |x1|^a (tau has the sign of x1), so 0 is reached within
int_0^1 dx/(beta_s kappa_x1 x^a) = 1/(beta_s kappa_x1 (1 - a)).  a >= 1/2 keeps the control bounded on
the sliding set (sigma'(x1) x1' = -beta sigma' sigma ~ |x1|^(2a - 1) there).  The certificate
(:mod:`fxtsym.verification.settling_certificate`) proves every number of this for a scenario with arb.

The price (stated, not hidden): off the sliding set, sigma'(x1) x1' is unbounded where x1 crosses 0 with
x1' != 0 (the terminal-sliding-mode singularity; integrable in time, so x2 stays bounded, but u is not).
In floating point the factor |x1|^(a - 1) is evaluated at max(|x1|, ``x1_floor``) (F1.f, a guard
against 0^(a-1) = inf, not part of the continuous-time law; with a = 1/2 and a floor of 1e-9 m the 1 kHz
loop diverged at the first zero crossing), and u0 is clamped by the envelope as in the paper's variant.
The theorem assumes I-bar = I in (41): the lag of the filter (40) and of the attitude loop is outside it;
against that lag a steep slope kappa a |x1|^(a-1) near 0 sets off limit cycles, which is what the
defaults (:data:`DEFAULTS`, chosen by measurement, ``bench/bench_fixed_time.py``) trade against T_max,
which grows like 1/(kappa_x1 (1 - a)).  The full argument is docs/fixed-time.md.
"""
from __future__ import annotations

import sympy as sp

from ..core import scalar as S
from ..core.general import Shaping
from ..core.limits import boundary_layer, soft_saturation
from .rules import P as _P, Rule as _Rule

__all__ = ["PARAMS", "UNITS", "PARAM_RULES", "DEFAULTS", "sig_a", "sig_a_slope", "sigma", "sigma_slope", "shaping"]

#: the fixed-time variant's parameters (layout order, appended to the paper's)
PARAMS = (("kappa_x1", 1), ("a_x1", 1), ("x1_floor", 1))
UNITS = {
    "kappa_x1": "m^(1-a), weight of sign(e_p,i)|e_p,i|^a in the sliding surface (F1)",
    "a_x1": "exponent a of sign(e_p,i)|e_p,i|^a in the sliding surface, 1/2 <= a < 1 (F1)",
    "x1_floor": "m, |e_p,i|^(a-1) in sigma' is evaluated at max(|e_p,i|, x1_floor) (F1.f, floating-point guard)",
}
#: defaults when a scenario has no [fixed_time] section
DEFAULTS = {"kappa_x1": 0.1, "a_x1": 0.75, "x1_floor": 1e-6}


def _r(id_, test, text, member):
    return _Rule(id_, test, text, "F1", member, kind="gain")


#: rules on the parameters above (added to the shared ones of :mod:`.rules`)
PARAM_RULES = (
    _r("kappa_x1_positive", _P("kappa_x1") > 0, "kappa_x1 > 0 (F1)", "kappa_x1"),
    _r("a_x1_half", _P("a_x1") >= 0.5, "a_x1 >= 1/2 (F1: the control is bounded on the sliding set)", "a_x1"),
    _r("a_x1_below_1", _P("a_x1") < 1, "a_x1 < 1 (F1: finite-time convergence near 0)", "a_x1"),
    _r("x1_floor_positive", _P("x1_floor") > 0, "x1_floor > 0 (F1.f)", "x1_floor"),
    _r("x1_floor_small", _P("x1_floor") <= 1e-3, "x1_floor <= 1e-3 m (F1.f: a guard, not a boundary layer)",
       "x1_floor"),
)


def _is_sympy(B) -> bool:
    return isinstance(B, S.SympyBackend)


def sig_a(x, a, B=S.SYMPY):
    """sign(x)|x|^a, the homogeneous term of (F1.14).  0 at x = 0.

    Parameters
    ----------
    x : SX or SymPy expression
        The argument (a position error component).
    a : float or SX
        The exponent, 1/2 <= a < 1.
    B : backend
        :data:`fxtsym.core.scalar.SYMPY` (exact) or a CasADi backend (numerically safe).

    Returns
    -------
    SX or SymPy expression
    """
    return B.sign(x) * B.power(B.abs(x), a).value()


def sig_a_slope(x, a, floor=0, B=S.SYMPY):
    """d/dx sign(x)|x|^a = a |x|^(a - 1) (F1.11), with |x| floored at ``floor`` in CasADi (F1.f).

    Parameters
    ----------
    x : SX or SymPy expression
        The argument.
    a : float or SX
        The exponent, 1/2 <= a < 1.
    floor : float or SX
        CasADi only: |x| is replaced by max(|x|, floor) (m); SymPy gives the exact a |x|^(a - 1), infinite at 0.
    B : backend
        :data:`fxtsym.core.scalar.SYMPY` or a CasADi backend.

    Returns
    -------
    SX or SymPy expression
    """
    if _is_sympy(B):
        return a * sp.Abs(x) ** (a - 1)
    import casadi as ca
    return a * B.power(ca.fmax(B.abs(x), floor), a - 1).value()


def sigma(x, lam, kappa, a, B=S.SYMPY):
    """sigma(x1) = tau(x1, lambda_x1) + kappa_x1 sign(x1)|x1|^a, (F1.14).

    Parameters
    ----------
    x : SX or SymPy expression
        The position error component x1.
    lam : float or SX
        lambda_x1 of (5).
    kappa : float or SX
        kappa_x1 > 0.
    a : float or SX
        The exponent, 1/2 <= a < 1.
    B : backend
        :data:`fxtsym.core.scalar.SYMPY` or a CasADi backend.

    Returns
    -------
    SX or SymPy expression
    """
    return S.tau(x, lam, B) + kappa * sig_a(x, a, B)


def sigma_slope(x, lam, kappa, a, floor=0, B=S.SYMPY):
    """sigma'(x1) = phi_lambda(x1) + kappa_x1 a |x1|^(a - 1), (F1.11).

    Parameters
    ----------
    x : SX or SymPy expression
        The position error component x1.
    lam : float or SX
        lambda_x1 of (5), (11).
    kappa : float or SX
        kappa_x1 > 0.
    a : float or SX
        The exponent, 1/2 <= a < 1.
    floor : float or SX
        The guard of :func:`sig_a_slope` (F1.f).
    B : backend
        :data:`fxtsym.core.scalar.SYMPY` or a CasADi backend.

    Returns
    -------
    SX or SymPy expression
    """
    return S.phi(x, lam, B) + kappa * sig_a_slope(x, a, floor, B)


def shaping(P, B, limits: bool = False) -> Shaping:
    """The substitution F1 in (14), (20) as a :class:`fxtsym.core.general.Shaping`, from the parameter fields ``P``.

    Parameters
    ----------
    P : dict
        The parameter fields (:func:`fxtsym.quadrotor.controller.unpack`): lambda_x1, kappa_x1, a_x1, x1_floor and,
        with ``limits``, the practical variant's error_linear, error_margin, position_boundary, s_cap.
    B : backend
        A CasADi backend.
    limits : bool
        True: the flight-ready P1-P3 of :mod:`.practical` on top (e_p -> ebar inside sigma, the boundary layer on
        sign(s), h capped); False: (F1.20) exactly.

    Returns
    -------
    fxtsym.core.general.Shaping
    """
    import casadi as ca
    lam, kap, a, fl = P["lambda_x1"], P["kappa_x1"], P["a_x1"], P["x1_floor"]
    if not limits:
        return Shaping(surface=lambda x1: (sigma(x1, lam, kap, a, B), sigma_slope(x1, lam, kap, a, fl, B)),
                       switch=B.sign, h_arg=lambda s: s,
                       reach=lambda x1: S.phi(x1, lam, B))

    def surface(x1):
        ebar, debar = soft_saturation(x1, P["error_linear"], P["error_margin"])
        return sigma(ebar, lam, kap, a, B), sigma_slope(ebar, lam, kap, a, fl, B) * debar

    def reach(x1):
        ebar, debar = soft_saturation(x1, P["error_linear"], P["error_margin"])
        return S.phi(ebar, lam, B) * debar

    return Shaping(surface=surface, switch=lambda s: boundary_layer(s, P["position_boundary"]),
                   h_arg=lambda s: ca.fmin(ca.fabs(s), P["s_cap"]), reach=reach)
