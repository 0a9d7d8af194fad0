"""``fxtsym simulate``: the closed loop of Section IV through the generated controller.

Writes into OUT: metrics.json, claims.md (the paper's claims, each measured), trajectory.npz
and trajectory.csv, the figures (fig2-4 as in the paper, plus commands), and with --sweeps the
designer's sweeps (sweeps.md, sweeps.json, sweep_*.png).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import scenario
from .codegen.pipeline import default_out_dir
from .quadrotor.controller import LAYOUT
from .sim import experiments, figures, metrics
from .sim.artifacts import load_artifacts
from .sim.engine import check_positive, simulate

HELP = "simulate the closed loop through the generated controller; measure the paper's claims"


def configure(p):
    p.add_argument("--scenario", default=None, help="scenario TOML file (default: the paper's Section IV)")
    p.add_argument("--backend", choices=("casadi", "c"), default="c",
                   help="casadi: the saved .casadi Functions; c: the generated C compiled for the host (default)")
    p.add_argument("--duration", type=float, default=None, help="simulated time in s (default: the scenario's)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--generated", default=None,
                   help="folder written by `fxtsym generate` (default: the repository's generated/)")
    p.add_argument("--sweeps", action="store_true", help="also run the designer's sweeps (rate, gains, law)")
    p.add_argument("--no-step-check", action="store_true", help="skip the RK4 step-halving error estimate")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _columns():
    cols = ["t"] + [f"x_{n}" for n in ("px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz")]
    for name, n in LAYOUT["command"]:
        cols += [name] if n == 1 else [f"{name}_{i}" for i in range(n)]
    for name, n in LAYOUT["setpoint"]:
        cols += [name] if n == 1 else [f"{name}_{i}" for i in range(n)]
    return cols + ["d1_0", "d1_1", "d1_2"]


def write_trajectory(r, out: Path):
    data = np.column_stack([r.t, r.x, r.command, r.setpoint, r.d1])
    cols = _columns()
    np.savez_compressed(out / "trajectory.npz", data=data, columns=np.array(cols), x_final=r.x_final)
    np.savetxt(out / "trajectory.csv", data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")


def run_simulation(scn_path, out: Path, backend="c", duration=None, generated=None, sweeps=False,
                   step_check=True, progress=True) -> dict:
    scn = scenario.load(scn_path)
    if duration is not None:
        check_positive("duration", duration)
    art = load_artifacts(generated if generated is not None else default_out_dir())
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = simulate(scn, art, backend=backend, duration=duration, progress=progress)
    m = metrics.metrics(r)
    write_trajectory(r, out)
    if r.t.size > 1:
        m["figures"] = figures.write_figures(r, out)
    if r.diverged:
        m["claims"] = metrics.claims_table(m)
        (out / "metrics.json").write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
        (out / "claims.md").write_text(m["claims"] + "\n")
        return m
    if step_check:
        m["rk4_step_halving"] = experiments.step_halving(scn, art, backend, r)
    m.update(experiments.response_times(scn, art, backend))
    m["claims"] = metrics.claims_table(m)
    if sweeps:
        m["sweeps"] = experiments.run_sweeps(scn, art, backend, out)
    (out / "metrics.json").write_text(json.dumps(m, indent=2, sort_keys=True, default=float) + "\n")
    (out / "claims.md").write_text("# The paper's claims, measured\n\n" + m["claims"] + "\n")
    return m


def run(args) -> int:
    if args.duration is not None:
        check_positive("duration", args.duration)
    m = run_simulation(args.scenario, Path(args.out), args.backend, args.duration, args.generated, args.sweeps,
                       not args.no_step_check, not args.quiet)
    print(m["claims"])
    if m["diverged"]:
        print(f"fxtsym simulate: {m['message']}; results up to then are in {args.out}")
        return 1
    print(f"fxtsym simulate: {m['simulated_s']:g} s simulated in {m['wall_s']:.3g} s wall ({args.backend}); "
          f"results in {args.out}")
    return 0


def pipeline_stage(scn_path, out_dir: Path, generated=None, **_) -> dict:
    m = run_simulation(scn_path, out_dir, backend="c", generated=generated, sweeps=True, progress=False)
    if m["diverged"]:
        return {"status": "diverged", "detail": m["message"]}
    return {"status": "ok",
            "detail": f"t_track_1cm = {m['t_track_1cm']} s, ev_plus_d1_rms = {m['ev_plus_d1_rms']:.3g} m/s, "
                      f"peak_torque = {m['peak_torque']:.3g} N m, lowest tracking rate = "
                      f"{m['sweeps']['lowest_tracking_rate_hz']} Hz",
            "files": {"claims": str(Path(out_dir) / "claims.md"), "sweeps": str(Path(out_dir) / "sweeps.md")}}

