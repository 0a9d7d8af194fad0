"""The rules that choose each gain and limit of the practical variant from the airframe and the requirements.

Each rule returns the value and its statement (written beside the value in the scenario).  Symbols are the
paper's; the loops' linear poles near the origin are (tau(x)/x -> 1/tanh(1), h(0) = 1, sat(s/eps) = s/eps):

* (53) s_omega' = -K0 tau(s_omega): the rate loop, pole K0/tanh(1);
* (50) s_omega = e_omega + k_eps eps with eps' = 1/2 e_omega: the attitude loop, pole k_eps/2;
* (40) u_f' = -gamma (u_f - u): the desired attitude's filter, pole gamma;
* (20) with P1: s' = -(k_s1/tanh(1) + K_s/eps_s) s: the velocity (sliding-variable) loop, pole ~K_s/eps_s;
* (14) on the surface: e_p' = -beta tau(e_p): the position loop, pole beta_M/tanh(1).

The reference is the paper's own gains (Section IV), which fly the paper's vehicle: a rule keeps a paper gain
unless the airframe's limit (:mod:`.bandwidth`, lowered by the model error) is lower; the disturbance
bound raises K_s above the paper's 1.5 when (23) asks for more; the boundary layer keeps the paper's
velocity-loop pole relative to the surface pole.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.numeric import tau
from ..verification.conditions import mu
from .bandwidth import HEADROOM_MAX, HEADROOM_SHARE, collective, thrust_headroom

__all__ = ["TANH1", "K_S_MARGIN", "PAPER", "VELOCITY_RATIO", "GAMMA_LAG_PHASE_DEG", "TILT_MAX_DEG",
           "LAMBDA_OMEGA", "LAMBDA_S", "LAMBDA_X1", "K_S1", "rate_gain", "attitude_gain", "filter_cutoff",
           "surface_gains", "reaching_gain", "boundary_layer", "integral", "thrust_headroom", "collective", "max_tilt",
           "attitude_rate_saturation", "attitude_s_saturation", "omega_d_dot_cutoff", "model_error_scale"]

TANH1 = math.tanh(1.0)
#: K_s is this factor above the bound delta_s/mu_s of (23)
K_S_MARGIN = 1.5
#: the paper's gains (Section IV), the reference design: it flies the paper's vehicle (bench/bench_practical.py).
#: A rule keeps a paper gain unless the airframe's limit is lower.
PAPER = {"K0": (67.5, 45.0, 45.0), "k_eps": 15.0, "gamma": 15.0, "K_s": 1.5, "beta_M": 3.0, "beta_m": 1.0,
         "lambda_beta": 2.0, "position_boundary": 0.1}
#: the paper's velocity-loop pole K_s/eps_s = 1.5/0.1 over its surface pole beta_M/tanh(1) = 3/tanh(1)
VELOCITY_RATIO = (PAPER["K_s"] / PAPER["position_boundary"]) / (PAPER["beta_M"] / TANH1)
#: degrees: the rotors' phase lag atan(gamma tau_m) at the cut-off of (40)
GAMMA_LAG_PHASE_DEG = 20.0
#: the largest tilt limit, degrees
TILT_MAX_DEG = 60.0
#: the paper's exponent gains (they satisfy (7), (17), (22) with a margin; Lemma 2.3 b) up to 8.13)
LAMBDA_OMEGA, LAMBDA_S, LAMBDA_X1, K_S1 = 3.0, 3.0, 3.0, 0.1
#: integral action (P10): its pole over the surface pole; its bound over the mass error's acceleration
INTEGRAL_RATIO, INTEGRAL_LIMIT_MARGIN = 1.0 / 3.0, 1.5
#: the integral's pole is at most gamma over this
INTEGRAL_GAMMA_DIVISOR = 20.0


def model_error_scale(error: float) -> float:
    """A loop whose gain the model error scales by up to (1 + error) keeps its margin at the bandwidth w/(1 + error)."""
    return 1.0 / (1.0 + error)


def rate_gain(k_rate: float):
    """K0 of (51)-(53), per axis: the paper's unless the rate loop's gain k (K0/tanh(1), the ``rate_pole`` of
    :class:`~.bandwidth.Bandwidths` lowered by the inertia error) is lower."""
    cap = TANH1 * k_rate
    K0 = tuple(min(k, cap) for k in PAPER["K0"])
    lim = "the paper's K_0 = diag(67.5, 45, 45)" if cap >= max(PAPER["K0"]) else (
        f"the paper's K_0 = diag(67.5, 45, 45) at most tanh(1) k = {cap:.4g}")
    return K0, f"(53) {lim}, k = {k_rate:.4g} 1/s the rate loop's gain"


def attitude_gain(w_att: float):
    """k_eps of (50): the paper's 15 unless the attitude bandwidth w_att is lower (eps' = 1/2 e_omega: pole k_eps/2)."""
    k = min(PAPER["k_eps"], 2.0 * w_att)
    return k, f"(50) the paper's k_eps = 15 at most 2 x the attitude bandwidth {w_att:.4g} rad/s (pole k_eps/2)"


def filter_cutoff(w_att: float, time_constant: float):
    """gamma of (40): the paper's 15 rad/s, at most the attitude bandwidth and at most tan(20 deg)/tau_m (the
    rotors lag the filtered attitude by at most 20 degrees at the cut-off)."""
    lag = math.tan(math.radians(GAMMA_LAG_PHASE_DEG)) / time_constant if time_constant > 0 else math.inf
    g = min(PAPER["gamma"], w_att, lag)
    which = "the paper's 15" if g == PAPER["gamma"] else ("the motor lag" if g == lag else "the attitude bandwidth")
    return g, (f"(40) {which}: min(15, attitude bandwidth {w_att:.4g}, tan({GAMMA_LAG_PHASE_DEG:g} deg)/tau_m = "
               f"{lag:.4g} for {1e3 * time_constant:g} ms) rad/s")


def surface_gains(w_pos: float):
    """beta_M, beta_m, lambda_beta of (15): the paper's (3, 1, 2), scaled down together when the position
    bandwidth w_pos is below the paper's surface pole beta_M/tanh(1) = 3.9 rad/s."""
    pole = min(PAPER["beta_M"] / TANH1, w_pos)
    r = pole / (PAPER["beta_M"] / TANH1)
    return (PAPER["beta_M"] * r, PAPER["beta_m"] * r, PAPER["lambda_beta"] * r,
            f"(14), (15): the paper's beta_M = 3 (surface pole 3.9 rad/s) at most the position bandwidth "
            f"{w_pos:.4g} rad/s; beta_m, lambda_beta scaled with it")


def reaching_gain(delta_s: float):
    """K_s of (20), (23): the paper's 1.5, at least K_S_MARGIN x delta_s/mu_s (mu_s = mu(lambda_s))."""
    m = mu(LAMBDA_S)
    k = max(PAPER["K_s"], K_S_MARGIN * delta_s / m)
    return k, f"(23) K_s = max(the paper's 1.5, {K_S_MARGIN:g} delta_s/mu_s = {K_S_MARGIN:g} x {delta_s:.4g}/{m:.4g})"


def boundary_layer(k_s: float, beta_M: float):
    """P1's eps_s: the velocity loop's pole K_s/eps_s is the paper's ratio VELOCITY_RATIO (3.85) times the surface
    pole beta_M/tanh(1) (the paper's 0.1 m/s with K_s = 1.5, beta_M = 3)."""
    w_vel = VELOCITY_RATIO * beta_M / TANH1
    return k_s / w_vel, (f"P1: eps_s = K_s/{w_vel:.4g}: the velocity loop's pole inside the layer, {VELOCITY_RATIO:.3g} x "
                         f"the surface pole (the paper's ratio: 1.5/0.1 against 3/tanh(1))")


def integral(beta_M: float, gamma: float, mass_error: float, force: float, g: float):
    """P10 (xi' = k_I^2 clamp(s), u0 - xi): inside the boundary layer s' = -w_vel s - (xi - d), so the integral
    settles with the pole p = k_I^2/w_vel (w_vel = VELOCITY_RATIO w_surf, the velocity loop's pole, w_surf =
    beta_M/tanh(1) the surface pole).  p = min(INTEGRAL_RATIO w_surf, gamma/INTEGRAL_GAMMA_DIVISOR): slower than
    the position loop and than the attitude chain that carries its correction (gamma of (40), which the motor lag
    limits: a faster integral made the Crazyflie's 72 ms lag oscillate in the design campaign).
    integral_limit = INTEGRAL_LIMIT_MARGIN x (the mass error's acceleration at hover e g + the force disturbance)."""
    w_surf = beta_M / TANH1
    w_vel = VELOCITY_RATIO * w_surf
    p = min(INTEGRAL_RATIO * w_surf, gamma / INTEGRAL_GAMMA_DIVISOR)
    k = math.sqrt(p * w_vel)
    lim = INTEGRAL_LIMIT_MARGIN * (mass_error * g + force)
    return k, lim, (f"P10: the integral's pole k_I^2/w_vel = {p:.3g} 1/s = min({INTEGRAL_RATIO:.3g} x the surface pole "
                    f"{w_surf:.4g}, gamma/{INTEGRAL_GAMMA_DIVISOR:g})",
                    f"P10: {INTEGRAL_LIMIT_MARGIN:g} x (mass error {mass_error:g} g + force {force:.3g}) m/s^2")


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
    """P9: s_omega saturated at S (linear S/2, margin S/2) with K0 tau(S) = alpha, the roll/pitch authority (rad/s^2,
    with the inertia error): the reaching torque may use the rotors' authority and no more (S at most 10)."""
    lo, hi = 0.0, 10.0
    if K0 * float(tau(hi, LAMBDA_OMEGA)) <= alpha:
        lo = hi
    else:
        for _ in range(100):
            m = 0.5 * (lo + hi)
            lo, hi = (m, hi) if K0 * float(tau(m, LAMBDA_OMEGA)) <= alpha else (lo, m)
    S = lo
    return S / 2.0, S / 2.0, (f"P9: the reaching torque K0 tau(s_omega) stays within the roll/pitch authority "
                              f"{alpha:.4g} rad/s^2 (s_omega saturated at {S:.3g} rad/s)")


def omega_d_dot_cutoff(gamma: float):
    """omega_d' filter: a third of gamma (the paper vehicle's practical scenario: 5 rad/s with gamma = 15)."""
    return gamma / 3.0, "omega_d' low-pass at gamma/3: the slow part of omega_d' (as paper_vehicle_practical)"
