"""The closed loop: the generated controller at its own rate, the plant by fixed-step RK4, zero-order hold.

Per control period k (t_k = k dt, computed as dt * k whatever the chunk: a run cut into chunks is the
run in one chunk, bit for bit):

    setpoint_k, d(t_k) = reference(t_k)
    measurement_k    = measure(x_k, noise_k)          (noise 0 unless [simulation.noise])
    state_{k+1}, command_k = controller(params, state_k, setpoint_k, measurement_k, dt)
    act_k            = [thrust, torque] of command_k, or with rotors the mixer's rotor thrusts
    x_{k+1} = RK4 over [t_k, t_k + dt] with act_k held, nsub = dt/h steps

Backends (both run the generated controller and mixer, never the symbolic ones):

* ``casadi``: the saved .casadi Functions, composed with the plant and rolled out with
  CasADi's ``mapaccum`` in chunks (no Python loop per step);
* ``c``: the generated C compiled for the host with a C loop around it (:mod:`fxtsym.sim.cbackend`).

The vector layouts (params, command, rotor command) come from the generated folder's manifest,
so a practical controller, a paper controller on an airframe with rotors and the paper's own
scenario all run through the same loop.  The run is split into chunks (for the progress bar, to
stop early on divergence or Ctrl-C, and to stream long runs to disk: :class:`Flight`).  The
derived integers (substeps, periods) are checked by :func:`fxtsym.scenarios.limits.timing`.  A
run that diverges (a non-finite value, |p| or |v| > 1e4, |omega| > 1e5 rad/s, or a controller
status other than OK) stops with a message naming the time and the state; what was computed up
to then is kept.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..baselines import controller_for
from ..core import interrupt
from ..core.errors import InputError, positive_finite
from ..scenarios import Scenario
from ..scenarios.limits import timing
from .artifacts import MIX, RESET, Artifacts
from .model import (NNOISE, initial_plant_state, measure_function, noise_samples, period_function, plant_size,
                    reference_function)

__all__ = ["SimResult", "Flight", "simulate", "check_positive", "LogLayout", "result_from_logs"]


def check_positive(name, value):
    return positive_finite(name, value)


def _offset(fields, name):
    i = 0
    for n, k in fields:
        if n == name:
            return i, k
        i += k
    raise KeyError(name)


@dataclass(frozen=True)
class LogLayout:
    """Columns of one logged control period: t, plant state, command, setpoint, d1, rotor command."""

    nx: int                       # plant states (13, or 17 with lagged rotors)
    command: tuple                # ((name, size), ...) of the generated command
    nsp: int
    rotor: tuple = ()             # ((name, size), ...) of the mixer's output, () without rotors

    @property
    def nc(self) -> int:
        return sum(k for _, k in self.command)

    @property
    def nr(self) -> int:
        return sum(k for _, k in self.rotor)

    @property
    def width(self) -> int:
        return 1 + self.nx + self.nc + self.nsp + 3 + self.nr

    def slices(self) -> dict:
        i0 = 1 + self.nx
        i1 = i0 + self.nc
        i2 = i1 + self.nsp
        return {"t": slice(0, 1), "x": slice(1, i0), "command": slice(i0, i1), "setpoint": slice(i1, i2),
                "d1": slice(i2, i2 + 3), "rotor": slice(i2 + 3, i2 + 3 + self.nr)}

    @staticmethod
    def of(scn: Scenario, art: Artifacts) -> "LogLayout":
        return LogLayout(plant_size(scn), tuple(art.fields("command")), art.size("setpoint"),
                         tuple(art.fields("rotor_command")) if art.has_mixer else ())


@dataclass
class SimResult:
    """Logged at every control instant t_k (k = 0..n-1), plus the final plant state x_n."""

    t: np.ndarray                 # (n,)
    x: np.ndarray                 # (n, 13) plant state at t_k (before command_k acts): p, v, q, omega
    command: np.ndarray           # (n, nc) controller output at t_k (the manifest's command layout)
    setpoint: np.ndarray          # (n, 11)
    d1: np.ndarray                # (n, 3)
    x_final: np.ndarray           # (nx,)
    dt: float
    h: float
    backend: str
    law: str
    wall_s: float
    diverged: bool = False
    message: str = ""
    status: np.ndarray = field(default=None)   # (n,) controller status (C backend), 0 = OK
    layout: LogLayout | None = None
    rotor: np.ndarray | None = None            # (n, nr) mixer output at t_k (rotor_command), None without rotors
    rotor_state: np.ndarray | None = None      # (n, rotors) actual (lagged) rotor thrusts at t_k, None without lag
    variant: str = "paper"

    def cmd(self, name):
        i, k = _offset(self.layout.command, name)
        return self.command[:, i:i + k] if k > 1 else self.command[:, i]

    def rotor_cmd(self, name):
        i, k = _offset(self.layout.rotor, name)
        return self.rotor[:, i:i + k] if k > 1 else self.rotor[:, i]


def _bad_row(x, cmd):
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(cmd))):
        return "a non-finite value"
    if np.abs(x[0:6]).max() > 1e4:
        return "|p| or |v| > 1e4"
    if np.abs(x[10:13]).max() > 1e5:
        return "|omega| > 1e5 rad/s"
    return None


def _progress(done, total, el, enabled):
    if not enabled:
        return
    frac = done / total
    bar = "#" * int(30 * frac)
    sys.stderr.write(f"\r[fxtsym simulate] [{bar:<30}] {100 * frac:5.1f}%  {el:6.1f} s")
    if done >= total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def _actuation(cmd_fields, art, P, cmd, mix):
    """The actuator input of a period: the mixer's rotor thrusts, or [thrust, torque] of the command."""
    if mix is not None:
        rc = mix(P, cmd)
        n, _ = _offset(art.fields("rotor_command"), "rotor_speed")      # the rotor thrusts come first
        return rc[0:n], rc
    i, _ = _offset(cmd_fields, "thrust")
    j, _ = _offset(cmd_fields, "torque")
    return ca.vertcat(cmd[i], cmd[j:j + 3]), None


class _CasadiRollout:
    """mapaccum of one closed-loop control period built from the saved .casadi controller and mixer."""

    def __init__(self, scn, art: Artifacts, dt, h, nsub, law, chunk, lay: LogLayout):
        step = art.function(art.step_name(law))
        self.reset = art.function(RESET)
        mix = art.function(MIX) if art.has_mixer else None
        period = period_function(scn, h, nsub, scaled=True)
        ref = reference_function(scn)
        meas = measure_function(scn)
        nxc = step.size1_in(1)
        nx = lay.nx
        carry = ca.MX.sym("carry", nx + nxc)
        col = ca.MX.sym("col", 1 + NNOISE)          # t_k and the noise sample of period k
        tk, nz = col[0], col[1:]
        P = ca.MX.sym("params", step.size1_in(0))
        ds = ca.MX.sym("disturbance_scale")
        xp, xc = carry[0:nx], carry[nx:]
        sp_, d1 = ref(tk)
        xc_next, cmd = step(P, xc, sp_, meas(xp, nz), dt)
        act, rc = _actuation(lay.command, art, P, cmd, mix)
        xp_next = period(xp, act, tk, ds)
        parts = [tk, xp, cmd, sp_, ds * d1] + ([rc] if rc is not None else [])
        one = ca.Function("cl_period", [carry, col, P, ds], [ca.vertcat(xp_next, xc_next), ca.vertcat(*parts)])
        self.nxc = nxc
        self.chunk = chunk
        self.roll = one.mapaccum("cl_rollout", chunk)

    def run(self, P, xc0, xp0, k0, dt, n, noise, dscale=1.0):
        carry = np.concatenate([xp0, xc0])
        k = min(n, self.chunk)
        cols = np.zeros((1 + NNOISE, self.chunk))
        cols[0] = dt * (k0 + np.arange(self.chunk)).astype(float)     # t_k = dt k, as the C loop computes it
        if noise is not None:
            cols[1:, :k] = noise[:k].T
        carries, logs = self.roll(carry, cols, P, dscale)
        return np.array(carries)[:, :k], np.array(logs)[:, :k]


def _check_compatible(scn: Scenario, art: Artifacts, P):
    want = [(n, k) for n, k in controller_for(scn).layout_for(scn)["params"]]
    have = art.fields("params")
    if want != have:
        raise InputError(
            f"the generated controller in {art.folder} (variant {art.variant!r}, "
            f"{'with' if art.has_mixer else 'without'} rotors, {len(have)} parameter fields) does not match scenario "
            f"{scn.name!r} (variant {scn.controller.variant!r}, {'with' if scn.vehicle.rotors else 'without'} rotors, "
            f"{len(want)} fields); rule: generate the controller from this scenario (fxtsym generate --scenario ... --out DIR) "
            f"and pass --generated DIR")
    if len(P) != art.size("params"):
        raise InputError(f"params vector has {len(P)} entries; the generated controller expects {art.size('params')}")


class Flight:
    """One closed-loop run as a sequence of chunks, for streaming (memory independent of duration).

    Iterating yields ``(log, status)`` per chunk: ``log`` is (layout.width, k) (the rows of
    :class:`LogLayout`), ``status`` the controller status per period.  The iteration stops at the
    end, at divergence (``diverged``, ``message``; the diverging period is not yielded) or after the
    chunk during which Ctrl-C was pressed (``interrupted``; the computation of a chunk runs under
    :func:`fxtsym.core.interrupt.deferred`, and so should the consumer's loop).  ``x_final`` is the
    plant state after the last period yielded; ``done`` counts the periods yielded.

    ``params`` (optional) overrides the controller's parameter vector (default: the scenario's), e.g.
    for a controller whose model of the vehicle differs from the plant's.  ``disturbance_scale``
    multiplies the scenario's d1, d2 and d3 (not the wind), at run time: flights that differ only in
    it share one compiled loop.
    """

    def __init__(self, scn: Scenario, art: Artifacts, backend: str = "casadi", duration=None, control_rate=None,
                 h=None, law: str | None = None, progress: bool = False, chunk: int = 500, params=None,
                 disturbance_scale: float = 1.0):
        tm = timing(scn.simulation.duration if duration is None else duration,
                    scn.simulation.control_rate if control_rate is None else control_rate,
                    scn.simulation.integration_step if h is None else h)
        self.timing = tm
        self.dt, self.h, self.nsub, self.n = tm.dt, tm.h, tm.nsub, tm.n
        law = law or art.law
        if law not in ("derived", "paper44"):
            raise InputError(f"law={law!r} breaks the rule: 'derived' or 'paper44'")
        self.law, self.backend, self.progress = law, backend, progress
        self.scn, self.variant = scn, art.variant
        ds = disturbance_scale
        if isinstance(ds, bool) or not isinstance(ds, (int, float, np.floating)) or not (math.isfinite(ds) and ds >= 0):
            raise InputError(f"disturbance_scale={ds!r} breaks the rule: a finite number >= 0")
        self.dscale = float(ds)
        self.P = np.array(controller_for(scn).params_vector(scn) if params is None else params, dtype=float)
        _check_compatible(scn, art, self.P)
        self.layout = LogLayout.of(scn, art)
        self.xp = initial_plant_state(scn)
        t_start = time.perf_counter()
        if backend == "casadi":
            self.eng = _CasadiRollout(scn, art, self.dt, self.h, self.nsub, law, min(chunk, self.n), self.layout)
            self.xc = np.array(self.eng.reset(self.P)).ravel()
        elif backend == "c":
            from .cbackend import CRollout
            self.eng = CRollout(scn, art, self.dt, self.h, self.nsub, law, self.layout, chunk=max(chunk, 2000))
            self.xc = self.eng.reset(self.P)
        else:
            raise InputError(f"backend={backend!r} breaks the rule: 'casadi' or 'c'")
        self.setup_s = time.perf_counter() - t_start
        self.done, self.diverged, self.interrupted, self.message = 0, False, False, ""
        self.wall_s = 0.0

    @property
    def x_final(self):
        return self.xp

    def __iter__(self):
        eng, P, dt, n, lay = self.eng, self.P, self.dt, self.n, self.layout
        while self.done < n:
            t_run = time.perf_counter()
            k = min(eng.chunk, n - self.done)
            noise = noise_samples(self.scn, self.done, k)
            with interrupt.deferred():        # Ctrl-C during the computation: stop after it
                if self.backend == "casadi":
                    carries, log = eng.run(P, self.xc, self.xp, self.done, dt, k, noise, self.dscale)
                    status = np.zeros(k, dtype=int)
                else:
                    carries, log, status = eng.run(P, self.xc, self.xp, self.done, dt, k, noise, self.dscale)
            cut, message = _scan(log, carries, status, k, lay)
            if cut is not None:
                self.diverged, self.message = True, message
                self.xp = log[lay.slices()["x"], cut].copy()
                self.done += cut
                self.wall_s += time.perf_counter() - t_run
                if self.progress:
                    sys.stderr.write("\n")
                if cut:
                    yield log[:, :cut], status[:cut]
                return
            kk = log.shape[1]
            self.xp = carries[0:lay.nx, kk - 1].copy()
            self.xc = carries[lay.nx:, kk - 1].copy()
            self.done += kk
            self.wall_s += time.perf_counter() - t_run
            _progress(self.done, n, self.wall_s, self.progress)
            yield log, status
            if interrupt.requested():
                self.interrupted = True
                self.message = f"interrupted at t = {self.done * dt:.6g} s"
                if self.progress:
                    sys.stderr.write("\n")
                return


def _scan(log, carries, status, k, lay: LogLayout):
    """The first diverging period of a chunk (vectorised: no Python loop per step) and the message."""
    sl = lay.slices()
    X = log[sl["x"]]
    Cm = log[sl["command"]]
    fin = np.isfinite(X).all(axis=0) & np.isfinite(Cm).all(axis=0)
    with np.errstate(invalid="ignore"):           # NaN compares False; it is caught by fin
        big_pv = (np.abs(X[0:6]) > 1e4).any(axis=0)
        big_w = (np.abs(X[10:13]) > 1e5).any(axis=0)
    bad = ~fin | big_pv | big_w | (status != 0)
    cut = int(np.flatnonzero(bad)[0]) if bad.any() else None
    kk = log.shape[1]
    if cut is None and (kk < k or _bad_row(carries[0:lay.nx, kk - 1], np.zeros(1))):
        cut = kk - 1
    if cut is None:
        return None, ""
    xr = X[:, cut]
    why = _bad_row(xr, Cm[:, cut]) or (f"controller status {int(status[cut])}" if status[cut] != 0 else
                                       "the next plant state is not finite or too large")
    return cut, (f"diverged at t = {log[0, cut]:.6g} s ({why}): p = {np.array2string(xr[0:3], precision=4)}, "
                 f"v = {np.array2string(xr[3:6], precision=4)}, q = {np.array2string(xr[6:10], precision=4)}, "
                 f"omega = {np.array2string(xr[10:13], precision=4)}")


def simulate(scn: Scenario, art: Artifacts, backend: str = "casadi", duration=None, control_rate=None, h=None,
             law: str | None = None, progress: bool = False, chunk: int = 500, params=None,
             disturbance_scale: float = 1.0) -> SimResult:
    """Run the closed loop and keep every period in memory (for short runs; see :class:`Flight` to stream).

    ``params`` (optional) overrides the controller's parameter vector (default: the scenario's);
    ``disturbance_scale`` multiplies d1, d2, d3 (see :class:`Flight`).
    Raises KeyboardInterrupt when the run was interrupted (Ctrl-C under the command line)."""
    fl = Flight(scn, art, backend, duration, control_rate, h, law, progress, chunk, params, disturbance_scale)
    logs, statuses = [], []
    with interrupt.deferred():
        for log, status in fl:
            logs.append(log)
            statuses.append(status)
    if fl.interrupted:
        raise KeyboardInterrupt
    res = result_from_logs(logs, statuses, fl)
    res.setup_s = fl.setup_s
    return res


def result_from_logs(logs, statuses, fl) -> SimResult:
    """A :class:`SimResult` from chunks of a :class:`Flight` (or rows picked from them)."""
    lay = fl.layout
    sl = lay.slices()
    L = np.concatenate(logs, axis=1) if logs else np.zeros((lay.width, 0))
    X = L[sl["x"]].T
    return SimResult(t=L[0], x=X[:, 0:13], command=L[sl["command"]].T, setpoint=L[sl["setpoint"]].T,
                     d1=L[sl["d1"]].T, x_final=fl.x_final, dt=fl.dt, h=fl.h, backend=fl.backend, law=fl.law,
                     wall_s=fl.wall_s, diverged=fl.diverged, message=fl.message,
                     status=np.concatenate(statuses) if statuses else np.zeros(0, int), layout=lay,
                     rotor=L[sl["rotor"]].T if lay.nr else None,
                     rotor_state=X[:, 13:lay.nx] if lay.nx > 13 else None, variant=fl.variant)
