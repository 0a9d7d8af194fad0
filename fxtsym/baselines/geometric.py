"""The geometric baseline: Lee, Leok and McClamroch's tracking controller on SE(3).

T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
CDC 2010 (arXiv:1003.2005) -- the paper's reference [25], where its vehicle (m = 4.34 kg,
J = diag(0.0820, 0.0845, 0.1377) kg m^2) comes from.  This module implements the controller protocol
of :mod:`fxtsym.baselines` for the scenario variant ``"geometric"``; its gains come from the scenario's
``[geometric]`` section.

Frames.  Lee's inertial e3 points *down* (gravity + m g e3, thrust - f R e3); fxtsym's world frame
has z up (gravity - g e3, thrust + f R e3, (31)-(34)), and its body frame z_b up.  The map between
the two is the rotation T = diag(1, -1, -1) (half a turn about x), applied to the world frame and to
the body frame: x = T x_Lee, R = T R_Lee T, Omega = T Omega_Lee, M = T M_Lee, J = T J_Lee T (= J for a
diagonal J), and e3 = -T e3.  Since T is a rotation, cross products, hat/vee and the attitude errors
keep their form; only the gravity and thrust signs of the position loop change.  In fxtsym's frame
the law (Lee et al., Section III: the position controller with the attitude controller as its inner
loop) reads

    e_x = p - p_d,  e_v = v - v_d
    A   = -k_x e_x - k_v e_v + m g e3 + m a_d      (Lee: -k_x e_x - k_v e_v - m g e3 + m x_d'')
    f   = A . R e3                                 (Lee: f = -(...) . R e3)
    b3c = A/|A|,  b2c = b3c x b1d/|b3c x b1d|,  b1c = b2c x b3c,  R_c = [b1c b2c b3c]
          with b1d = (cos psi_d, sin psi_d, 0) -- :func:`fxtsym.quadrotor.desired.desired_attitude`
    e_R = 1/2 vee(R_c' R - R' R_c),  e_Omega = Omega - R' R_c Omega_c
    M   = -k_R e_R - k_Omega e_Omega + Omega x J Omega - J (hat(Omega) R' R_c Omega_c - R' R_c Omega_c')

with Omega_c = vee(R_c' R_c'), Omega_c' = vee(R_c' R_c'' - hat(Omega_c)^2) (Lee's hat Omega_c = R_c' R_c').

k_x and k_v.  [25] gives k_x = 16 m and k_v = 5.6 m: multiples of the mass (N/m and N s/m), i.e. a
position loop of natural frequency 4 rad/s and damping 0.7.  The scenario gives the factors
(``k_x_per_mass``, ``k_v_per_mass``); the step multiplies them by its ``mass`` parameter, so a
controller whose model mass differs from the plant's scales its gains with its own model, as
"16 m" says.  k_R and k_Omega are absolute (N m/rad, N m s/rad, with J in kg m^2).

Omega_c and Omega_c' (the choice).  Their exact values need the first two time derivatives of A,
hence the reference's jerk and snap, which the setpoint does not carry, and e_v', e_v'' (the
disturbances).  This step computes them as Lee's group does in their own code (fdcl-gwu
``uav_geometric_control``, ``position_control.m``): along the *nominal* model, with the measured state
and the thrust f just computed,

    e_v'  = (f/m) b3 - g e3 - a_d,                    b3 = R e3,  b3' = R (Omega x e3)
    A'    = -k_x e_v - k_v e_v' + m j_d,              f' = A' . b3 + A . b3'
    e_v'' = (f'/m) b3 + (f/m) b3' - j_d,              A'' = -k_x e_v' - k_v e_v'' + m s_d

and R_c', R_c'' by forward-mode AD of :func:`~fxtsym.quadrotor.desired.desired_attitude` along
(A', psi_d') and (A'', psi_d'').  The reference's jerk j_d, snap s_d and psi_d'' are estimated in the
controller state: the backward difference of a_d (of psi_d') over one period, low-pass filtered with
cut-off ``reference_derivative_cutoff`` (rad/s; 0 takes them as 0), and s_d the filtered backward
difference of that jerk estimate.  Effect: without disturbances and with ideal actuators Omega_c is
exact up to the filter's lag on j_d, s_d (the zero-order hold makes e_v' exact within a period);
the disturbances d1, d2 (and rotor lag) enter e_v' as unmodelled terms, so Omega_c is then off by
k_v |d2|/|A| (rad/s) at most -- a feed-forward error, corrected by the attitude feedback.
``desired_rates = "zero"`` sets Omega_c = Omega_c' = 0 (pure attitude feedback, as in RotorPy's SE3Control,
which keeps only psi_d' on z) for comparison.

Input conditioning (:data:`ENVELOPE`): as in :mod:`fxtsym.quadrotor.controller`, every input is clamped
to limits far outside any flight condition, and the derivative chain is bounded: R_c depends on the
direction of A only, so R_c', R_c'' are computed from A/c, A'/c, A''/c with c = max(max_i |A_i|, a_min)
(exact: a constant scale does not change the direction), A'/c and A''/c clamped, and Omega_c, Omega_c'
clamped; below a_min = 1e-6 N of commanded force the direction is undefined and Omega_c = Omega_c' = 0.
Inside the envelope the law is Lee's.  So every finite input gives finite outputs, double and float.

On the first call after reset (``initialized = 0``) j_d = s_d = psi_d'' = 0.  The command holds the
fields the simulator's metrics and figures read (thrust, torque, e_p, e_v, q_e the scalar-first
quaternion of R_e = R_c' R with eta >= 0, e_omega, omega_d = Omega_c) and Lee's own e_R and Omega_c';
with rotors the mixer ``fxt_quav_mix`` of :mod:`fxtsym.quadrotor.mixer` is generated too.
"""
from __future__ import annotations

import math

import casadi as ca

from ..core.so3 import quat_normalize, quat_to_rot, rot_to_quat, skew, vee
from ..quadrotor import controller as _qc
from ..quadrotor.desired import desired_attitude
from ..quadrotor.rules import P as _P, Rule as _Rule

__all__ = ["VARIANT", "LAYOUT", "ENVELOPE", "UNITS", "PARAM_RULES", "layout", "layout_for", "variant_of", "build_step",
           "build_reset", "build_mix", "build_mix_direct", "default_params", "params_vector"]

VARIANT = "geometric"

LAYOUT = {
    "params": [
        ("mass", 1), ("gravity", 1), ("inertia", 9),
        ("k_x_per_mass", 1), ("k_v_per_mass", 1), ("k_R", 1), ("k_Omega", 1),
        ("reference_derivative_cutoff", 1), ("desired_rates_model", 1),
    ],
    "state": [
        ("a_d_prev", 3), ("jerk_d", 3), ("snap_d", 3), ("psi_d_dot_prev", 1), ("psi_d_ddot", 1), ("initialized", 1),
    ],
    "setpoint": list(_qc.LAYOUT["setpoint"]),
    "meas": list(_qc.LAYOUT["meas"]),
    "command": [
        ("thrust", 1), ("torque", 3), ("e_p", 3), ("e_v", 3), ("e_R", 3), ("q_e", 4), ("e_omega", 3),
        ("omega_d", 3), ("omega_d_dot", 3),
    ],
}

UNITS = dict(_qc.UNITS)
UNITS.update({
    "k_x_per_mass": "1/s^2 (k_x = k_x_per_mass * mass, N/m)", "k_v_per_mass": "1/s (k_v = k_v_per_mass * mass, N s/m)",
    "k_R": "N m/rad", "k_Omega": "N m s/rad",
    "reference_derivative_cutoff": "rad/s, low-pass of the jerk, snap and psi_d'' estimates (0: taken as 0)",
    "desired_rates_model": "1: Omega_c, Omega_c' from the nominal model; 0: both 0",
    "a_d_prev": "m/s^2", "jerk_d": "m/s^3, filtered estimate", "snap_d": "m/s^4, filtered estimate",
    "psi_d_dot_prev": "rad/s", "psi_d_ddot": "rad/s^2, filtered estimate",
    "e_R": "1/2 vee(R_c' R - R' R_c)", "q_e": "unit quaternion of R_c' R, scalar first, eta >= 0",
    "omega_d": "rad/s, Omega_c (desired frame)", "omega_d_dot": "rad/s^2, Omega_c' (desired frame)",
    "e_omega": "rad/s, Omega - R' R_c Omega_c (body)",
})

#: Input conditioning (field: (lower, upper), SI units), see the module docstring.
ENVELOPE = {
    "e_p": (-1e3, 1e3), "e_v": (-1e3, 1e3), "a_d": (-1e4, 1e4), "psi_d_dot": (-1e4, 1e4),
    "omega": (-1e4, 1e4), "dt": (1e-6, 1.0),
    "a_d_prev": (-1e4, 1e4), "jerk_d": (-1e8, 1e8), "snap_d": (-1e12, 1e12), "psi_d_dot_prev": (-1e4, 1e4),
    "psi_d_ddot": (-1e8, 1e8),
    "A_rate": (-1e4, 1e4), "A_accel": (-1e8, 1e8), "omega_d": (-1e4, 1e4), "omega_d_dot": (-1e8, 1e8),
}
UNITS.update({"A_rate": "1/s, A'/c (relative rate of the commanded force)", "A_accel": "1/s^2, A''/c"})

#: the parameter rules of this controller beyond those of :mod:`fxtsym.quadrotor.rules` (vehicle, rotors):
#: Lee's gains are positive (his conditions on their size depend on bounds of the errors; not checked)
PARAM_RULES = tuple(
    [_Rule(f"{n}_positive", _P(n) > 0, f"{n} > 0", "[25]", n, kind="gain")
     for n in ("k_x_per_mass", "k_v_per_mass", "k_R", "k_Omega")]
    + [_Rule("reference_derivative_cutoff_nonneg", _P("reference_derivative_cutoff") >= 0,
             "reference_derivative_cutoff >= 0", "jerk/snap filter", "reference_derivative_cutoff", kind="gain")])

#: below this commanded force (N) the desired direction is undefined: Omega_c = Omega_c' = 0
FORCE_MIN = 1e-6

E3 = ca.DM([0, 0, 1])


def layout(rotors: bool | int = False) -> dict:
    """The vector layout, with the rotor fields of :mod:`fxtsym.quadrotor.controller` when ``rotors`` (True: four
    rotors, or their number)."""
    out = {k: list(v) for k, v in LAYOUT.items()}
    if rotors:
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


def _direction_derivatives(A, A_dot, A_ddot, psi, psi_dot, psi_ddot):
    """(R_c, R_c', R_c'') of R_c = desired_attitude(A, psi) along (A', psi') and (A'', psi''), by
    forward-mode AD, computed on A/c (c = max(max_i |A_i|, FORCE_MIN), exact since R_c depends on the
    direction of A only) with A'/c, A''/c clamped; the flag says whether |A| is large enough to use them."""
    c = ca.fmax(ca.fmax(ca.fmax(ca.fabs(A[0]), ca.fabs(A[1])), ca.fabs(A[2])), FORCE_MIN)
    ok = ca.norm_inf(A) >= FORCE_MIN
    x = ca.SX.sym("x", 4)
    xd = ca.SX.sym("xd", 4)
    xdd = ca.SX.sym("xdd", 4)
    R = ca.vec(desired_attitude(x[0:3], x[3]))
    R1 = ca.jtimes(R, x, xd)
    R2 = ca.jtimes(R1, x, xd) + ca.jtimes(R, x, xdd)
    F = ca.Function("R_c_derivatives", [x, xd, xdd], [R, R1, R2])
    Rv, R1v, R2v = F(ca.vertcat(A / c, psi), ca.vertcat(_clamp(A_dot / c, "A_rate"), psi_dot),
                     ca.vertcat(_clamp(A_ddot / c, "A_accel"), psi_ddot))
    return ca.reshape(Rv, 3, 3), ca.reshape(R1v, 3, 3), ca.reshape(R2v, 3, 3), ok


def _step_expressions(P, X, SP, Y, dt, lay):
    m, g = P["mass"], P["gravity"]
    J = ca.reshape(P["inertia"], 3, 3).T
    k_x, k_v = P["k_x_per_mass"] * m, P["k_v_per_mass"] * m
    R = quat_to_rot(quat_normalize(Y["q"]))
    e_p = _clamp(Y["p"] - SP["p_d"], "e_p")
    e_v = _clamp(Y["v"] - SP["v_d"], "e_v")
    dt = _clamp(dt, "dt")
    Om = _clamp(Y["omega"], "omega")
    a_d, psi_d, psi_dot = _clamp(SP["a_d"], "a_d"), SP["psi_d"], _clamp(SP["psi_d_dot"], "psi_d_dot")
    X = dict(X, **{k: _clamp(X[k], k) for k in ("a_d_prev", "jerk_d", "snap_d", "psi_d_dot_prev", "psi_d_ddot")})

    # reference derivatives the setpoint does not carry: filtered backward differences (module docstring)
    first = X["initialized"] < 0.5
    alpha = -ca.expm1(-P["reference_derivative_cutoff"] * dt)           # 1 - exp(-c dt), accurate for small c dt

    def lowpass(prev_est, raw, name):
        return _clamp(ca.if_else(first, ca.DM.zeros(raw.shape[0]), prev_est + alpha * (raw - prev_est)), name)

    jerk = lowpass(X["jerk_d"], (a_d - X["a_d_prev"]) / dt, "jerk_d")
    snap = lowpass(X["snap_d"], (jerk - X["jerk_d"]) / dt, "snap_d")
    psi_ddot = lowpass(X["psi_d_ddot"], (psi_dot - X["psi_d_dot_prev"]) / dt, "psi_d_ddot")

    # position loop, in fxtsym's frame (module docstring)
    A = -k_x * e_p - k_v * e_v + m * g * E3 + m * a_d
    b3 = R @ E3
    f = ca.dot(A, b3)

    # the nominal model's derivatives of A (module docstring)
    b3_dot = R @ ca.cross(Om, E3)
    ev_dot = (f / m) * b3 - g * E3 - a_d
    A_dot = -k_x * e_v - k_v * ev_dot + m * jerk
    f_dot = ca.dot(A_dot, b3) + ca.dot(A, b3_dot)
    ev_ddot = (f_dot / m) * b3 + (f / m) * b3_dot - jerk
    A_ddot = -k_x * ev_dot - k_v * ev_ddot + m * snap

    R_c, R_c1, R_c2, ok = _direction_derivatives(A, A_dot, A_ddot, psi_d, psi_dot, psi_ddot)
    use = ca.logic_and(ok, P["desired_rates_model"] > 0.5)
    Om_c = vee(R_c.T @ R_c1)
    W = skew(Om_c)
    Om_c_dot = vee(R_c.T @ R_c2 - W @ W)
    Om_c = _clamp(ca.if_else(use, Om_c, ca.DM.zeros(3)), "omega_d")
    Om_c_dot = _clamp(ca.if_else(use, Om_c_dot, ca.DM.zeros(3)), "omega_d_dot")

    # attitude loop: e_R, e_Omega and the moment M
    R_e = R_c.T @ R
    e_R = 0.5 * vee(R_e - R_e.T)
    RtRc = R_e.T
    e_Om = Om - RtRc @ Om_c
    M = (-P["k_R"] * e_R - P["k_Omega"] * e_Om + ca.cross(Om, J @ Om)
         - J @ (skew(Om) @ (RtRc @ Om_c) - RtRc @ Om_c_dot))

    state_next = _qc.pack("state", {
        "a_d_prev": a_d, "jerk_d": jerk, "snap_d": snap, "psi_d_dot_prev": psi_dot, "psi_d_ddot": psi_ddot,
        "initialized": 1}, lay)
    command = _qc.pack("command", {
        "thrust": f, "torque": M, "e_p": e_p, "e_v": e_v, "e_R": e_R, "q_e": rot_to_quat(R_e), "e_omega": e_Om,
        "omega_d": Om_c, "omega_d_dot": Om_c_dot}, lay)
    return state_next, command


def _symbols(lay):
    return {k: ca.SX.sym(k, _qc.size(k, lay)) for k in ("params", "state", "setpoint", "meas")}


def build_step(scenario=None, precision: str = "double", law: str | None = None) -> ca.Function:
    """``quav_step_geometric(params, state, setpoint, meas, dt) -> (state_next, command)``.

    One form for both precisions (the law has no function that needs a float-specific guard);
    ``law`` (the paper's position-law switch) does not apply: only None or "derived" are accepted."""
    del precision
    if law not in (None, "derived"):
        raise ValueError(f"law={law!r}: the geometric controller has no position-law variant")
    lay = layout_for(scenario)
    s = _symbols(lay)
    dt = ca.SX.sym("dt")
    xn, cmd = _step_expressions(*(_qc.unpack(k, s[k], lay) for k in ("params", "state", "setpoint", "meas")), dt, lay)
    return ca.Function("quav_step_geometric", [s["params"], s["state"], s["setpoint"], s["meas"], dt], [xn, cmd],
                       ["params", "state", "setpoint", "meas", "dt"], ["state_next", "command"], {"cse": True})


def build_reset(scenario=None, precision: str = "double") -> ca.Function:
    """``quav_reset_geometric(params) -> state``: every estimate 0, ``initialized`` = 0."""
    del precision
    lay = layout_for(scenario)
    p = ca.SX.sym("params", _qc.size("params", lay))
    z3 = ca.DM.zeros(3)
    x = _qc.pack("state", {"a_d_prev": z3, "jerk_d": z3, "snap_d": z3, "psi_d_dot_prev": 0, "psi_d_ddot": 0,
                           "initialized": 0}, lay)
    return ca.Function("quav_reset_geometric", [p], [x], ["params"], ["state"])


def build_mix(scenario, precision: str = "double") -> ca.Function | None:
    """The shared mixer (:func:`fxtsym.quadrotor.controller.build_mix`) on this layout (None without rotors)."""
    return _qc.build_mix(scenario, precision, lay=layout_for(scenario))


def build_mix_direct(scenario, precision: str = "double") -> ca.Function | None:
    """The shared mixer's feasible case (:func:`fxtsym.quadrotor.controller.build_mix_direct`) on this layout."""
    return _qc.build_mix_direct(scenario, precision, lay=layout_for(scenario))


def default_params(scenario) -> dict:
    """The parameter fields of a scenario: {field: [floats]} in layout order (gains from ``[geometric]``)."""
    v, gm = scenario.vehicle, scenario.geometric
    if gm is None:
        raise ValueError(f"scenario {scenario.name!r} has no [geometric] section (the geometric controller's gains)")
    vals = {
        "mass": [v.mass], "gravity": [v.gravity], "inertia": [x for row in v.inertia for x in row],
        "k_x_per_mass": [gm.k_x_per_mass], "k_v_per_mass": [gm.k_v_per_mass], "k_R": [gm.k_R],
        "k_Omega": [gm.k_Omega], "reference_derivative_cutoff": [gm.reference_derivative_cutoff],
        "desired_rates_model": [1.0 if gm.desired_rates == "model" else 0.0],
    }
    lay = layout_for(scenario)
    if "rotor_command" in lay:
        vals.update(_qc.rotor_param_values(v))
    assert [k for k, _ in lay["params"]] == list(vals), "default_params out of step with the layout"
    for k, n in lay["params"]:
        assert len(vals[k]) == n and all(math.isfinite(x) for x in vals[k]), k
    return vals


def params_vector(scenario):
    """The scenario's parameters as one flat list (layout order)."""
    vals = default_params(scenario)
    return [x for k, _ in layout_for(scenario)["params"] for x in vals[k]]
