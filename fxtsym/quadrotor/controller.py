"""The complete quadrotor controller of Section III as one discrete-time step function.

One call of ``quav_step(params, state, setpoint, meas, dt) -> (state_next, command)`` runs,
in this order (all symbols as in the paper):

1. e_p, e_v (35) from the measurement and the setpoint; R_b from the normalised quaternion.
2. The differentiator's estimate of e_p' (see :mod:`.differentiator`).
3. beta(t), beta'(t) of (15), t = time since reset.
4. u0 and s: (20) applied to (42)-(43) (:func:`.position.position_law`), or (44) as printed.
5. R_df from the filter state u_f and psi_d (37), u = R_df R_b' u0 (39), thrust f = m|u|.
6. u_f' = -gamma (u_f - u) (40) and omega_d = vee(R_df' R_df') exactly along (40).
7. omega_d': backward difference of omega_d, low-pass filtered (cut-off ``omega_d_dot_cutoff``;
   0 gives omega_d' = 0).  The paper does not say how omega_d' is obtained; this is the choice.
8. R_e, e_omega, q_e (45)-(49), s_omega (50), tau0 (52), torque (51).
9. State update: t += dt (compensated: ``t_lo`` carries the rounding error, see :func:`time_step`),
   u_f by the exact discretisation of (40), the differentiator, omega_d.

Constants of the parameters and dt (:func:`step_constants`: the omega_d' filter's 1 - exp(-cutoff dt)
and the filter factor exp(-gamma dt) of (40)) are kept in the state (``cache``) with the values they
were computed from (``cache_key``: dt and the parameters of :data:`CONSTANT_KEYS`).  The step uses the
cached constants when the key equals the current (dt, parameters) exactly and they lie in
:data:`CACHE_RANGE`, and computes them otherwise, so that for every state the step itself wrote the
result is the same as if they were computed every time, and no cache gives a non-finite output; the
C library computes them only in the second case (after a reset, or when dt or one of those
parameters changes).

Input conditioning: every input is first clamped to :data:`ENVELOPE` (limits far outside any
flight condition), and u0 and omega_d are saturated there too, so that every finite input gives
finite outputs in double and in float.

On the first call after reset (``initialized = 0``) the differentiator starts at z0 = e_p and
omega_d' = 0.  The controller is meant to be called at a fixed rate 1/dt (the scenario's
``control_rate``), with the command held constant in between (zero-order hold).

Everything is a CasADi SX expression; :data:`LAYOUT` fixes the order of every vector, so the
C structs in generated/ and the Python side agree by construction.

Variants (the scenario's ``[controller] variant``): ``"paper"`` is the law above, exactly as the
paper gives it (with the position law ``derived`` or ``paper44``); ``"practical"`` is the flight-ready
variant of :mod:`.practical` (the same steps with the named deviations P1-P9); ``"fixed_time"`` is the
fixed-time variant of :mod:`.fixed_time` (F1: sigma = tau + kappa_x1 sign|e|^a in (14), (20); its parameters
``kappa_x1``, ``a_x1``, ``x1_floor`` are appended, and with ``[fixed_time] limits = "practical"`` the
practical variant's parameters and P1-P9 too).  The vector layout of
a scenario is :func:`layout_for`: the paper's :data:`LAYOUT`, plus the practical variant's
parameters, plus the rotor geometry (:data:`ROTOR_PARAMS`) when the scenario has a
``[vehicle.rotors]`` section, plus, for the practical variant, the command field ``demand`` (the
wrench asked for before the rotor limits).  :func:`build_mix` is the mixer (:mod:`.mixer`) on the
same parameters.
"""
from __future__ import annotations

import math

import casadi as ca

from ..core import scalar as S
from ..core.so3 import quat_normalize, quat_to_rot
from . import attitude, desired, differentiator, fixed_time, mixer, position, practical

__all__ = ["LAYOUT", "VARIANTS", "ROTOR_PARAMS", "ROTOR_COMMAND", "CONSTANT_KEYS", "CACHE_RANGE", "layout", "layout_for",
           "variant_of", "size", "build_step", "build_step_parts", "build_reset", "build_mix", "build_mix_direct",
           "step_constants",
           "time_step", "default_params", "params_vector", "rotor_param_values", "rotor_params",
           "unpack", "pack"]

#: the controller variants a scenario can choose
VARIANTS = ("paper", "practical", "fixed_time")

LAYOUT = {
    "params": [
        ("mass", 1), ("gravity", 1), ("inertia", 9),
        ("lambda_x1", 1), ("lambda_s", 1), ("k_s1", 1), ("K_s", 3),
        ("beta_m", 1), ("beta_M", 1), ("lambda_beta", 1),
        ("lambda_omega", 1), ("k_eps", 1), ("gamma", 1), ("K0", 3),
        ("diff_L", 1), ("diff_lambda0", 1), ("diff_lambda1", 1), ("diff_velocity_aided", 1),
        ("omega_d_dot_cutoff", 1),
    ],
    "state": [
        ("t", 1), ("u_f", 3), ("z0", 3), ("z1", 3), ("omega_d_prev", 3), ("omega_d_dot", 3),
        ("t_lo", 1), ("cache_key", 3), ("cache", 2), ("initialized", 1),
    ],
    "setpoint": [("p_d", 3), ("v_d", 3), ("a_d", 3), ("psi_d", 1), ("psi_d_dot", 1)],
    "meas": [("p", 3), ("v", 3), ("q", 4), ("omega", 3)],
    "command": [
        ("thrust", 1), ("torque", 3), ("s", 3), ("s_omega", 3), ("e_p", 3), ("e_v", 3),
        ("e_p_dot_hat", 3), ("q_e", 4), ("e_omega", 3), ("omega_d", 3),
    ],
}

#: units of each field, for the generated documentation
UNITS = {
    "mass": "kg", "gravity": "m/s^2", "inertia": "kg m^2 (row-major 3x3)", "lambda_beta": "1/s", "gamma": "rad/s",
    "omega_d_dot_cutoff": "rad/s", "t": "s", "u_f": "m/s^2", "z0": "m", "z1": "m/s", "omega_d_prev": "rad/s",
    "omega_d_dot": "rad/s^2", "p_d": "m", "v_d": "m/s", "a_d": "m/s^2", "psi_d": "rad", "psi_d_dot": "rad/s",
    "p": "m", "v": "m/s", "q": "unit quaternion, scalar first", "omega": "rad/s (body)", "thrust": "N",
    "torque": "N m (body)", "e_p": "m", "e_v": "m/s", "e_p_dot_hat": "m/s", "e_omega": "rad/s",
    "omega_d": "rad/s (desired frame)", "diff_L": "bound of the differentiated signal's 2nd derivative",
    "diff_velocity_aided": "1: velocity-aided, 0: plain", "initialized": "0 after reset, 1 after the first step",
    "dt": "s", "u0": "m/s^2",
    "t_lo": "s, rounding error of t (t + t_lo is the time since reset to about twice the precision)",
    "cache_key": "dt (s) and the parameters the cached constants were computed for (see CONSTANT_KEYS)",
    "cache": "constants of the parameters and dt: 1 - exp(-omega_d_dot_cutoff dt), exp(-gamma dt)",
}

#: the key of the cached constants (:func:`step_constants`): "dt" and the parameter fields they depend on,
#: in the order of the state's ``cache_key`` (generation checks that they depend on nothing else)
CONSTANT_KEYS = ("dt", "omega_d_dot_cutoff", "gamma")
#: cached constants are used only inside this range: that of 1 - exp(-c dt) and exp(-gamma dt) for
#: c, gamma >= 0.  (With a negative gain the constants fall outside and are computed every step.)
CACHE_RANGE = (0.0, 1.0)


def rotor_params(n: int = 4) -> tuple:
    """The rotor geometry and limits in the parameters of an airframe with n rotors (see :mod:`.rotors`):
    positions, yaw coefficients, the allocation's pseudo-inverse (4 n: column j of B, then column j + 1), limits."""
    return (("rotor_x", n), ("rotor_y", n), ("rotor_yaw", n), ("rotor_pinv", 4 * n), ("rotor_thrust_min", 1),
            ("rotor_thrust_max", 1), ("rotor_k_f", 1))


#: the rotor fields of the parameters of a four-rotor airframe (:func:`rotor_params`)
ROTOR_PARAMS = rotor_params(4)
#: the output of the mixer (fxt_quav_mix) of a four-rotor airframe, see :mod:`.mixer` (``mixer.mix_outputs(n)``)
ROTOR_COMMAND = tuple(mixer.mix_outputs(4))

UNITS.update(practical.UNITS)
UNITS.update(fixed_time.UNITS)
#: rules on the fixed-time variant's own parameters (:mod:`fxtsym.baselines`' protocol; they apply only to a
#: layout that has those members)
PARAM_RULES = fixed_time.PARAM_RULES
UNITS.update({
    "rotor_x": "m, rotor positions along body x", "rotor_y": "m, rotor positions along body y",
    "rotor_yaw": "m, yaw torque per N of rotor thrust (spin * c_tau_f)", "rotor_thrust_min": "N, per rotor",
    "rotor_pinv": "pseudo-inverse B (n x 4) of the allocation, by column: B[i, j] at j n + i (m^-1 for the torque "
                  "columns; must match rotor_x, rotor_y, rotor_yaw: the parameter rules)",
    "rotor_thrust_max": "N, per rotor", "rotor_k_f": "N/(rad/s)^2, thrust coefficient (0: unknown, speeds 0)",
    "demand": "thrust (N) and torque (N m) asked for before the rotor limits (P8)",
    "rotor_thrust": "N, per rotor", "rotor_speed": "rad/s, sqrt(f/k_f) (0 if k_f is unknown)",
    "wrench": "thrust (N) and torque (N m) the rotor thrusts produce", "thrust_clip": "N, commanded - applied thrust",
    "roll_pitch_scale": "1: roll/pitch torque kept; < 1: scaled down", "yaw_scale": "1: yaw torque kept; < 1: scaled",
    "saturated": "1: the command was changed to fit the rotors",
})


def layout(variant: str = "paper", rotors: bool | int = False, limits: bool = False) -> dict:
    """The vector layout of a variant (``"paper"``, ``"practical"`` or ``"fixed_time"``), with or without rotor fields.

    ``layout("paper", False)`` is :data:`LAYOUT`.  ``rotors``: False, True (four rotors) or the number of
    rotors n.  The practical variant always has rotors (its limits come from them; four when not given); so
    does the fixed-time variant with the flight-ready ``limits`` on top (the practical variant's parameters and
    state, then its own parameters)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant={variant!r}: must be one of {VARIANTS}")
    out = {k: list(v) for k, v in LAYOUT.items()}
    if variant == "fixed_time":
        if limits:
            out["params"] += list(practical.PARAMS)
            out["state"] += list(practical.STATE)
            out["command"] += [("demand", 4)]
            rotors = rotors or True
        out["params"] += list(fixed_time.PARAMS)
    if variant == "practical":
        out["params"] += list(practical.PARAMS)
        out["state"] += list(practical.STATE)
        out["command"] += [("demand", 4)]
        rotors = rotors or True
    if rotors:
        n = 4 if rotors is True else int(rotors)
        out["params"] += list(rotor_params(n))
        out["rotor_command"] = list(mixer.mix_outputs(n))
    return out


def variant_of(scenario) -> str:
    """The scenario's controller variant ("paper" when the scenario has no [controller] section)."""
    ctl = getattr(scenario, "controller", None)
    return getattr(ctl, "variant", "paper") if ctl is not None else "paper"


def _has_rotors(scenario) -> bool | int:
    """False without rotors, else the number of rotors."""
    r = getattr(getattr(scenario, "vehicle", None), "rotors", None)
    return False if r is None else len(r.spin)


def fixed_time_limits(scenario) -> bool:
    """True when the scenario's fixed-time variant has the flight-ready limits on top (``[fixed_time] limits``)."""
    ft = getattr(scenario, "fixed_time", None)
    return variant_of(scenario) == "fixed_time" and ft is not None and ft.limits == "practical"


def layout_for(scenario) -> dict:
    """The layout of a scenario's controller: its variant, with rotor fields if it has rotors."""
    if scenario is None:
        return layout()
    return layout(variant_of(scenario), _has_rotors(scenario), fixed_time_limits(scenario))


def size(kind: str, lay: dict | None = None) -> int:
    return sum(n for _, n in (lay or LAYOUT)[kind])


def unpack(kind: str, vec, lay: dict | None = None):
    """Split a vector (SX or NumPy) into a dict of its fields."""
    out, i = {}, 0
    for name, n in (lay or LAYOUT)[kind]:
        out[name] = vec[i:i + n] if n > 1 else vec[i]
        i += n
    return out


def pack(kind: str, fields: dict, lay: dict | None = None):
    """Concatenate fields into the vector of ``kind`` (SX)."""
    return ca.vertcat(*[fields[name] for name, _ in (lay or LAYOUT)[kind]])


#: Input conditioning: every input of the step is clamped to this envelope before use (and the
#: two internal signals u0 and omega_d are saturated), so that any finite input gives finite
#: outputs in double and in float.  The limits are far outside any flight condition; inside
#: them the law is exactly the paper's.  (field: (lower, upper), SI units)
ENVELOPE = {
    "e_p": (-1e3, 1e3), "e_v": (-1e3, 1e3), "a_d": (-1e4, 1e4), "psi_d_dot": (-1e4, 1e4),
    "omega": (-1e4, 1e4), "t": (0.0, 1e9), "dt": (1e-6, 1.0),
    "u_f": (-1e4, 1e4), "z0": (-1e4, 1e4), "z1": (-1e3, 1e3), "omega_d_prev": (-1e4, 1e4),
    "omega_d_dot": (-1e8, 1e8), "u0": (-1e4, 1e4), "omega_d": (-1e4, 1e4),
    "t_lo": (-1e3, 1e3),        # |t_lo| <= ulp(t)/2, at most 32 s in float at the top of t's range
    "integral": (-1e4, 1e4),    # P10's state (then clamped to +-integral_limit)
}


def _clamp(v, name):
    lo, hi = ENVELOPE[name]
    return ca.fmin(ca.fmax(v, lo), hi)


def _backend(precision):
    return {"double": S.CASADI_DOUBLE, "float": S.CASADI_FLOAT}[precision]


def time_step(t, t_lo, dt):
    """(t_next, t_lo_next): t + dt with compensated summation, so that time does not drift.

    t is the time since reset rounded to the working precision and t_lo the rounding error carried
    (Kahan/Moller): y = dt + t_lo, t_next = t + y, t_lo_next = y - (t_next - t) (the part of y the
    addition lost; exact when |t| >= |y|, Dekker's Fast2Sum).  After n equal steps t is within about
    one unit in the last place of the exact sum n dt, where plain t + dt drifts by up to n/2 units
    (float: 991.14 s instead of 1000 s after 1e6 steps of 1 ms).  The clamp of t to its envelope keeps
    CasADi from simplifying (t + y) - t to y, which would drop the compensation."""
    y = dt + t_lo
    t_next = _clamp(t + y, "t")
    return t_next, y - (t_next - t)


def step_constants(P, dt):
    """The step's constants of the parameters and dt, as a vector (the state's ``cache``, in this order):
    alpha = 1 - exp(-omega_d_dot_cutoff dt) of the omega_d' filter and exp(-gamma dt) of the exact
    discretisation of (40) (:func:`.desired.filter_decay`).  ``dt`` is the raw input (clamped here as in
    the step)."""
    dt = _clamp(dt, "dt")
    return ca.vertcat(1 - ca.exp(-P["omega_d_dot_cutoff"] * dt), desired.filter_decay(P["gamma"], dt))


def _constant_key(P, dt):
    return ca.vertcat(*[dt if k == "dt" else P[k] for k in CONSTANT_KEYS])


def _cached_constants(P, X, dt):
    """The cached constants when the state's key equals (dt, parameters) exactly and they lie in
    :data:`CACHE_RANGE`, else fresh ones."""
    key = _constant_key(P, dt)
    lo, hi = CACHE_RANGE
    valid = 1
    for i in range(key.numel()):
        valid = valid * (X["cache_key"][i] == key[i])
    for i in range(X["cache"].numel()):
        valid = valid * (X["cache"][i] >= lo) * (X["cache"][i] <= hi)
    return ca.if_else(valid, X["cache"], step_constants(P, dt))


def _step_expressions(P, X, SP, Y, dt, law, B, variant="paper", lay=None, constants=None):
    """(state_next, command).  ``constants``: the vector of :func:`step_constants` (the C library's
    core kernel, given them by its wrapper); None takes them from the state's cache or computes them."""
    dt_in = dt
    if constants is None:
        constants = _cached_constants(P, X, dt_in)
    alpha, decay = constants[0], constants[1]
    M = ca.reshape(P["inertia"], 3, 3).T
    qn = quat_normalize(Y["q"])
    R_b = quat_to_rot(qn)
    e_p, e_v = position.error_system(Y["p"], Y["v"], SP["p_d"], SP["v_d"])
    # input conditioning (ENVELOPE): identity in any flight condition
    e_p, e_v = _clamp(e_p, "e_p"), _clamp(e_v, "e_v")
    dt = _clamp(dt, "dt")
    omega_b = _clamp(Y["omega"], "omega")
    SP = dict(SP, a_d=_clamp(SP["a_d"], "a_d"), psi_d_dot=_clamp(SP["psi_d_dot"], "psi_d_dot"))
    X = dict(X, **{k: _clamp(X[k], k) for k in ("t", "t_lo", "u_f", "z0", "z1", "omega_d_prev", "omega_d_dot")})
    first = X["initialized"] < 0.5
    aided = P["diff_velocity_aided"] > 0.5
    known = ca.if_else(aided, e_v, ca.DM.zeros(3))
    z0 = ca.if_else(first, e_p, X["z0"])
    z1 = ca.if_else(first, ca.if_else(aided, ca.DM.zeros(3), e_v), X["z1"])
    e_p_dot = differentiator.differentiator_output(z1, known)

    t = X["t"]
    limited = variant == "fixed_time" and "position_boundary" in P                               # F1 + P1-P9
    practical_ = variant == "practical" or limited
    if variant == "fixed_time":
        u0, s = position.position_law(e_p, e_p_dot, SP["a_d"], t, _Gains(P), P["K_s"], P["gravity"], B,
                                      fixed_time.shaping(P, B, limits=limited))                    # F1
        if limited:
            xi = practical.integral_term(_clamp(X["integral"], "integral"), P)                    # P10
            u0 = practical.limit_acceleration(_clamp(u0 - xi, "u0"), P)                         # P4
        else:
            u0 = _clamp(u0, "u0")
    elif practical_:
        u0, s = position.position_law(e_p, e_p_dot, SP["a_d"], t, _Gains(P), P["K_s"], P["gravity"], B,
                                      practical.position_shaping(P, B))
        xi = practical.integral_term(_clamp(X["integral"], "integral"), P)                        # P10
        u0 = practical.limit_acceleration(_clamp(u0 - xi, "u0"), P)                             # P4
    else:
        law_fn = {"derived": position.position_law, "paper44": position.position_law_paper44}[law]
        u0, s = law_fn(e_p, e_p_dot, SP["a_d"], t, _Gains(P), P["K_s"], P["gravity"], B)
        u0 = _clamp(u0, "u0")

    u_f = X["u_f"]
    R_df = desired.desired_attitude(u_f, SP["psi_d"])
    if practical_:
        u39, _ = desired.desired_input(u0, R_df, R_b, P["mass"])
        u = ca.if_else(P["use_eq39"] > 0.5, u39, u0)                                              # P5
        thrust = practical.thrust_command(u, u0, R_b, P)                                          # P6
    else:
        u, thrust = desired.desired_input(u0, R_df, R_b, P["mass"])
    u_f_dot = desired.filter_rate(u_f, u, P["gamma"])
    omega_d = _clamp(desired.desired_angular_velocity(u_f, u_f_dot, SP["psi_d"], SP["psi_d_dot"]), "omega_d")

    raw = (omega_d - X["omega_d_prev"]) / dt
    omega_d_dot = _clamp(ca.if_else(first, ca.DM.zeros(3), X["omega_d_dot"] + alpha * (raw - X["omega_d_dot"])),
                         "omega_d_dot")

    R_e, q_e, e_omega = attitude.attitude_error(R_df, R_b, omega_b, omega_d)
    torque, s_omega = attitude.attitude_law(M, omega_b, R_e, q_e, e_omega, omega_d, omega_d_dot,
                                            P["k_eps"], P["K0"], P["lambda_omega"], B,
                                            practical.attitude_surface(P) if practical_ else None,     # P7
                                            practical.attitude_reach(P) if practical_ else None)       # P9
    extra = {}
    if practical_:
        extra["demand"] = ca.vertcat(thrust, torque)
        thrust, torque = practical.feasible_wrench(thrust, torque, P)                                 # P8

    z0n, z1n = differentiator.differentiator_step(z0, z1, e_p, known, dt, P["diff_L"], P["diff_lambda0"],
                                                  P["diff_lambda1"])
    t_next, t_lo_next = time_step(t, X["t_lo"], dt)
    if practical_:
        extra_state = {"integral": practical.integral_step(xi, s, dt, P)}                         # P10
    else:
        extra_state = {}
    state_next = pack("state", {
        "t": t_next, "t_lo": t_lo_next, "u_f": desired.filter_step(u_f, u, decay), "z0": z0n, "z1": z1n,
        "omega_d_prev": omega_d, "omega_d_dot": omega_d_dot,
        "cache_key": _constant_key(P, dt_in), "cache": constants, "initialized": 1, **extra_state,
    }, lay)
    command = pack("command", {
        "thrust": thrust, "torque": torque, "s": s, "s_omega": s_omega, "e_p": e_p, "e_v": e_v,
        "e_p_dot_hat": e_p_dot, "q_e": q_e, "e_omega": e_omega, "omega_d": omega_d, **extra,
    }, lay)
    return state_next, command


class _Gains:
    """Position gains read from the parameter vector."""

    def __init__(self, P):
        for n in ("k_s1", "lambda_s", "lambda_x1", "beta_m", "beta_M", "lambda_beta"):
            setattr(self, n, P[n])


def _symbols(lay, constants=None):
    syms = {k: ca.SX.sym(k, size(k, lay)) for k in ("params", "state", "setpoint", "meas")}
    syms["dt"] = ca.SX.sym("dt")
    if constants is not None:
        syms["constants"] = ca.SX.sym("constants", constants)
    return syms


def _variant_law(scenario, law):
    variant = variant_of(scenario) if scenario is not None else "paper"
    if law is None:
        law = scenario.position.law if scenario is not None else "derived"
    if law not in ("derived", "paper44"):
        raise ValueError(f"law={law!r}: must be 'derived' or 'paper44'")
    return variant, law


def _step_name(variant, law):
    return {"practical": "quav_step_practical", "fixed_time": "quav_step_fixed_time"}.get(variant, "quav_step" if law == "derived" else "quav_step_paper44")


def build_step(scenario=None, precision: str = "double", law: str | None = None) -> ca.Function:
    """The CasADi Function ``quav_step(params, state, setpoint, meas, dt) -> (state_next, command)``.

    The variant and the layout come from the scenario (:func:`layout_for`; the paper's law without
    rotors if no scenario is given).  ``law`` (paper variant only) defaults to the scenario's
    ``position.law`` ("derived" if no scenario is given); "paper44" builds the step with (44) as printed.
    """
    variant, law = _variant_law(scenario, law)
    lay = layout_for(scenario)
    s = _symbols(lay)
    xn, cmd = _step_expressions(*(unpack(k, s[k], lay) for k in ("params", "state", "setpoint", "meas")), s["dt"],
                                law, _backend(precision), variant, lay)
    return ca.Function(_step_name(variant, law), [s[k] for k in ("params", "state", "setpoint", "meas", "dt")],
                       [xn, cmd], ["params", "state", "setpoint", "meas", "dt"], ["state_next", "command"],
                       {"cse": True})


def build_step_parts(scenario=None, precision: str = "double", law: str | None = None):
    """The step of :func:`build_step` in the two parts the C library runs, and the cache's key.

    Returns ``(constants, core, key, valid_range)``: ``constants(params, dt) -> constants`` (:func:`step_constants`),
    ``core(params, state, setpoint, meas, dt, constants) -> (state_next, command)`` (the step given the
    constants) and ``key`` (:data:`CONSTANT_KEYS`: "dt" and parameter names, in the order of the state's
    ``cache_key``), and :data:`CACHE_RANGE`.  ``build_step`` is ``core`` applied to the state's ``cache``
    when ``cache_key`` equals the key's values exactly and the cache lies in the range, and to
    ``constants(params, dt)`` otherwise."""
    variant, law = _variant_law(scenario, law)
    lay = layout_for(scenario)
    s = _symbols(lay, dict(lay["state"])["cache"])
    P = unpack("params", s["params"], lay)
    constants = ca.Function("quav_step_constants", [s["params"], s["dt"]], [step_constants(P, s["dt"])],
                            ["params", "dt"], ["constants"], {"cse": True})
    xn, cmd = _step_expressions(P, *(unpack(k, s[k], lay) for k in ("state", "setpoint", "meas")), s["dt"], law,
                                _backend(precision), variant, lay, constants=s["constants"])
    ins = ("params", "state", "setpoint", "meas", "dt", "constants")
    core = ca.Function(_step_name(variant, law) + "_core", [s[k] for k in ins], [xn, cmd], list(ins),
                       ["state_next", "command"], {"cse": True})
    return constants, core, CONSTANT_KEYS, CACHE_RANGE


def build_reset(scenario=None, precision: str = "double") -> ca.Function:
    """``quav_reset(params) -> state``: t = 0, u_f = g e3 (hover), differentiator and omega_d' cleared, the
    cache of constants empty: key 0 and values below :data:`CACHE_RANGE` (-1), so that the first step
    computes them whatever its dt and gains."""
    lay = layout_for(scenario)
    p = ca.SX.sym("params", size("params", lay))
    P = unpack("params", p, lay)
    sz = dict(lay["state"])
    x = pack("state", {"t": 0, "t_lo": 0, "u_f": ca.vertcat(0, 0, P["gravity"]), "z0": ca.DM.zeros(3),
                       "z1": ca.DM.zeros(3), "omega_d_prev": ca.DM.zeros(3), "omega_d_dot": ca.DM.zeros(3),
                       "cache_key": ca.DM.zeros(sz["cache_key"]), "cache": ca.DM.ones(sz["cache"]) * (CACHE_RANGE[0] - 1.0),
                       "initialized": 0, **({"integral": ca.DM.zeros(3)} if "integral" in sz else {})}, lay)
    return ca.Function("quav_reset", [p], [x], ["params"], ["state"])


def _mix_inputs(scenario, lay):
    lay = layout_for(scenario) if lay is None else lay
    if "rotor_command" not in lay:
        return None
    p = ca.SX.sym("params", size("params", lay))
    c = ca.SX.sym("command", size("command", lay))
    P, Cm = unpack("params", p, lay), unpack("command", c, lay)
    args = (Cm["thrust"], Cm["torque"], P["rotor_x"], P["rotor_y"], P["rotor_yaw"], P["rotor_pinv"],
            P["rotor_thrust_min"], P["rotor_thrust_max"], P["rotor_k_f"])
    return lay, p, c, args


def build_mix(scenario, precision: str = "double", lay: dict | None = None) -> ca.Function | None:
    """``quav_mix(params, command) -> rotor_command``: the mixer (:mod:`.mixer`) applied to the command's
    thrust and torque, for a scenario with rotors (None without rotors).  ``lay`` (default
    :func:`layout_for`) is the vector layout, for another controller module with the same rotor fields."""
    del precision                          # the mixer has no transcendental function: one form for both
    got = _mix_inputs(scenario, lay)
    if got is None:
        return None
    lay, p, c, args = got
    out = mixer.prioritized_mix(*args)
    return ca.Function("quav_mix", [p, c], [pack("rotor_command", out, lay)], ["params", "command"],
                       ["rotor_command"], {"cse": True})


def build_mix_direct(scenario, precision: str = "double", lay: dict | None = None) -> ca.Function | None:
    """``quav_mix_direct(params, command) -> (rotor_command, feasible)``: step 0 of the mixer
    (:func:`.mixer.direct_mix`): when ``feasible`` is 1 its rotor command is :func:`build_mix`'s, bit for bit
    (the same expressions), and the C library's ``fxt_quav_mix`` returns it without the priority stages."""
    del precision
    got = _mix_inputs(scenario, lay)
    if got is None:
        return None
    lay, p, c, args = got
    out, ok = mixer.direct_mix(*args)
    return ca.Function("quav_mix_direct", [p, c], [pack("rotor_command", out, lay), ok], ["params", "command"],
                       ["rotor_command", "feasible"], {"cse": True})


def default_params(scenario) -> dict:
    """The parameter fields of a scenario: {field: [floats]} in the order of :func:`layout_for`."""
    v, pg, ag, dg = scenario.vehicle, scenario.position, scenario.attitude, scenario.differentiator
    vals = {
        "mass": [v.mass], "gravity": [v.gravity], "inertia": [x for row in v.inertia for x in row],
        "lambda_x1": [pg.lambda_x1], "lambda_s": [pg.lambda_s], "k_s1": [pg.k_s1], "K_s": list(pg.K_s),
        "beta_m": [pg.beta_m], "beta_M": [pg.beta_M], "lambda_beta": [pg.lambda_beta],
        "lambda_omega": [ag.lambda_omega], "k_eps": [ag.k_eps], "gamma": [ag.gamma], "K0": list(ag.K0),
        "diff_L": [dg.L], "diff_lambda0": [dg.lambda0], "diff_lambda1": [dg.lambda1],
        "diff_velocity_aided": [1.0 if dg.kind == "levant_velocity_aided" else 0.0],
        "omega_d_dot_cutoff": [ag.omega_d_dot_cutoff],
    }
    lay = layout_for(scenario)
    if variant_of(scenario) == "practical":
        vals.update(_practical_values(scenario.practical))
    if variant_of(scenario) == "fixed_time":
        if fixed_time_limits(scenario):
            vals.update(_practical_values(scenario.practical))
        ft = scenario.fixed_time
        vals.update({k: [getattr(ft, k) if ft is not None else fixed_time.DEFAULTS[k]] for k, _ in fixed_time.PARAMS})
    if "rotor_command" in lay:
        vals.update(rotor_param_values(v))
    assert [k for k, _ in lay["params"]] == list(vals), "default_params out of step with the layout"
    for (k, n) in lay["params"]:
        assert len(vals[k]) == n and all(math.isfinite(x) for x in vals[k]), k
    return vals


def _practical_values(pr) -> dict:
    """The :data:`fxtsym.quadrotor.practical.PARAMS` fields of a ``[practical]`` section: {field: [floats]}."""
    return {
        "position_boundary": [pr.position_boundary], "error_linear": [pr.error_linear],
        "error_margin": [pr.error_margin], "s_cap": [pr.s_cap], "thrust_headroom": [pr.thrust_headroom],
        "max_tilt": [math.radians(pr.max_tilt_deg)], "attitude_rate_linear": [pr.attitude_rate_linear],
        "attitude_rate_margin": [pr.attitude_rate_margin],
        "use_eq39": [1.0 if pr.desired_input == "paper39" else 0.0],
        "thrust_norm": [1.0 if pr.thrust == "norm" else 0.0],
        "attitude_s_linear": [pr.attitude_s_linear], "attitude_s_margin": [pr.attitude_s_margin],
        "integral_gain": [pr.integral_gain], "integral_limit": [pr.integral_limit],
    }


def rotor_param_values(vehicle) -> dict:
    """The :func:`rotor_params` fields of a vehicle with ``[vehicle.rotors]``: {field: [floats]}.

    ``rotor_pinv`` is the allocation's pseudo-inverse (:func:`.rotors.pseudo_inverse`): the closed form for
    the '+' and 'x' layouts, the general formula for positions."""
    from .rotors import pseudo_inverse, rotor_xy
    r = vehicle.rotors
    rx, ry = rotor_xy(r)
    ryaw = [sp_ * r.c_tau_f for sp_ in r.spin]
    B = pseudo_inverse(rx, ry, ryaw, closed_form=r.positions is None)
    return {"rotor_x": list(rx), "rotor_y": list(ry), "rotor_yaw": ryaw,
            "rotor_pinv": [float(x) for x in B.T.ravel()],
            "rotor_thrust_min": [r.thrust_min], "rotor_thrust_max": [r.thrust_max],
            "rotor_k_f": [r.k_f if r.k_f is not None else 0.0]}


def params_vector(scenario):
    """The scenario's parameters as one flat list (layout order)."""
    vals = default_params(scenario)
    return [x for k, _ in layout_for(scenario)["params"] for x in vals[k]]
