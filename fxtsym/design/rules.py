"""The rules that choose each gain and limit of the practical variant from the airframe and the requirements.

Each rule returns the value and its statement (written beside the value in the scenario).  Symbols are the
paper's; the loops' linear poles near the origin are (tau(x)/x -> 1/tanh(1), h(0) = 1, sat(s/eps) = s/eps):

* (53) s_omega' = -K0 tau(s_omega): the rate loop, pole K0/tanh(1);
* (50) s_omega = e_omega + k_eps eps with eps' = 1/2 e_omega: the attitude loop, pole k_eps/2;
* (40) u_f' = -gamma (u_f - u): the desired attitude's filter, pole gamma;
* (20) with P1: s' = -(k_s1/tanh(1) + K_s/eps_s) s: the velocity (sliding-variable) loop, pole ~K_s/eps_s;
* (14) on the surface: e_p' = -beta tau(e_p): the position loop, pole beta_M/tanh(1).
"""
from __future__ import annotations

import math

import numpy as np

from ..core.numeric import tau
from ..verify.conditions import mu
from .bandwidth import HEADROOM_MAX, HEADROOM_SHARE, collective, thrust_headroom

__all__ = ["TANH1", "K_S_MARGIN", "SURFACE_RATIO", "HEADROOM_SHARE", "HEADROOM_MAX", "TILT_MAX_DEG",
           "LAMBDA_OMEGA", "LAMBDA_S", "LAMBDA_X1", "K_S1", "rate_gain", "attitude_gain", "filter_cutoff",
           "surface_gains", "reaching_gain", "boundary_layer", "thrust_headroom", "collective", "max_tilt",
           "attitude_rate_saturation", "attitude_s_saturation", "omega_d_dot_cutoff", "model_error_scale"]

TANH1 = math.tanh(1.0)
#: K_s is this factor above the bound delta_s/mu_s of (23)
K_S_MARGIN = 1.5
#: the surface pole beta_M/tanh(1) is this fraction of the velocity loop's pole K_s/eps_s
SURFACE_RATIO = 0.5
#: the largest tilt limit, degrees
TILT_MAX_DEG = 60.0
#: the paper's exponent gains (they satisfy (7), (17), (22) with a margin; Lemma 2.3 b) up to 8.13)
LAMBDA_OMEGA, LAMBDA_S, LAMBDA_X1, K_S1 = 3.0, 3.0, 3.0, 0.1


def model_error_scale(error: float) -> float:
    """A loop whose gain the model error scales by up to (1 + error) keeps its margin at the bandwidth w/(1 + error)."""
    return 1.0 / (1.0 + error)


def rate_gain(k_rate: float):
    """K0 (each axis) of (51)-(53) from the rate loop's gain k (:class:`~.bandwidth.Bandwidths` ``rate_pole``):
    K0/tanh(1) = k."""
    return TANH1 * k_rate, f"(53) rate-loop gain K0/tanh(1) = {k_rate:.4g} 1/s"


def attitude_gain(w_att: float):
    """k_eps of (50) from the attitude bandwidth: eps' = 1/2 e_omega, so the pole is k_eps/2 = w_att."""
    return 2.0 * w_att, f"(50) attitude pole k_eps/2 = {w_att:.4g} rad/s, the attitude bandwidth"


def filter_cutoff(w_att: float, time_constant: float):
    """gamma of (40): the attitude bandwidth (the desired attitude moves no faster than the attitude loop
    follows it through the rotors' lag, which limits that bandwidth), at least 3x the position loop's."""
    g = w_att
    return g, (f"(40) gamma = the attitude bandwidth {w_att:.4g} rad/s (motor lag {1e3 * time_constant:g} ms "
               f"enters through it)")


def surface_gains(w_vel: float):
    """beta_M, beta_m, lambda_beta of (15): surface pole beta_M/tanh(1) = SURFACE_RATIO x the velocity pole;
    beta_m = beta_M/2; lambda_beta = the surface pole (beta within 14% of beta_M after two of its time constants)."""
    pole = SURFACE_RATIO * w_vel
    bM = TANH1 * pole
    return (bM, bM / 2.0, pole,
            f"(14), (15): surface pole beta_M/tanh(1) = {pole:.4g} rad/s = {SURFACE_RATIO:g} x the velocity loop's "
            f"{w_vel:.4g} rad/s")


def reaching_gain(delta_s: float):
    """K_s of (20), (23): K_S_MARGIN x delta_s/mu_s (mu_s = mu(lambda_s))."""
    m = mu(LAMBDA_S)
    k = K_S_MARGIN * delta_s / m
    return k, f"(23) K_s = {K_S_MARGIN:g} delta_s/mu_s = {K_S_MARGIN:g} x {delta_s:.4g}/{m:.4g} m/s^2"


def boundary_layer(k_s: float, w_vel: float):
    """P1's eps_s: the layer in which the reaching term K_s sat(s/eps_s) is linear with slope w_vel."""
    return k_s / w_vel, f"P1: eps_s = K_s/w_vel so the velocity loop's pole inside the layer is {w_vel:.4g} rad/s"


def max_tilt(vehicle, h: float):
    """P4's tilt limit: the tilt at which the top of the collective range still holds the weight,
    acos(m g / T_hi), at most TILT_MAX_DEG."""
    _, hi = collective(vehicle, h)
    W = vehicle.mass * vehicle.gravity
    deg = min(TILT_MAX_DEG, math.degrees(math.acos(min(1.0, W / hi))))
    return deg, (f"P4: acos(m g/T_hi) = acos({W:.4g}/{hi:.4g} N) (altitude held at full tilt), at most "
                 f"{TILT_MAX_DEG:g} deg; lateral acceleration up to {vehicle.gravity * math.tan(math.radians(deg)):.3g} m/s^2")


def attitude_rate_saturation(k_eps: float, angle: float):
    """P7: |k_eps eps| linear up to the rate it asks at a tilt error ``angle`` (eps ~ angle/2), margin half that."""
    lin = k_eps * angle / 2.0
    return lin, lin / 2.0, f"P7: k_eps eps unchanged up to a {angle:g} rad error ({lin:.3g} rad/s), margin half that"


def attitude_s_saturation(K0: float, alpha: float):
    """P9: s_omega saturated at S (linear S/2, margin S/2) with K0 tau(S) = the roll/pitch authority alpha
    (rad/s^2), at most 1 (then K0 tau(1) = K0)."""
    if K0 * float(tau(1.0, LAMBDA_OMEGA)) <= alpha:
        S = 1.0
    else:
        lo, hi = 0.0, 1.0
        for _ in range(100):
            m = 0.5 * (lo + hi)
            lo, hi = (m, hi) if K0 * float(tau(m, LAMBDA_OMEGA)) <= alpha else (lo, m)
        S = lo
    return S / 2.0, S / 2.0, (f"P9: the reaching torque K0 tau(s_omega) stays within the roll/pitch authority "
                              f"{alpha:.4g} rad/s^2 (s_omega saturated at {S:.3g} rad/s)")


def omega_d_dot_cutoff(gamma: float):
    """omega_d' filter: a third of gamma (the paper vehicle's practical scenario: 5 rad/s with gamma = 15)."""
    return gamma / 3.0, "omega_d' low-pass at gamma/3: the slow part of omega_d' (as paper_vehicle_practical)"
