"""Lee, Leok and McClamroch's geometric tracking controller, transcribed by hand in NumPy (imports nothing
from fxtsym): the independent reference of tests/baselines/test_geometric_law.py.

Written from the paper (T. Lee, M. Leok, N. H. McClamroch, CDC 2010, arXiv:1003.2005), mapped to
fxtsym's frame (z up, gravity -g e3, thrust +f R e3) by T = diag(1, -1, -1):

    A   = -k_x e_x - k_v e_v + m g e3 + m a_d,      f = A . R e3
    b3c = A/|A|,  b2c = (b3c x b1d)/|b3c x b1d|,  b1c = b2c x b3c,   b1d = (cos psi, sin psi, 0)
    e_R = 1/2 vee(Rc' R - R' Rc),   e_W = W - R' Rc Wc
    M   = -k_R e_R - k_W e_W + W x J W - J (hat(W) R' Rc Wc - R' Rc Wc')
    Wc  = vee(Rc' Rc'),   Wc' = vee(Rc' Rc'' - hat(Wc)^2)

The derivatives of Rc are written out column by column with the derivative of a unit vector
u = x/|x| (the form of Lee's group's ``deriv_unit_vector.m``, with the second derivative expanded):

    u'  = x'/n - x (x.x')/n^3
    u'' = x''/n - 2 x' (x.x')/n^3 - x (x'.x' + x.x'')/n^3 + 3 x (x.x')^2/n^5

A', A'' follow the nominal model (no disturbance) with the reference's jerk j and snap s given:

    e_v' = (f/m) b3 - g e3 - a_d,   A' = -k_x e_v - k_v e_v' + m j,   f' = A'.b3 + A.b3',  b3' = R (W x e3)
    e_v'' = (f'/m) b3 + (f/m) b3' - j,   A'' = -k_x e_v' - k_v e_v'' + m s

and j, s, psi'' are the controller's first-order low-pass estimates of the backward differences
(``lowpass``), gain alpha = 1 - exp(-cutoff dt).
"""
from __future__ import annotations

import numpy as np

E3 = np.array([0.0, 0.0, 1.0])


def hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def vee(S):
    """The vector of a skew-symmetric matrix (its skew part: 1/2 (S - S'))."""
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def quat_to_rot(q):
    q = np.asarray(q, float) / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rot_to_quat(R):
    """Scalar-first unit quaternion of R with w >= 0 (from the largest of 1 + trace, 1 + 2 R_ii - trace)."""
    tr = np.trace(R)
    cands = [1 + tr, 1 + R[0, 0] - R[1, 1] - R[2, 2], 1 - R[0, 0] + R[1, 1] - R[2, 2], 1 - R[0, 0] - R[1, 1] + R[2, 2]]
    i = int(np.argmax(cands))
    s = 2 * np.sqrt(cands[i])
    if i == 0:
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif i == 1:
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif i == 2:
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = np.array(q)
    return -q if q[0] < 0 else q


def unit_derivatives(x, xd, xdd):
    n = np.linalg.norm(x)
    u = x / n
    ud = xd / n - x * (x @ xd) / n ** 3
    udd = (xdd / n - 2 * xd * (x @ xd) / n ** 3 - x * (xd @ xd + x @ xdd) / n ** 3
           + 3 * x * (x @ xd) ** 2 / n ** 5)
    return u, ud, udd


def lowpass(first, prev_est, raw, alpha):
    return np.zeros_like(raw) if first else prev_est + alpha * (raw - prev_est)


def lee_step(p, x, sp, y, dt, desired_rates_model=True):
    """One controller step.  p: m, g, J (3x3), k_x_per_mass, k_v_per_mass, k_R, k_Omega, cutoff;
    x: a_d_prev, jerk_d, snap_d, psi_d_dot_prev, psi_d_ddot, first (bool); sp: p_d, v_d, a_d, psi_d, psi_d_dot;
    y: p, v, q (scalar first), omega.  Returns (state_next, command) as dicts."""
    m, g, J = p["m"], p["g"], np.asarray(p["J"])
    kx, kv = p["k_x_per_mass"] * m, p["k_v_per_mass"] * m
    alpha = 1 - np.exp(-p["cutoff"] * dt)
    first = x["first"]
    a_d, psi, psi_d = np.asarray(sp["a_d"]), sp["psi_d"], sp["psi_d_dot"]
    j = lowpass(first, x["jerk_d"], (a_d - x["a_d_prev"]) / dt, alpha)
    s = lowpass(first, x["snap_d"], (j - x["jerk_d"]) / dt, alpha)
    psi_dd = float(lowpass(first, np.array([x["psi_d_ddot"]]), np.array([(psi_d - x["psi_d_dot_prev"]) / dt]), alpha)[0])

    R = quat_to_rot(y["q"])
    W = np.asarray(y["omega"], float)
    ex = np.asarray(y["p"]) - sp["p_d"]
    ev = np.asarray(y["v"]) - sp["v_d"]
    A = -kx * ex - kv * ev + m * g * E3 + m * a_d
    b3 = R @ E3
    f = A @ b3
    b3d = R @ np.cross(W, E3)
    evd = f / m * b3 - g * E3 - a_d
    Ad = -kx * ev - kv * evd + m * j
    fd = Ad @ b3 + A @ b3d
    evdd = fd / m * b3 + f / m * b3d - j
    Add = -kx * evd - kv * evdd + m * s

    c3, c3d, c3dd = unit_derivatives(A, Ad, Add)
    b1 = np.array([np.cos(psi), np.sin(psi), 0.0])
    b1d_ = psi_d * np.array([-np.sin(psi), np.cos(psi), 0.0])
    b1dd = psi_dd * np.array([-np.sin(psi), np.cos(psi), 0.0]) - psi_d ** 2 * np.array([np.cos(psi), np.sin(psi), 0.0])
    C = np.cross(c3, b1)
    Cd = np.cross(c3d, b1) + np.cross(c3, b1d_)
    Cdd = np.cross(c3dd, b1) + 2 * np.cross(c3d, b1d_) + np.cross(c3, b1dd)
    c2, c2d, c2dd = unit_derivatives(C, Cd, Cdd)
    c1 = np.cross(c2, c3)
    c1d = np.cross(c2d, c3) + np.cross(c2, c3d)
    c1dd = np.cross(c2dd, c3) + 2 * np.cross(c2d, c3d) + np.cross(c2, c3dd)
    Rc = np.column_stack([c1, c2, c3])
    Rcd = np.column_stack([c1d, c2d, c3d])
    Rcdd = np.column_stack([c1dd, c2dd, c3dd])
    if desired_rates_model:
        Wc = vee(Rc.T @ Rcd)
        Wcd = vee(Rc.T @ Rcdd - hat(Wc) @ hat(Wc))
    else:
        Wc = Wcd = np.zeros(3)

    eR = 0.5 * vee(Rc.T @ R - R.T @ Rc)
    eW = W - R.T @ Rc @ Wc
    M = (-p["k_R"] * eR - p["k_Omega"] * eW + np.cross(W, J @ W)
         - J @ (hat(W) @ R.T @ Rc @ Wc - R.T @ Rc @ Wcd))
    state = {"a_d_prev": a_d, "jerk_d": j, "snap_d": s, "psi_d_dot_prev": psi_d, "psi_d_ddot": psi_dd, "initialized": 1.0}
    cmd = {"thrust": f, "torque": M, "e_p": ex, "e_v": ev, "e_R": eR, "q_e": rot_to_quat(Rc.T @ R), "e_omega": eW,
           "omega_d": Wc, "omega_d_dot": Wcd}
    return state, cmd
