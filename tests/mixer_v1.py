"""REFERENCE, frozen: fxtsym/quadrotor/mixer.py as it was at commit 1e7062e (the four-rotor mixer before issue 18),
with the two functions of fxtsym/quadrotor/rotors.py it used copied in below.  tests/quadrotor/test_mixer_nrotor.py
checks that the n-rotor mixer gives its results, to rounding, on the '+' and 'x' layouts.  Do not edit.

The mixer: a commanded wrench (thrust, torque) to rotor thrusts, with a stated priority (not in the paper).

:func:`prioritized_mix` is the one definition; the generated ``fxt_quav_mix`` and the wrench limit
of the practical variant (P8) both call it.  With n = 4 rotors, thrust limits [f_min, f_max] per
rotor and B = A^-1 (:mod:`.rotors`), write the rotor thrusts as

    f_i = f0 + delta + s_rp c_i + s_yaw y_i,   f0 = T/n,  c_i = B[i,1] tau_x + B[i,2] tau_y,  y_i = B[i,3] tau_z,

with T = clamp(T_cmd, n f_min, n f_max).  Priority: collective thrust and roll/pitch before yaw.

1. **Exact when feasible, yaw reduced first.**  With delta = 0 and s_rp = 1 (thrust and roll/pitch
   kept exactly), the yaw scales that keep every rotor in its limits form an interval [s_lo, s_hi].
   If it meets [0, 1], s_yaw = min(1, s_hi): the largest yaw that fits.  In particular, when the
   command itself fits (nothing saturates), s_yaw = 1 and f = A^-1 (T, tau) exactly.
2. **Otherwise** no yaw reduction alone can keep thrust and roll/pitch: the yaw is held at
   s_f = clamp((s_lo + s_hi)/2, 0, 1) (the scale closest to fitting; this keeps the mixer continuous
   where step 1 stops applying), reduced further only if the spread of the torque part
   max_i - min_i (c_i + s y_i) exceeds the room f_max - f_min, and if even c alone does, the roll/pitch
   torque is scaled by s_rp = room/spread(c) with no yaw (its direction is kept).  Then the common
   shift delta of all rotors, the smallest in magnitude, brings every rotor into [f_min, f_max]: the
   collective thrust moves only as much as needed.

Every step is a min/max/clamp of finite numbers, so every finite input gives rotor thrusts inside
[f_min, f_max]; the rotor speeds are sqrt(f_i/k_f) when the thrust coefficient k_f > 0 is known, else 0.
"""
from __future__ import annotations

import casadi as ca

N_ROTORS = 4


def allocation(rx, ry, ryaw):
    """The 4x4 allocation matrix A (CasADi SX or DM) from rotor x, y and yaw coefficients k_i."""
    rows = [[1, 1, 1, 1], [ry[i] for i in range(4)], [-rx[i] for i in range(4)], [ryaw[i] for i in range(4)]]
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def allocation_inverse(rx, ry, ryaw):
    """A^-1 = A' diag(1/|row_j|^2) for the orthogonal-row allocations of the '+' and 'x' layouts."""
    A = allocation(rx, ry, ryaw)
    n2 = [ca.sumsqr(A[j, :]) for j in range(4)]
    return ca.horzcat(*[A[j, :].T / n2[j] for j in range(4)])

__all__ = ["prioritized_mix", "MIX_OUTPUTS", "TORQUE_ENVELOPE"]

#: input conditioning: the torque is clamped to +-TORQUE_ENVELOPE (N m) per axis before mixing (far
#: beyond any rotor's authority, so it never changes a result; it keeps every float intermediate finite)
TORQUE_ENVELOPE = 1e6

#: outputs of :func:`prioritized_mix`, in order, with their sizes
MIX_OUTPUTS = (("rotor_thrust", 4), ("rotor_speed", 4), ("wrench", 4), ("thrust_clip", 1), ("roll_pitch_scale", 1),
               ("yaw_scale", 1), ("saturated", 1))


def _min(vals):
    out = vals[0]
    for v in vals[1:]:
        out = ca.fmin(out, v)
    return out


def _max(vals):
    out = vals[0]
    for v in vals[1:]:
        out = ca.fmax(out, v)
    return out


def prioritized_mix(thrust, torque, rx, ry, ryaw, f_min, f_max, k_f, tiny=1e-12, big=1e30):
    """The mixer of the module docstring.  Returns a dict of the :data:`MIX_OUTPUTS` (SX).

    ``thrust`` (N) and ``torque`` (3, N m, body) are the command; ``rx, ry, ryaw`` the rotor geometry;
    ``f_min < f_max`` (N) the per-rotor thrust limits; ``k_f`` the thrust coefficient (N s^2/rad^2, 0 = unknown).
    ``saturated`` is 1 when the command was changed (thrust clipped or shifted, or a torque scaled), else 0.
    """
    n = N_ROTORS
    Binv = allocation_inverse(rx, ry, ryaw)
    torque = ca.fmin(ca.fmax(torque, -TORQUE_ENVELOPE), TORQUE_ENVELOPE)
    T = ca.fmin(ca.fmax(thrust, n * f_min), n * f_max)
    f0 = T / n
    room = f_max - f_min
    c = [Binv[i, 1] * torque[0] + Binv[i, 2] * torque[1] for i in range(n)]
    y = [Binv[i, 3] * torque[2] for i in range(n)]

    # 1. yaw interval with thrust and roll/pitch kept exactly
    los, his = [], []
    for i in range(n):
        b = f0 + c[i]
        inside = (b >= f_min) * (b <= f_max)
        up, dn = y[i] > tiny, y[i] < -tiny
        yp, yn = ca.fmax(y[i], tiny), ca.fmin(y[i], -tiny)
        los.append(ca.if_else(up, (f_min - b) / yp, ca.if_else(dn, (f_max - b) / yn, ca.if_else(inside, -big, big))))
        his.append(ca.if_else(up, (f_max - b) / yp, ca.if_else(dn, (f_min - b) / yn, ca.if_else(inside, big, -big))))
    s_lo, s_hi = _max(los), _min(his)
    exact_fit = (s_hi >= s_lo) * (s_hi >= 0.0) * (s_lo <= 1.0)
    s_yaw1 = ca.fmin(1.0, s_hi)

    # 2. otherwise: yaw held at s_f, reduced to fit the room, then roll/pitch scaled; then the smallest shift
    s_f = ca.fmin(ca.fmax(0.5 * (s_lo + s_hi), 0.0), 1.0)
    spread_c = _max(c) - _min(c)
    spread_f = _max([c[i] + s_f * y[i] for i in range(n)]) - _min([c[i] + s_f * y[i] for i in range(n)])
    pair_bounds = []
    for i in range(n):
        for j in range(n):
            if i != j:
                dy = y[i] - y[j]
                pair_bounds.append(ca.if_else(dy > tiny, (room - (c[i] - c[j])) / ca.fmax(dy, tiny), big))
    s_fit = ca.fmax(ca.fmin(s_f, _min(pair_bounds)), 0.0)
    s_rp2 = ca.if_else(spread_c > room, room / ca.fmax(spread_c, tiny), 1.0)
    s_yaw2 = ca.if_else(spread_f <= room, s_f, ca.if_else(spread_c > room, 0.0, s_fit))

    s_rp = ca.if_else(exact_fit, 1.0, s_rp2)
    s_yaw = ca.if_else(exact_fit, s_yaw1, s_yaw2)
    part = [s_rp * c[i] + s_yaw * y[i] for i in range(n)]
    lo = _max([f_min - f0 - p for p in part])
    hi = _min([f_max - f0 - p for p in part])
    delta = ca.if_else(exact_fit, 0.0, ca.fmin(ca.fmax(0.0, lo), ca.fmax(lo, hi)))
    f = ca.vertcat(*[ca.fmin(ca.fmax(f0 + delta + part[i], f_min), f_max) for i in range(n)])
    wrench = allocation(rx, ry, ryaw) @ f
    speed = ca.if_else(k_f > 0, ca.sqrt(ca.fmax(f, 0.0) / ca.fmax(k_f, tiny)), ca.DM.zeros(n))
    clip = thrust - (T + n * delta)
    changed = (ca.fabs(clip) > 1e-5 * ca.fmax(1.0, ca.fabs(thrust))) + (s_rp < 1.0) + (s_yaw < 1.0)
    return {"rotor_thrust": f, "rotor_speed": speed, "wrench": wrench, "thrust_clip": clip,
            "roll_pitch_scale": s_rp, "yaw_scale": s_yaw, "saturated": ca.if_else(changed > 0, 1.0, 0.0)}
