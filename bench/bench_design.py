#!/usr/bin/env python3
"""Targets of `fxtsym design` for the designed scenarios, no hand edit.

    .venv/bin/python bench/bench_design.py [--presets crazyflie,hummingbird,...] [--duration 10] [--skip-rotorpy]
                                            [--campaign] [--workers N] [--out DIR]

For each preset: ``fxtsym.gain_design.design(load_vehicle(preset))`` -> the scenario (its rules beside its values),
its controller generated (fxtsym.codegen.generate), then

1. **RotorPy** (needs ``fxtsym[rotorpy]``): RotorPy's own Multirotor with the preset's stock ``quad_params``
   (its rotor model, its motor lag, its aerodynamics), RotorPy's ``ThreeDCircularTraj`` (a 1 m circle at
   0.2 Hz, centre (0, 0, 1)), starting at rest at the centre (1 m off p_d(0)), RotorPy's Environment at
   500 Hz, no wind (``--wind W``: designed for and flown in RotorPy's ConstantWind(W, 0, 0)).  The same run
   with RotorPy's SE3Control and its stock gains.  Printed: RMS |e_p| after
   3 s for both, their ratio, the exit of each; target: fxtsym <= SE3Control and no divergence.  Only for
   presets RotorPy ships (crazyflie, hummingbird).
2. **fxtsym's simulator** (``--campaign``; the c backend, rotors with their lag): the shipped spec
   ``campaigns/design_<preset>.toml`` through ``fxtsym.campaigns.run.run_campaign``: 20 seeded random draws of
   0-2 m, 0-2 m/s, 0-60 degrees of initial error, -30..+30% mass and inertia error of the controller, the
   designed disturbance; converged = |e_p| < 5 cm from t = 8 s to the end of a 10 s flight.  Target: at
   least 95% converged.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np

ROTORPY = {"crazyflie": "crazyflie_params", "hummingbird": "hummingbird_params"}


def designed(preset: str, work: Path, wind: float = 0.0):
    """(Design, scenario file, generated folder) of a preset (designed for a constant ``wind``, m/s)."""
    from fxtsym.codegen import generate
    from fxtsym.gain_design import Requirements, design
    from fxtsym.scenarios.vehicles import load_vehicle_file
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vf = load_vehicle_file(preset)
        d = design(vf.vehicle, Requirements(wind=wind), name=f"{preset}_designed")
    f = work / f"{preset}_designed.toml"
    f.write_text(d.to_toml(header=f"designed for {preset} by bench/bench_design.py"))
    gen = work / f"{preset}_generated"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        generate(gen, f)
    return d, f, gen


def rotorpy_circle(controller_factory, quad_params, duration: float, wind: float = 0.0):
    """RMS |e_p| after 3 s, max |e_p|, exit name: RotorPy's Environment on the 1 m, 0.2 Hz circle from its centre
    (in RotorPy's ConstantWind(wind, 0, 0) when ``wind`` > 0)."""
    from rotorpy.environments import Environment
    from rotorpy.wind.default_winds import ConstantWind
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.multirotor import Multirotor
    traj = ThreeDCircularTraj(center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.0]),
                              freq=np.array([0.2, 0.2, 0.0]))
    hover = math.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
    x0 = {"x": np.array([0.0, 0.0, 1.0]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3),
          "wind": np.zeros(3), "rotor_speeds": np.full(4, hover)}
    vehicle = Multirotor(quad_params, initial_state=x0, control_abstraction="cmd_motor_speeds")
    env = Environment(vehicle=vehicle, controller=controller_factory(), trajectory=traj, sim_rate=500,
                      wind_profile=ConstantWind(wind, 0.0, 0.0) if wind > 0 else None)
    res = env.run(t_final=duration, plot=False, animate_bool=False, verbose=False)
    err = np.linalg.norm(res["state"]["x"] - res["flat"]["x"], axis=1)
    t = res["time"]
    late = t >= 3.0
    rms = float(np.sqrt(np.mean(err[late] ** 2))) if late.any() and np.all(np.isfinite(err)) else math.inf
    return rms, float(np.nanmax(err)), res["exit"].name


def bench_rotorpy(preset, gen, duration, wind=0.0):
    import importlib
    from rotorpy.controllers.quadrotor_control import SE3Control
    from fxtsym.integrations import load
    from fxtsym.integrations.rotorpy import FxtsymController
    qp = importlib.import_module(f"rotorpy.vehicles.{ROTORPY[preset]}").quad_params
    ctl = load(gen)
    t0 = time.perf_counter()
    ours = rotorpy_circle(lambda: FxtsymController(ctl, quad_params=qp), qp, duration, wind)
    theirs = rotorpy_circle(lambda: SE3Control(qp), qp, duration, wind)
    ok = ours[2] == "TIMEOUT" and ours[0] <= theirs[0]
    print(f"  RotorPy circle 1 m 0.2 Hz from 1 m off, wind {wind:g} m/s, stock {preset} (motor lag {1e3 * qp['tau_m']:g} ms): "
          f"RMS |e_p| after 3 s fxtsym {1e3 * ours[0]:.2f} mm ({ours[2]}, max {1e3 * ours[1]:.0f} mm), SE3Control "
          f"{1e3 * theirs[0]:.2f} mm ({theirs[2]}); ratio {ours[0] / theirs[0]:.3g}; target <= 1 and no divergence: "
          f"{'MET' if ok else 'NOT MET'} ({time.perf_counter() - t0:.0f} s)")
    return ok


def bench_campaign(preset: str, out: Path, workers: int) -> bool:
    """The shipped spec campaigns/design_<preset>.toml through run_campaign: converged share, target >= 95%."""
    import pyarrow.parquet as pq

    from fxtsym.campaigns.run import run_campaign
    spec = Path(__file__).resolve().parents[1] / "campaigns" / f"design_{preset}.toml"
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_campaign(spec, out / f"campaign_{preset}", workers=workers, progress=False)
    rows = pq.read_table(out / f"campaign_{preset}" / "flights.parquet").to_pandas()
    n, ok = len(rows), int(rows["converged"].sum())
    met = ok >= 0.95 * n
    worst = rows["ep_rms_last2s"].max()
    print(f"  fxtsym simulator, {spec.name}: {ok}/{n} converged ({100 * ok / n:.0f}%; |e_p| < 5 cm from 8 s), "
          f"diverged {int(rows['diverged'].sum())}, RMS |e_p| over the last 2 s median "
          f"{1e3 * rows['ep_rms_last2s'].median():.1f} mm, worst {1e3 * worst:.1f} mm; target >= 95%: "
          f"{'MET' if met else 'NOT MET'} ({time.perf_counter() - t0:.0f} s)")
    return met


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--presets", default="crazyflie,hummingbird")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--skip-rotorpy", action="store_true")
    ap.add_argument("--campaign", action="store_true", help="also run the shipped campaigns/design_<preset>.toml")
    ap.add_argument("--wind", type=float, default=0.0, help="design for and fly in a constant wind (m/s, along x)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-design-") as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        for preset in args.presets.split(","):
            d, f, gen = designed(preset, work, args.wind)
            s = d.scenario
            print(f"{preset}: K0 {s.attitude.K0[0]:.4g}, k_eps {s.attitude.k_eps:.4g}, gamma {s.attitude.gamma:.4g}, "
                  f"beta_M {s.position.beta_M:.4g}, K_s {s.position.K_s[0]:.4g}, eps_s {s.practical.position_boundary:.4g}, "
                  f"tilt {s.practical.max_tilt_deg:.3g} deg, headroom {s.practical.thrust_headroom:.3g}; "
                  f"paper conditions not held: {len(d.unmet)}")
            if not args.skip_rotorpy and preset in ROTORPY:
                bench_rotorpy(preset, gen, args.duration, args.wind)
            if args.campaign:
                bench_campaign(preset, work, args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
