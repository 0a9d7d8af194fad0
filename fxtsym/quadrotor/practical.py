"""The flight-ready ("practical") variant of the controller: the paper's laws with named, bounded deviations.

The paper's law as printed cannot fly a real airframe: sign(s) in (20) makes u, and with it the
thrust and the desired rate omega_d, switch at the control rate; tau and h grow like |e_p|^9 for
large errors; the torque it asks for exceeds what four rotors can give by two orders of magnitude.
This module defines what replaces what.  Each deviation is configurable in the scenario
(``[practical]``) and is the identity wherever its limit is not active, so that inside that region
the law is exactly the paper's (P10 adds a term, off by default):

=====  =======================================================  ===============================================
 id    deviation                                                where it is the paper's law exactly
=====  =======================================================  ===============================================
 P1    sign(s) of (20) -> sat(s/eps_s), boundary layer width     |s_i| >= eps_s (sign), i.e. outside the layer
       eps_s = ``position_boundary`` (m/s)
 P2    e_pi in (14), (20) -> ebar_i = C^1 saturation of e_pi     |e_pi| <= ``error_linear``; |ebar| < linear +
       (linear region r, margin w); phi -> phi(ebar) ebar'       ``error_margin`` always
       (the exact derivative of tau(ebar(e)))
 P3    h(s) of (21) -> h(min(|s|, s_cap))                        |s_i| <= ``s_cap``
 P4    u0 -> limited u0: vertical component in the collective    no limit active
       range of the rotors (with ``thrust_headroom`` kept for
       torque), horizontal part |u0_xy| <= u0_z tan(max_tilt)
       and |u0| <= u_max (vertical first)
 P5    (39) u = R_df R_b' u0 -> u = u0 (``desired_input``)       R_b = R_df; "paper39" keeps (39)
 P6    thrust m |u| (38) -> m (u0 . z_b), clamped to the         z_b = z_bd; "norm" keeps m |u|
       collective range (``thrust``)
 P7    k_eps eps in (50) -> C^1 saturation of its length (linear  |k_eps eps| <= ``attitude_rate_linear``
       region ``attitude_rate_linear``, margin ``..._margin``);
       k_eps eps' in (51) -> its exact derivative J eps', so (53)
       still holds
 P8    torque (51) and thrust -> the wrench the rotors can give, the command is feasible for the rotors
       by the mixer's priority (:mod:`.mixer`: thrust, then
       roll/pitch, then yaw)
 P9    s_omega,i in tau0 of (52) -> its C^1 saturation (linear   |s_omega,i| <= ``attitude_s_linear``
       region ``attitude_s_linear``, margin ``..._margin``):
       the reaching torque K0 tau(.) stays near the rotors'
       authority instead of growing like |s_omega|^2.7
 P10   u0 -> u0 - xi: integral action on the sliding variable    ``integral_gain`` = 0 (the default: xi stays 0);
       s of (14), xi' = k_I^2 clamp(s, -s_cap, s_cap), |xi_i|     otherwise the paper's law (with P1-P9) plus
       <= ``integral_limit`` (anti-windup: the state is clamped,  that term, everywhere
       and s only as far as P3's cap); k_I = ``integral_gain``
=====  =======================================================  ===============================================

Why (P10): the law has no integral action, so a constant disturbance the switching term rejects only
inside its boundary layer (P1), or a controller mass off from the plant's (the thrust m_c (u0 . z_b)
gives the acceleration (m_c/m) u0), leaves a steady error: inside the layer s' = -a s + d for a
residual constant acceleration d, and s settles at d/a, e_p at about tau^-1(d/(a beta)).  With
xi' = k_I^2 s and u0 - xi the loop on s is s'' + a s' + k_I^2 s = 0 (a PI on s; natural frequency
k_I, stable for every k_I > 0), so s -> 0, e_p -> 0 and xi -> d: a -30% mass error needs
xi_z = g (1/0.7 - 1) = 4.2 m/s^2, which sets the size of ``integral_limit`` with the wind's.  The
integral state starts at 0 at reset.

Why (P5, P6): (39) rotates the desired thrust direction by the attitude error, so after a large
tilt the desired attitude turns away from upright instead of back to it; m |u| pushes with full
thrust in whatever direction the body points (downwards when upside down).  Projecting u0 on the
actual body axis is the standard choice of geometric controllers (Lee et al., the paper's [25]).
"""
from __future__ import annotations

import math

import casadi as ca

from ..core import scalar as S
from ..core.general import Shaping
from ..core.limits import boundary_layer, clip_norm, soft_saturation, soft_saturation_vec
from .mixer import prioritized_mix

__all__ = ["position_shaping", "limit_acceleration", "collective_range", "attitude_surface", "attitude_reach",
           "feasible_wrench", "integral_term", "integral_step", "STATE",
           "PARAMS", "UNITS"]

#: the practical variant's parameters (LAYOUT order; appended to the paper's) with their units
PARAMS = (
    ("position_boundary", 1), ("error_linear", 1), ("error_margin", 1), ("s_cap", 1),
    ("thrust_headroom", 1), ("max_tilt", 1), ("attitude_rate_linear", 1), ("attitude_rate_margin", 1),
    ("use_eq39", 1), ("thrust_norm", 1), ("attitude_s_linear", 1), ("attitude_s_margin", 1),
    ("integral_gain", 1), ("integral_limit", 1),
)
#: the practical variant's state (LAYOUT order; appended to the paper's)
STATE = (("integral", 3),)
UNITS = {
    "integral": "m/s^2, the integral action's acceleration xi (P10), subtracted from u0",
    "position_boundary": "m/s, boundary layer of sign(s) in (20) (P1)",
    "error_linear": "m, |e_p,i| up to which (14), (20) use e_p unchanged (P2)",
    "error_margin": "m, smooth saturation margin beyond error_linear (P2)",
    "s_cap": "m/s, h(s) of (21) evaluated at min(|s|, s_cap) (P3)",
    "thrust_headroom": "fraction of (f_max - f_min) per rotor kept free for torque (P4)",
    "max_tilt": "rad, largest angle of u0 from the vertical (P4)",
    "attitude_rate_linear": "rad/s, |k_eps eps| up to which (50) is unchanged (P7)",
    "attitude_rate_margin": "rad/s, smooth saturation margin of k_eps eps (P7)",
    "use_eq39": "1: u = R_df R_b' u0 as (39); 0: u = u0 (P5)",
    "thrust_norm": "1: thrust m |u| as (38); 0: m (u0 . z_b) (P6)",
    "attitude_s_linear": "rad/s, |s_omega,i| up to which tau0 of (52) is unchanged (P9)",
    "attitude_s_margin": "rad/s, smooth saturation margin of s_omega in (52) (P9)",
    "integral_gain": "1/s, rate of the integral of the position error's surface (P10; 0: off)",
    "integral_limit": "m/s^2, bound of the integral's acceleration contribution (P10, anti-windup)",
}


def position_shaping(P, B) -> Shaping:
    """The substitutions P1-P3 in (14), (20), from the parameter fields ``P``."""
    lam = P["lambda_x1"]

    def surface(x1):
        ebar, debar = soft_saturation(x1, P["error_linear"], P["error_margin"])
        return S.tau(ebar, lam, B), S.phi(ebar, lam, B) * debar

    return Shaping(surface=surface,
                   switch=lambda s: boundary_layer(s, P["position_boundary"]),
                   h_arg=lambda s: ca.fmin(ca.fabs(s), P["s_cap"]))


def collective_range(P):
    """(T_lo, T_hi): the collective thrust range (N) the position loop may ask for (P4):
    max_i (f_min + h (f_max - f_min))/b_i .. min_i (f_max - h (f_max - f_min))/b_i, h = thrust_headroom and
    b = B e_1 the rotor thrusts of a unit collective thrust (:mod:`.mixer`); for the '+' and 'x' layouts
    (b_i = 1/n) n (f_min + h ..) .. n (f_max - h ..)."""
    room = P["rotor_thrust_max"] - P["rotor_thrust_min"]
    h = P["thrust_headroom"] * room
    n = P["rotor_x"].numel()
    b = [ca.fmax(P["rotor_pinv"][i], 1e-12) for i in range(n)]
    lo, hi = (P["rotor_thrust_min"] + h) / b[0], (P["rotor_thrust_max"] - h) / b[0]
    for i in range(1, n):
        lo, hi = ca.fmax(lo, (P["rotor_thrust_min"] + h) / b[i]), ca.fmin(hi, (P["rotor_thrust_max"] - h) / b[i])
    return lo, hi


def limit_acceleration(u0, P):
    """P4: u0 (specific force, m/s^2, gravity included) limited, vertical component first.

    u0_z in [T_lo/m, T_hi/m]; then |u0_xy| <= min(u0_z tan(max_tilt), sqrt(u_max^2 - u0_z^2)),
    u_max = T_hi/m, direction kept.  Continuous in u0; the identity when no limit is active.
    """
    lo, hi = collective_range(P)
    uz_min, u_max = lo / P["mass"], hi / P["mass"]
    uz = ca.fmin(ca.fmax(u0[2], uz_min), u_max)
    h_max = ca.fmax(ca.fmin(uz * ca.tan(P["max_tilt"]), ca.sqrt(ca.fmax(u_max * u_max - uz * uz, 0.0))), 0.0)
    uxy = clip_norm(u0[0:2], h_max)
    return ca.vertcat(uxy, uz)


def thrust_command(u, u0, R_b, P):
    """P6: m |u| (38) when ``thrust_norm`` is 1; else m (u0 . z_b) clamped to the collective range."""
    lo, hi = collective_range(P)
    projected = ca.fmin(ca.fmax(P["mass"] * ca.dot(u0, R_b[:, 2]), lo), hi)
    return ca.if_else(P["thrust_norm"] > 0.5, P["mass"] * ca.norm_2(u), projected)


def integral_term(xi, P):
    """P10: the integral's acceleration contribution (m/s^2), the state xi clamped to +-integral_limit (it is
    subtracted from u0 before P4)."""
    lim = P["integral_limit"]
    return ca.fmin(ca.fmax(xi, -lim), lim)


def integral_step(xi, s, dt, P):
    """P10: xi after one step of xi' = k_I^2 clamp(s, -s_cap, s_cap) (forward Euler), clamped to +-integral_limit;
    k_I = ``integral_gain`` (0: xi stays 0), s_cap of P3."""
    k, cap = P["integral_gain"], P["s_cap"]
    rate = k * k * ca.fmin(ca.fmax(s, -cap), cap)
    return integral_term(integral_term(xi, P) + dt * rate, P)


def attitude_surface(P):
    """P7: eps -> sigma(eps), the C^1 saturation of the length of k_eps eps; sigma = k_eps eps inside."""
    def sigma(eps):
        return soft_saturation_vec(P["k_eps"] * eps, P["attitude_rate_linear"], P["attitude_rate_margin"])
    return sigma


def attitude_reach(P):
    """P9: s -> the C^1 saturation of s_omega,i before tau of (52): the identity for |s| <= attitude_s_linear."""
    def reach(s):
        return soft_saturation(s, P["attitude_s_linear"], P["attitude_s_margin"])[0]
    return reach


def feasible_wrench(thrust, torque, P):
    """P8: the wrench the rotors realise for the command, by the mixer's priority (:func:`.mixer.prioritized_mix`)."""
    m = prioritized_mix(thrust, torque, P["rotor_x"], P["rotor_y"], P["rotor_yaw"], P["rotor_pinv"],
                        P["rotor_thrust_min"], P["rotor_thrust_max"], P["rotor_k_f"])
    w = m["wrench"]
    return w[0], w[1:4]


def degrees(rad: float) -> float:
    return rad * 180.0 / math.pi
