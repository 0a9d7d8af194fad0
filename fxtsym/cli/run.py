"""``fxtsym run``: the whole pipeline on one scenario, into one report folder.

Stages, in order: ``generate`` (C and CasADi
artifacts into OUT/generated), ``verify`` (the paper audit and gains report into OUT/verify),
``simulate`` (the closed loop into OUT/simulate).  The scenario's gain conditions are always
evaluated and summarised in OUT/summary.md and OUT/summary.json.  OUT follows the rule of
:mod:`fxtsym.core.files` (its stage folders too); Ctrl-C stops the running stage, which keeps
what it finished, and the summary lists the stages done.
"""
from __future__ import annotations

import importlib
import json
import time

HELP = "run the whole pipeline (generate, verify, simulate) on a scenario and write a report folder"

#: the stages, each a module fxtsym.cli.<name> with
#: ``pipeline_stage(scn_path, out_dir, **context) -> dict`` (keys "status", "detail"); the context
#: carries what earlier stages produced (``generated``: the folder the generate stage wrote).
STAGES = ("generate", "verify", "simulate")


def configure(p):
    p.add_argument("--scenario", default=None, help="scenario TOML file (default: the paper's Section IV)")
    p.add_argument("--out", default="report", help="report folder (default: ./report)")
    p.add_argument("--no-figures", action="store_true", help="do not draw the simulation figures")
    p.add_argument("--force", action="store_true",
                   help="write into folders that hold files fxtsym did not write (generate replaces its folder)")


def _stage(name):
    return importlib.import_module(f"fxtsym.cli.{name}").pipeline_stage


def run(args) -> int:
    from .. import scenarios as scenario
    from ..core.files import OutputFolder
    from ..core.interrupt import Interrupted
    from ..verification import gains
    scn = scenario.load(args.scenario)
    folder = OutputFolder(args.out, "run", force=args.force)
    out = folder.path
    summary = {"scenario": scn.name, "scenario_file": scn.source, "stages": {}}
    t0 = time.perf_counter()
    rep = gains.scenario_conditions(scn)
    summary["gains"] = rep.to_dict()
    status = 0
    context = {}
    lines = [f"# fxtsym report: {scn.name}", "", f"Scenario file: `{scn.source}`", ""]
    interrupted = None
    for name in STAGES:
        fn = _stage(name)
        print(f"[fxtsym run] {name} ...", flush=True)
        folder.subfolder(name)
        try:
            res = fn(args.scenario, out / name, force=args.force, figures=not args.no_figures, **context)
        except KeyboardInterrupt as exc:
            msg = exc.message if isinstance(exc, Interrupted) else "interrupted"
            res = {"status": "interrupted", "detail": msg}
            interrupted = name
        summary["stages"][name] = res
        context.update(res.get("context", {}))
        if res.get("status") not in ("ok", None):
            status = 1
        if interrupted:
            break
    lines += ["## Stages", "", "| stage | status | detail |", "|---|---|---|"]
    for name, res in summary["stages"].items():
        lines.append(f"| {name} | {res.get('status')} | {res.get('detail', '')} |")
        for k, v in res.get("files", {}).items():
            lines.append(f"|  | {k} | `{v}` |")
    if interrupted:
        summary["partial"] = True
        lines += ["", f"**Interrupted during the {interrupted} stage; the stages after it did not run.**"]
    lines += ["", "## Gain conditions of the scenario (Theorem 2.1 per position axis, Lemma 2.2 per attitude axis)",
              "", f"Disturbance bounds ({rep.bounds['method']}, horizon {rep.bounds['horizon']} s): "
              f"sup|d1'| = {rep.bounds['d1_dot']}, sup|d2| = {rep.bounds['d2']} m/s^2, "
              f"sup|d3| = {rep.bounds['d3']} rad/s^2", "", rep.markdown(), ""]
    viol = rep.violated
    lines.append(f"**{len(viol)} condition(s) violated.**" if viol else "All gain conditions hold.")
    summary["wall_s"] = time.perf_counter() - t0
    folder.write_text("summary.json", json.dumps(summary, indent=2, sort_keys=True, default=str) + "\n")
    folder.write_text("summary.md", "\n".join(lines) + "\n")
    folder.finish()
    if interrupted:
        raise Interrupted(f"interrupted during the {interrupted} stage; finished stages and the summary are in "
                          f"{out} (summary.json marked partial)")
    print(f"[fxtsym run] scenario {scn.name}: {len(viol)} gain condition(s) violated; report in {out}/summary.md")
    for a, c in viol:
        print(f"  violated: {a}: {c.line()}")
    return status
