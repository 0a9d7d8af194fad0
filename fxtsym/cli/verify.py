"""``fxtsym verify``: the paper audit, the phi certificate and a scenario's gains report -> report.md/json.

The work is :func:`fxtsym.verification.report.verify`; see :mod:`fxtsym.verification.report` for the three parts,
the files written and the exit status.
"""
from __future__ import annotations

import sys
from pathlib import Path

HELP = "audit the paper's equations, certify phi_lambda > 0, and check a scenario's gains -> report.md/json"

__all__ = ["HELP", "configure", "run", "pipeline_stage"]


def configure(p):
    p.add_argument("--scenario", metavar="FILE", default=None,
                   help="scenario TOML file (default: the shipped paper scenario, Section IV)")
    p.add_argument("--lambda", dest="lam", metavar="L", default="3",
                   help="lambda of the phi certificate (default 3); a positive finite number")
    p.add_argument("--out", metavar="DIR", required=True, help="report folder (created if missing)")
    p.add_argument("--force", action="store_true",
                   help="write into an output folder that holds files fxtsym verify did not write")


def run(args) -> int:
    from ..verification.report import summary_line, verify
    res = verify(args.scenario, args.lam, args.out, force=args.force)
    print(f"fxtsym verify: {summary_line(res)}; report in {Path(args.out) / 'report.md'} ({res.seconds:.1f} s)")
    if not res.ok:
        print(f"fxtsym verify: check failed: {res.reason()}", file=sys.stderr)
        return 1
    return 0


def pipeline_stage(scenario_path, out_dir: Path, **context) -> dict:
    """The ``verify`` stage of ``fxtsym run``: the report into ``out_dir``, status "ok" or "failed" (or "error").

    ``context`` (what earlier stages produced) is accepted and not needed (but ``force``): verify
    works from the symbolic definitions and the scenario only.
    """
    from ..core.errors import FxtError
    from ..verification.report import summary_line, verify
    force = bool(context.pop("force", False))
    try:
        res = verify(scenario_path, 3.0, out_dir, force=force)
    except FxtError as exc:
        return {"status": "error", "detail": str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__}
    out = Path(out_dir)
    detail = summary_line(res) if res.ok else "check failed: " + res.reason()
    return {"status": "ok" if res.ok else "failed", "detail": detail,
            "files": {name: str(out / name) for name in ("report.md", "report.json", "phi_certificate.json")},
            "exit_status": 0 if res.ok else 1, "seconds": round(res.seconds, 2)}
