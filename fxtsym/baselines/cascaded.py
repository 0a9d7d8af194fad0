"""The cascaded baseline: the controller the PX4 and Crazyflie flight stacks fly (variant ``"cascaded"``).

Four loops, each the structure of PX4's multicopter controllers (``mc_pos_control``'s
``PositionControl``, ``mc_att_control``'s ``AttitudeControl``, ``mc_rate_control``'s ``RateControl``;
BSD-3, read for the structure), written in fxtsym's frame (world z up, thrust along +z_b, so PX4's
NED signs of the vertical axis are flipped; thrust in N and torque in N m instead of PX4's
normalised units: the rate loop's output is an angular acceleration, multiplied by the model's J):

1. **Position P** (``_positionControl``): v_sp = v_d + K_p (p_d - p), the horizontal part limited to
   ``vel_max_xy`` with the position term given priority over the feed-forward v_d (PX4's
   ``ControlMath::constrainXY``), the vertical part clamped to +-``vel_max_z``.
2. **Velocity PID** (``_velocityControl``, ``_accelerationControl``):
   a_sp = a_d + K_vp e + i - K_vd v_dot (e = v_sp - v, i the integral, v_dot the measured velocity's
   filtered backward difference, cut-off ``derivative_cutoff``).  The thrust direction
   b3 = (a_sp,x, a_sp,y, g)/|.|, tilted at most ``max_tilt`` from the vertical (``limitTilt``); the
   collective thrust m (a_sp,z + g)/(b3 . e3) along it; then the vertical thrust clamped to the
   rotors' collective range (with ``thrust_headroom``, :func:`fxtsym.quadrotor.practical.collective_range`)
   and the horizontal thrust limited to sqrt(T_hi^2 - T_z^2): **vertical priority**.  Anti-windup:
   vertically, the integral stops where the vertical thrust is clamped and the error pushes further
   (PX4's conditional integration); horizontally, tracking anti-windup with gain 2/K_vp,x on the
   acceleration the limit removed (Rundqwist 1990, as PX4).  The integral is clamped to
   +-``vel_int_limit`` (m/s^2) besides.
3. **Attitude P, reduced attitude** (``AttitudeControl::update``; Brescianini, Hehn, D'Andrea,
   "Nonlinear quadrocopter attitude control", ETH 2013): the desired attitude q_d from the thrust
   direction and psi_d (``bodyzToAttitude``); the reduced attitude q_red = q(e_z -> e_z,d) q, the
   shortest rotation that aligns the thrust axis; the yaw part of q_red^-1 q_d scaled by
   ``yaw_weight`` (roll and pitch first); q_e = q^-1 q_d' with q_e,0 >= 0 and
   omega_sp = 2 imag(q_e) . (K_att,x, K_att,y, K_att,z / yaw_weight) + R' e3 psi_d' (the yaw-rate
   feed-forward), each clamped to +-``rate_max``.  Near a half turn of the thrust axis
   (1 + e_z . e_z,d < 1e-5) the full attitude q_d is used, as PX4 does.
4. **Rate PID** (``RateControl``): alpha = K_rp (omega_sp - omega) + i_w - K_rd omega_dot_f,
   torque = J alpha.  Anti-windup as PX4: the integral of an axis stops growing in the direction in
   which the rotors saturate that axis (here: the mixer's feasible torque of this very step, where
   PX4 uses the allocator's flags of the previous one), its gain is scaled by
   max(0, 1 - (e/400 deg/s)^2), and it is clamped to +-``rate_int_limit`` (rad/s^2).

The command's thrust and torque are the wrench the rotors give by the mixer's priority (as the
practical variant's P8, :func:`fxtsym.quadrotor.practical.feasible_wrench`), ``demand`` the wrench
asked for.  Gains: :mod:`fxtsym.gain_design.baseline_gains` (from the vehicle's bandwidths); the scenario's
``[cascaded]`` section holds them.  Every input is clamped to :data:`ENVELOPE` and every division is
guarded, so every finite input gives finite outputs in double and float.
"""
from __future__ import annotations

import math

import casadi as ca

from ..core.limits import clip_norm
from ..core.so3 import quat_conj, quat_mul, quat_normalize, quat_to_rot, rot_to_quat
from ..quadrotor import controller as _qc
from ..quadrotor import practical as _pr
from ..quadrotor.rules import P as _P, Rule as _Rule

__all__ = ["VARIANT", "LAYOUT", "ENVELOPE", "UNITS", "PARAM_RULES", "GAINS", "layout", "layout_for", "variant_of",
           "build_step", "build_reset", "build_mix", "default_params", "params_vector", "body_z_to_rotation",
           "limit_tilt", "constrain_xy", "reduced_attitude_error"]

VARIANT = "cascaded"

#: the gains and limits of ``[cascaded]`` (scenario key -> (layout size, unit))
GAINS = {
    "pos_p": (3, "1/s, position P gain (x, y, z)"),
    "vel_p": (3, "1/s, velocity P gain (acceleration per m/s of error)"),
    "vel_i": (3, "1/s^2, velocity integral gain"),
    "vel_d": (3, "-, velocity D gain on the measured acceleration"),
    "vel_int_limit": (3, "m/s^2, bound of the velocity integral"),
    "vel_max_xy": (1, "m/s, horizontal speed limit of the velocity setpoint"),
    "vel_max_z": (1, "m/s, vertical speed limit of the velocity setpoint"),
    "max_tilt": (1, "rad, largest tilt of the thrust direction"),
    "thrust_headroom": (1, "fraction of (f_max - f_min) per rotor kept free for torque"),
    "att_p": (3, "1/s, attitude P gains (roll, pitch, yaw)"),
    "yaw_weight": (1, "-, weight of the yaw error in the reduced attitude (0..1)"),
    "rate_max": (3, "rad/s, body-rate setpoint limits"),
    "rate_p": (3, "1/s, rate P gain (angular acceleration per rad/s of error)"),
    "rate_i": (3, "1/s^2, rate integral gain"),
    "rate_d": (3, "-, rate D gain on the measured angular acceleration"),
    "rate_int_limit": (3, "rad/s^2, bound of the rate integral"),
    "derivative_cutoff": (1, "rad/s, low-pass of the D terms' backward differences"),
}

LAYOUT = {
    "params": [("mass", 1), ("gravity", 1), ("inertia", 9)] + [(k, n) for k, (n, _) in GAINS.items()],
    "state": [("vel_int", 3), ("rate_int", 3), ("v_prev", 3), ("v_dot", 3), ("omega_prev", 3), ("omega_dot", 3),
              ("initialized", 1)],
    "setpoint": list(_qc.LAYOUT["setpoint"]),
    "meas": list(_qc.LAYOUT["meas"]),
    "command": [("thrust", 1), ("torque", 3), ("demand", 4), ("e_p", 3), ("e_v", 3), ("vel_sp", 3), ("acc_sp", 3),
                ("q_e", 4), ("e_omega", 3), ("omega_d", 3)],
}

UNITS = dict(_qc.UNITS)
UNITS.update({k: u for k, (_, u) in GAINS.items()})
UNITS.update({
    "vel_int": "m/s^2, velocity integral", "rate_int": "rad/s^2, rate integral", "v_prev": "m/s",
    "v_dot": "m/s^2, filtered estimate", "omega_prev": "rad/s", "omega_dot": "rad/s^2, filtered estimate",
    "vel_sp": "m/s, velocity setpoint", "acc_sp": "m/s^2, acceleration setpoint (before the limits)",
    "q_e": "unit quaternion of R_d' R (full desired attitude), scalar first, eta >= 0",
    "e_omega": "rad/s, omega - omega_sp (body)", "omega_d": "rad/s, the body-rate setpoint omega_sp",
    "demand": "thrust (N) and torque (N m) asked for before the rotor limits",
})

#: Input conditioning (field: (lower, upper), SI units), see the module docstring.
ENVELOPE = {
    "e_p": (-1e3, 1e3), "e_v": (-1e3, 1e3), "v": (-1e3, 1e3), "v_d": (-1e3, 1e3), "a_d": (-1e4, 1e4),
    "psi_d_dot": (-1e4, 1e4), "omega": (-1e4, 1e4), "dt": (1e-6, 1.0),
    "vel_int": (-1e4, 1e4), "rate_int": (-1e6, 1e6), "v_prev": (-1e3, 1e3), "v_dot": (-1e8, 1e8),
    "omega_prev": (-1e4, 1e4), "omega_dot": (-1e8, 1e8),
}

#: the parameter rules of this controller beyond those of :mod:`fxtsym.quadrotor.rules` (the vehicle, the rotors,
#: and -- shared with the practical variant -- ``max_tilt`` in (0, 90) degrees and the collective range of
#: ``thrust_headroom`` containing the hover thrust)
def _rules():
    out = []
    for n, strict in (("pos_p", True), ("vel_p", True), ("att_p", True), ("rate_p", True), ("rate_max", True),
                      ("vel_max_xy", True), ("vel_max_z", True), ("derivative_cutoff", True),
                      ("vel_i", False), ("vel_d", False), ("vel_int_limit", False), ("rate_i", False),
                      ("rate_d", False), ("rate_int_limit", False)):
        size = GAINS[n][0]
        for i in range(size):
            test = _P(n, i) > 0 if strict else _P(n, i) >= 0
            out.append(_Rule(f"{n}_{'positive' if strict else 'nonneg'}" + (f"_{i}" if size > 1 else ""), test,
                             f"{n} {'>' if strict else '>='} 0", "cascaded", n, i, kind="gain"))
    out += [_Rule("yaw_weight_positive", _P("yaw_weight") > 0, "0 < yaw_weight <= 1", "PX4 MC_YAW_WEIGHT", "yaw_weight",
                  kind="gain"),
            _Rule("yaw_weight_at_most_1", _P("yaw_weight") <= 1, "0 < yaw_weight <= 1", "PX4 MC_YAW_WEIGHT",
                  "yaw_weight", kind="gain")]
    return tuple(out)


PARAM_RULES = _rules()

E3 = ca.DM([0, 0, 1])
#: PX4's scale of the rate integral's gain reduction, max(0, 1 - (e / 400 deg/s)^2)
I_FACTOR_RATE = math.radians(400.0)
#: below this squared length a direction is undefined (body_z, a rejection): a fixed fallback is used
TINY = 1e-12


def layout(rotors: bool | int = True) -> dict:
    """The vector layout with the rotor fields of :mod:`fxtsym.quadrotor.controller` (True: four rotors, or their
    number; always there: the variant needs ``[vehicle.rotors]``)."""
    if not rotors:
        raise ValueError("the cascaded controller needs [vehicle.rotors]: its thrust limits come from the rotors")
    out = {k: list(v) for k, v in LAYOUT.items()}
    full = _qc.layout("paper", rotors)
    out["params"] += full["params"][len(_qc.LAYOUT["params"]):]
    out["rotor_command"] = full["rotor_command"]
    return out


def variant_of(scenario) -> str:
    return VARIANT


def layout_for(scenario) -> dict:
    r = getattr(getattr(scenario, "vehicle", None), "rotors", None)
    return layout(False if r is None else len(r.spin))


def _clamp(v, name):
    lo, hi = ENVELOPE[name]
    return ca.fmin(ca.fmax(v, lo), hi)


def _safe_unit(v, fallback):
    """v/|v|, or ``fallback`` when |v|^2 < TINY."""
    n2 = ca.sumsqr(v)
    ok = n2 >= TINY
    return ca.if_else(ok, v / ca.sqrt(ca.fmax(n2, TINY)), fallback)


def constrain_xy(v0, v1, vmax):
    """PX4's ``ControlMath::constrainXY``: v0 + v1 limited to length vmax, v0 (the feedback) first.

    |v0 + v1| <= vmax: v0 + v1; |v0| >= vmax: v0 scaled to vmax; else v0 + s v1 with s in [0, 1) such
    that |v0 + s v1| = vmax."""
    n01 = ca.sumsqr(v0 + v1)
    n0 = ca.sumsqr(v0)
    u2 = ca.fmax(ca.sumsqr(v1), TINY)
    b = ca.dot(v0, v1)
    s = (-b + ca.sqrt(ca.fmax(b * b - u2 * (n0 - vmax * vmax), 0.0))) / u2
    s = ca.fmin(ca.fmax(s, 0.0), 1.0)
    return ca.if_else(n01 <= vmax * vmax, v0 + v1, ca.if_else(n0 >= vmax * vmax, clip_norm(v0, vmax), v0 + s * v1))


def limit_tilt(body, max_tilt):
    """PX4's ``ControlMath::limitTilt`` against the vertical: the unit vector ``body`` turned towards e3
    until its angle from e3 is at most ``max_tilt`` (the identity inside)."""
    c = body[2]
    rej = ca.vertcat(body[0], body[1], 0.0)
    r = _safe_unit(rej, ca.DM([1.0, 0.0, 0.0]))
    limited = ca.cos(max_tilt) * E3 + ca.sin(max_tilt) * r
    return ca.if_else(c < ca.cos(max_tilt), limited, body)


def body_z_to_rotation(body_z, yaw):
    """PX4's ``ControlMath::bodyzToAttitude`` in a z-up frame: R_d = [x y z] with z = body_z/|body_z|,
    x = (y_C x z)/|.|, y_C = (-sin yaw, cos yaw, 0) (x flipped when z points down, x = e3 when z is
    horizontal), y = z x x."""
    z = _safe_unit(body_z, E3)
    y_c = ca.vertcat(-ca.sin(yaw), ca.cos(yaw), 0.0)
    x = ca.cross(y_c, z)
    x = ca.if_else(z[2] < 0, -x, x)
    x = ca.if_else(ca.fabs(z[2]) < 1e-6, E3, x)
    x = _safe_unit(x, ca.DM([1.0, 0.0, 0.0]))
    y = ca.cross(z, x)
    return ca.horzcat(x, y, z)


def _canonical(q):
    return ca.if_else(q[0] < 0, -q, q)


def reduced_attitude_error(q, q_d, yaw_weight):
    """PX4's ``AttitudeControl::update`` attitude error (Brescianini et al.): 2 imag(q_e) with
    q_e = q^-1 q_d', q_d' the desired attitude with its yaw part weighted by ``yaw_weight``."""
    e_z = quat_to_rot(q)[:, 2]
    e_zd = quat_to_rot(q_d)[:, 2]
    w = 1.0 + ca.dot(e_z, e_zd)
    q_tilt = quat_normalize(ca.vertcat(w, ca.cross(e_z, e_zd)))
    q_red = ca.if_else(w < 1e-5, q_d, quat_mul(q_tilt, q))
    q_mix = _canonical(quat_mul(quat_conj(q_red), q_d))
    half_yaw = ca.atan2(ca.fmin(ca.fmax(q_mix[3], -1.0), 1.0), ca.fmin(ca.fmax(q_mix[0], -1.0), 1.0))
    q_d2 = quat_mul(q_red, ca.vertcat(ca.cos(yaw_weight * half_yaw), 0.0, 0.0, ca.sin(yaw_weight * half_yaw)))
    q_e = _canonical(quat_mul(quat_conj(q), q_d2))
    return 2.0 * q_e[1:4]


def _lowpass(first, prev, raw, alpha, name):
    return _clamp(ca.if_else(first, ca.DM.zeros(raw.shape[0]), prev + alpha * (raw - prev)), name)


def _step_expressions(P, X, SP, Y, dt, lay):
    m, g = P["mass"], P["gravity"]
    J = ca.reshape(P["inertia"], 3, 3).T
    q = quat_normalize(Y["q"])
    R = quat_to_rot(q)
    e_p = _clamp(Y["p"] - SP["p_d"], "e_p")
    v = _clamp(Y["v"], "v")
    v_d = _clamp(SP["v_d"], "v_d")
    e_v = _clamp(Y["v"] - SP["v_d"], "e_v")
    a_d, psi_dot = _clamp(SP["a_d"], "a_d"), _clamp(SP["psi_d_dot"], "psi_d_dot")
    om = _clamp(Y["omega"], "omega")
    dt = _clamp(dt, "dt")
    X = dict(X, **{k: _clamp(X[k], k) for k in ("vel_int", "rate_int", "v_prev", "v_dot", "omega_prev", "omega_dot")})
    first = X["initialized"] < 0.5
    alpha = -ca.expm1(-P["derivative_cutoff"] * dt)

    # 1. position P, velocity setpoint limited (feedback first)
    vel_pos = -P["pos_p"] * e_p
    vxy = constrain_xy(vel_pos[0:2], v_d[0:2], P["vel_max_xy"])
    vz = ca.fmin(ca.fmax(vel_pos[2] + v_d[2], -P["vel_max_z"]), P["vel_max_z"])
    vel_sp = ca.vertcat(vxy, vz)

    # 2. velocity PID, acceleration -> thrust with the tilt limit and vertical priority
    v_dot = _lowpass(first, X["v_dot"], (v - X["v_prev"]) / dt, alpha, "v_dot")
    vel_err = vel_sp - v
    acc_sp = a_d + P["vel_p"] * vel_err + X["vel_int"] - P["vel_d"] * v_dot
    body_z = limit_tilt(_safe_unit(ca.vertcat(acc_sp[0], acc_sp[1], g), E3), P["max_tilt"])
    collective = m * (acc_sp[2] + g) / ca.fmax(body_z[2], 1e-6)
    thr = body_z * collective
    t_lo, t_hi = _pr.collective_range(P)
    err_z = ca.if_else(ca.logic_or(ca.logic_and(thr[2] <= t_lo, vel_err[2] <= 0),
                                   ca.logic_and(thr[2] >= t_hi, vel_err[2] >= 0)), 0.0, vel_err[2])
    thr_z = ca.fmin(ca.fmax(thr[2], t_lo), t_hi)
    thr_xy = clip_norm(thr[0:2], ca.sqrt(ca.fmax(t_hi * t_hi - thr_z * thr_z, 0.0)))
    acc_xy_made = thr_xy / m
    arw = ca.if_else(ca.sumsqr(acc_sp[0:2]) > ca.sumsqr(acc_xy_made),
                     (2.0 / P["vel_p"][0]) * (acc_sp[0:2] - acc_xy_made), ca.DM.zeros(2))
    err_int = ca.vertcat(vel_err[0:2] - arw, err_z)
    lim_v = P["vel_int_limit"]
    vel_int = ca.fmin(ca.fmax(X["vel_int"] + P["vel_i"] * err_int * dt, -lim_v), lim_v)
    thr_sp = ca.vertcat(thr_xy, thr_z)
    thrust = ca.norm_2(thr_sp)

    # 3. attitude P on the reduced attitude, with the yaw-rate feed-forward
    R_d = body_z_to_rotation(thr_sp, SP["psi_d"])
    q_d = rot_to_quat(R_d)
    e_att = reduced_attitude_error(q, q_d, P["yaw_weight"])
    w_yaw = P["yaw_weight"]
    gain = ca.vertcat(P["att_p"][0], P["att_p"][1], P["att_p"][2] / ca.fmax(w_yaw, 1e-4))
    rate_sp = gain * e_att + R.T @ E3 * psi_dot
    rate_sp = ca.fmin(ca.fmax(rate_sp, -P["rate_max"]), P["rate_max"])

    # 4. rate PID, torque = J alpha, the wrench the rotors give, anti-windup on their saturation
    om_dot = _lowpass(first, X["omega_dot"], (om - X["omega_prev"]) / dt, alpha, "omega_dot")
    e_w = rate_sp - om
    torque = J @ (P["rate_p"] * e_w + X["rate_int"] - P["rate_d"] * om_dot)
    f_ok, tau_ok = _pr.feasible_wrench(thrust, torque, P)
    tol = 1e-9 * (1.0 + ca.fabs(torque))
    e_i = ca.if_else(tau_ok < torque - tol, ca.fmin(e_w, 0.0), e_w)
    e_i = ca.if_else(tau_ok > torque + tol, ca.fmax(e_i, 0.0), e_i)
    factor = ca.fmax(0.0, 1.0 - (e_i / I_FACTOR_RATE) ** 2)
    lim_w = P["rate_int_limit"]
    rate_int = ca.fmin(ca.fmax(X["rate_int"] + factor * P["rate_i"] * e_i * dt, -lim_w), lim_w)

    state_next = _qc.pack("state", {
        "vel_int": vel_int, "rate_int": rate_int, "v_prev": v, "v_dot": v_dot, "omega_prev": om,
        "omega_dot": om_dot, "initialized": 1}, lay)
    command = _qc.pack("command", {
        "thrust": f_ok, "torque": tau_ok, "demand": ca.vertcat(thrust, torque), "e_p": e_p, "e_v": e_v,
        "vel_sp": vel_sp, "acc_sp": acc_sp, "q_e": rot_to_quat(R_d.T @ R), "e_omega": -e_w, "omega_d": rate_sp}, lay)
    return state_next, command


def _symbols(lay):
    return {k: ca.SX.sym(k, _qc.size(k, lay)) for k in ("params", "state", "setpoint", "meas")}


def build_step(scenario=None, precision: str = "double", law: str | None = None) -> ca.Function:
    """``quav_step_cascaded(params, state, setpoint, meas, dt) -> (state_next, command)`` (one form for both
    precisions; ``law`` does not apply: only None or "derived")."""
    del precision
    if law not in (None, "derived"):
        raise ValueError(f"law={law!r}: the cascaded controller has no position-law variant")
    lay = layout_for(scenario) if scenario is not None else layout()
    s = _symbols(lay)
    dt = ca.SX.sym("dt")
    xn, cmd = _step_expressions(*(_qc.unpack(k, s[k], lay) for k in ("params", "state", "setpoint", "meas")), dt, lay)
    return ca.Function("quav_step_cascaded", [s["params"], s["state"], s["setpoint"], s["meas"], dt], [xn, cmd],
                       ["params", "state", "setpoint", "meas", "dt"], ["state_next", "command"], {"cse": True})


def build_reset(scenario=None, precision: str = "double") -> ca.Function:
    """``quav_reset_cascaded(params) -> state``: integrals and filters 0, ``initialized`` = 0."""
    del precision
    lay = layout_for(scenario) if scenario is not None else layout()
    p = ca.SX.sym("params", _qc.size("params", lay))
    z3 = ca.DM.zeros(3)
    x = _qc.pack("state", {"vel_int": z3, "rate_int": z3, "v_prev": z3, "v_dot": z3, "omega_prev": z3,
                           "omega_dot": z3, "initialized": 0}, lay)
    return ca.Function("quav_reset_cascaded", [p], [x], ["params"], ["state"])


def build_mix(scenario, precision: str = "double") -> ca.Function | None:
    """The shared mixer (:func:`fxtsym.quadrotor.controller.build_mix`) on this layout."""
    return _qc.build_mix(scenario, precision, lay=layout_for(scenario))


def default_params(scenario) -> dict:
    """The parameter fields of a scenario: {field: [floats]} in layout order (gains from ``[cascaded]``)."""
    v, cs = scenario.vehicle, getattr(scenario, "cascaded", None)
    if cs is None:
        raise ValueError(f"scenario {scenario.name!r} has no [cascaded] section (the cascaded controller's gains)")
    vals = {"mass": [v.mass], "gravity": [v.gravity], "inertia": [x for row in v.inertia for x in row]}
    for k, (n, _) in GAINS.items():
        x = math.radians(cs.max_tilt_deg) if k == "max_tilt" else getattr(cs, k)
        vals[k] = [float(y) for y in x] if n > 1 else [float(x)]
    vals.update(_qc.rotor_param_values(v))
    lay = layout_for(scenario)
    assert [k for k, _ in lay["params"]] == list(vals), "default_params out of step with the layout"
    for k, n in lay["params"]:
        assert len(vals[k]) == n and all(math.isfinite(x) for x in vals[k]), k
    return vals


def params_vector(scenario):
    """The scenario's parameters as one flat list (layout order)."""
    vals = default_params(scenario)
    return [x for k, _ in layout_for(scenario)["params"] for x in vals[k]]
