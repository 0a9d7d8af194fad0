"""Float C, long flights: one hour at 1 kHz of the paper's step, float against double.

codegen/drivers/fxt_flight.c flies the generated controller in closed loop around a double-precision
vehicle model for 3.6e6 control periods and prints the controller state at ten checkpoints.  Before
the compensated time summation of the step (``t_lo``, :func:`fxtsym.quadrotor.controller.time_step`)
the float build's clock read 991.142 s after 1e6 steps of 1 ms (the naive float32 sum below, checked
here too) and 3530.2 s after an hour.
"""
from __future__ import annotations

import subprocess
from fractions import Fraction

import numpy as np

from test_codegen_common import ROOT, gen_dir  # noqa: F401  (fixture)

from fxtsym.codegen import build as B
from fxtsym.quadrotor import controller as C

RATE = 1000.0
STEPS = 3_600_000          # one hour at 1 kHz
CHECKPOINTS = 10


def _fly(gen, tmp_path):
    """{precision: checkpoint rows} of the two builds, flown at the same time (two processes)."""
    procs = {}
    for prec in ("float", "double"):
        exe = B.compile_host(gen, prec, tmp_path / f"flight_{prec}", main=ROOT / "codegen" / "drivers" / "fxt_flight.c")
        procs[prec] = subprocess.Popen([str(exe), str(STEPS), str(CHECKPOINTS), repr(RATE)], stdout=subprocess.PIPE,
                                       text=True)
    rows = {}
    for prec, proc in procs.items():
        out, _ = proc.communicate(timeout=300)
        assert proc.returncode == 0, out[-2000:]
        rows[prec] = np.array([[float(v) for v in line.split()[1:]] for line in out.splitlines()])
        assert rows[prec].shape == (CHECKPOINTS + 1, C.size("state") + C.size("command") + 4)
    return rows


def _state(rows, name):
    i = 0
    for field, n in C.LAYOUT["state"]:
        if field == name:
            return rows[:, i:i + n]
        i += n
    raise KeyError(name)


def test_naive_float_time_drifts():
    """The reference of the issue: t += dt in float32 reads 991.14 s after 1e6 steps of 1 ms."""
    dt = np.float32(1e-3)
    naive = np.cumsum(np.full(1_000_000, dt, dtype=np.float32), dtype=np.float32)[-1]
    assert abs(float(naive) - 991.142) < 1e-3


def test_one_hour_in_float_against_double(gen_dir, tmp_path):  # noqa: F811
    rows = _fly(gen_dir, tmp_path)
    fl, db = rows["float"], rows["double"]
    k = np.arange(CHECKPOINTS + 1) * (STEPS // CHECKPOINTS)
    # the clock: the exact sums of the dt each build is given (float32(1e-3) and the double 1e-3)
    dt_f, dt_d = Fraction(float(np.float32(1.0 / RATE))), Fraction(1.0 / RATE)
    exact_f = np.array([float(n * dt_f) for n in k])
    exact_d = np.array([float(n * dt_d) for n in k])
    t_f, lo_f = _state(fl, "t")[:, 0], _state(fl, "t_lo")[:, 0]
    t_d, lo_d = _state(db, "t")[:, 0], _state(db, "t_lo")[:, 0]
    ulp_f = np.spacing(exact_f.astype(np.float32)).astype(float)
    assert np.all(np.abs(t_f - exact_f) <= ulp_f), (t_f, exact_f)               # t is the correctly rounded time
    assert np.all(np.abs((t_f + lo_f) - exact_f) <= 1e-9 * np.maximum(exact_f, 1.0))  # t + t_lo: to ~2e-16 relative
    assert np.all(np.abs(t_d - exact_d) <= np.spacing(exact_d)) and np.all(np.abs(t_d + lo_d - exact_d) <= 1e-12)
    assert t_f[-1] == np.float32(3600.0001709908247)       # the float nearest to the time flown
    # the flight: both track the reference all the hour, the float build as well as the double one
    err_f, err_d = fl[1:, -1], db[1:, -1]                   # max |p - p_d| over each 6-minute interval (m)
    assert np.all(err_d < 3e-3) and np.all(err_f < 3e-3), (err_d, err_f)      # observed 1.6-1.8 mm both
    assert np.all(err_f <= 1.25 * err_d + 5e-4), (err_f, err_d)
    # (the commands themselves are not compared at an instant: sign(s) switches at the control rate on the
    # sliding surface, in both builds, at different instants)
