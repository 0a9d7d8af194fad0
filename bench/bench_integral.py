"""P10 (integral action, issue 18): the steady position error of the practical variant on the paper's vehicle
with rotors and motor lag, under a controller mass off by -30 .. +30% and a constant wind, with and without
the integral.  Prints one row per case and the largest steady error; the target is < 1 cm with the integral.

Each flight: fxtsym's simulator through the generated C (backend c), the shipped scenario
``paper_vehicle_practical`` with the paper's time-varying disturbances off (what is asked is the error
the *constant* ones leave), a hover setpoint 1 m above the start, 20 s; steady error = max |e_p| over the
last 5 s.  Mass error: the controller's mass parameter is (1 + e) times the plant's.  Wind: a constant
``[simulation.wind]`` velocity with quadratic drag sized so that it pushes DRAG_ACCEL m/s^2 at rest.

    .venv/bin/python bench/bench_integral.py [--gain K] [--limit L] [--quick]
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

from fxtsym import scenarios as S
from fxtsym.baselines import controller_for
from fxtsym.codegen import generate
from fxtsym.sim import engine as E
from fxtsym.sim.artifacts import load_artifacts

#: the wind: 4 m/s along x_w (RotorPy's Hummingbird case of the issue), drag sized to push 2 m/s^2
WIND = 4.0
DRAG_ACCEL = 2.0
MASS_ERRORS = (-0.30, -0.15, 0.0, 0.15, 0.30)


def scenario(gain: float, limit: float, wind: bool, path: Path):
    base = S.load(S.shipped("paper_vehicle_practical"))
    text = S.shipped("paper_vehicle_practical").read_text()
    text = text.replace('thrust = "projected"', f'thrust = "projected"\nintegral_gain = {gain}\nintegral_limit = {limit}')
    path.write_text(text)
    scn = S.load(path)
    zero = (sp.Integer(0),) * 3
    wind_v = (sp.Float(WIND), sp.Integer(0), sp.Integer(0)) if wind else zero
    drag = DRAG_ACCEL * base.vehicle.mass / WIND ** 2 if wind else 0.0
    return dataclasses.replace(
        scn, trajectory=S.model.Trajectory((sp.Integer(0), sp.Integer(0), sp.Integer(1)), sp.Integer(0)),
        disturbances=dataclasses.replace(scn.disturbances, d1=zero, d2=zero, d3=zero),
        initial=dataclasses.replace(scn.initial, p=(0.0, 0.0, 0.0)),
        simulation=dataclasses.replace(scn.simulation, duration=20.0, wind=S.model.Wind(wind_v, drag)))


def steady_error(scn, art, mass_error: float) -> tuple[float, bool]:
    mod = controller_for(scn)
    fields = mod.layout_for(scn)["params"]
    P = np.array(mod.params_vector(scn), dtype=float)
    off = 0
    for name, k in fields:
        if name == "mass":
            P[off] *= 1.0 + mass_error
        off += k
    r = E.simulate(scn, art, backend="c", params=P)
    ep = np.linalg.norm(r.cmd("e_p"), axis=1)
    ok = bool(np.all(r.status == 0)) and np.all(np.isfinite(ep))
    last = r.t >= r.t[-1] - 5.0
    return float(ep[last].max()), ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gain", type=float, default=1.0, help="integral_gain (1/s)")
    ap.add_argument("--limit", type=float, default=6.0, help="integral_limit (m/s^2)")
    ap.add_argument("--quick", action="store_true", help="only -30%%, 0, +30%% mass error")
    a = ap.parse_args(argv)
    errors = (-0.30, 0.0, 0.30) if a.quick else MASS_ERRORS
    t0 = time.perf_counter()
    worst = {}
    print(f"P10 steady error, paper vehicle with rotors and lag, hover 1 m, 20 s, max |e_p| over the last 5 s")
    print(f"{'integral':>16} {'wind':>10} " + " ".join(f"{f'm {100 * e:+.0f}%':>10}" for e in errors))
    with tempfile.TemporaryDirectory() as tmp:
        for gain, label in ((0.0, "off"), (a.gain, f"k_I={a.gain:g}, L={a.limit:g}")):
            for wind in (False, True):
                scn = scenario(gain, a.limit if gain > 0 else 0.0, wind, Path(tmp) / f"s{gain}.toml")
                out = Path(tmp) / f"gen_{gain}"
                if not out.exists():
                    generate(out, Path(tmp) / f"s{gain}.toml")
                art = load_artifacts(out)
                row = []
                for e in errors:
                    err, ok = steady_error(scn, art, e)
                    row.append(f"{1000 * err:8.2f}mm" if ok else "  failed  ")
                    worst[label] = max(worst.get(label, 0.0), err if ok else np.inf)
                wtxt = f"{WIND:g} m/s" if wind else "none"
                print(f"{label:>16} {wtxt:>10} " + " ".join(f"{x:>10}" for x in row), flush=True)
    for label, w in worst.items():
        print(f"largest steady error, integral {label}: {1000 * w:.2f} mm "
              f"({'meets' if w < 0.01 else 'misses'} the 10 mm target)")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
