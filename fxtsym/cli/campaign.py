"""``fxtsym campaign``: every flight of a campaign spec on Dask; one row per flight, a report.

Writes into OUT (the rule of :mod:`fxtsym.core.files`): campaign.json, spec.toml, scenarios/ and
generated/ (one per variant), parts/ (one file per finished flight), flights.parquet (flights.csv
with --csv), report.md and its figures; trajectories/ only with --keep-trajectories.  Rerunning
into the same OUT resumes: finished flights are skipped.  The work is
:func:`fxtsym.campaigns.run.run_campaign`.
"""
from __future__ import annotations

from pathlib import Path

HELP = "fly a campaign of many flights (initial conditions, disturbances, model errors) on Dask; report"


def _workers(text):
    import argparse
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} breaks the rule: at least 1 worker")
    return n


def configure(p):
    p.add_argument("--spec", required=True, help="campaign spec (TOML), e.g. campaigns/fixed_time.toml")
    p.add_argument("--out", required=True, help="output folder (rerun into it to resume)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://HOST:8786 (default: a LocalCluster on this machine's "
                        "cores, started and closed by the command)")
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="worker processes of the LocalCluster (default: the number of cores)")
    p.add_argument("--csv", action="store_true", help="also write flights.csv (the rows of flights.parquet)")
    p.add_argument("--keep-trajectories", action="store_true",
                   help="also write each flight's trajectory (100 Hz) to trajectories/<variant>-<index>.npz")
    p.add_argument("--quiet", action="store_true", help="no progress bar (it is off anyway when stderr is not a terminal)")
    p.add_argument("--force", action="store_true",
                   help="write into an output folder that holds files fxtsym campaign did not write")


def run(args) -> int:
    from ..campaigns.run import _require_extra, run_campaign
    _require_extra()
    s = run_campaign(args.spec, Path(args.out), scheduler=args.scheduler, workers=args.workers, csv=args.csv,
                     keep_trajectories=args.keep_trajectories, force=args.force,
                     progress=False if args.quiet else None)
    import sys
    if s.get("rejected_campaign_json"):
        print(f"fxtsym campaign: warning: {Path(args.out) / 'campaign.json'} {s['rejected_campaign_json']}; not "
              f"trusted (its run history is not carried on; every part was checked on its own)", file=sys.stderr)
    if s.get("rejected_parts_count"):
        first = s["rejected_parts"][0]
        print(f"fxtsym campaign: warning: {s['rejected_parts_count']} part files did not match the spec and were flown "
              f"again, never merged (first: {first['part']} {first['reason']}; all in campaign.json)", file=sys.stderr)
    print(f"fxtsym campaign: {s['flights_finished']} of {s['flights_total']} flights finished "
          f"({s['flown_this_run']} flown now, {s['skipped_this_run']} already done, {s['flights_failed']} failed) in "
          f"{s['wall_s']:.3g} s; report in {Path(args.out) / 'report.md'}")
    for section in ("settling", "limits", "tracking"):
        for line in s.get("report", {}).get("answers", {}).get(section, []):
            print(line)
    return 0
