"""``fxtsym generate``: C99 code (double and float), .casadi files and a manifest.

Everything comes from the symbolic core (:mod:`fxtsym.core.scalar`, :mod:`fxtsym.quadrotor.controller`);
see :mod:`fxtsym.codegen` for what is written and the rules it enforces.
"""
from __future__ import annotations

HELP = "emit C99 kernels + C API (double and float), .casadi files and manifest.json"


def configure(parser):
    parser.add_argument("--scenario", metavar="FILE", default=None,
                        help="scenario TOML file (default: the shipped paper scenario; with --target crazyflie the shipped "
                             "Crazyflie 2.1 scenario, fxtsym/scenarios/crazyflie21_practical.toml)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder, replaced as a whole (default: the repository's generated/)")
    parser.add_argument("--target", choices=("library", "crazyflie"), default="library",
                        help="library: the C library, .casadi files and manifest (default); crazyflie: a Crazyflie "
                             "out-of-tree controller app (the float library, the firmware glue, Makefile, Kbuild, "
                             "app-config)")
    parser.add_argument("--hold-ticks", metavar="N", type=int, default=None,
                        help="crazyflie: on a non-OK status hold the last good command for up to N control ticks, "
                             "then fall back to the firmware's PID controller (default 0: at once)")
    parser.add_argument("--force", action="store_true",
                        help="replace the output folder even if it holds files fxtsym generate did not write "
                             "(they are deleted)")


def run(args) -> int:
    from ..codegen import default_out_dir, generate
    from ..core.errors import InputError

    if args.target == "crazyflie":
        from ..codegen.crazyflie import DEFAULT_HOLD_TICKS, generate_app
        if args.out is None:
            raise InputError("--target crazyflie needs --out DIR; rule: the repository's generated/ holds the library")
        hold = DEFAULT_HOLD_TICKS if args.hold_ticks is None else args.hold_ticks
        manifest = generate_app(args.out, args.scenario, hold_ticks=hold, force=args.force)
        t = manifest["target"]
        print(f"fxtsym generate: wrote {len(manifest['artifacts']) + 1} files to {args.out} (Crazyflie out-of-tree "
              f"controller app, scenario {manifest['scenario']['name']}, step at {t['rate_macro']}, "
              f"{len(t['param'])} PARAM and {len(t['log'])} LOG entries, hold {t['hold_ticks']} ticks)")
        return 0
    if args.hold_ticks is not None:
        raise InputError(f"--hold-ticks {args.hold_ticks}; rule: only with --target crazyflie")
    out = args.out if args.out is not None else default_out_dir()
    manifest = generate(out, args.scenario, force=args.force)
    n = len(manifest["artifacts"]) + 1
    print(f"fxtsym generate: wrote {n} files to {out} (scenario {manifest['scenario']['name']}, "
          f"sources sha256 {manifest['source_sha256'][:12]})")
    return 0


def pipeline_stage(scn_path, out_dir, force=False, **context) -> dict:
    """Stage of ``fxtsym run``: generate into ``out_dir``; report status, detail, files, context."""
    from pathlib import Path

    from ..codegen import generate
    from ..core.errors import FxtError

    out = Path(out_dir)
    try:
        manifest = generate(out, scn_path, force=force)
    except FxtError as exc:
        return {"status": "error", "detail": str(exc)}
    n = len(manifest["artifacts"]) + 1
    return {
        "status": "ok",
        "detail": f"{n} files (C99 double + float, .casadi, manifest), sources sha256 {manifest['source_sha256'][:12]}",
        "files": {"manifest": str(out / "manifest.json"), "README": str(out / "README.md"),
                  "C (double)": str(out / "double"), "C (float)": str(out / "float")},
        "context": {"generated": str(out)},
    }
