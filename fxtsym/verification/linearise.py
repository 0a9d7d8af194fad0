"""The sampled-data closed loop about hover, linearised: the matrix whose eigenvalues say whether it flies.

The loop that flies (``fxtsym simulate``, the C library on a vehicle) is sampled-data:

* the plant (31)-(34) (:func:`fxtsym.quadrotor.plant.plant_rhs`) with the first-order motor lag of each
  rotor thrust, f_i' = (f_cmd,i - f_i)/time_constant, in continuous time; the rotor thrusts make the
  wrench A f (:func:`fxtsym.quadrotor.rotors.allocation`);
* the commanded rotor thrusts held over one control period dt (zero-order hold);
* the controller's step (:func:`fxtsym.quadrotor.controller.build_step`, the CasADi Function the C is
  generated from) and its mixer (:func:`~fxtsym.quadrotor.controller.build_mix`): a discrete map with
  its own state, the filter (40) ``u_f``, the omega_d' filter (``omega_d_prev``, ``omega_d_dot``) and
  the differentiator (``z0``, ``z1``).

Linearised about hover (p = p_d = 0, v = 0, q = 1, omega = 0, every rotor at m g/4, u_f = g e3,
z0 = z1 = 0, omega_d = 0, no disturbance), with the plant discretised exactly over one period
(``scipy.signal.cont2discrete``, ZOH: the matrix exponential), it is

    x_p[k+1] = Ad x_p[k] + Bd u[k]             y[k] = C x_p[k]            (the measurement)
    x_c[k+1] = F x_c[k] + G y[k]               u[k] = H x_c[k] + D y[k]   (the step and the mixer)

and the closed loop is x[k+1] = Phi x[k], Phi = [[Ad + Bd D C, Bd H], [G C, F]] (:func:`close_loop`).
The quaternion enters as its vector part q_v (q = (1, q_v) to first order); the plant state is
[p, v, q_v, omega] and, with a lag, the rotor thrusts (as many as the layout has).

What is linearised, and what is not (stated in every prediction, :data:`ASSUMPTIONS`):

* **beta(t) at beta_M**: the step is evaluated at t = :func:`steady_time` (beta within 1e-12 relative
  of beta_M, beta' = 0): the steady hover the prediction is about, not the first second.
* **Only the practical variant.**  The paper's law has sign(s) in (20) and in (52): at hover s = 0 and
  sign has no derivative (its describing gain grows without bound as the amplitude goes to 0).  The
  practical variant's boundary layers (P1: sat(s/eps_s)) and saturations (P2, P3, P7, P9) are linear
  near hover, so its step is differentiable there.  :func:`hover_model` refuses the other variants
  with the reason (:class:`NotLinearisable`).
* **The differentiator is not linearised.**  Levant's differentiator has sign(sigma) and
  |sigma|^(1/2) sign(sigma): neither is differentiable at sigma = 0, and its discrete-time behaviour
  at hover is a chattering of amplitude O(L dt^2), not a linear mode.  For the velocity-aided kind
  (the shipped one) the estimate is e_p' = e_v + z1, and z1 changes by at most lambda0 L dt per step
  (|z1'| <= lambda0 L): it is a bounded, slowly varying input to the loop, not a feedback path.  The
  prediction holds z1 = 0 (so the estimate is the measured e_v) and drops z0, z1 from the state.  The
  plain kind (``levant``), where z1 *is* the velocity estimate, is refused.  Whether this is honest is
  decided by flights: ``bench/bench_flight_prediction.py``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.signal import cont2discrete

from ..core.errors import FxtError, InputError
from ..quadrotor import controller as ctl
from ..quadrotor.plant import plant_rhs
from ..quadrotor.rotors import allocation

__all__ = ["NotLinearisable", "HoverModel", "SampledLoop", "hover_model", "close_loop", "zoh", "steady_time",
           "ASSUMPTIONS", "PLANT_STATES", "CONTROLLER_STATES"]

#: the controller's state fields in the linearised loop (z0, z1, t and the caches are held, see module docstring)
CONTROLLER_STATES = ("u_f", "omega_d_prev", "omega_d_dot")
#: the plant's state fields in the linearised loop (and "rotor_thrust" with a lag)
PLANT_STATES = ("p", "v", "q_v", "omega")

#: the central-difference step of the controller's Jacobians (in m, m/s, rad, rad/s, m/s^2: every input)
FD_STEP = 1e-6

ASSUMPTIONS = (
    "sampled-data loop about hover: plant (31)-(34) with first-order rotor lag discretised exactly over one "
    "control period (zero-order hold), the generated step and mixer linearised (central differences of the CasADi step)",
    "beta(t) at beta_M (steady hover, t large)",
    "practical variant only: its boundary layer P1 makes (20) linear near s = 0 (sign(s) of the paper's law has "
    "no linearisation)",
    "differentiator not linearised: velocity-aided, its correction z1 is rate-limited (|z1'| <= lambda0 L) and is "
    "held at 0, so the estimate of e_p' is the measured e_v",
)


class NotLinearisable(FxtError, ValueError):
    """The scenario's closed loop has no linearisation at hover; the message says why."""


@dataclass(frozen=True)
class SampledLoop:
    """The linearised closed loop over one control period.

    Attributes
    ----------
    phi : ndarray (n, n)
        x[k+1] = phi x[k], x = [plant state, controller state].
    names : tuple of str
        one name per entry of x (``"p[0]"``, ..., ``"u_f[2]"``).
    dt : float
        the control period (s).
    time_constant : float
        the motor lag (s) of this loop.
    """
    phi: np.ndarray
    names: tuple
    dt: float
    time_constant: float

    def eigenvalues(self) -> np.ndarray:
        """The discrete-time eigenvalues of ``phi``, sorted by decreasing modulus (then angle)."""
        ev = np.linalg.eigvals(self.phi)
        return ev[np.lexsort((np.angle(ev), -np.abs(ev)))]

    def spectral_radius(self) -> float:
        return float(np.abs(self.eigenvalues()).max())


def zoh(A, B, dt: float):
    """(Ad, Bd): the exact zero-order-hold discretisation of x' = A x + B u over dt (``cont2discrete``)."""
    n, m = A.shape[0], B.shape[1]
    Ad, Bd, *_ = cont2discrete((A, B, np.zeros((0, n)), np.zeros((0, m))), dt, method="zoh")
    return np.asarray(Ad), np.asarray(Bd)


def close_loop(Ad, Bd, C, F, G, H, D) -> np.ndarray:
    """Phi of the sampled loop x_p+ = Ad x_p + Bd u, y = C x_p, x_c+ = F x_c + G y, u = H x_c + D y."""
    top = np.hstack([Ad + Bd @ D @ C, Bd @ H])
    bottom = np.hstack([G @ C, F])
    return np.vstack([top, bottom])


def steady_time(lambda_beta: float) -> float:
    """The time (s) at which the step is linearised: beta(t) within 1e-12 (relative) of beta_M."""
    return max(1.0, 28.0 / lambda_beta) if lambda_beta > 0 else 1.0


def _refusal(scenario) -> str | None:
    variant = ctl.variant_of(scenario)
    if variant != "practical":
        return (f"variant {variant!r}: the prediction linearises the practical variant only (rule); the paper's law "
                f"has sign(s) in (20) and (52), which has no derivative at hover (s = 0)"
                if variant == "paper" else
                f"variant {variant!r}: the prediction linearises the practical variant only (rule)")
    if scenario.differentiator.kind != "levant_velocity_aided":
        return (f"differentiator kind {scenario.differentiator.kind!r}: the prediction needs 'levant_velocity_aided' "
                f"(rule); in the plain kind z1 is the velocity estimate, driven only by sign(sigma), which has no "
                f"linearisation at hover")
    if scenario.vehicle.rotors is None:
        return "no [vehicle.rotors]: the prediction needs the rotors (rule)"
    return None


def _fields(lay, kind, names):
    """Indices into the vector of ``kind`` of the fields ``names`` and one label per index."""
    idx, labels, i = [], [], 0
    for name, n in lay[kind]:
        if name in names:
            idx += list(range(i, i + n))
            labels += [f"{name}[{j}]" for j in range(n)] if n > 1 else [name]
        i += n
    return idx, labels


class HoverModel:
    """The Jacobians of one scenario's controller and plant at hover, built once, evaluated per (rate, lag).

    Build it with :func:`hover_model`.  :meth:`loop` returns the :class:`SampledLoop` at a control rate
    (Hz) and motor lag (s); the scenario's own values when omitted.
    """

    def __init__(self, scenario):
        why = _refusal(scenario)
        if why is not None:
            raise NotLinearisable(why)
        self.scenario = scenario
        v = scenario.vehicle
        self.rotors = v.rotors
        self.mass, self.gravity = float(v.mass), float(v.gravity)
        self.M = np.array(v.inertia, dtype=float)
        lay = ctl.layout_for(scenario)
        self.layout = lay
        self._build_controller(lay)
        self._build_plant()

    # -- the controller: step and mixer, linearised at hover ------------------------------------------------
    def _build_controller(self, lay):
        scn = self.scenario
        step = ctl.build_step(scn)
        mix = ctl.build_mix(scn)
        P = np.array(ctl.params_vector(scn), dtype=float)
        self.params = P
        reset = ctl.build_reset(scn)
        x0 = np.array(reset(P)).ravel()
        Xf = ctl.unpack("state", np.arange(x0.size), lay)
        ns = ctl.size("state", lay)
        nm = ctl.size("meas", lay)
        xs = ca.SX.sym("x", ns)
        ys = ca.SX.sym("y", nm)
        dt = ca.SX.sym("dt")
        sp = np.zeros(ctl.size("setpoint", lay))
        # the steady state: t at beta_M, initialized, the cache of constants filled for this dt
        x_eq = ca.SX(x0)
        t_idx = int(Xf["t"])
        x_eq[t_idx] = steady_time(scn.position.lambda_beta)
        x_eq[int(Xf["initialized"])] = 1.0
        ps = ca.SX.sym("params", P.size)
        consts = ctl.step_constants(ctl.unpack("params", ps, lay), dt)
        key = ca.vertcat(*[dt if k == "dt" else ps[self._param_index(k)] for k in ctl.CONSTANT_KEYS])
        for j, i in enumerate(np.atleast_1d(Xf["cache_key"])):
            x_eq[int(i)] = key[j]
        for j, i in enumerate(np.atleast_1d(Xf["cache"])):
            x_eq[int(i)] = consts[j]
        cidx, self.controller_names = _fields(lay, "state", CONTROLLER_STATES)
        self.cidx = cidx
        self._xc_eq = x0[cidx]                 # u_f = g e3, the omega_d' filter at 0 (the reset values)
        # the linearised state enters as a deviation from x_eq
        x_full = x_eq
        for j, i in enumerate(cidx):
            x_full[i] = x_eq[i] + xs[j]
        xs_c = xs[:len(cidx)]
        xn, cmd = step(ps, x_full, sp, ys, dt)
        rotor = mix(ps, cmd)
        rc = dict(lay["rotor_command"])
        rt_off = 0
        for name, n in lay["rotor_command"]:
            if name == "rotor_thrust":
                break
            rt_off += n
        u = rotor[rt_off:rt_off + rc["rotor_thrust"]]
        # the rotor thrusts at hover: the mixer's for the command (thrust m g, torque 0)
        hover_cmd = {k: np.zeros(n) for k, n in lay["command"]}
        hover_cmd["thrust"] = np.array([self.mass * self.gravity])
        hover_vec = np.concatenate([hover_cmd[k] for k, _ in lay["command"]])
        self._hover_thrusts = lambda: np.array(mix(P, hover_vec)).ravel()[rt_off:rt_off + rc["rotor_thrust"]]
        xc_next = ca.vertcat(*[xn[i] for i in cidx])
        f = ca.Function("hover_controller", [xs_c, ys, dt, ps], [ca.vertcat(xc_next, u)])
        self._n_in = (len(cidx), nm)
        self._controller = f
        # central differences: 2 (n_c + n_y) evaluations at once
        self._controller_map = f.map(2 * (len(cidx) + nm))
        self.nm = nm

    def _param_index(self, name):
        i = 0
        for n_, k in self.layout["params"]:
            if n_ == name:
                return i
            i += k
        raise KeyError(name)

    def _measurement_at_hover(self):
        return np.array([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0], dtype=float)

    # -- the plant: (31)-(34) with rotor lag, linearised at hover -------------------------------------------
    def _build_plant(self):
        # the rotor geometry as the controller's parameters hold it (the scenario's [vehicle.rotors]), so that
        # any number of rotors the layout has is linearised the same way
        P, lay = self.params, self.layout
        sizes = dict(lay["params"])
        geo = {k: P[self._param_index(k):self._param_index(k) + sizes[k]] for k in ("rotor_x", "rotor_y", "rotor_yaw")}
        n = len(geo["rotor_x"])
        self.n_rotors = n
        A_alloc = allocation([float(x) for x in geo["rotor_x"]], [float(y) for y in geo["rotor_y"]],
                             [float(k) for k in geo["rotor_yaw"]])
        z = ca.SX.sym("z", 12)                        # p, v, q_v, omega
        f = ca.SX.sym("f", n)                         # rotor thrusts
        X = ca.vertcat(z[0:6], 1, z[6:9], z[9:12])
        W = A_alloc @ f
        M = ca.DM(self.M)
        zero3 = ca.DM.zeros(3)
        xdot = plant_rhs(X, W[0], W[1:4], zero3, zero3, zero3, self.mass, self.gravity, M)
        zdot = ca.vertcat(xdot[0:6], xdot[7:10], xdot[10:13])
        F = ca.Function("hover_plant", [z, f], [zdot, ca.jacobian(zdot, z), ca.jacobian(zdot, f)])
        # hover: the rotor thrusts the mixer gives for (m g, 0) (equal thrusts for the symmetric layouts)
        self.f_hover = np.array(self._hover_thrusts(), dtype=float).ravel()
        r0, A0, B0 = (np.array(o) for o in F(np.zeros(12), self.f_hover))
        self.plant_residual = float(np.abs(r0).max())
        self.A_rigid, self.B_rigid = A0, B0
        # measurement y = [p, v, q (4), omega] of [p, v, q_v, omega]: q = (1, q_v) to first order
        C = np.zeros((13, 12))
        C[0:6, 0:6] = np.eye(6)
        C[7:10, 6:9] = np.eye(3)
        C[10:13, 9:12] = np.eye(3)
        self.C_rigid = C
        self.plant_names = tuple(f"{n}[{j}]" for n in PLANT_STATES for j in range(3))

    def continuous_plant(self, time_constant: float):
        """(A, B, C, names) of the plant about hover; with a lag > 0 the rotor thrusts are four more states."""
        A0, B0, C0 = self.A_rigid, self.B_rigid, self.C_rigid
        if time_constant <= 0:
            return A0, B0, C0, self.plant_names
        n = self.n_rotors
        A = np.zeros((12 + n, 12 + n))
        A[0:12, 0:12] = A0
        A[0:12, 12:] = B0
        A[12:, 12:] = -np.eye(n) / time_constant
        B = np.zeros((12 + n, n))
        B[12:, :] = np.eye(n) / time_constant
        C = np.hstack([C0, np.zeros((13, n))])
        return A, B, C, self.plant_names + tuple(f"rotor_thrust[{j}]" for j in range(n))

    def controller(self, dt: float, params=None):
        """(F, G, H, D, residual) of the controller at hover for the period dt; ``residual`` is the largest
        change of the state or the rotor thrusts from their hover values in one step (0 at an equilibrium).

        The Jacobians are central differences of the CasADi step (step :data:`FD_STEP` in every input):
        the practical step is differentiable at hover, but its automatic derivative is not finite there
        (norms of zero vectors in P7, |x|^p in tau and phi, each multiplied by a factor that vanishes at
        hover), so CasADi's own Jacobian cannot be evaluated at the point itself.  The one-sided
        derivatives agree; the error of the central difference is O(FD_STEP) for these kinks."""
        nc, ny = self._n_in
        P = self.params if params is None else np.asarray(params, dtype=float)
        y0 = self._measurement_at_hover()
        z0 = np.concatenate([np.zeros(nc), y0])
        n = nc + ny
        E = np.eye(n) * FD_STEP
        Z = np.hstack([z0[:, None] + E, z0[:, None] - E])
        out = np.array(self._controller_map(Z[:nc], Z[nc:], dt, P))
        J = (out[:, :n] - out[:, n:]) / (2 * FD_STEP)
        centre = np.array(self._controller(np.zeros(nc), y0, dt, P)).ravel()
        F, G = J[:nc, :nc], J[:nc, nc:]
        H, D = J[nc:, :nc], J[nc:, nc:]
        resid = max(float(np.abs(centre[:nc] - self._xc_eq).max()), float(np.abs(centre[nc:] - self.f_hover).max()))
        for name, a in (("F", F), ("G", G), ("H", H), ("D", D)):
            if not np.isfinite(a).all():
                raise NotLinearisable(f"the step's Jacobian {name} at hover is not finite (dt = {dt!r} s)")
        return F, G, H, D, resid

    def param_index(self, name: str) -> int:
        """The index of a (one-entry) parameter field in the parameter vector :attr:`params`."""
        return self._param_index(name)

    def loop(self, control_rate: float | None = None, time_constant: float | None = None,
             params=None) -> SampledLoop:
        """The :class:`SampledLoop` at ``control_rate`` (Hz) and motor lag ``time_constant`` (s); ``params``: another
        parameter vector for the controller (default: the scenario's, :attr:`params`)."""
        rate = self.scenario.simulation.control_rate if control_rate is None else control_rate
        lag = self.rotors.time_constant if time_constant is None else time_constant
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise InputError(f"control_rate={rate!r}: rule: a finite number > 0 (Hz)")
        if not (isinstance(lag, (int, float)) and math.isfinite(lag) and lag >= 0):
            raise InputError(f"time_constant={lag!r}: rule: a finite number >= 0 (s)")
        dt = 1.0 / float(rate)
        A, B, C, pnames = self.continuous_plant(float(lag))
        Ad, Bd = zoh(A, B, dt)
        F, G, H, D, _ = self.controller(dt, params)
        phi = close_loop(Ad, Bd, C, F, G, H, D)
        return SampledLoop(phi=phi, names=tuple(pnames) + tuple(self.controller_names), dt=dt,
                           time_constant=float(lag))


def hover_model(scenario) -> HoverModel:
    """The :class:`HoverModel` of a scenario; raises :class:`NotLinearisable` (with the reason) for a scenario
    whose loop has no linearisation at hover (see the module docstring)."""
    return HoverModel(scenario)
