"""``fxtsym simulate``: the closed loop of Section IV through the generated controller.

``--engine rotorpy`` flies the scenario in RotorPy instead of fxtsym's simulator
(:mod:`fxtsym.integrations.rotorpy_flight`; the optional extra ``fxtsym[rotorpy]``): the same
metrics.json, claims.md, trajectory and figures, without the step-halving check, the response-time
experiments and the sweeps (experiments with fxtsym's own plant).

Writes into OUT: metrics.json, claims.md (the paper's claims, each measured), trajectory.npz
(at --log-rate, 100 Hz by default; --csv adds trajectory.csv with the same rows), the figures
(fig2-4 as in the paper, plus commands; --no-figures skips them), and with --sweeps the
designer's sweeps (sweeps.md, sweeps.json, sweep_*.png).  The work is
:func:`fxtsym.sim.run.run_simulation`; OUT follows the rule of :mod:`fxtsym.core.files`.
"""
from __future__ import annotations

from pathlib import Path

HELP = "simulate the closed loop through the generated controller; measure the paper's claims"


def configure(p):
    p.add_argument("--scenario", default=None, help="scenario TOML file (default: the paper's Section IV)")
    p.add_argument("--engine", choices=("fxtsym", "rotorpy"), default="fxtsym",
                   help="fxtsym: the built-in simulator (default); rotorpy: RotorPy's multirotor model (needs "
                        "pip install 'fxtsym[rotorpy]'), the same metrics and figures")
    p.add_argument("--backend", choices=("casadi", "c"), default="c",
                   help="casadi: the saved .casadi Functions; c: the generated C compiled for the host (default)")
    p.add_argument("--duration", type=float, default=None, help="simulated time in s (default: the scenario's)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--generated", default=None,
                   help="folder written by `fxtsym generate` (default: the repository's generated/)")
    p.add_argument("--sweeps", action="store_true", help="also run the designer's sweeps (rate, gains, law)")
    p.add_argument("--no-step-check", action="store_true", help="skip the RK4 step-halving error estimate")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--log-rate", default="100", metavar="HZ",
                   help="rows per second of the trajectory file (default 100; 'full' = every control period); "
                        "the metrics always use every period")
    p.add_argument("--csv", action="store_true", help="also write trajectory.csv (the same rows as trajectory.npz)")
    p.add_argument("--no-figures", action="store_true", help="do not draw the figures (batch use)")
    p.add_argument("--max-output-mb", type=float, default=1000.0, metavar="MB",
                   help="refuse, before running, a trajectory estimated larger than this (default 1000)")
    p.add_argument("--force", action="store_true",
                   help="write into an output folder that holds files fxtsym simulate did not write")


def run(args) -> int:
    if args.engine == "rotorpy":
        return _run_rotorpy(args)
    from ..sim.run import run_simulation
    m = run_simulation(args.scenario, Path(args.out), args.backend, args.duration, args.generated, args.sweeps,
                       not args.no_step_check, not args.quiet, figures_on=not args.no_figures, csv=args.csv,
                       log_rate=args.log_rate, max_output_mb=args.max_output_mb, force=args.force)
    print(m["claims"])
    if m["diverged"]:
        print(f"fxtsym simulate: {m['message']}; results up to then are in {args.out}")
        return 1
    print(f"fxtsym simulate: {m['simulated_s']:g} s simulated in {m['wall_s']:.3g} s wall ({args.backend}); "
          f"results in {args.out}")
    return 0


def _run_rotorpy(args) -> int:
    from ..core.errors import InputError
    if args.sweeps:
        raise InputError("--sweeps with --engine rotorpy: the sweeps are experiments with fxtsym's own simulator; "
                         "rule: use --engine fxtsym for them")
    try:
        from ..integrations.rotorpy_flight import run_rotorpy_simulation
        import rotorpy  # noqa: F401
    except ImportError:
        raise InputError("--engine rotorpy needs RotorPy: pip install 'fxtsym[rotorpy]' (rotorpy==3.0.0)") from None
    m = run_rotorpy_simulation(args.scenario, Path(args.out), args.duration, args.generated, progress=not args.quiet,
                               figures_on=not args.no_figures, csv=args.csv, log_rate=args.log_rate, force=args.force)
    print(m["claims"])
    if m["diverged"]:
        print(f"fxtsym simulate: {m['message']}; results up to then are in {args.out}")
        return 1
    print(f"fxtsym simulate: {m['simulated_s']:g} s simulated in {m['wall_s']:.3g} s wall (RotorPy "
          f"{m['rotorpy']['rotorpy_version']}, {m['rotorpy']['sim_rate_hz']:g} Hz); results in {args.out}")
    return 0


def pipeline_stage(scn_path, out_dir: Path, generated=None, figures=True, force=False, **_) -> dict:
    from ..sim.run import run_simulation
    m = run_simulation(scn_path, out_dir, backend="c", generated=generated, sweeps=True, progress=False,
                       figures_on=figures, force=force)
    if m["diverged"]:
        return {"status": "diverged", "detail": m["message"]}
    return {"status": "ok",
            "detail": f"t_track_1cm = {m['t_track_1cm']} s, ev_plus_d1_rms = {m['ev_plus_d1_rms']:.3g} m/s, "
                      f"peak_torque = {m['peak_torque']:.3g} N m, lowest tracking rate = "
                      f"{m['sweeps']['lowest_tracking_rate_hz']} Hz",
            "files": {"claims": str(Path(out_dir) / "claims.md"), "sweeps": str(Path(out_dir) / "sweeps.md")}}

