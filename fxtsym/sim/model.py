"""The simulator's truth model: the plant (31)-(34) with the scenario's disturbances, and the reference.

These are the simulator's own CasADi Functions (the plant is not part of the controller
artifacts); the controller always comes from generated/ (see :mod:`fxtsym.sim.artifacts`).

* ``sim_rk4(x, act, d_a, d_m, d_b, h) -> x_next``: one fixed RK4 step with the actuator input held,
  the disturbances given at the step's three times; the quaternion is renormalised after every
  step.  ``sim_period`` chains ``nsub`` of them over one control period (zero-order hold).
* the actuator input ``act`` (:func:`act_size`) is the wrench [thrust, torque] applied exactly (the
  paper's assumption, no ``[vehicle.rotors]``), or, with n rotors, the n commanded rotor thrusts: they
  are clipped to [thrust_min, thrust_max] and pass a first-order lag with the motor time constant (n
  more plant states, the actual rotor thrusts, starting at each rotor's hover thrust m g B_i0: m g/n
  for the '+' and 'x' layouts); the plant receives the wrench A f they produce
  (:mod:`fxtsym.quadrotor.rotors`, any geometry);
* ``[simulation.wind]``: quadratic drag -drag |v - w| (v - w)/m on v', w(t) the wind velocity;
* ``sim_reference(t) -> (setpoint, d1)``: the controller's setpoint [p_d, v_d, a_d, psi_d,
  psi_d_dot] and d1 (logged); ``sim_disturbance(t)``: [d1, d2, d3, wind] in the units of (31)-(34);
* ``sim_measure(x, noise) -> meas``: the controller's measurement [p, v, q, omega] from the plant
  state plus a noise sample [dp, dv, dtheta, domega] (12; q is rotated by the small rotation dtheta).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from ..core.expressions import sympy_to_casadi
from ..core.so3 import quat_mul
from ..quadrotor.plant import NX, plant_rhs
from ..quadrotor.rotors import allocation, hover_thrusts, rotor_xy
from ..scenarios import T, Scenario

__all__ = ["reference_function", "disturbance_function", "rk4_step_function", "period_function",
           "initial_plant_state", "measure_function", "noise_samples", "plant_size", "act_size", "ND", "NNOISE", "NACT"]

#: size of the disturbance vector [d1, d2, d3, wind]
ND = 12
#: size of a measurement-noise sample [dp, dv, dtheta, domega]
NNOISE = 12
#: size of the actuator input without rotors: [thrust, torque] (:func:`act_size`: n with n rotors)
NACT = 4


def _lagged(scn) -> bool:
    r = scn.vehicle.rotors
    return r is not None and r.time_constant > 0


def act_size(scn) -> int:
    """Size of the actuator input: 4 ([thrust, torque]) without rotors, else the number of rotors."""
    r = scn.vehicle.rotors
    return NACT if r is None else len(r.spin)


def plant_size(scn) -> int:
    """Number of plant states: 13, plus the n rotor thrusts when they lag."""
    return NX + (act_size(scn) if _lagged(scn) else 0)


def _sig(exprs, t):
    return ca.vertcat(*[sympy_to_casadi(e, (T,), (t,)) for e in exprs])


def reference_function(scn: Scenario) -> ca.Function:
    """``sim_reference(t) -> (setpoint, d1)``: the setpoint [p_d, v_d, a_d, psi_d, psi_d_dot] and d1 (for
    the logs); the plant's disturbances come from :func:`disturbance_function`."""
    t = ca.SX.sym("t")
    p, v, a = scn.reference()
    psi = scn.trajectory.psi_d
    sp_vec = ca.vertcat(_sig(p, t), _sig(v, t), _sig(a, t), _sig((psi,), t), _sig((sp.diff(psi, T),), t))
    return ca.Function("sim_reference", [t], [sp_vec, _sig(scn.disturbances.d1, t)], ["t"], ["setpoint", "d1"])


def disturbance_function(scn: Scenario, scaled: bool = False) -> ca.Function:
    """``sim_disturbance(t) -> d``: [d1, d2, d3, wind] (12) in the units of (31)-(34), wind in m/s.

    ``scaled``: ``sim_disturbance(t, scale)`` with d1, d2, d3 multiplied by ``scale`` (the wind is not),
    the disturbance amplitude of a campaign, given at run time (the C loop does the same)."""
    t = ca.SX.sym("t")
    d = ca.vertcat(_sig(scn.disturbances.d1, t), _sig(scn.d2_accel(), t), _sig(scn.d3_accel(), t))
    wind = _sig(scn.simulation.wind.velocity, t)
    if not scaled:
        return ca.Function("sim_disturbance", [t], [ca.vertcat(d, wind)], ["t"], ["d"], {"cse": True})
    k = ca.SX.sym("scale")
    return ca.Function("sim_disturbance", [t, k], [ca.vertcat(k * d, wind)], ["t", "scale"], ["d"], {"cse": True})


def _rhs_function(scn: Scenario):
    """(Z, act, d) -> Zdot of the truth model (module docstring)."""
    M = ca.DM(np.array(scn.vehicle.inertia))
    m, g = scn.vehicle.mass, scn.vehicle.gravity
    ro = scn.vehicle.rotors
    drag = scn.simulation.wind.drag
    n = act_size(scn)
    if ro is not None:
        rx, ry = rotor_xy(ro)
        A = allocation(rx, ry, [sp_ * ro.c_tau_f for sp_ in ro.spin])

    def rhs(Z, act, d):
        if ro is None:
            thrust, torque = act[0], act[1:4]
        else:
            f_cmd = ca.fmin(ca.fmax(act, ro.thrust_min), ro.thrust_max)
            f = Z[NX:NX + n] if _lagged(scn) else f_cmd
            W = A @ f
            thrust, torque = W[0], W[1:4]
        xdot = plant_rhs(Z[0:NX], thrust, torque, d[0:3], d[3:6], d[6:9], m, g, M)
        if drag > 0:
            v_air = Z[3:6] - d[9:12]
            xdot = ca.vertcat(xdot[0:3], xdot[3:6] - (drag / m) * ca.norm_2(v_air) * v_air, xdot[6:NX])
        if _lagged(scn):
            xdot = ca.vertcat(xdot, (f_cmd - Z[NX:NX + n]) / ro.time_constant)
        return xdot

    return rhs


def rk4_step_function(scn: Scenario) -> ca.Function:
    """``sim_rk4(x, act, d_a, d_m, d_b, h) -> x_next``: one classical RK4 step of the truth model with the
    actuator input held and the disturbances [d1, d2, d3, wind] given at t, t + h/2 and t + h (so that a
    loop evaluates them twice per step, not three times); the quaternion is renormalised afterwards."""
    nx = plant_size(scn)
    X = ca.SX.sym("x", nx)
    act = ca.SX.sym("act", act_size(scn))
    da, dm, db = ca.SX.sym("d_a", ND), ca.SX.sym("d_m", ND), ca.SX.sym("d_b", ND)
    h = ca.SX.sym("h")
    rhs = _rhs_function(scn)
    k1 = rhs(X, act, da)
    k2 = rhs(X + h / 2 * k1, act, dm)
    k3 = rhs(X + h / 2 * k2, act, dm)
    k4 = rhs(X + h * k3, act, db)
    Z = X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    q = Z[6:10]
    Z = ca.vertcat(Z[0:6], q / ca.norm_2(q), Z[10:nx])
    return ca.Function("sim_rk4", [X, act, da, dm, db, h], [Z],
                       ["x", "act", "d_a", "d_m", "d_b", "h"], ["x_next"], {"cse": True})


def measure_function(scn: Scenario) -> ca.Function:
    """``sim_measure(x, noise) -> meas``: [p + dp, v + dv, q * exp(dtheta/2), omega + domega] (13)."""
    X = ca.SX.sym("x", plant_size(scn))
    nz = ca.SX.sym("noise", NNOISE)
    th = nz[6:9]
    a = ca.norm_2(th)
    half = 0.5 * a
    # exp(dtheta/2) as a unit quaternion; sin(a/2)/a -> 1/2 at a = 0
    k = ca.if_else(a > 1e-12, ca.sin(half) / ca.fmax(a, 1e-12), 0.5)
    dq = ca.vertcat(ca.cos(half), k * th)
    q = quat_mul(X[6:10], dq)
    y = ca.vertcat(X[0:3] + nz[0:3], X[3:6] + nz[3:6], q / ca.norm_2(q), X[10:13] + nz[9:12])
    return ca.Function("sim_measure", [X, nz], [y], ["x", "noise"], ["meas"], {"cse": True})


def period_function(scn: Scenario, h: float, nsub: int, scaled: bool = False) -> ca.Function:
    """nsub RK4 steps of size h with the actuator input held: x(t + nsub h) from x(t).

    The sub-step times are t + i h and t + i h + h/2, computed exactly as the C loop of the
    ``c`` backend computes them.  ``scaled``: a fourth input, the disturbance scale of
    :func:`disturbance_function`."""
    step = rk4_step_function(scn)
    dist = disturbance_function(scn, scaled)
    X = ca.MX.sym("x", plant_size(scn))
    act = ca.MX.sym("act", act_size(scn))
    t = ca.MX.sym("t")
    k = ca.MX.sym("scale")
    extra = (k,) if scaled else ()
    Z = X
    d_a = dist(t, *extra)
    for i in range(nsub):
        ti = t + i * h
        d_m = dist(ti + h / 2, *extra)
        d_b = dist(t + (i + 1) * h, *extra)
        Z = step(Z, act, d_a, d_m, d_b, h)
        d_a = d_b
    if scaled:
        return ca.Function("sim_period", [X, act, t, k], [Z], ["x", "act", "t", "scale"], ["x_next"])
    return ca.Function("sim_period", [X, act, t], [Z], ["x", "act", "t"], ["x_next"])


def initial_plant_state(scn: Scenario) -> np.ndarray:
    """[p, v, q, omega] of ``[initial]``, plus the rotor thrusts at hover (m g B_i0, m g/n for the '+' and 'x'
    layouts) when they lag."""
    i = scn.initial
    x = [i.p, i.v, i.q, i.omega]
    if _lagged(scn):
        ro = scn.vehicle.rotors
        rx, ry = rotor_xy(ro)
        if ro.positions is None:
            x.append([scn.vehicle.mass * scn.vehicle.gravity / len(ro.spin)] * len(ro.spin))
        else:
            x.append(hover_thrusts(rx, ry, [s * ro.c_tau_f for s in ro.spin], scn.vehicle.mass * scn.vehicle.gravity))
    return np.concatenate(x).astype(float)


def noise_samples(scn: Scenario, k0: int, n: int) -> np.ndarray | None:
    """Measurement-noise samples (n, 12) for control periods k0 .. k0 + n - 1, or None without noise.

    Sample k depends only on (seed, k) (NumPy Philox keyed by the seed, advanced to k), so a chunked run
    and a resumed run see the same noise."""
    nz = scn.simulation.noise
    sig = np.repeat([nz.p, nz.v, nz.q, nz.omega], 3)
    if not np.any(sig > 0):
        return None
    bitgen = np.random.Philox(key=nz.seed)
    bitgen.advance(k0 * NNOISE * 2 // 4)     # Philox4x64: one counter step gives four 64-bit draws
    # Box-Muller on uniform pairs keeps the draw count fixed per sample, so advance() is exact
    u = np.random.Generator(bitgen).random((n, NNOISE, 2))
    z = np.sqrt(-2.0 * np.log1p(-u[..., 0])) * np.cos(2.0 * np.pi * u[..., 1])
    return z * sig
