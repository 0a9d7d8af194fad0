"""The cascaded (PX4-structure) controller, transcribed by hand in NumPy (imports nothing from fxtsym): the
independent reference of tests/baselines/test_cascaded_law.py.

Written from PX4's documented structure (mc_pos_control PositionControl: _positionControl,
_velocityControl, _accelerationControl, ControlMath::constrainXY / limitTilt / bodyzToAttitude;
mc_att_control AttitudeControl::update, the reduced attitude of Brescianini, Hehn and D'Andrea 2013;
mc_rate_control RateControl::update/updateIntegral), in a z-up world frame with thrust along +z_b and
SI units (thrust in N, the rate loop's output an angular acceleration times J).  Where PX4's code uses
``acosf``/``asinf`` for the yaw weighting, so does this transcription (fxtsym uses atan2 of the same
quaternion: equal for a pure-yaw quaternion).  ``saturated(torque)`` is the rotor saturation of each
axis (+1, -1 or 0), given by the caller (PX4: the control allocator's flags).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

E3 = np.array([0.0, 0.0, 1.0])


def qmul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def qinv(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def canonical(q):
    return -q if q[0] < 0 else q


def q2R(q):
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()


def R2q(R):
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return canonical(np.array([w, x, y, z]))


def constrain_xy(v0, v1, vmax):
    if np.linalg.norm(v0 + v1) <= vmax:
        return v0 + v1
    if np.linalg.norm(v0) >= vmax:
        return v0 / np.linalg.norm(v0) * vmax
    # |v0 + s v1|^2 = vmax^2, the root in [0, 1]
    a, b, c = v1 @ v1, 2 * v0 @ v1, v0 @ v0 - vmax ** 2
    s = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return v0 + s * v1


def limit_tilt(body, max_tilt):
    angle = math.acos(np.clip(body @ E3, -1, 1))
    if angle <= max_tilt:
        return body
    rej = body - (body @ E3) * E3
    return math.cos(max_tilt) * E3 + math.sin(max_tilt) * rej / np.linalg.norm(rej)


def bodyz_to_R(body_z, yaw):
    z = body_z / np.linalg.norm(body_z)
    y_c = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    x = np.cross(y_c, z)
    if z[2] < 0:
        x = -x
    x = x / np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def attitude_rate_setpoint(q, q_d, gains, yaw_weight, psi_dot, rate_max):
    """AttitudeControl::update (without the reference model): the body-rate setpoint."""
    e_z, e_zd = q2R(q)[:, 2], q2R(q_d)[:, 2]
    q_red = np.r_[1 + e_z @ e_zd, np.cross(e_z, e_zd)]
    q_red = q_red / np.linalg.norm(q_red)
    q_red = qmul(q_red, q)
    q_mix = canonical(qmul(qinv(q_red), q_d))
    q_d2 = qmul(q_red, np.array([math.cos(yaw_weight * math.acos(np.clip(q_mix[0], -1, 1))), 0, 0,
                                 math.sin(yaw_weight * math.asin(np.clip(q_mix[3], -1, 1)))]))
    q_e = canonical(qmul(qinv(q), q_d2))
    k = np.array([gains[0], gains[1], gains[2] / yaw_weight])
    rate = 2 * q_e[1:4] * k + q2R(q).T @ E3 * psi_dot
    return np.clip(rate, -rate_max, rate_max)


def step(P, X, SP, Y, dt, saturated=lambda torque: np.zeros(3)):
    """One step: (state_next, command) dicts.  P: mass, gravity, J (3x3), the gains by their scenario names
    (max_tilt in rad), f_min, f_max (per rotor, 4 rotors); X: vel_int, rate_int, v_prev, v_dot, omega_prev,
    omega_dot, first; SP: p_d, v_d, a_d, psi_d, psi_d_dot; Y: p, v, q, omega."""
    m, g, J = P["mass"], P["gravity"], P["J"]
    q = Y["q"] / np.linalg.norm(Y["q"])
    R = q2R(q)
    alpha = 1 - math.exp(-P["derivative_cutoff"] * dt)
    first = X["first"]

    vel_pos = P["pos_p"] * (SP["p_d"] - Y["p"])
    vel_sp = np.r_[constrain_xy(vel_pos[:2], SP["v_d"][:2], P["vel_max_xy"]),
                   np.clip(vel_pos[2] + SP["v_d"][2], -P["vel_max_z"], P["vel_max_z"])]

    v_dot = np.zeros(3) if first else X["v_dot"] + alpha * ((Y["v"] - X["v_prev"]) / dt - X["v_dot"])
    err = vel_sp - Y["v"]
    acc = SP["a_d"] + P["vel_p"] * err + X["vel_int"] - P["vel_d"] * v_dot
    bz = np.array([acc[0], acc[1], g])
    bz = limit_tilt(bz / np.linalg.norm(bz), P["max_tilt"])
    thr = bz * m * (acc[2] + g) / bz[2]
    room = P["f_max"] - P["f_min"]
    lo, hi = 4 * (P["f_min"] + P["thrust_headroom"] * room), 4 * (P["f_max"] - P["thrust_headroom"] * room)
    err_i = err.copy()
    if (thr[2] <= lo and err[2] <= 0) or (thr[2] >= hi and err[2] >= 0):
        err_i[2] = 0.0
    thr[2] = np.clip(thr[2], lo, hi)
    xy_max = math.sqrt(max(hi * hi - thr[2] ** 2, 0.0))
    if np.linalg.norm(thr[:2]) > xy_max:
        thr[:2] = thr[:2] / np.linalg.norm(thr[:2]) * xy_max
    made = thr[:2] / m
    if acc[:2] @ acc[:2] > made @ made:
        err_i[:2] = err_i[:2] - 2 / P["vel_p"][0] * (acc[:2] - made)
    vel_int = np.clip(X["vel_int"] + P["vel_i"] * err_i * dt, -P["vel_int_limit"], P["vel_int_limit"])
    thrust = np.linalg.norm(thr)

    R_d = bodyz_to_R(thr, SP["psi_d"])
    rate_sp = attitude_rate_setpoint(q, R2q(R_d), P["att_p"], P["yaw_weight"], SP["psi_d_dot"], P["rate_max"])

    om = Y["omega"]
    om_dot = np.zeros(3) if first else X["omega_dot"] + alpha * ((om - X["omega_prev"]) / dt - X["omega_dot"])
    e_w = rate_sp - om
    torque = J @ (P["rate_p"] * e_w + X["rate_int"] - P["rate_d"] * om_dot)
    sat = saturated(torque)
    rate_int = X["rate_int"].copy()
    for i in range(3):
        e = e_w[i]
        if sat[i] > 0:
            e = min(e, 0.0)
        if sat[i] < 0:
            e = max(e, 0.0)
        factor = max(0.0, 1 - (e / math.radians(400)) ** 2)
        rate_int[i] = np.clip(rate_int[i] + factor * P["rate_i"][i] * e * dt, -P["rate_int_limit"][i],
                              P["rate_int_limit"][i])
    xn = {"vel_int": vel_int, "rate_int": rate_int, "v_prev": Y["v"], "v_dot": v_dot, "omega_prev": om,
          "omega_dot": om_dot}
    cmd = {"demand": np.r_[thrust, torque], "vel_sp": vel_sp, "acc_sp": acc, "omega_d": rate_sp,
           "e_omega": -e_w, "q_e": R2q(R_d.T @ R), "e_p": Y["p"] - SP["p_d"], "e_v": Y["v"] - SP["v_d"]}
    return xn, cmd
