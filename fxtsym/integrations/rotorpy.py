"""The generated controller in RotorPy (rotorpy 3.0.0, the optional extra ``fxtsym[rotorpy]``; no torch).

* :class:`FxtsymController`: a RotorPy controller (``update(t, state, flat_output) -> dict``) running the
  generated C (through :mod:`.binding`) at its own fixed control rate inside RotorPy's steps, holding the
  command in between;
* :func:`quad_params_from_scenario` (RotorPy's ``quad_params`` from a scenario with ``[vehicle.rotors]``)
  and :func:`vehicle_from_quad_params` (the scenario's ``[vehicle]`` tables from ``quad_params``, and the
  rotor order);
* :class:`ScenarioMultirotor`: RotorPy's ``Multirotor`` with what fxtsym's plant has and RotorPy lacks:
  ideal actuation (the commanded wrench applied directly: the paper's assumption, for a scenario without
  rotors), the scenario's disturbances d1, d2, d3 of (31)-(34), its gravity, a lag-free rotor model;
* :class:`ScenarioWind`: the scenario's wind as a RotorPy wind profile.

Conventions mapped (``generated/README.md``, "Conventions"): both worlds are z up and both body frames
have z along the thrust; RotorPy's quaternion ``[x, y, z, w]`` (scalar last, body to world) becomes
fxtsym's ``(w, x, y, z)``; RotorPy's ``w`` is the body rate in body coordinates, as fxtsym's ``omega``;
the flat outputs ``x, x_dot, x_ddot, yaw, yaw_dot`` are ``p_d, v_d, a_d, psi_d, psi_d_dot``.  The
controller's clock (beta(t)) starts at the first ``update`` after construction or :meth:`reset`
(``generated/README.md``, "Time, beta(t) and reset").

Outputs (always all of them: RotorPy's ``Environment.run`` builds its Plotter from ``cmd_q``,
``cmd_motor_speeds``, ``cmd_moment`` and ``cmd_thrust`` even without plotting): ``cmd_thrust`` (N),
``cmd_moment`` (N m, body), ``cmd_motor_speeds`` (rad/s, RotorPy's rotor order; with a mixer, fxtsym's
own: ``fxt_quav_mix``), ``cmd_motor_thrusts`` (N), ``cmd_q`` (the desired attitude R_d, scalar last),
``cmd_w`` (the desired rate ``R_e' omega_d`` in body coordinates).  Give the vehicle
``control_abstraction='cmd_motor_speeds'`` (fxtsym's mixer) or ``'cmd_ctbm'`` (RotorPy's allocation).
"""
from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError

try:
    from rotorpy.vehicles.multirotor import Multirotor
except ImportError as exc:                       # pragma: no cover - depends on the installation
    raise ImportError("fxtsym.integrations.rotorpy needs RotorPy: pip install 'fxtsym[rotorpy]' "
                      f"(rotorpy==3.0.0) ({exc})") from exc

__all__ = ["FxtsymController", "ScenarioMultirotor", "ScenarioWind", "quad_params_from_scenario",
           "vehicle_from_quad_params", "vehicle_toml", "replace_vehicle", "initial_state", "rotor_order",
           "ABSTRACTIONS", "NO_AERO_KEYS"]

#: the control abstractions of RotorPy the controller feeds
ABSTRACTIONS = ("cmd_motor_speeds", "cmd_ctbm")
#: RotorPy's rotor-aerodynamics coefficients fxtsym's plant does not have (set to 0 by quad_params_from_scenario)
NO_AERO_KEYS = ("k_d", "k_z", "k_h", "k_flap")


# ----------------------------------------------------------------------------- quaternions
def _quat_mul(p, q):
    """Hamilton product, scalar first."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw])


def _rot(q):
    """R(q), scalar first (body to world)."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


# ----------------------------------------------------------------------------- quad_params
def _rotor_geometry(scn):
    from ..quadrotor.rotors import rotor_xy
    r = scn.vehicle.rotors
    xs, ys = rotor_xy(r)
    return xs, ys, r


_PLACEHOLDER = "placeholder (unused: ideal actuation applies the commanded wrench; see ScenarioMultirotor)"


def quad_params_from_scenario(scn, *, k_f: float | None = None) -> dict:
    """RotorPy's ``quad_params`` for a scenario's vehicle.

    With ``[vehicle.rotors]``: the rotors in fxtsym's order (``rotor_pos`` keys r1..r4 counter-clockwise
    from the layout's first rotor), ``rotor_directions`` = ``spin`` (the same convention), ``k_eta`` =
    ``k_f`` (the scenario's, or the argument), ``k_m`` = ``c_tau_f k_f``, the speed limits from the thrust
    limits (``omega_max`` if given), ``tau_m`` = ``time_constant`` (0: no lag, which RotorPy's model
    cannot express: use :class:`ScenarioMultirotor`, which then sets the rotor speeds to the command).
    Without rotors: a placeholder rotor set, for :class:`ScenarioMultirotor` with ``ideal=True`` only
    (``quad_params["fxtsym_rotors"]`` says so).  Parasitic drag: the scenario's wind drag (isotropic, so
    RotorPy's body-frame drag equals fxtsym's); RotorPy's rotor aerodynamics (:data:`NO_AERO_KEYS`) 0."""
    v = scn.vehicle
    J = np.array(v.inertia, dtype=float)
    drag = float(scn.simulation.wind.drag)
    qp = {"mass": float(v.mass), "Ixx": J[0, 0], "Iyy": J[1, 1], "Izz": J[2, 2], "Ixy": J[0, 1], "Ixz": J[0, 2],
          "Iyz": J[1, 2], "num_rotors": 4, "c_Dx": drag, "c_Dy": drag, "c_Dz": drag,
          **{k: 0.0 for k in NO_AERO_KEYS}, "motor_noise_std": 0.0}
    if v.rotors is None:
        arm = 0.25
        kf = 1e-5
        qp.update(rotor_pos={f"r{i + 1}": arm * np.array([math.cos(a), math.sin(a), 0.0])
                             for i, a in enumerate((0.0, math.pi / 2, math.pi, 1.5 * math.pi))},
                  rotor_directions=np.array([1, -1, 1, -1]), k_eta=kf, k_m=0.02 * kf, tau_m=0.01,
                  rotor_speed_min=0.0, rotor_speed_max=math.sqrt(10 * v.mass * v.gravity / kf),
                  fxtsym_rotors=_PLACEHOLDER)
        return qp
    xs, ys, r = _rotor_geometry(scn)
    kf = r.k_f if r.k_f is not None else k_f
    if kf is None or not kf > 0:
        raise InputError(f"scenario {scn.name!r}: RotorPy's rotor model needs the thrust coefficient (k_eta); rule: "
                         f"give vehicle.rotors.k_f (N/(rad/s)^2) in the scenario, or k_f=...")
    w_max = r.omega_max if r.omega_max is not None else math.sqrt(r.thrust_max / kf)
    qp.update(rotor_pos={f"r{i + 1}": np.array([xs[i], ys[i], 0.0]) for i in range(4)},
              rotor_directions=np.array(r.spin, dtype=int), k_eta=float(kf), k_m=float(r.c_tau_f * kf),
              tau_m=float(r.time_constant), rotor_speed_min=math.sqrt(r.thrust_min / kf),
              rotor_speed_max=float(w_max), fxtsym_rotors="scenario")
    return qp


def rotor_order(quad_params, rotor_x, rotor_y, tol: float = 1e-6) -> list:
    """perm with RotorPy rotor j = fxtsym rotor perm[j]: the rotors matched by position (x, y) in the body frame.

    InputError if RotorPy's rotors are not the same four positions (relative ``tol`` of the arm)."""
    pos = [np.asarray(p, dtype=float)[:2] for p in quad_params["rotor_pos"].values()]
    ours = np.column_stack([rotor_x, rotor_y])
    if len(pos) != 4:
        raise InputError(f"quad_params has {len(pos)} rotors; rule: 4 (fxtsym's mixer and RotorPy's Multirotor)")
    scale = max(float(np.abs(ours).max()), 1e-12)
    perm = []
    for j, pj in enumerate(pos):
        d = np.linalg.norm(ours - pj, axis=1)
        i = int(np.argmin(d))
        if d[i] > tol * scale or i in perm:
            raise InputError(f"RotorPy rotor {list(quad_params['rotor_pos'])[j]!r} at {pj.tolist()} m is not one of the "
                             f"controller's rotors {ours.tolist()}; rule: the same airframe (generate the controller "
                             f"from a scenario with these rotors: vehicle_from_quad_params)")
        perm.append(i)
    return perm


def vehicle_from_quad_params(quad_params, *, gravity: float = 9.81) -> dict:
    """The scenario's ``[vehicle]`` and ``[vehicle.rotors]`` tables for RotorPy's ``quad_params``.

    Returns {"vehicle": {...TOML keys..., "rotors": {...}}, "rotor_order": [RotorPy rotor key of fxtsym rotor
    i], "not_represented": {key: value} (RotorPy's aerodynamic coefficients fxtsym's plant lacks)}.  The layout
    ('+' or 'x') is recognised from the rotor positions; the spins are ``rotor_directions`` in fxtsym's order."""
    from ..quadrotor.rotors import LAYOUT_ANGLES_DEG
    keys = list(quad_params["rotor_pos"])
    pos = np.array([np.asarray(quad_params["rotor_pos"][k], dtype=float) for k in keys])
    if pos.shape != (4, 3):
        raise InputError(f"quad_params has {pos.shape[0]} rotors; rule: 4")
    arms = np.linalg.norm(pos[:, :2], axis=1)
    arm = float(arms.mean())
    if not np.all(np.abs(arms - arm) <= 1e-6 * arm) or np.any(np.abs(pos[:, 2]) > 1e-9 * arm):
        raise InputError(f"rotor positions {pos.tolist()}: rule: four rotors at the same distance in the x-y plane")
    ang = np.degrees(np.arctan2(pos[:, 1], pos[:, 0])) % 360
    layout = order = None
    for name, angles in LAYOUT_ANGLES_DEG.items():
        idx = []
        for a in angles:
            d = np.abs((ang - a + 180) % 360 - 180)
            idx.append(int(np.argmin(d)) if d.min() < 1e-3 else -1)
        if -1 not in idx and len(set(idx)) == 4:
            layout, order = name, idx
    if layout is None:
        raise InputError(f"rotor angles {ang.tolist()} degrees: rule: a '+' (0, 90, 180, 270) or 'x' (45, 135, 225, "
                         f"315) layout")
    dirs = np.asarray(quad_params["rotor_directions"]).astype(int)
    k_eta, k_m = float(quad_params["k_eta"]), float(quad_params["k_m"])
    w_min, w_max = float(quad_params["rotor_speed_min"]), float(quad_params["rotor_speed_max"])
    J = [[quad_params["Ixx"], quad_params["Ixy"], quad_params["Ixz"]],
         [quad_params["Ixy"], quad_params["Iyy"], quad_params["Iyz"]],
         [quad_params["Ixz"], quad_params["Iyz"], quad_params["Izz"]]]
    diag = all(J[i][j] == 0 for i in range(3) for j in range(3) if i != j)
    rotors = {"layout": layout, "arm": arm, "thrust_min": k_eta * w_min ** 2, "c_tau_f": k_m / k_eta,
              "spin": [int(dirs[i]) for i in order], "time_constant": float(quad_params["tau_m"]),
              "k_f": k_eta, "omega_max": w_max}
    vehicle = {"mass": float(quad_params["mass"]),
               "inertia": [float(J[i][i]) for i in range(3)] if diag else [[float(x) for x in row] for row in J],
               "gravity": float(gravity), "rotors": rotors}
    lost = {k: quad_params[k] for k in NO_AERO_KEYS + ("c_Dx", "c_Dy", "c_Dz", "motor_noise_std")
            if quad_params.get(k, 0.0)}
    return {"vehicle": vehicle, "rotor_order": [keys[i] for i in order], "not_represented": lost}


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def vehicle_toml(vehicle: dict) -> str:
    """The ``[vehicle]`` and ``[vehicle.rotors]`` tables of :func:`vehicle_from_quad_params`'s ``vehicle`` as TOML."""
    lines = ["[vehicle]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in vehicle.items() if k != "rotors"]
    if vehicle.get("rotors"):
        lines += ["", "[vehicle.rotors]"] + [f"{k} = {_toml_value(v)}" for k, v in vehicle["rotors"].items()]
    return "\n".join(lines) + "\n"


def replace_vehicle(scenario_text: str, vehicle: dict, name: str | None = None) -> str:
    """A scenario file's text with its ``[vehicle]`` and ``[vehicle.rotors]`` tables replaced by ``vehicle``
    (and its ``name`` by ``name``): another airframe for the same controller settings."""
    out, skip = [], False
    for line in scenario_text.splitlines():
        head = line.strip()
        if head.startswith("[") and not head.startswith("[["):
            skip = head.split("]")[0].strip("[ ") in ("vehicle", "vehicle.rotors")
        if name is not None and not skip and head.startswith("name") and head.split("=")[0].strip() == "name":
            line = f"name = {_toml_value(name)}"
        if not skip:
            out.append(line)
    return "\n".join(out).rstrip("\n") + "\n\n" + vehicle_toml(vehicle)


def initial_state(scn, quad_params) -> dict:
    """RotorPy's ``initial_state`` for the scenario's ``[initial]``: rotors at the hover speed (RotorPy's default
    is the Crazyflie's 1788.53 rad/s, a thrust kick on any other airframe)."""
    i = scn.initial
    w_h = math.sqrt(scn.vehicle.mass * scn.vehicle.gravity / (4 * quad_params["k_eta"]))
    q = np.array(i.q, dtype=float)
    return {"x": np.array(i.p, dtype=float), "v": np.array(i.v, dtype=float), "q": np.array([q[1], q[2], q[3], q[0]]),
            "w": np.array(i.omega, dtype=float), "wind": np.zeros(3), "rotor_speeds": np.full(4, w_h)}


# ----------------------------------------------------------------------------- the vehicle
def _signal(exprs):
    """t -> NumPy array of scenario expressions in t (SymPy lambdified with the math module: a few us per call,
    which matters inside solve_ivp's right-hand side)."""
    import sympy as sp

    from ..scenarios import T
    f = sp.lambdify(T, list(exprs), "math")
    return lambda t: np.array(f(float(t)), dtype=float)


def disturbance_signal(scn):
    """t -> [d1, d2, d3] (9) of a scenario in the units of (31)-(34) (m/s, m/s^2, rad/s^2)."""
    return _signal(tuple(scn.disturbances.d1) + tuple(scn.d2_accel()) + tuple(scn.d3_accel()))


class ScenarioWind:
    """A scenario's ``[simulation.wind]`` velocity as a RotorPy wind profile (``update(t, position)``)."""

    def __init__(self, scn):
        self._w = _signal(scn.simulation.wind.velocity)

    def update(self, t, position):
        return self._w(t)


class ScenarioMultirotor(Multirotor):
    """RotorPy's ``Multirotor`` with fxtsym's plant options (module docstring).

    ``ideal``: the body wrench is the commanded ``cmd_thrust`` (along z_b) and ``cmd_moment`` (body), held over
    each step; the rotor states are frozen (no rotors, no lag, no limits: fxtsym's plant without
    ``[vehicle.rotors]``); the parasitic drag of ``aero`` is kept.  ``disturbances``: a scenario whose d1, d2,
    d3 (in the units of (31)-(34)) are added to p', v', omega' at the absolute time (the vehicle counts its
    steps from ``t0``).  ``gravity`` replaces RotorPy's fixed 9.81.  ``tau_m = 0`` in quad_params (no motor
    lag) sets the rotor speeds to the clipped command at the start of each step."""

    def __init__(self, quad_params, initial_state, *, ideal: bool = False, disturbances=None, gravity=None,
                 control_abstraction=None, aero=None, integrator_kwargs=None, t0: float = 0.0):
        qp = dict(quad_params)
        self._no_lag = not ideal and not qp["tau_m"] > 0
        if self._no_lag:
            qp["tau_m"] = 1.0                  # unused: the rotor states are frozen
        if control_abstraction is None:
            control_abstraction = "cmd_ctbm" if ideal else "cmd_motor_speeds"
        if ideal and control_abstraction != "cmd_ctbm":
            raise InputError(f"control_abstraction={control_abstraction!r} with ideal=True; rule: 'cmd_ctbm' (the "
                             f"wrench is applied directly)")
        if aero is None:
            aero = any(qp.get(k, 0.0) for k in ("c_Dx", "c_Dy", "c_Dz") + NO_AERO_KEYS)
        super().__init__(qp, initial_state=initial_state, control_abstraction=control_abstraction, aero=aero,
                         integrator_kwargs=integrator_kwargs)
        self.ideal = ideal
        if gravity is not None:
            self.g = float(gravity)
            self.weight = np.array([0.0, 0.0, -self.mass * self.g])
        self._dist = None if disturbances is None else disturbance_signal(disturbances)
        self.t = float(t0)
        self._u = (0.0, np.zeros(3))

    def _latch(self, control):
        if self.ideal:
            self._u = (float(control["cmd_thrust"]), np.asarray(control["cmd_moment"], dtype=float))

    def step(self, state, control, t_step):
        self._latch(control)
        if self._no_lag:
            state = dict(state)
            state["rotor_speeds"] = np.clip(self.get_cmd_motor_speeds(state, control), self.rotor_speed_min,
                                            self.rotor_speed_max)
        out = super().step(state, control, t_step)
        self.t += t_step
        return out

    def statedot(self, state, control, t_step):
        self._latch(control)
        return super().statedot(state, control, t_step)

    def compute_body_wrench(self, body_rates, rotor_speeds, body_airspeed_vector):
        if not self.ideal:
            return super().compute_body_wrench(body_rates, rotor_speeds, body_airspeed_vector)
        T, M = self._u
        F = np.array([0.0, 0.0, T])
        if self.aero:
            F = F - Multirotor._norm(body_airspeed_vector) * self.drag_matrix @ body_airspeed_vector
        return F, M

    def _s_dot_fn(self, t, s, cmd_rotor_speeds):
        sd = super()._s_dot_fn(t, s, cmd_rotor_speeds)
        if self._dist is not None:
            d = self._dist(self.t + t)
            sd[0:3] += d[0:3]
            sd[3:6] += d[3:6]
            sd[10:13] += d[6:9]
        if self.ideal or self._no_lag:
            sd[16:] = 0.0
        return sd


# ----------------------------------------------------------------------------- the controller
class FxtsymController:
    """The generated controller as a RotorPy controller (module docstring).

    ``controller``: a :class:`~fxtsym.integrations.binding.Controller` (or a generated folder, loaded in
    double).  ``control_rate``: Hz (default: the scenario's, ``FXT_QUAV_CONTROL_RATE_HZ``): the controller
    steps at t0 + k/rate (t0: the first ``update``), as many times as are due at each ``update``, and holds
    its command in between; run RotorPy at a multiple of it.  ``quad_params``: RotorPy's (needed for
    ``cmd_motor_speeds`` without ``rotor_k_f`` in the params, and to map the rotor order; checked against
    the controller's rotor geometry).  ``on_error``: "safe" (a nonzero status holds the safe command, counted
    in ``errors``) or "raise".  ``log=True`` keeps one row per control step in ``rows`` (plant state,
    command, setpoint, rotor command: what :func:`fxtsym.integrations.rotorpy_flight.fly` turns into fxtsym's
    metrics)."""

    def __init__(self, controller, *, control_rate: float | None = None, quad_params=None,
                 abstraction: str = "cmd_motor_speeds", on_error: str = "safe", log: bool = False):
        from .binding import Controller, load
        ctl = controller if isinstance(controller, Controller) else load(controller)
        self.ctl = ctl
        rate = control_rate if control_rate is not None else (1.0 / ctl.dt if ctl.dt else None)
        if rate is None or not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise InputError(f"control_rate={control_rate!r} breaks the rule: a positive number of Hz")
        self.dt = 1.0 / float(rate)
        if abstraction not in ABSTRACTIONS:
            raise InputError(f"abstraction={abstraction!r} breaks the rule: one of {', '.join(ABSTRACTIONS)}")
        if on_error not in ("safe", "raise"):
            raise InputError(f"on_error={on_error!r} breaks the rule: 'safe' or 'raise'")
        self.abstraction, self.on_error, self.log = abstraction, on_error, log
        self._perm = list(range(4))
        self._k_eta = None
        if ctl.has_mixer:
            if quad_params is not None:
                self._perm = rotor_order(quad_params, ctl.params.rotor_x, ctl.params.rotor_y)
                self._k_eta = float(quad_params["k_eta"])
                self._check_airframe(quad_params)
            elif not ctl.params.rotor_k_f > 0 and abstraction == "cmd_motor_speeds":
                raise InputError("the controller's params have rotor_k_f = 0 (the scenario gives no k_f); rule: pass "
                                 "quad_params (RotorPy's k_eta converts the mixer's rotor thrusts to speeds)")
        elif abstraction == "cmd_motor_speeds":
            if quad_params is None:
                raise InputError("abstraction 'cmd_motor_speeds' with a controller without a mixer (no "
                                 "[vehicle.rotors]); rule: pass quad_params (RotorPy's allocation converts the "
                                 "wrench to rotor speeds), or use 'cmd_ctbm'")
            self._k_eta = float(quad_params["k_eta"])
            f_to_TM = np.vstack([np.ones(4), np.array([np.cross(quad_params["rotor_pos"][k], [0, 0, 1])[0:2]
                                                        for k in quad_params["rotor_pos"]]).T,
                                 quad_params["k_m"] / quad_params["k_eta"] * np.asarray(quad_params["rotor_directions"])])
            self._TM_to_f = np.linalg.inv(f_to_TM)
        lay = {k: ctl._layouts[k].members for k in ctl._layouts}
        self._sl = {k: {n: slice(o, o + m) for n, (o, m) in v.items()} for k, v in lay.items()}
        self.rows, self.errors, self.statuses = [], 0, []
        self.reset()

    def _check_airframe(self, qp):
        yaw = np.asarray(self.ctl.params.rotor_yaw, dtype=float)
        dirs = np.asarray(qp["rotor_directions"], dtype=float)
        k = qp["k_m"] / qp["k_eta"]
        for j, i in enumerate(self._perm):
            if not math.isclose(yaw[i], dirs[j] * k, rel_tol=1e-6, abs_tol=1e-12):
                raise InputError(f"RotorPy rotor {j + 1}: yaw torque per N {dirs[j] * k:g} m (rotor_directions * k_m/"
                                 f"k_eta) differs from the controller's rotor_yaw {yaw[i]:g} m; rule: the same airframe")

    def reset(self):
        """Restart the controller: its clock (beta(t)) starts at the next ``update``."""
        self._t0 = None
        self._k = 0
        self._out = None

    def _measure(self, state):
        y, s = self.ctl.meas.array, self._sl["meas"]
        y[s["p"]] = state["x"]
        y[s["v"]] = state["v"]
        q = state["q"]
        y[s["q"]] = (q[3], q[0], q[1], q[2])
        y[s["omega"]] = state["w"]

    def _reference(self, flat):
        r, s = self.ctl.setpoint.array, self._sl["setpoint"]
        r[s["p_d"]] = flat["x"]
        r[s["v_d"]] = flat["x_dot"]
        r[s["a_d"]] = flat["x_ddot"]
        r[s["psi_d"]] = flat["yaw"]
        r[s["psi_d_dot"]] = flat["yaw_dot"]

    def update(self, t, state, flat_output) -> dict:
        """RotorPy's controller call: step the controller if a control instant is due, return the held command."""
        if self._t0 is None:
            self._t0 = float(t)
            self.ctl.reset()
        due = math.floor((float(t) - self._t0) / self.dt + 1e-6)
        if due >= self._k or self._out is None:
            self._measure(state)
            self._reference(flat_output)
            while self._k <= due:
                self._control(state)
                self._k += 1
        return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._out.items()}

    def _control(self, state):
        from .binding import ControllerError
        ctl = self.ctl
        st = ctl.step_status(ctl.setpoint, ctl.meas, self.dt)
        if st:
            self.errors += 1
            if self.on_error == "raise":
                raise ctl._error("fxt_quav_step", int(st))
        self.statuses.append(int(st))
        c = ctl.command
        thrust, torque = c.thrust, np.array(c.torque, dtype=float)
        rotor = None
        if ctl.has_mixer:
            try:
                rc = ctl.mix(c)
            except ControllerError:
                rc = ctl.rotor_command              # the safe rotor command the C wrote
            f = np.array(rc.rotor_thrust, dtype=float)
            w = (np.array(rc.rotor_speed, dtype=float) if ctl.params.rotor_k_f > 0 else
                 np.sqrt(np.maximum(f, 0.0) / self._k_eta))
            rotor = rc.array.astype(float)
            speeds, thrusts = w[self._perm], f[self._perm]
        elif self._k_eta is not None:
            f = self._TM_to_f @ np.concatenate([[thrust], torque])
            thrusts = f
            speeds = np.sign(f) * np.sqrt(np.abs(f) / self._k_eta)
        else:
            thrusts = speeds = np.zeros(4)
        qb = np.asarray(ctl.meas.q, dtype=float)
        qb = qb / np.linalg.norm(qb) if np.linalg.norm(qb) > 0 else np.array([1.0, 0, 0, 0])
        qe = np.asarray(c.q_e, dtype=float)
        qd = _quat_mul(qb, np.array([qe[0], -qe[1], -qe[2], -qe[3]]))          # R_d = R_b R_e'
        w_body = _rot(qe).T @ np.asarray(c.omega_d, dtype=float)              # R_e' omega_d
        self._out = {"cmd_thrust": thrust, "cmd_moment": torque, "cmd_motor_speeds": speeds,
                     "cmd_motor_thrusts": thrusts, "cmd_q": np.array([qd[1], qd[2], qd[3], qd[0]]), "cmd_w": w_body}
        if self.log:
            rs = state.get("rotor_speeds")
            self.rows.append((self._k * self.dt, np.concatenate([state["x"], state["v"], ctl.meas.q, state["w"]]),
                              None if rs is None else np.asarray(rs, dtype=float).copy(),
                              c.array.astype(float), ctl.setpoint.array.astype(float), rotor))
