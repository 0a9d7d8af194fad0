"""A scenario flown in RotorPy: ``fxtsym simulate --engine rotorpy``, with fxtsym's metrics and figures.

:func:`fly` builds the RotorPy vehicle of the scenario (:class:`~.rotorpy.ScenarioMultirotor`: RotorPy's
rotor model -- speed lag, limits, k_eta w^2, k_m w^2 -- when the scenario has ``[vehicle.rotors]``, the
commanded wrench applied directly when it has not; the scenario's disturbances d1, d2, d3 and gravity
added; its wind through RotorPy's drag), the controller (:class:`~.rotorpy.FxtsymController` on the
generated C, the scenario's parameters, its control rate), the reference (:class:`ScenarioTrajectory`)
and runs :func:`rotorpy.simulate.simulate` with RotorPy's ``solve_ivp`` at the tolerances given (default
``rtol = 1e-8``, ``atol = 1e-10``; RotorPy's own default rtol 1e-3 is too coarse to compare controllers)
and one simulator step per control period.  RotorPy's sensors are replaced by stand-ins that measure
nothing (the controller reads the true state, as fxtsym's simulator does without ``[simulation.noise]``;
this engine does not model that noise and says so: a :class:`~fxtsym.core.errors.ScenarioWarning` and
``metrics.json``'s ``rotorpy.measurement_noise``).  The scenario's wind acts through RotorPy's drag, with
RotorPy's timing: the wind velocity is evaluated once per step (at its end), not continuously.

Each control period is one row of :class:`fxtsym.sim.engine.LogLayout` (t, plant state with the actual
rotor thrusts k_eta w^2 when they lag, command, setpoint, d1, rotor command), so the metrics
(:class:`fxtsym.sim.metrics.Accumulator`) and the figures are fxtsym's.  The flight stops at RotorPy's own
safety limits (|v_i| > 20 m/s: OVER_SPEED, |omega_i| > 100 rad/s: OVER_SPIN), on a non-finite state, on a
controller status other than OK, or at Ctrl-C; the rows up to then are kept.  RotorPy keeps its histories
in memory (a 10 s flight at 1 kHz: a few MB).

:func:`run_rotorpy_simulation` writes a flight into a folder with the rules of :mod:`fxtsym.core.files`.
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import interrupt
from ..core.errors import InputError
from ..core.interrupt import Interrupted

__all__ = ["ScenarioTrajectory", "RotorPyFlight", "RotorPyRun", "fly", "metrics_of", "run_rotorpy_simulation",
           "DEFAULT_RTOL", "DEFAULT_ATOL"]

#: solve_ivp tolerances of the RotorPy engine
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-10


class ScenarioTrajectory:
    """The scenario's reference as a RotorPy trajectory: ``update(t)`` -> the flat outputs x, x_dot, ..., x_ddddot
    (world, the exact derivatives of ``trajectory.p_d``), yaw, yaw_dot, yaw_ddot (of ``psi_d``)."""

    def __init__(self, scn):
        import casadi as ca
        import sympy as sp

        from ..core.expressions import sympy_to_casadi
        from ..scenarios import T
        t = ca.SX.sym("t")
        p = list(scn.trajectory.p_d)
        ders = [p]
        for _ in range(4):
            ders.append([sp.diff(x, T) for x in ders[-1]])
        psi = [scn.trajectory.psi_d]
        for _ in range(2):
            psi.append(sp.diff(psi[-1], T))
        out = [ca.vertcat(*[sympy_to_casadi(e, (T,), (t,)) for e in d]) for d in ders + [[x] for x in psi]]
        self._f = ca.Function("flat", [t], out)
        self.names = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot", "yaw_ddot")

    def update(self, t):
        vals = self._f(float(t))
        out = {}
        for name, v in zip(self.names, vals):
            a = np.array(v, dtype=float).ravel()
            out[name] = a if a.size == 3 else float(a[0])
        return out


#: RotorPy's safety exits (rotorpy.simulate.safety_exit), as they are tested
_EXITS = {"OVER_SPEED": "a velocity component above 20 m/s", "OVER_SPIN": "a body rate component above 100 rad/s",
          "COLLISION": "a collision"}


class _NoImu:
    """Stands in for RotorPy's IMU: measures nothing (the controller reads the true state)."""

    def measurement(self, state, statedot, with_noise=True):
        return {}


class _NoMocap:
    with_artifacts = False

    def measurement(self, state, with_noise=True, with_artifacts=False):
        return {}


class _Stop(Exception):
    pass


@dataclass
class RotorPyFlight:
    """The outcome of :func:`fly`: the log rows ((LogLayout.width, n)), the layout, the controller statuses."""

    log: np.ndarray
    layout: object
    status: np.ndarray
    dt: float
    variant: str
    law: str
    diverged: bool
    message: str
    exit: str                       # RotorPy's exit status name (TIMEOUT, OVER_SPIN, ...) or why fxtsym stopped
    wall_s: float
    x_final: np.ndarray
    interrupted: bool = False
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.log.shape[1]


class _Watch:
    """Wraps the controller: stops RotorPy's loop on divergence, a bad status or Ctrl-C; draws progress."""

    def __init__(self, ctrl, t_final, progress):
        self.ctrl, self.t_final, self.progress = ctrl, t_final, progress
        self.why, self.kind, self.drop_last = "", None, False
        self._shown = -1
        self.t0 = time.perf_counter()

    def update(self, t, state, flat):
        if interrupt.requested():
            self.kind, self.why = "interrupted", f"interrupted at t = {t:.6g} s"
            raise _Stop
        x = np.concatenate([state["x"], state["v"], state["q"], state["w"]])
        if not np.all(np.isfinite(x)):
            self.kind, self.why = "diverged", f"diverged at t = {t:.6g} s (a non-finite value)"
            raise _Stop
        if np.abs(x[0:6]).max() > 1e4:
            self.kind, self.why = "diverged", f"diverged at t = {t:.6g} s (|p| or |v| > 1e4)"
            raise _Stop
        out = self.ctrl.update(t, state, flat)
        if self.ctrl.statuses and self.ctrl.statuses[-1] != 0:
            self.kind, self.why = "diverged", (f"diverged at t = {t:.6g} s (controller status "
                                               f"{self.ctrl.statuses[-1]})")
            self.drop_last = True
            raise _Stop
        if self.progress:
            pct = int(100 * min(t / self.t_final, 1.0)) if self.t_final > 0 else 100
            if pct != self._shown:
                self._shown = pct
                bar = "#" * (pct * 30 // 100)
                sys.stderr.write(f"\r[fxtsym simulate, rotorpy] [{bar:<30}] {pct:5.1f}%  "
                                 f"{time.perf_counter() - self.t0:6.1f} s")
                sys.stderr.flush()
        return out


def _quiet_imports():
    """RotorPy imports matplotlib.pyplot; keep it headless."""
    import matplotlib
    matplotlib.use("Agg")


class RotorPyRun:
    """One RotorPy flight of a scenario, set up (everything checked, the C compiled) by the constructor and
    flown by :meth:`run` -- so that a caller can check its output folder in between, as ``fxtsym simulate``
    does.  The arguments are those of :func:`fly`."""

    def __init__(self, scn, art, *, duration=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, k_f=None, progress=False,
                 params=None, disturbances: bool = True):
        _quiet_imports()
        from ..baselines import controller_for
        from ..scenarios.limits import timing
        from ..sim.engine import LogLayout, _check_compatible
        from .binding import Controller
        from .rotorpy import FxtsymController, ScenarioMultirotor, initial_state, quad_params_from_scenario
        self.scn, self.art, self.progress = scn, art, progress
        self.tm = tm = timing(scn.simulation.duration if duration is None else duration, scn.simulation.control_rate,
                              scn.simulation.integration_step,
                              names={"duration": "--duration"} if duration is not None else None)
        for name, v in (("rtol", rtol), ("atol", atol)):
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{name}={v!r} breaks the rule: a positive number")
        P = np.array(controller_for(scn).params_vector(scn) if params is None else params, dtype=float)
        _check_compatible(scn, art, P)
        ctl = Controller(art, "double")
        ctl.params.array[:] = P
        self.ideal = ideal = scn.vehicle.rotors is None
        self.qp = qp = quad_params_from_scenario(scn, k_f=k_f)
        self.integ = {"method": "RK45", "rtol": float(rtol), "atol": float(atol), "first_step": tm.dt}
        self.vehicle = ScenarioMultirotor(qp, initial_state(scn, qp), ideal=ideal,
                                          disturbances=scn if disturbances else None, gravity=scn.vehicle.gravity,
                                          integrator_kwargs=self.integ)
        self.ctrl = FxtsymController(ctl, control_rate=scn.simulation.control_rate, quad_params=None if ideal else qp,
                                     abstraction="cmd_ctbm" if ideal else "cmd_motor_speeds", log=True)
        self.wind = _wind(scn)
        # RotorPy's step: 1/sim_rate ([simulation] sim_rate, an integer multiple of the control rate: the loader
        # checks it), the controller every k-th step
        self.sim_dt = tm.dt if scn.simulation.sim_rate is None else 1.0 / scn.simulation.sim_rate
        self.steps_per_period = int(round(tm.dt / self.sim_dt))
        self.integ["first_step"] = self.sim_dt
        self.layout = LogLayout.of(scn, art)
        nz = scn.simulation.noise
        self.noise_ignored = any(getattr(nz, k) > 0 for k in ("p", "v", "q", "omega"))
        if self.noise_ignored:
            import warnings

            from ..core.errors import ScenarioWarning
            warnings.warn(ScenarioWarning(scn.source, "simulation.noise", "the RotorPy engine does not model the "
                                          "measurement noise: the controller reads RotorPy's true state"), stacklevel=2)

    def run(self) -> RotorPyFlight:
        from rotorpy.estimators.nullestimator import NullEstimator
        from rotorpy.simulate import simulate
        from rotorpy.world import World

        from ..sim.model import disturbance_function, plant_size
        scn, tm, ctrl, vehicle = self.scn, self.tm, self.ctrl, self.vehicle
        watch = _Watch(ctrl, tm.duration, self.progress)
        world = World.empty((-1e5, 1e5, -1e5, 1e5, -1e5, 1e5))
        exit_name, kind, why = "TIMEOUT", None, ""
        t_run = time.perf_counter()
        # RotorPy steps while time < t_final, calling the controller after each step of h = sim_dt: with t_final
        # between (n - 1) dt - h and (n - 1) dt the controller runs at 0, dt, ..., (n - 1) dt: exactly n periods
        t_final = (tm.n - 1) * tm.dt - 0.5 * self.sim_dt
        try:
            with interrupt.deferred():
                out = simulate(world, vehicle.initial_state, vehicle, watch, _trajectory(scn), self.wind,
                               _NoImu(), _NoMocap(), NullEstimator(), t_final, self.sim_dt, 0.0, False, terminate=False)
            exit_name = out[8].name
            if exit_name != "TIMEOUT":
                t_end = float(out[0][-1])
                kind, why = "diverged", (f"diverged at t = {t_end:.6g} s: RotorPy stopped the flight, {exit_name} "
                                         f"({_EXITS.get(exit_name, out[8].value)})")
        except _Stop:
            kind, why, exit_name = watch.kind, watch.why, "STOPPED"
        except ValueError as exc:            # RotorPy's Rotation on a NaN quaternion
            kind, why, exit_name = "diverged", f"RotorPy failed: {str(exc).splitlines()[0][:200]}", "ERROR"
        except KeyboardInterrupt:            # a second Ctrl-C
            kind, why, exit_name = "interrupted", "interrupted", "STOPPED"
        if self.progress:
            sys.stderr.write("\n")
        wall = time.perf_counter() - t_run
        if watch.drop_last and ctrl.rows:
            ctrl.rows.pop()                  # the period whose status was not OK (as fxtsym's simulator: not logged)
        lay = self.layout
        log = _log(ctrl, lay, scn, self.qp, plant_size(scn), disturbance_function(scn))
        x_final = log[1:1 + lay.nx, -1].copy() if log.shape[1] else np.zeros(lay.nx)
        info = {"rotorpy_version": _rotorpy_version(), "sim_rate_hz": 1.0 / self.sim_dt,
                "control_rate_hz": 1.0 / tm.dt, "sim_steps_per_control_period": self.steps_per_period,
                "trajectory": _named(scn.trajectory.rotorpy, "fxtsym's ScenarioTrajectory (the scenario's p_d, psi_d)"),
                "wind": _named(scn.simulation.wind.rotorpy, "fxtsym's ScenarioWind" if scn.simulation.wind.drag > 0
                               else "NoWind"),
                "rotor_drag": {"k_d": self.qp.get("k_d", 0.0), "k_z": self.qp.get("k_z", 0.0)}, "integrator": self.integ,
                "ideal_actuation": self.ideal, "abstraction": ctrl.abstraction, "exit": exit_name,
                "controller_errors": ctrl.errors, "aero": bool(vehicle.aero),
                "measurement_noise": "ignored (not modelled)" if self.noise_ignored else "none"}
        return RotorPyFlight(log=log, layout=lay, status=np.array(ctrl.statuses[:log.shape[1]], dtype=int), dt=tm.dt,
                             variant=self.art.variant, law=self.art.law, diverged=kind == "diverged", message=why,
                             exit=exit_name, wall_s=wall, x_final=x_final, interrupted=kind == "interrupted", info=info)


def fly(scn, art, *, duration=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, k_f=None, progress=False,
        params=None, disturbances: bool = True) -> RotorPyFlight:
    """Fly scenario ``scn`` in RotorPy with the generated controller of ``art`` (see the module docstring).

    ``duration`` (default: the scenario's), ``rtol``/``atol`` of RotorPy's solve_ivp, ``k_f`` the thrust
    coefficient if the scenario gives none; ``params`` (optional) overrides the controller's parameter vector
    (default: the scenario's); ``disturbances=False`` leaves the scenario's d1, d2, d3 out of RotorPy's plant
    (for comparisons; the logged d1 is then still the scenario's)."""
    return RotorPyRun(scn, art, duration=duration, rtol=rtol, atol=atol, k_f=k_f, progress=progress, params=params,
                      disturbances=disturbances).run()


def _named(spec, default: str) -> str:
    return default if spec is None else f"RotorPy's {spec[0]}({', '.join(f'{k}={v!r}' for k, v in spec[1])})"


def _trajectory(scn):
    """RotorPy's own trajectory class when the scenario names one, else fxtsym's ScenarioTrajectory."""
    spec = scn.trajectory.rotorpy
    if spec is None:
        return ScenarioTrajectory(scn)
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.trajectories.lissajous_traj import TwoDLissajous
    name, keys = spec[0], dict(spec[1])
    if name == "hover":
        return HoverTraj(x0=np.array(keys["x0"], dtype=float))
    if name == "circle":
        r, f = keys["radius"], keys["freq"]
        return ThreeDCircularTraj(center=np.array(keys["center"], dtype=float), radius=np.array([r, r, 0.0]),
                                  freq=np.array([f, f, f]), yaw_bool=keys["yaw_bool"])
    if name == "circle3d":
        return ThreeDCircularTraj(center=np.array(keys["center"], dtype=float), radius=np.array(keys["radius"]),
                                  freq=np.array(keys["freq"]), yaw_bool=keys["yaw_bool"])
    return TwoDLissajous(**keys)


def _wind(scn):
    """RotorPy's own wind model when the scenario names one (it acts through the drag), else ScenarioWind/NoWind."""
    from rotorpy.wind.default_winds import ConstantWind, NoWind, SinusoidWind

    from .rotorpy import ScenarioWind
    w = scn.simulation.wind
    if w.drag == 0 or (w.rotorpy is not None and w.rotorpy[0] == "NoWind"):
        return NoWind()
    if w.rotorpy is None:
        return ScenarioWind(scn)
    keys = dict(w.rotorpy[1])
    if w.rotorpy[0] == "ConstantWind":
        return ConstantWind(keys["wx"], keys["wy"], keys["wz"])
    return SinusoidWind(np.array(keys["amplitudes"]), np.array(keys["frequencies"]), np.array(keys["phase"]))


def _rotorpy_version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("rotorpy")
    except PackageNotFoundError:       # pragma: no cover
        return "unknown"


def _log(ctrl, lay, scn, qp, nx, dist) -> np.ndarray:
    """The controller's rows as LogLayout columns (t, x, command, setpoint, d1, rotor)."""
    rows = ctrl.rows
    out = np.zeros((lay.width, len(rows)))
    sl = lay.slices()
    inv = np.argsort(ctrl._perm)                 # fxtsym rotor i = RotorPy rotor inv[i]
    for k, (t, x, speeds, cmd, sp_, rot) in enumerate(rows):
        out[0, k] = t
        out[1:14, k] = x
        if nx > 13:
            out[14:nx + 1, k] = qp["k_eta"] * np.square(speeds[inv])
        out[sl["command"], k] = cmd
        out[sl["setpoint"], k] = sp_
        out[sl["d1"], k] = np.array(dist(t)).ravel()[0:3]
        if lay.nr:
            out[sl["rotor"], k] = rot
    return out


def _result(fl: RotorPyFlight):
    from ..sim.engine import SimResult
    L, lay = fl.log, fl.layout
    sl = lay.slices()
    X = L[sl["x"]].T
    return SimResult(t=L[0], x=X[:, 0:13], command=L[sl["command"]].T, setpoint=L[sl["setpoint"]].T, d1=L[sl["d1"]].T,
                     x_final=fl.x_final, dt=fl.dt, h=float("nan"), backend="rotorpy", law=fl.law, wall_s=fl.wall_s,
                     diverged=fl.diverged, message=fl.message, status=fl.status, layout=lay,
                     rotor=L[sl["rotor"]].T if lay.nr else None, rotor_state=X[:, 13:17] if lay.nx > 13 else None,
                     variant=fl.variant)


def metrics_of(fl: RotorPyFlight) -> dict:
    """fxtsym's metrics of a RotorPy flight (:class:`fxtsym.sim.metrics.Accumulator` on its rows)."""
    from ..sim import metrics
    acc = metrics.Accumulator(fl.dt, fl.layout, fl.variant)
    if fl.n:
        acc.add(fl.log)
    m = acc.result(diverged=fl.diverged, message=fl.message, wall_s=fl.wall_s, backend="rotorpy", law=fl.law, h=None)
    m["engine"] = "rotorpy"
    m["rotorpy"] = dict(fl.info)
    return m


def run_rotorpy_simulation(scn_path, out: Path, duration=None, generated=None, *, progress=True,
                           figures_on: bool = True, csv: bool = False, log_rate="100", force: bool = False,
                           rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL) -> dict:
    """``fxtsym simulate --engine rotorpy``: one RotorPy flight into ``out`` (metrics.json, claims.md, trajectory,
    figures), the same files as the built-in simulator (without its step-halving check, response-time
    experiments and sweeps, which are experiments with fxtsym's own plant)."""
    from .. import scenarios as scenario
    from ..codegen.pipeline import default_out_dir
    from ..core.files import OutputFolder
    from ..scenarios.limits import log_stride, output_bytes
    from ..sim import figures, metrics
    from ..sim.artifacts import load_artifacts
    from ..sim.engine import LogLayout
    from ..sim.run import DEFAULT_MAX_OUTPUT_MB, FIGURE_POINTS
    from ..sim.trajectory import TrajectoryLog, trajectory_columns
    scn = scenario.load(scn_path)
    art = load_artifacts(generated if generated is not None else default_out_dir())
    stride = log_stride(scn.simulation.control_rate, log_rate)
    lay = LogLayout.of(scn, art)
    n_est = int(round((scn.simulation.duration if duration is None else float(duration)) * scn.simulation.control_rate))
    est = output_bytes(-(-max(n_est, 1) // stride), len(trajectory_columns(lay)), csv)
    if est / 1e6 > DEFAULT_MAX_OUTPUT_MB:
        raise InputError(f"the trajectory would take about {est / 1e6:,.0f} MB; rule: at most {DEFAULT_MAX_OUTPUT_MB:g} "
                         f"MB with --engine rotorpy: lower --log-rate or shorten --duration")
    flight = RotorPyRun(scn, art, duration=duration, rtol=rtol, atol=atol, progress=progress)   # checks, builds
    folder = OutputFolder(out, "simulate", force=force)
    fl = flight.run()
    log = TrajectoryLog(folder, stride, csv, fl.layout)
    try:
        if fl.n:
            log.add(fl.log)
    except BaseException:
        log.discard()
        raise
    files = log.close(fl.x_final)
    m = metrics_of(fl)
    m["log_rate_hz"] = scn.simulation.control_rate / stride
    m["trajectory_files"] = files
    m["figures"] = []
    if figures_on and fl.n > 1:
        step = max(1, math.ceil(fl.n / FIGURE_POINTS))
        r = _result(fl)
        r = _thin(r, step)
        m["figures"] = figures.write_figures(r, folder)
    if fl.interrupted:
        m["partial"] = True
        m["missing"] = ["the flight"]
    m["claims"] = metrics.claims_table(m)
    title = "# The paper's claims, measured (RotorPy" + (", partial: interrupted" if fl.interrupted else "") + ")\n\n"
    folder.write_text("metrics.json", json.dumps(m, indent=2, sort_keys=True, default=float) + "\n")
    folder.write_text("claims.md", ("" if fl.diverged else title) + m["claims"] + "\n")
    folder.finish()
    if fl.interrupted:
        raise Interrupted(f"interrupted after {m['simulated_s']:g} s of flight; the finished part is in {folder.path} "
                          f"(metrics.json marked partial)", m)
    return m


def _thin(r, step):
    if step == 1:
        return r
    import dataclasses
    pick = slice(None, None, step)
    return dataclasses.replace(r, t=r.t[pick], x=r.x[pick], command=r.command[pick], setpoint=r.setpoint[pick],
                               d1=r.d1[pick], rotor=None if r.rotor is None else r.rotor[pick],
                               rotor_state=None if r.rotor_state is None else r.rotor_state[pick])
