#!/usr/bin/env python3
"""Benchmark of the Python binding (fxtsym.integrations.load): microseconds per step from Python, next to the
C's nanoseconds per step, measured in the same run.

    python bench/bench_binding.py [--gen DIR] [--steps N] [--runs R] [--precision double|float]

* C: codegen/bench.py's host harness (bench/bench_host.c: gcc -O2, a recorded closed-loop flight replayed
  into fxt_quav_step, the median of 7 rounds per process, ``--runs`` processes);
* Python: the same generated C compiled by the binding (gcc -O2, the same flags as the C tests), a flight of
  the paper scenario recorded by fxtsym's simulator (its measurements and setpoints, every control period)
  replayed into ``Controller.step``, reset every 2000 steps as the C harness does; the median of 7 rounds of
  ``--steps`` calls, three ways:
    - structs: ``ctl.step(ctl.setpoint, ctl.meas, dt)`` with the inputs already in the structs (the call alone);
    - arrays:  ``ctl.meas.array[:] = y[k]; ctl.setpoint.array[:] = r[k]; ctl.step(...)`` (a simulator's loop);
    - vectors: ``ctl.step(r[k], y[k], dt)`` (flat NumPy rows, copied by the binding).
Target: one step from Python <= 5 us on the host, the "arrays" way.  Prints the figures; the exit
status is 0 even when the target is missed (the report says so).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "codegen"))

import numpy as np  # noqa: E402

TARGET_US = 5.0
REPLAY = 2000


def record(gen: Path, n: int):
    """(setpoints, measurements) of n control periods of the paper scenario, flown by fxtsym's simulator."""
    from fxtsym import scenarios
    from fxtsym.sim.artifacts import load_artifacts
    from fxtsym.sim.engine import simulate
    scn = scenarios.load()
    art = load_artifacts(gen)
    r = simulate(scn, art, backend="c", duration=n / scn.simulation.control_rate)
    meas = np.column_stack([r.x[:, 0:3], r.x[:, 3:6], r.x[:, 6:10], r.x[:, 10:13]])
    return r.setpoint.copy(), meas, r.dt


def python_rounds(ctl, R, Y, dt, steps, how, rounds=7):
    out = []
    sp, me, step = ctl.setpoint, ctl.meas, ctl.step
    spa, mea = sp.array, me.array
    n = len(Y)
    for _ in range(rounds):
        ctl.reset()
        t0 = time.perf_counter()
        k = 0
        if how == "structs":
            spa[:] = R[0]
            mea[:] = Y[0]
            for i in range(steps):
                step(sp, me, dt)
        elif how == "arrays":
            for i in range(steps):
                k = i % n
                if k == 0 and i:
                    ctl.reset()
                mea[:] = Y[k]
                spa[:] = R[k]
                step(sp, me, dt)
        else:
            for i in range(steps):
                k = i % n
                if k == 0 and i:
                    ctl.reset()
                step(R[k], Y[k], dt)
        out.append((time.perf_counter() - t0) / steps * 1e6)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gen", type=Path, default=REPO / "generated", help="generated folder (default: the repo's)")
    ap.add_argument("--steps", type=int, default=20000, help="Python steps per round (default 20000)")
    ap.add_argument("--runs", type=int, default=3, help="C harness processes (7 rounds each; default 3)")
    ap.add_argument("--precision", choices=("double", "float"), default="double")
    args = ap.parse_args(argv)

    import bench as cbench                       # codegen/bench.py: the C host harness
    from fxtsym.integrations import load

    ctl = load(args.gen, args.precision)
    R, Y, dt = record(args.gen, REPLAY)
    if args.precision == "float":
        R, Y = R.astype(np.float32), Y.astype(np.float32)
    with tempfile.TemporaryDirectory(prefix="fxt-bench-binding-") as tmp:
        exe = cbench.host_exe(args.gen, args.precision, Path(tmp))
        c_rounds = []
        py = {"structs": [], "arrays": [], "vectors": []}
        for _ in range(args.runs):                # interleaved: the machine's load hits both alike
            c_rounds += cbench.host_rounds(exe, 200000)
            for how in py:
                py[how] += python_rounds(ctl, R, Y, dt, args.steps, how)
    c_ns = statistics.median(c_rounds)
    print(f"fxt_quav_step from Python (fxtsym.integrations.load, {args.precision}) vs the C harness, {args.gen}")
    print(f"  {'':<52} {'median':>9} {'min':>9}")
    print(f"  {'C (codegen/bench.py host harness, gcc -O2), ns/step':<52} {c_ns:>9.1f} {min(c_rounds):>9.1f}")
    for how, label in (("structs", "Python, inputs already in the structs, us/step"),
                       ("arrays", "Python, meas/setpoint copied from NumPy rows, us/step"),
                       ("vectors", "Python, flat NumPy rows passed to step(), us/step")):
        v = py[how]
        print(f"  {label:<52} {statistics.median(v):>9.2f} {min(v):>9.2f}")
    arrays = statistics.median(py["arrays"])
    print(f"  Python overhead over the C step (arrays): {arrays - c_ns / 1000:.2f} us "
          f"({arrays / (c_ns / 1000):.1f}x the C step alone)")
    ok = arrays <= TARGET_US
    print(f"target: one step from Python <= {TARGET_US:g} us (arrays): {'OK' if ok else 'MISSED'} ({arrays:.2f} us)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
