"""The loop bandwidths an airframe allows: position, attitude and body rate, each with its binding limit.

Not in the paper (which assumes any wrench, at once).  The controller is a cascade: the body-rate loop
(s_omega of (50), (53): pole K0/tanh(1) near s_omega = 0), the attitude loop (eps of (50): pole k_eps/2, since
eps' = 1/2 e_omega for small errors) and the position loop ((14), (20): surface pole beta_M/tanh(1)).  Each
loop can be only as fast as the airframe lets it be:

* **rate** -- the motor lag tau_m and the control rate f: the rate loop L(s) = k/s (k = K0/tanh(1)) seen
  through the rotors' first-order lag and the sampled loop's delay D (the zero-order hold's half period plus
  one period of computation, D = 1.5/f), L(s) = k e^(-sD)/(s (tau_m s + 1)), keeps a phase margin of
  :data:`RATE_PHASE_MARGIN_DEG` at its crossover w: pi/2 - atan(w tau_m) - w D >= that margin; the
  crossover of gain k is where k = w sqrt(1 + (w tau_m)^2).  The bandwidth is the largest such w, and
  ``rate_pole`` the k that puts the crossover there.  The binding limit is whichever of the two phase
  losses is larger at w ("motor lag" or "control rate").
* **attitude** -- :data:`SEPARATION` times slower than the rate loop (time-scale separation of the cascade;
  its binding limit is then the rate loop's), and the torque authority: a tilt error of
  :data:`ATTITUDE_REFERENCE_ANGLE` rad corrected at bandwidth w asks for an angular acceleration of about
  w^2 theta, which must stay within the roll/pitch authority at hover alpha = tau_max/J (yaw, the mixer's
  lowest priority, is not a limit): w <= sqrt(alpha/theta).
* **position** -- :data:`POSITION_SEPARATION` times slower than the attitude loop, and the thrust margin: a position
  error of :data:`POSITION_REFERENCE_ERROR` m corrected at bandwidth w asks for an acceleration of about
  w^2 e, which must stay within the smaller of the vertical margins of the collective thrust above and
  below hover (P4's range, :func:`collective`, with the headroom of :func:`thrust_headroom` kept for
  torque): w <= sqrt(a/e).

The authority is that of the rotors at hover, through the allocation's pseudo-inverse (exact for every
geometry that can make every torque direction; the closed form of :mod:`fxtsym.quadrotor.rotors` for the
'+' and 'x' layouts gives the same numbers): the largest torque about one body axis alone that keeps the
hover thrust and every rotor inside [f_min, f_max].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError

__all__ = ["Bandwidths", "bandwidths", "rotor_geometry", "hover_authority", "rate_limit", "thrust_headroom",
           "collective", "HEADROOM_SHARE", "HEADROOM_MAX",
           "RATE_PHASE_MARGIN_DEG", "SEPARATION", "POSITION_SEPARATION", "ATTITUDE_REFERENCE_ANGLE", "POSITION_REFERENCE_ERROR",
           "CONTROL_DELAY_PERIODS"]

#: phase margin (degrees) the rate loop keeps against the motor lag and the sampling delay
RATE_PHASE_MARGIN_DEG = 20.0
#: the sampled loop's delay in control periods: half a period of zero-order hold plus one of computation
CONTROL_DELAY_PERIODS = 1.5
#: the attitude loop is this many times slower than the rate loop's crossover
SEPARATION = 3.0
#: the position loop is this many times slower than the attitude loop (the paper's gains: beta_M/tanh(1) = 3.9
#: rad/s against k_eps/2 = 7.5 rad/s)
POSITION_SEPARATION = 2.0
#: rad: the tilt error the attitude loop corrects without asking for more than the torque authority
ATTITUDE_REFERENCE_ANGLE = 0.5
#: m: the position error the position loop corrects linearly without asking for more than the thrust margin
#: (larger errors are saturated smoothly by P2 and their acceleration limited by P4)
POSITION_REFERENCE_ERROR = 0.25
#: the share of the smaller of the rotors' rooms at hover (above and below) kept free for torque (P4)
HEADROOM_SHARE = 0.5
#: the largest headroom (the paper vehicle's practical scenario keeps 0.2)
HEADROOM_MAX = 0.2


@dataclass(frozen=True)
class Bandwidths:
    """The loop bandwidths (rad/s) an airframe allows at a control rate, each with its binding limit.

    Attributes
    ----------
    position, attitude, rate : float
        The largest bandwidth of each loop, rad/s.
    position_limit, attitude_limit, rate_limit : str
        The limit that binds it: ``"thrust margin"``, ``"torque authority"``, ``"motor lag"`` or
        ``"control rate"`` (a loop limited by the one inside it names that loop's limit).
    rate_pole : float
        1/s: the rate loop's gain k = K0/tanh(1) whose crossover is ``rate``.
    candidates : tuple
        Every limit considered, as (loop, limit, rad/s), for the design's comments.
    """

    position: float
    attitude: float
    rate: float
    position_limit: str
    attitude_limit: str
    rate_limit: str
    rate_pole: float = math.nan
    candidates: tuple = ()

    def explain(self, loop: str) -> str:
        """One line: the bandwidth of ``loop`` ("position", "attitude", "rate") and what limits it."""
        w = getattr(self, loop)
        others = ", ".join(f"{lim} {v:.3g}" for lp, lim, v in self.candidates if lp == loop)
        return f"{loop} bandwidth {w:.4g} rad/s, limited by the {getattr(self, loop + '_limit')} ({others})"


def rotor_geometry(rotors) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, yaw coefficient) of every rotor: ``positions`` when the vehicle gives them, else the layout's."""
    pos = getattr(rotors, "positions", None)
    if pos is not None:
        xy = np.array(pos, dtype=float).reshape(-1, 2)
        xs, ys = xy[:, 0], xy[:, 1]
    else:
        from ..quadrotor.rotors import rotor_positions
        xs, ys = (np.array(v, dtype=float) for v in rotor_positions(rotors.layout, rotors.arm))
    yaw = np.array(rotors.spin, dtype=float) * rotors.c_tau_f
    if not (len(xs) == len(ys) == len(yaw)):
        raise InputError(f"vehicle.rotors: {len(xs)} positions and {len(yaw)} spins; rule: one spin per rotor")
    return xs, ys, yaw


def hover_authority(vehicle) -> dict:
    """The largest torque (N m) about each body axis alone at the hover thrust, every rotor in [f_min, f_max].

    Through the allocation's pseudo-inverse: the torque tau e_j needs the rotor thrusts f_hover + tau A^+ e_j
    (A the 4xN allocation of :mod:`fxtsym.quadrotor.rotors`), so tau <= min over rotors of the room each has in
    the direction of its change.  Returns {"x", "y", "z" (N m), "alpha_x", "alpha_y", "alpha_z" (rad/s^2, the
    diagonal of the inertia), "hover" (N per rotor)}.
    """
    ro = vehicle.rotors
    xs, ys, yaw = rotor_geometry(ro)
    n = len(xs)
    A = np.vstack([np.ones(n), ys, -xs, yaw])
    if np.linalg.matrix_rank(A) < 4:
        raise InputError("vehicle.rotors: the allocation has rank < 4; rule: the rotors must make every torque "
                         "direction and the thrust independently")
    Ap = np.linalg.pinv(A)
    W = vehicle.mass * vehicle.gravity
    f0 = Ap @ np.array([W, 0.0, 0.0, 0.0])
    out = {"hover": float(f0.mean())}
    J = np.array(vehicle.inertia, dtype=float)
    for j, ax in ((1, "x"), (2, "y"), (3, "z")):
        col = Ap[:, j]
        room = []
        for i in range(n):
            if col[i] > 0:
                room.append((ro.thrust_max - f0[i]) / col[i])
            elif col[i] < 0:
                room.append((ro.thrust_min - f0[i]) / col[i])
            # a symmetric torque needs both signs: the smaller of the two directions
            if col[i] > 0:
                room.append((f0[i] - ro.thrust_min) / col[i])
            elif col[i] < 0:
                room.append((f0[i] - ro.thrust_max) / col[i])
        tau = max(0.0, min(room)) if room else math.inf
        out[ax] = float(tau)
        out["alpha_" + ax] = float(tau / J[j - 1, j - 1])
    return out


def thrust_headroom(vehicle):
    """P4's headroom h: HEADROOM_SHARE of the smaller room of a rotor at hover, as a fraction of its range,
    at most HEADROOM_MAX (the other half of that room is the vertical control's)."""
    ro = vehicle.rotors
    n = len(ro.spin)
    f_h = vehicle.mass * vehicle.gravity / n
    rng = ro.thrust_max - ro.thrust_min
    room = min(ro.thrust_max - f_h, f_h - ro.thrust_min) / rng
    h = min(HEADROOM_MAX, HEADROOM_SHARE * room)
    return h, (f"P4: {HEADROOM_SHARE:g} x the smaller room at hover ({100 * room:.3g}% of the rotor range), "
               f"at most {HEADROOM_MAX:g}")


def collective(vehicle, h: float):
    """(T_lo, T_hi), N: the collective range of P4 with headroom h."""
    ro = vehicle.rotors
    n = len(ro.spin)
    r = h * (ro.thrust_max - ro.thrust_min)
    return n * (ro.thrust_min + r), n * (ro.thrust_max - r)


def rate_limit(time_constant: float, control_rate_hz: float) -> tuple[float, float, str]:
    """The largest rate-loop crossover w (rad/s) with pi/2 - atan(w tau_m) - 1.5 w/f >= the phase margin.

    Bisection on the phase loss, which increases strictly in w.  Returns (w, k, binding limit): k =
    w sqrt(1 + (w tau_m)^2), the loop gain with that crossover; the limit is "motor lag" when atan(w tau_m) is
    the larger of the two phase losses at w, else "control rate"."""
    tau, f = float(time_constant), float(control_rate_hz)
    budget = math.pi / 2 - math.radians(RATE_PHASE_MARGIN_DEG)

    def loss(w):
        return math.atan(w * tau) + CONTROL_DELAY_PERIODS * w / f

    lo, hi = 0.0, budget * f / CONTROL_DELAY_PERIODS        # the delay alone uses the budget at hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if loss(mid) <= budget:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    w = lo
    k = w * math.sqrt(1.0 + (w * tau) ** 2)
    return w, k, ("motor lag" if math.atan(w * tau) > CONTROL_DELAY_PERIODS * w / f else "control rate")


def bandwidths(vehicle, control_rate_hz: float) -> Bandwidths:
    """The loop bandwidths of a vehicle with ``[vehicle.rotors]`` at a control rate (Hz): module docstring.

    Parameters
    ----------
    vehicle : fxtsym.scenarios.model.Vehicle
        With ``rotors`` (the limits come from them).
    control_rate_hz : float
        The controller's rate, Hz (finite, > 0).

    Returns
    -------
    Bandwidths
    """
    f = float(control_rate_hz) if isinstance(control_rate_hz, (int, float)) and not isinstance(control_rate_hz, bool) \
        else math.nan
    if not (math.isfinite(f) and f > 0):
        raise InputError(f"control rate {control_rate_hz!r} Hz; rule: a finite number > 0")
    ro = getattr(vehicle, "rotors", None)
    if ro is None:
        raise InputError("the vehicle has no [vehicle.rotors]; rule: the bandwidths come from the rotors' thrust range, "
                         "torque authority and lag")
    auth = hover_authority(vehicle)
    w_rate, k_rate, rate_lim = rate_limit(ro.time_constant, f)
    alpha = min(auth["alpha_x"], auth["alpha_y"])
    w_auth = math.sqrt(alpha / ATTITUDE_REFERENCE_ANGLE)
    cand = [("rate", rate_lim, w_rate), ("attitude", f"rate loop / {SEPARATION:g} ({rate_lim})", w_rate / SEPARATION),
            ("attitude", "torque authority", w_auth)]
    if w_auth < w_rate / SEPARATION:
        w_att, att_lim = w_auth, "torque authority"
    else:
        w_att, att_lim = w_rate / SEPARATION, rate_lim
    n = len(ro.spin)
    W = vehicle.mass * vehicle.gravity
    if not n * ro.thrust_min < W < n * ro.thrust_max:
        raise InputError(f"the rotors' collective thrust [{n * ro.thrust_min:g}, {n * ro.thrust_max:g}] N does not "
                         f"contain the hover thrust m g = {W:g} N; rule: the vehicle must be able to hover")
    lo, hi = collective(vehicle, thrust_headroom(vehicle)[0])
    a_margin = min(hi - W, W - lo) / vehicle.mass
    w_thrust = math.sqrt(a_margin / POSITION_REFERENCE_ERROR)
    cand += [("position", f"attitude loop / {POSITION_SEPARATION:g} ({att_lim})", w_att / POSITION_SEPARATION),
             ("position", "thrust margin", w_thrust)]
    if w_thrust < w_att / POSITION_SEPARATION:
        w_pos, pos_lim = w_thrust, "thrust margin"
    else:
        w_pos, pos_lim = w_att / POSITION_SEPARATION, att_lim
    return Bandwidths(w_pos, w_att, w_rate, pos_lim, att_lim, rate_lim, k_rate, tuple(cand))
