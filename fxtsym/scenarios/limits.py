"""The derived integers of a run (substeps per period, number of periods, logged rows), checked in one place.

:func:`timing` turns a duration, a control rate and an integration step into the integers the
simulator and the C loop use, and refuses values that do not fit their type or a sane limit:

* the control period dt = 1/control_rate must lie in the controller's envelope of dt,
  [1e-6, 1] s (the generated step clamps dt there);
* the integration step must divide dt into a whole number of substeps, at most
  :data:`MAX_SUBSTEPS` (a C ``int`` in the loop; 1e-300 would be 10^297);
* the duration must hold at least one control period and at most :data:`MAX_PERIODS` periods
  (the controller's clock stays inside its envelope, t <= 1e9 s, and a run ends in hours at most);
* :func:`log_stride` and :func:`output_bytes` size the trajectory written to disk.

Errors are :class:`~fxtsym.core.errors.InputError` naming the quantity (``duration``,
``control_rate``, ``integration_step``, or the names the caller gives, e.g. ``--duration``); the
scenario loader reports them under the scenario's key.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.errors import InputError

__all__ = ["Timing", "timing", "log_stride", "output_bytes", "MAX_SUBSTEPS", "MAX_PERIODS", "DT_RANGE",
           "MAX_DURATION"]

#: RK4 substeps per control period (an int in the C loop)
MAX_SUBSTEPS = 10_000
#: control periods of one run (at 1 kHz: 27.8 h of flight)
MAX_PERIODS = 100_000_000
#: the control period, s (the controller's envelope of dt)
DT_RANGE = (1e-6, 1.0)
#: the controller's clock envelope, s
MAX_DURATION = 1e9


@dataclass(frozen=True)
class Timing:
    dt: float                 # control period, s
    h: float                  # integration step, s (dt / nsub exactly as the loop uses it)
    nsub: int                 # RK4 steps per control period
    n: int                    # control periods

    @property
    def duration(self) -> float:
        return self.n * self.dt


def _positive(name, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{name}={v!r} is not a number; rule: a positive finite number")
    v = float(v)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}={v!r} breaks the rule: must be a positive finite number")
    return v


def timing(duration, control_rate, integration_step, *, names=None) -> Timing:
    """Check the three and derive dt, h, nsub and n; ``names`` maps each to the name the user gave it."""
    nm = {"duration": "duration", "control_rate": "control_rate", "integration_step": "integration_step",
          **(names or {})}
    duration = _positive(nm["duration"], duration)
    rate = _positive(nm["control_rate"], control_rate)
    h = _positive(nm["integration_step"], integration_step)
    dt = 1.0 / rate
    lo, hi = DT_RANGE
    if not (lo * (1 - 1e-12) <= dt <= hi * (1 + 1e-12)):
        raise InputError(f"{nm['control_rate']}={rate:g} Hz breaks the rule: the control period 1/rate must lie in "
                         f"[{lo:g}, {hi:g}] s (rate in [{1 / hi:g}, {1 / lo:g}] Hz)")
    if h > dt * (1 + 1e-9):
        raise InputError(f"{nm['integration_step']}={h:g} s breaks the rule: must not exceed the control period "
                         f"1/control_rate = {dt:g} s")
    ratio = dt / h
    if ratio > MAX_SUBSTEPS + 0.5:
        raise InputError(f"{nm['integration_step']}={h:g} s breaks the rule: at most {MAX_SUBSTEPS} RK4 steps per "
                         f"control period ({dt:g} s / {h:g} s = {ratio:.3g})")
    nsub = int(round(ratio))
    if nsub < 1 or abs(nsub * h - dt) > 1e-6 * dt:
        raise InputError(f"{nm['integration_step']}={h:g} s breaks the rule: must divide the control period "
                         f"{dt:g} s into a whole number of steps (ratio {ratio:.9g})")
    if duration > MAX_DURATION:
        raise InputError(f"{nm['duration']}={duration:g} s breaks the rule: at most {MAX_DURATION:g} s (the "
                         f"controller's clock envelope)")
    periods = duration * rate
    if periods > MAX_PERIODS:
        raise InputError(f"{nm['duration']}={duration:g} s breaks the rule: at most {MAX_PERIODS:,} control periods "
                         f"per run ({periods:.3g} at {rate:g} Hz)")
    n = int(round(periods))
    if n < 1:
        raise InputError(f"{nm['duration']}={duration:g} s breaks the rule: must hold at least one control period "
                         f"({dt:g} s at {rate:g} Hz)")
    return Timing(dt=dt, h=dt / nsub, nsub=nsub, n=n)


def log_stride(control_rate: float, log_rate, name="--log-rate") -> int:
    """Periods per logged row: 1 for ``log_rate`` None/"full" or >= the control rate, else round(rate/log_rate)."""
    if log_rate is None or (isinstance(log_rate, str) and log_rate.strip().lower() == "full"):
        return 1
    if isinstance(log_rate, str):
        try:
            log_rate = float(log_rate)
        except ValueError:
            raise InputError(f"{name}={log_rate!r} is not a number; rule: a positive rate in Hz, or 'full'") from None
    v = _positive(name, log_rate)
    if v >= control_rate:
        return 1
    return max(1, int(round(control_rate / v)))


def output_bytes(rows: int, columns: int, csv: bool = False) -> int:
    """Estimated bytes of the trajectory files: float64 NPZ (as written, uncompressed bound) and the CSV."""
    b = rows * columns * 8
    if csv:
        b += rows * columns * 17          # "%.10g," is at most 17 characters
    return b
