"""One simulated flight of a scenario into an output folder: metrics.json, claims.md, trajectory, figures.

:func:`run_simulation` is what ``fxtsym simulate`` (and the simulate stage of ``fxtsym run``) does:
load the scenario and the generated controller, check everything (the run's integers, the size
of the trajectory on disk, the output folder: :mod:`fxtsym.core.files`) before writing anything,
then fly, streaming:

* every control period feeds the metrics (:class:`fxtsym.sim.metrics.Accumulator`, full rate) and,
  when ``step_check`` is on, the RK4 step-halving comparison (the same flight with h/2, run in
  lockstep, compared period by period);
* one period every ``1/log_rate`` s goes to ``trajectory.npz`` (and ``trajectory.csv`` with
  ``csv=True``) through :class:`fxtsym.sim.trajectory.TrajectoryLog`;
* at most :data:`FIGURE_POINTS` evenly spaced periods are kept for the figures.

Memory does not grow with the duration.  Then the response-time experiments and, on request,
the designer's sweeps (:mod:`.experiments`).  Ctrl-C (under the command line) stops the flight
after the current chunk; what is finished is written, ``metrics.json`` says ``"partial": true``,
and :class:`fxtsym.core.interrupt.Interrupted` is raised with a one-line message.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .. import scenarios as scenario
from ..codegen.pipeline import default_out_dir
from ..core.errors import InputError
from ..core.files import OutputFolder
from ..core import interrupt
from ..core.interrupt import Interrupted
from ..scenarios.limits import log_stride, output_bytes, timing
from . import experiments, figures, metrics
from .artifacts import load_artifacts
from .engine import Flight, LogLayout, result_from_logs
from .trajectory import TrajectoryLog, trajectory_columns

__all__ = ["run_simulation", "trajectory_columns", "FIGURE_POINTS", "DEFAULT_LOG_RATE", "DEFAULT_MAX_OUTPUT_MB"]

#: periods kept in memory for the figures (evenly spaced; every period of a 10 s flight at 1 kHz)
FIGURE_POINTS = 20_000
#: rows per second of trajectory.npz by default
DEFAULT_LOG_RATE = 100.0
#: the largest trajectory (MB, estimated before the run) written without asking
DEFAULT_MAX_OUTPUT_MB = 1000.0


class _Halving:
    """The step-halving estimate, fed the two flights' chunks in lockstep."""

    def __init__(self, dt):
        self.dp = self.dq = self.dw = self.dp01 = -math.inf
        self.k01 = int(round(0.1 / dt))
        self.seen = 0

    def add(self, a, b):
        n = min(a.shape[1], b.shape[1])
        if not n:
            return
        xa, xb = a[1:14, :n], b[1:14, :n]
        d = np.abs(xa - xb)
        self.dp = max(self.dp, float(d[0:3].max()))
        self.dq = max(self.dq, float(d[6:10].max()))
        self.dw = max(self.dw, float(d[10:13].max()))
        m = min(n, self.k01 - self.seen)
        if m > 0:
            self.dp01 = max(self.dp01, float(d[0:3, :m].max()))
        self.seen += n

    def result(self, h, h2):
        nan = math.nan
        return {"h": h, "h_half": h2,
                "max_position_diff_m": self.dp if self.seen else nan,
                "max_quaternion_diff": self.dq if self.seen else nan,
                "max_omega_diff_rad_s": self.dw if self.seen else nan,
                "max_position_diff_first_0.1s_m": self.dp01 if self.seen and self.k01 else nan}


class _FigureSampler:
    """Every ``step``-th period (at most FIGURE_POINTS rows) for the figures."""

    def __init__(self, n):
        self.step = max(1, math.ceil(n / FIGURE_POINTS))
        self.periods = 0
        self.logs = []

    def add(self, log):
        first = (-self.periods) % self.step
        self.logs.append(log[:, first::self.step].copy())
        self.periods += log.shape[1]


def _write_metrics(folder, m, title="# The paper's claims, measured\n\n"):
    folder.write_text("metrics.json", json.dumps(m, indent=2, sort_keys=True, default=float) + "\n")
    folder.write_text("claims.md", title + m["claims"] + "\n")


def run_simulation(scn_path, out: Path, backend="c", duration=None, generated=None, sweeps=False,
                   step_check=True, progress=True, *, figures_on: bool = True, csv: bool = False,
                   log_rate=DEFAULT_LOG_RATE, max_output_mb=DEFAULT_MAX_OUTPUT_MB, force: bool = False) -> dict:
    """One flight into ``out``; see the module docstring.  ``log_rate`` None or "full" logs every period."""
    scn = scenario.load(scn_path)
    tm = timing(scn.simulation.duration if duration is None else duration, scn.simulation.control_rate,
                scn.simulation.integration_step, names={"duration": "--duration"} if duration is not None else None)
    stride = log_stride(scn.simulation.control_rate, log_rate)
    rows = -(-tm.n // stride)
    limit = math.inf if max_output_mb is None else float(max_output_mb)
    if not limit > 0:
        raise InputError(f"--max-output-mb={max_output_mb!r} breaks the rule: a positive number of MB")
    art = load_artifacts(generated if generated is not None else default_out_dir())
    lay = LogLayout.of(scn, art)
    est = output_bytes(rows, len(trajectory_columns(lay)), csv)
    if est / 1e6 > limit:
        raise InputError(f"the trajectory would take about {est / 1e6:,.0f} MB ({rows:,} rows at "
                         f"{scn.simulation.control_rate / stride:g} Hz{' + CSV' if csv else ''}); rule: at most "
                         f"--max-output-mb {limit:g}: raise it, lower --log-rate, or shorten --duration")
    flight = Flight(scn, art, backend=backend, duration=tm.duration, progress=progress)
    half = Flight(scn, art, backend=backend, h=flight.h / 2, duration=tm.duration) if step_check else None
    folder = OutputFolder(out, "simulate", force=force)

    acc = metrics.Accumulator(flight.dt, flight.layout, flight.variant)
    log = TrajectoryLog(folder, stride, csv, flight.layout)
    sampler = _FigureSampler(flight.n) if figures_on else None
    halving = _Halving(flight.dt) if half is not None else None
    half_iter = iter(half) if half is not None else None
    partial = []
    try:
        with interrupt.deferred():
            for chunk, _status in flight:
                acc.add(chunk)
                log.add(chunk)
                if sampler is not None:
                    sampler.add(chunk)
                if half_iter is not None:
                    other = next(half_iter, None)
                    if other is not None:
                        halving.add(chunk, other[0])
    except KeyboardInterrupt:           # a second Ctrl-C: stop now, keep what is finished
        flight.interrupted = True
    except BaseException:
        log.discard()
        raise
    if flight.interrupted:
        partial.append("the flight")
    files = log.close(flight.x_final)
    m = acc.result(diverged=flight.diverged, message=flight.message, wall_s=flight.wall_s, backend=backend,
                   law=flight.law, h=flight.h)
    m["log_rate_hz"] = scn.simulation.control_rate / stride
    m["trajectory_files"] = files
    m["figures"] = []
    try:
        if partial:
            raise KeyboardInterrupt
        if sampler is not None and flight.done > 1:
            r = result_from_logs(sampler.logs, [], flight)
            m["figures"] = figures.write_figures(r, folder)
        if flight.diverged:
            m["claims"] = metrics.claims_table(m)
            _write_metrics(folder, m, title="")
            folder.finish()
            return m
        if halving is not None:
            m["rk4_step_halving"] = halving.result(flight.h, half.h)
        m.update(experiments.response_times(scn, art, backend))
        if sweeps:
            m["sweeps"] = experiments.run_sweeps(scn, art, backend, folder)
    except KeyboardInterrupt:
        missing = [x for x in ("figures", "rk4_step_halving", "attitude_time_constant_s", "sweeps")
                   if x not in m or (x == "figures" and figures_on and not m["figures"])]
        if sweeps is False and "sweeps" in missing:
            missing.remove("sweeps")
        m["partial"] = True
        m["missing"] = partial + missing
        m["claims"] = metrics.claims_table(m)
        _write_metrics(folder, m, title="# The paper's claims, measured (partial: interrupted)\n\n")
        folder.finish()
        raise Interrupted(f"interrupted after {m['simulated_s']:g} s of flight; the finished part is in {folder.path} "
                          f"(metrics.json marked partial)", m) from None
    m["claims"] = metrics.claims_table(m)
    _write_metrics(folder, m)
    folder.finish()
    return m
