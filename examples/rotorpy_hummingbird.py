#!/usr/bin/env python3
"""Fly RotorPy's Hummingbird with fxtsym's flight-ready controller, using the RotorPy controller class directly.

    python examples/rotorpy_hummingbird.py [--duration S] [--out DIR]

Needs the optional extra: pip install 'fxtsym[rotorpy]'.  The script

1. takes RotorPy's stock Hummingbird parameters (vehicle_from_quad_params, as a vehicle file would hold
   them) and designs the practical controller for it (fxtsym.gain_design.design: every gain and limit from a
   stated rule, written beside it in the scenario file; `fxtsym design --vehicle rotorpy:hummingbird` does
   the same from the command line);
2. generates the controller's C for it (fxtsym generate) and loads it through the Python binding;
3. flies RotorPy's own Multirotor (rotor lag, aerodynamic drag, RotorPy's integrator) on a circle of
   RotorPy's ThreeDCircularTraj in RotorPy's Environment, with FxtsymController as the controller:
   the generated C at 500 Hz, fxtsym's mixer giving the rotor speeds (cmd_motor_speeds);
4. prints the tracking error.  RotorPy's aerodynamics (drag, rotor drag, translational lift) are
   not in the controller's model: they act as disturbances, which the sliding-mode law rejects.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")        # RotorPy's Environment imports matplotlib.pyplot

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    ap.add_argument("--out", type=Path, default=None, help="folder for the scenario and the generated code "
                                                            "(default: a temporary folder)")
    args = ap.parse_args(argv)

    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    from fxtsym.codegen import generate
    from fxtsym.gain_design import Requirements, design
    from fxtsym.integrations import load
    from fxtsym.integrations.rotorpy import FxtsymController, vehicle_from_quad_params
    from fxtsym.scenarios.vehicles import vehicle_from_dict

    with tempfile.TemporaryDirectory(prefix="fxtsym-hummingbird-") as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        # 1. the scenario: the practical controller designed for RotorPy's Hummingbird
        hb = vehicle_from_quad_params(quad_params)
        print(f"Hummingbird as a fxtsym vehicle: {hb['vehicle']}")
        print(f"  rotor order (fxtsym rotor i = RotorPy rotor): {hb['rotor_order']}; RotorPy aerodynamics fxtsym's "
              f"plant lacks: {hb['not_represented']}")
        vehicle = vehicle_from_dict({"name": "hummingbird", "source": "RotorPy hummingbird_params",
                                     "vehicle": hb["vehicle"]}).vehicle
        d = design(vehicle, Requirements(control_rate=500.0), name="hummingbird_practical")
        print(f"  designed: {d.bandwidths.explain('attitude')}; gamma {d.scenario.attitude.gamma:.3g} rad/s, "
              f"thrust_headroom {d.scenario.practical.thrust_headroom:.3g}, tilt limit "
              f"{d.scenario.practical.max_tilt_deg:.3g} deg")
        scenario_file = work / "hummingbird_practical.toml"
        scenario_file.write_text(d.to_toml(header="designed for RotorPy's Hummingbird by examples/rotorpy_hummingbird.py"))
        # 2. the controller: generated C, compiled and loaded through the binding
        generate(work / "generated", scenario_file)
        ctl = load(work / "generated")
        # 3. RotorPy: its own vehicle model, trajectory and environment; fxtsym's controller
        center, radius = np.array([0.0, 0.0, 1.0]), 1.0
        traj = ThreeDCircularTraj(center=center, radius=np.array([radius, radius, 0.0]), freq=np.array([0.2, 0.2, 0.0]))
        flat0 = traj.update(0.0)
        hover = np.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
        x0 = {"x": flat0["x"].astype(float), "v": flat0["x_dot"].astype(float), "q": np.array([0.0, 0.0, 0.0, 1.0]),
              "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, hover)}
        vehicle = Multirotor(quad_params, initial_state=x0, control_abstraction="cmd_motor_speeds")
        controller = FxtsymController(ctl, quad_params=quad_params)        # control rate: the scenario's 500 Hz
        env = Environment(vehicle=vehicle, controller=controller, trajectory=traj, sim_rate=500)
        res = env.run(t_final=args.duration)
    # 4. the result
    err = np.linalg.norm(res["state"]["x"] - res["flat"]["x"], axis=1)
    t = res["time"]
    late = t >= min(3.0, t[-1] / 2)
    print(f"exit: {res['exit'].name}; {len(t)} RotorPy steps, {int(round(ctl.time / ctl.dt))} controller steps")
    print(f"|x - x_des|: max {1e3 * err.max():.1f} mm, RMS after {t[late][0]:.1f} s {1e3 * np.sqrt(np.mean(err[late] ** 2)):.1f} mm, "
          f"final {1e3 * err[-1]:.1f} mm")
    ok = res["exit"].name == "TIMEOUT" and np.all(np.isfinite(err))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
