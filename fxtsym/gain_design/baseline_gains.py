"""The baselines' gains from the vehicle: the same bandwidths as the flight-ready variant's design.

Not hand-tuned per vehicle: every gain and limit of the cascaded baseline (:mod:`fxtsym.baselines.cascaded`)
and of the geometric baseline as flown (``[geometric] form = "flown"``, :mod:`fxtsym.baselines.geometric`)
is a stated function of the loop bandwidths of :func:`fxtsym.gain_design.bandwidth.bandwidths` (position
w_p, attitude w_a, rate w_r, rad/s: from the thrust margin, the torque authority, the motor lag and the
control rate) and of the vehicle (mass, inertia, the rotors' hover authority
:func:`fxtsym.gain_design.bandwidth.hover_authority`).  The rules:

Shared limits, by the flight-ready variant's own rules (:func:`fxtsym.gain_design.bandwidth.thrust_headroom` and
:func:`fxtsym.gain_design.rules.max_tilt`: P4's headroom and tilt limit).  With them a_xy = g tan(max_tilt) is
the largest horizontal acceleration and a_z the smaller vertical margin of the collective range with
headroom, (T_hi - m g)/m and (m g - T_lo)/m.

Cascaded (PX4's loops; damping :data:`ZETA`):

* position P: pos_p = w_p/(2 zeta); velocity P: vel_p = 2 zeta w_p, so the two loops have the characteristic
  polynomial s^2 + 2 zeta w_p s + w_p^2 (natural frequency w_p, damping zeta);
* velocity I: vel_i = vel_p w_p / :data:`INTEGRAL_SEPARATION` (the integral's zero a fifth of the loop's
  bandwidth); D: vel_d = 0 (the motor lag and noise; PX4's default D is small);
  vel_int_limit = (a_xy, a_xy, a_z)/2;
* speed limits: vel_max_xy = 2 a_xy/w_p, vel_max_z = 2 a_z/w_p (the speed from which the limited
  acceleration stops the vehicle in 2/w_p);
* attitude P: att_p = (w_a, w_a, w_a / SEPARATION) with yaw_weight = :data:`YAW_WEIGHT` (PX4's
  MC_YAW_WEIGHT default): yaw, the mixer's lowest priority, one cascade step slower;
  rate_max = sqrt(2) att_p (the rate the P loop asks for at a 90 degree error);
* rate P: rate_p = k_r, the design's ``rate_pole`` (the loop alpha = rate_p e_w is k_r/s, through the motor
  lag and the sampling delay: the gain whose crossover is the rate bandwidth w_r);
  rate I: rate_i = rate_p w_a / INTEGRAL_SEPARATION; D: rate_d = 0; rate_int_limit =
  :data:`RATE_INTEGRAL_SHARE` of the hover authority alpha_x, alpha_y, alpha_z (PX4's MC_RR_INT_LIM);
  derivative_cutoff = w_r (used only by a nonzero D).

Geometric as flown (Lee's law with the same bandwidths):

* k_x/m = w_p^2, k_v/m = 2 zeta w_p (the position loop s^2 + 2 zeta w_p s + w_p^2);
* k_R = J_xy w_a^2, k_Omega = 2 zeta_a J_xy w_a with J_xy = max(J_xx, J_yy) and zeta_a = :data:`ZETA_ATTITUDE`;
* k_i/m = w_p^3 / INTEGRAL_SEPARATION (the PID's integral zero k_i/k_x a fifth of w_p; the third-order loop
  s^3 + k_v/m s^2 + k_x/m s + k_i/m is Hurwitz since k_v k_x / m^2 = 2 zeta w_p^3 > k_i/m), integral_limit = a_xy/2;
* position_error_max = a_xy/(k_x/m) (where the P term alone reaches the horizontal acceleration limit);
* reference_derivative_cutoff and desired_rates as the [25] scenario's (200 rad/s, "model").
"""
from __future__ import annotations

import math

__all__ = ["cascaded_gains", "geometric_gains", "design_gains", "limits", "ZETA",
           "ZETA_ATTITUDE", "INTEGRAL_SEPARATION", "SEPARATION", "YAW_WEIGHT", "RATE_INTEGRAL_SHARE"]

#: damping of the position loops
ZETA = 0.7
#: damping of the geometric attitude loop
ZETA_ATTITUDE = 1.0
#: an integral's zero sits this many times below the bandwidth of the loop around it
INTEGRAL_SEPARATION = 5.0
#: the cascade's separation (yaw one step slower than roll/pitch)
SEPARATION = 3.0
#: PX4's MC_YAW_WEIGHT default
YAW_WEIGHT = 0.4
#: the rate integral's bound as a share of the hover authority (PX4's MC_RR_INT_LIM default 0.3)
RATE_INTEGRAL_SHARE = 0.3


def limits(vehicle) -> tuple[float, float]:
    """(max_tilt_deg, thrust_headroom) by the flight-ready variant's rules (P4)."""
    from .bandwidth import thrust_headroom
    from .rules import max_tilt
    if vehicle.rotors is None:
        raise ValueError("the baselines' gains need [vehicle.rotors] (the thrust margin)")
    h, _ = thrust_headroom(vehicle)
    return max_tilt(vehicle, h)[0], h


def _accelerations(vehicle):
    """(a_xy, a_z): the largest horizontal acceleration under the tilt limit and the smaller vertical margin of
    the collective range with headroom (m/s^2)."""
    from .bandwidth import collective
    tilt, h = limits(vehicle)
    t_lo, t_hi = collective(vehicle, h)
    w = vehicle.mass * vehicle.gravity
    a_z = min(t_hi - w, w - t_lo) / vehicle.mass
    return vehicle.gravity * math.tan(math.radians(tilt)), a_z


def cascaded_gains(vehicle, bw, authority) -> dict:
    """The ``[cascaded]`` section (keys as the scenario's) for a vehicle, its bandwidths ``bw`` (``position``,
    ``attitude``, ``rate`` in rad/s) and its hover authority (``alpha_x``, ``alpha_y``, ``alpha_z`` in rad/s^2)."""
    wp, wa, wr = float(bw.position), float(bw.attitude), float(bw.rate)
    kr = float(getattr(bw, "rate_pole", wr))
    a_xy, a_z = _accelerations(vehicle)
    tilt, h = limits(vehicle)
    vel_p = 2 * ZETA * wp
    att_p = [wa, wa, wa / SEPARATION]
    return {
        "pos_p": [wp / (2 * ZETA)] * 3, "vel_p": [vel_p] * 3, "vel_i": [vel_p * wp / INTEGRAL_SEPARATION] * 3,
        "vel_d": [0.0] * 3, "vel_int_limit": [a_xy / 2, a_xy / 2, a_z / 2],
        "vel_max_xy": 2 * a_xy / wp, "vel_max_z": 2 * a_z / wp,
        "max_tilt_deg": tilt, "thrust_headroom": h,
        "att_p": att_p, "yaw_weight": YAW_WEIGHT, "rate_max": [math.sqrt(2) * g for g in att_p],
        "rate_p": [kr] * 3, "rate_i": [kr * wa / INTEGRAL_SEPARATION] * 3, "rate_d": [0.0] * 3,
        "rate_int_limit": [RATE_INTEGRAL_SHARE * float(authority[f"alpha_{a}"]) for a in "xyz"],
        "derivative_cutoff": wr,
    }


def geometric_gains(vehicle, bw) -> dict:
    """The ``[geometric]`` section of the form as flown (keys as the scenario's) for a vehicle and its bandwidths."""
    wp, wa = float(bw.position), float(bw.attitude)
    a_xy, _ = _accelerations(vehicle)
    tilt, h = limits(vehicle)
    J = vehicle.inertia
    j_xy = max(J[0][0], J[1][1])
    kx = wp * wp
    return {
        "form": "flown", "k_x_per_mass": kx, "k_v_per_mass": 2 * ZETA * wp, "k_R": j_xy * wa * wa,
        "k_Omega": 2 * ZETA_ATTITUDE * j_xy * wa, "reference_derivative_cutoff": 200.0, "desired_rates": "model",
        "position_error_max": a_xy / kx, "max_tilt_deg": tilt, "thrust_headroom": h,
        "k_i_per_mass": wp ** 3 / INTEGRAL_SEPARATION, "integral_limit": a_xy / 2,
    }


def design_gains(vehicle, control_rate_hz: float, variant: str) -> dict:
    """The section of ``variant`` ("cascaded" or "geometric") from :func:`fxtsym.gain_design.bandwidth.bandwidths`."""
    from .bandwidth import bandwidths, hover_authority
    bw = bandwidths(vehicle, control_rate_hz)
    if variant == "cascaded":
        return cascaded_gains(vehicle, bw, hover_authority(vehicle))
    if variant == "geometric":
        return geometric_gains(vehicle, bw)
    raise ValueError(f"variant={variant!r}: the baselines' gains are for 'cascaded' or 'geometric'")


#: the rule of each key, for the designed scenario's comments
RULES = {
    "pos_p": "w_p/(2 zeta)", "vel_p": "2 zeta w_p", "vel_i": "vel_p w_p/5 (integral zero at w_p/5)",
    "vel_d": "0 (motor lag, noise)", "vel_int_limit": "(a_xy, a_xy, a_z)/2", "vel_max_xy": "2 a_xy/w_p",
    "vel_max_z": "2 a_z/w_p", "max_tilt_deg": "P4's tilt rule (flight-ready variant)",
    "thrust_headroom": "P4's headroom rule (flight-ready variant)", "att_p": "(w_a, w_a, w_a/3)",
    "yaw_weight": "PX4's MC_YAW_WEIGHT default", "rate_max": "sqrt(2) att_p", "rate_p": "the design's rate pole",
    "rate_i": "rate_p w_a/5", "rate_d": "0 (motor lag, noise)", "rate_int_limit": "0.3 x the hover authority",
    "derivative_cutoff": "w_r", "form": "as flown", "k_x_per_mass": "w_p^2", "k_v_per_mass": "2 zeta w_p",
    "k_R": "J_xy w_a^2", "k_Omega": "2 J_xy w_a", "reference_derivative_cutoff": "as [25]'s scenario",
    "desired_rates": "as [25]'s scenario", "position_error_max": "a_xy/(k_x/m)", "k_i_per_mass": "w_p^3/5",
    "integral_limit": "a_xy/2",
}


def with_baseline(base, variant: str):
    """The design ``base`` (a :class:`fxtsym.gain_design.Design` of the flight-ready variant, for the same vehicle and
    requirements) with its controller replaced by the baseline ``variant`` ("cascaded", or "geometric" as
    flown), whose section comes from :func:`design_gains`; the rule of each new value in ``rules``."""
    import dataclasses
    import tomllib

    from ..scenarios.loader import from_dict
    scn = base.scenario
    sec = "cascaded" if variant == "cascaded" else "geometric"
    gains = design_gains(scn.vehicle, scn.simulation.control_rate, variant)
    data = tomllib.loads(scn.to_toml())
    data["controller"] = {"variant": variant}
    data[sec] = gains
    out = from_dict(data, f"<design of {scn.name}, variant {variant}>")
    rules = dict(base.rules)
    rules[("controller", "variant")] = f"the baseline {variant!r} (fxtsym.gain_design.baseline_gains)"
    rules.update({(sec, k): f"baseline: {RULES[k]}" for k in gains})
    return dataclasses.replace(base, scenario=out, rules=rules)
