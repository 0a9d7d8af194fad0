"""Does ``fxtsym verify``'s flight prediction agree with flights?  (issue 18, deliverable 5)

    nice -n 10 .venv/bin/python bench/bench_flight_prediction.py [--quick] [--out DIR]

For each airframe below and every (motor lag, control rate) of the grid (lags 5-150 ms, rates
50-2000 Hz), the script

1. predicts: :func:`fxtsym.verify.flight_margin.predict_model` (the hover loop linearised, ZOH, rotor lag;
   stable when its spectral radius is below 1);
2. flies the same scenario in fxtsym's own simulator (the generated C, the ``c`` backend; rotors with
   the first-order lag, the mixer): hover at the origin, no disturbance, no noise, from an initial
   offset of 5 cm along x, y and z and a 0.05 rad tilt about x, for :data:`DURATION` s;
3. classifies the flight: **converged** when it does not diverge and max |e_p| over its last
   :data:`WINDOW` s is below :data:`CONVERGED_M` (1 cm, a fifth of the initial 5 cm per axis);
   otherwise **not converged** (diverged, left the simulator's limits, or a sag or oscillation of at
   least 1 cm at the end);

and prints one line per airframe and lag, the disagreements, and the agreement percentage
(prediction stable == flight converged).  Target: >= 95%.

Airframes (the practical variant, ``paper_vehicle_practical.toml``'s gains):

* ``paper vehicle``: the shipped practical scenario (4.34 kg, '+', gamma = 15 rad/s);
* ``crazyflie g15``: RotorPy's Crazyflie (``vehicle_from_quad_params``; 30 g, 'x', thrust/weight 1.9),
  thrust_headroom 0.05 as in ``examples/rotorpy_hummingbird.py``, the paper's gamma = 15 rad/s;
* ``crazyflie g5``: the same with gamma = 5 rad/s.

The controller of each airframe is generated once (the lag is the plant's and the rate the step's
dt, neither a generated constant).  ``--quick``: three lags and three rates (a smoke run).
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate
from fxtsym.verify.flight_margin import predict_model
from fxtsym.verify.linearise import hover_model

LAGS_MS = (5.0, 10.0, 20.0, 35.0, 50.0, 72.0, 100.0, 150.0)
RATES_HZ = (50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0)
QUICK_LAGS_MS = (10.0, 72.0, 150.0)
QUICK_RATES_HZ = (50.0, 500.0, 2000.0)
DURATION = 12.0          # s
WINDOW = 2.0             # s, the end of the flight that is judged
CONVERGED_M = 0.01       # m
TARGET = 0.95
P0 = (0.05, 0.05, 0.05)  # m, the initial offset from the hover point
TILT0 = 0.05             # rad about x
H = 1e-4                 # s, RK4 step (divides every period of the grid)


def _airframes(tmp: Path) -> list:
    """(label, scenario file) of each airframe, written into tmp."""
    base = S.shipped("paper_vehicle_practical")
    out = [("paper vehicle", base)]
    from rotorpy.vehicles.crazyflie_params import quad_params

    from fxtsym.integrations.rotorpy import replace_vehicle, vehicle_from_quad_params
    text = base.read_text()
    assert "thrust_headroom = 0.2 " in text and "gamma = 15.0 " in text
    cf = vehicle_from_quad_params(quad_params)["vehicle"]
    cf_text = replace_vehicle(text.replace("thrust_headroom = 0.2 ", "thrust_headroom = 0.05 "), cf, name="crazyflie_g15")
    for label, gamma in (("crazyflie g15", None), ("crazyflie g5", 5.0)):
        t = cf_text if gamma is None else cf_text.replace("gamma = 15.0 ", f"gamma = {gamma!r} ").replace(
            'name = "crazyflie_g15"', 'name = "crazyflie_g5"')
        p = tmp / (label.replace(" ", "_") + ".toml")
        p.write_text(t)
        out.append((label, p))
    return out


def _hover(scn, lag):
    """The flight scenario: hover at the origin from the offset, no disturbance, the given motor lag."""
    import sympy as sp
    Z = (sp.Integer(0),) * 3
    rot = scn.vehicle.rotors
    import dataclasses
    rotors = dataclasses.replace(rot, time_constant=lag)
    th = TILT0
    return S.replace(scn, vehicle={"rotors": rotors},
                     trajectory={"p_d": Z, "psi_d": sp.Integer(0)}, disturbances={"d1": Z, "d2": Z, "d3": Z},
                     initial={"p": P0, "v": (0.0, 0.0, 0.0), "omega": (0.0, 0.0, 0.0),
                              "q": (math.cos(th / 2), math.sin(th / 2), 0.0, 0.0)})


def fly(scn, art, rate) -> dict:
    """One flight; returns converged (bool), the final window's max |e_p| (m) and the simulator's message."""
    r = simulate(scn, art, backend="c", duration=DURATION, control_rate=rate, h=H)
    if r.diverged or r.t.size == 0:
        return {"converged": False, "ep_end": math.inf, "why": r.message.split(":")[0] or "diverged"}
    ep = np.linalg.norm(r.cmd("e_p"), axis=1)
    late = ep[r.t >= r.t[-1] - WINDOW]
    e = float(late.max())
    return {"converged": e < CONVERGED_M, "ep_end": e, "why": f"max |e_p| over the last {WINDOW:g} s = {e:.3g} m"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="three lags x three rates")
    ap.add_argument("--out", type=Path, default=None, help="folder for the generated controllers (default: temporary)")
    args = ap.parse_args(argv)
    lags = QUICK_LAGS_MS if args.quick else LAGS_MS
    rates = QUICK_RATES_HZ if args.quick else RATES_HZ
    t_start = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory(prefix="fxtsym-flight-prediction-") as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        for label, path in _airframes(work):
            scn = S.load(path)
            gen = work / ("gen_" + label.replace(" ", "_"))
            generate(gen, path, force=True)
            art = load_artifacts(gen)
            model = hover_model(scn)
            print(f"\n{label} ({scn.vehicle.mass:g} kg, gamma {scn.attitude.gamma:g} rad/s): "
                  f"predicted stable? / flight converged?  (S/s stable, U/u unstable; capital = agree)")
            print("  lag ms  " + "".join(f"{r:>9g}" for r in rates))
            for lag_ms in lags:
                cells = []
                for rate in rates:
                    lag = lag_ms / 1e3
                    rho = model.loop(rate, lag).spectral_radius()
                    pred = rho < 1.0
                    fl = fly(_hover(scn, lag), art, rate)
                    agree = pred == fl["converged"]
                    rows.append({"airframe": label, "lag_ms": lag_ms, "rate_hz": rate, "rho": rho, "predicted": pred,
                                 **fl, "agree": agree})
                    mark = ("S" if pred else "U") if agree else ("s" if pred else "u")
                    cells.append(f"{mark}:{'ok' if fl['converged'] else 'no'}".rjust(9))
                print(f"  {lag_ms:6g}  " + "".join(cells))
            p = predict_model(model)
            print(f"  margins at the scenario's own {p.control_rate:g} Hz / {p.time_constant * 1e3:g} ms: largest stable "
                  f"lag {p.largest_stable_lag * 1e3:.4g} ms, lowest stable rate {p.lowest_stable_rate:.4g} Hz; "
                  f"warnings: {list(p.warnings) or 'none'}")
    n = len(rows)
    k = sum(r["agree"] for r in rows)
    print("\ndisagreements:" if k < n else "\ndisagreements: none")
    for r in rows:
        if not r["agree"]:
            print(f"  {r['airframe']}, {r['lag_ms']:g} ms, {r['rate_hz']:g} Hz: predicted "
                  f"{'stable' if r['predicted'] else 'unstable'} (rho = {r['rho']:.5f}), flight "
                  f"{'converged' if r['converged'] else 'did not converge'} ({r['why']})")
    conv = sum(r["converged"] for r in rows)
    print(f"\n{n} flights ({conv} converged, {n - conv} not), criterion: max |e_p| < {CONVERGED_M * 100:g} cm over the "
          f"last {WINDOW:g} s of {DURATION:g} s")
    print(f"agreement: {k}/{n} = {100 * k / n:.1f}%  (target >= {100 * TARGET:.0f}%: "
          f"{'met' if k / n >= TARGET else 'NOT met'})  [{time.perf_counter() - t_start:.0f} s]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
