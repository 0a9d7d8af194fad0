"""The mixer: a commanded wrench (thrust, torque) to n rotor thrusts, with a stated priority (not in the paper).

:func:`prioritized_mix` is the one definition; the generated ``fxt_quav_mix`` and the wrench limit
of the practical variant (P8) both call it.  With n >= 4 rotors, thrust limits [f_min, f_max] per
rotor and the allocation's pseudo-inverse B (n x 4, A B = I, :mod:`.rotors`; b = B e_1 the rotor
thrusts of a unit collective thrust, b_i > 0 by the parameter rules), write the rotor thrusts as

    f_i = t b_i + s_rp c_i + s_yaw y_i,   c_i = B[i,1] tau_x + B[i,2] tau_y,  y_i = B[i,3] tau_z,

so that A f = (t, s_rp tau_x, s_rp tau_y, s_yaw tau_z) exactly.  For the '+' and 'x' layouts b_i = 1/n
and a change of t is the common shift of all rotors.  A torque part p is *feasible* when some
collective thrust t fits it: L(p) <= U(p) with L(p) = max_i (f_min - p_i)/b_i, U(p) = min_i (f_max - p_i)/b_i
(for b_i = 1/n: the spread max_i p_i - min_i p_i is at most the room f_max - f_min).  First
T = clamp(T_cmd, n f_min, n f_max): the sums of rotor thrusts in the box (sum_i b_i = 1 and the torque
columns of B sum to 0, so sum_i f_i = t; this clamp never changes a command the rotors can make).
Priority: collective thrust and roll/pitch before yaw.

0. **Feasible: nothing to do.**  When the command itself fits -- T_cmd in [n f_min, n f_max] and every
   f_i = T_cmd b_i + (c_i + y_i) in [f_min, f_max] -- the result is these f (:func:`direct_mix`), and the
   stages below are not needed: the generated ``fxt_quav_mix`` runs them only when this test fails
   (they would give the same f to rounding: stage 1 with s_yaw = 1).
1. **Exact when feasible, yaw reduced first.**  With t = T and s_rp = 1 (thrust and roll/pitch kept
   exactly), the yaw scales that keep every rotor in its limits form an interval [s_lo, s_hi].  If it
   meets [0, 1], s_yaw = min(1, s_hi): the largest yaw that fits.  In particular, when the command
   itself fits (nothing saturates), s_yaw = 1 and f = B (T, tau) exactly.
2. **Otherwise** no yaw reduction alone can keep thrust and roll/pitch: the yaw is held at
   s_f = clamp((s_lo + s_hi)/2, 0, 1) (the scale closest to fitting; this keeps the mixer continuous
   where step 1 stops applying), reduced further only if c + s_f y is not feasible, to the largest
   s <= s_f for which c + s y is (the pairwise conditions b_i p_j - b_j p_i <= b_i f_max - b_j f_min,
   linear in s); if even c alone is not feasible, the roll/pitch torque is scaled by the largest
   s_rp for which s_rp c is (the same pairwise conditions), with no yaw (its direction is kept).
   Then the collective thrust t is the one closest to T that fits the torque part: t = clamp(T, L, U)
   -- the thrust moves only as much as needed.

Every step is a min/max/clamp of finite numbers, so every finite input gives rotor thrusts inside
[f_min, f_max]; the rotor speeds are sqrt(f_i/k_f) when the thrust coefficient k_f > 0 is known, else 0.
The allocation uses only the range of B (the rotor thrusts of least norm): with n > 4 rotors the
null space of A (rotor thrusts that make no wrench) is not used to extend the authority.
For the '+' and 'x' layouts this is, to rounding, the four-rotor mixer of fxtsym before issue 18
(``tests/quadrotor/test_mixer_nrotor.py`` compares them).
"""
from __future__ import annotations

import casadi as ca

from .rotors import allocation

__all__ = ["prioritized_mix", "direct_mix", "mix_outputs", "MIX_OUTPUTS", "TORQUE_ENVELOPE"]

#: input conditioning: the torque is clamped to +-TORQUE_ENVELOPE (N m) per axis before mixing (far
#: beyond any rotor's authority, so it never changes a result; it keeps every float intermediate finite)
TORQUE_ENVELOPE = 1e6


def mix_outputs(n: int = 4) -> tuple:
    """Outputs of :func:`prioritized_mix` for n rotors, in order, with their sizes."""
    return (("rotor_thrust", n), ("rotor_speed", n), ("wrench", 4), ("thrust_clip", 1), ("roll_pitch_scale", 1),
            ("yaw_scale", 1), ("saturated", 1))


#: outputs of :func:`prioritized_mix` for four rotors
MIX_OUTPUTS = mix_outputs(4)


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


def _numel(x) -> int:
    return x.numel() if hasattr(x, "numel") else len(x)


def _outputs(f, clip, s_rp, s_yaw, rx, ry, ryaw, thrust, k_f, tiny):
    """The outputs of :func:`mix_outputs` for rotor thrusts f, the thrust clipped and the scales."""
    n = f.numel()
    wrench = allocation(rx, ry, ryaw) @ f
    speed = ca.if_else(k_f > 0, ca.sqrt(ca.fmax(f, 0.0) / ca.fmax(k_f, tiny)), ca.DM.zeros(n))
    changed = (ca.fabs(clip) > 1e-5 * ca.fmax(1.0, ca.fabs(thrust))) + (s_rp < 1.0) + (s_yaw < 1.0)
    return {"rotor_thrust": f, "rotor_speed": speed, "wrench": wrench, "thrust_clip": clip,
            "roll_pitch_scale": s_rp, "yaw_scale": s_yaw, "saturated": ca.if_else(changed > 0, 1.0, 0.0)}


def _parts(thrust, torque, pinv, n, tiny):
    b = [ca.fmax(pinv[i], tiny) for i in range(n)]          # b_i > 0 by the rules; fmax keeps x/b_i finite
    torque = ca.fmin(ca.fmax(torque, -TORQUE_ENVELOPE), TORQUE_ENVELOPE)
    c = [pinv[n + i] * torque[0] + pinv[2 * n + i] * torque[1] for i in range(n)]
    y = [pinv[3 * n + i] * torque[2] for i in range(n)]
    return b, c, y


def direct_mix(thrust, torque, rx, ry, ryaw, pinv, f_min, f_max, k_f, tiny=1e-12):
    """Step 0 of the module docstring: (outputs, feasible) with f = B (T_cmd, tau) and feasible = 1 when the
    command fits the rotors as it is (then the outputs are those of :func:`prioritized_mix`)."""
    n = _numel(rx)
    b, c, y = _parts(thrust, torque, pinv, n, tiny)
    raw = [thrust * b[i] + (c[i] + y[i]) for i in range(n)]
    ok = (thrust >= n * f_min) * (thrust <= n * f_max)
    for i in range(n):
        ok = ok * (raw[i] >= f_min) * (raw[i] <= f_max)
    # the clamp is the identity when feasible; it bounds the outputs for the interval analysis of the C
    f = ca.vertcat(*[ca.fmin(ca.fmax(r, f_min), f_max) for r in raw])
    one = ca.SX(1.0)
    return _outputs(f, ca.SX(0.0), one, one, rx, ry, ryaw, thrust, k_f, tiny), ok


def prioritized_mix(thrust, torque, rx, ry, ryaw, pinv, f_min, f_max, k_f, tiny=1e-12, big=1e30):
    """The mixer of the module docstring.  Returns a dict of the outputs :func:`mix_outputs` (SX).

    ``thrust`` (N) and ``torque`` (3, N m, body) are the command; ``rx, ry, ryaw`` the rotor geometry (n each);
    ``pinv`` the allocation's pseudo-inverse B by column (4 n: B[i, j] at j n + i, :func:`.rotors.pseudo_inverse`);
    ``f_min < f_max`` (N) the per-rotor thrust limits; ``k_f`` the thrust coefficient (N s^2/rad^2, 0 = unknown).
    ``saturated`` is 1 when the command was changed (thrust clipped or shifted, or a torque scaled), else 0.
    """
    n = _numel(rx)
    b, c, y = _parts(thrust, torque, pinv, n, tiny)

    def lower(p):            # L(p): the least collective thrust that keeps every rotor >= f_min
        return _max([(f_min - p[i]) / b[i] for i in range(n)])

    def upper(p):            # U(p): the largest that keeps every rotor <= f_max
        return _min([(f_max - p[i]) / b[i] for i in range(n)])

    def largest_scale(p, q, cap):
        """The largest s <= cap with p + s q feasible (pairwise: s (b_i q_j - b_j q_i) <= b_i f_max - b_j f_min
        - (b_i p_j - b_j p_i)), for a feasible p."""
        bounds = [cap]
        for i in range(n):
            for j in range(n):
                if i != j:
                    d = b[i] * q[j] - b[j] * q[i]
                    num = b[i] * f_max - b[j] * f_min - (b[i] * p[j] - b[j] * p[i])
                    bounds.append(ca.if_else(d > tiny, num / ca.fmax(d, tiny), big))
        return _min(bounds)

    zero = [0.0] * n
    T = ca.fmin(ca.fmax(thrust, n * f_min), n * f_max)

    # 1. yaw interval with thrust and roll/pitch kept exactly
    los, his = [], []
    for i in range(n):
        base = T * b[i] + c[i]
        inside = (base >= f_min) * (base <= f_max)
        up, dn = y[i] > tiny, y[i] < -tiny
        yp, yn = ca.fmax(y[i], tiny), ca.fmin(y[i], -tiny)
        los.append(ca.if_else(up, (f_min - base) / yp, ca.if_else(dn, (f_max - base) / yn, ca.if_else(inside, -big, big))))
        his.append(ca.if_else(up, (f_max - base) / yp, ca.if_else(dn, (f_min - base) / yn, ca.if_else(inside, big, -big))))
    s_lo, s_hi = _max(los), _min(his)
    exact_fit = (s_hi >= s_lo) * (s_hi >= 0.0) * (s_lo <= 1.0)
    s_yaw1 = ca.fmin(1.0, s_hi)

    # 2. otherwise: yaw held at s_f, reduced to fit, then roll/pitch scaled; then the closest thrust
    s_f = ca.fmin(ca.fmax(0.5 * (s_lo + s_hi), 0.0), 1.0)
    pf = [c[i] + s_f * y[i] for i in range(n)]
    rp_fits = lower(c) <= upper(c)
    yaw_fits = lower(pf) <= upper(pf)
    s_fit = ca.fmax(largest_scale(c, y, s_f), 0.0)
    s_rp2 = ca.if_else(rp_fits, 1.0, ca.fmax(largest_scale(zero, c, 1.0), 0.0))
    s_yaw2 = ca.if_else(yaw_fits, s_f, ca.if_else(rp_fits, s_fit, 0.0))

    s_rp = ca.if_else(exact_fit, 1.0, s_rp2)
    s_yaw = ca.if_else(exact_fit, s_yaw1, s_yaw2)
    part = [s_rp * c[i] + s_yaw * y[i] for i in range(n)]
    lo, hi = lower(part), upper(part)
    t = ca.if_else(exact_fit, T, ca.fmin(ca.fmax(T, lo), ca.fmax(lo, hi)))
    f = ca.vertcat(*[ca.fmin(ca.fmax(t * b[i] + part[i], f_min), f_max) for i in range(n)])
    staged = _outputs(f, thrust - t, s_rp, s_yaw, rx, ry, ryaw, thrust, k_f, tiny)
    direct, ok = direct_mix(thrust, torque, rx, ry, ryaw, pinv, f_min, f_max, k_f, tiny)
    return {k: ca.if_else(ok, direct[k], staged[k]) for k in staged}
