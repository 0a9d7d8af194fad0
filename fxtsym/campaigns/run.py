"""``fxtsym campaign``: every flight of a spec, for every variant, into one folder; resumable.

:func:`run_campaign` reads and checks the spec, the base scenario and each variant's scenario
(:mod:`.variants`) and expands the samples (:mod:`.samples`) before anything is written; then, in
the output folder (the rule of :mod:`fxtsym.core.files`):

* ``campaign.json``: what the campaign is (the spec's values, the sha256 of each variant's scenario
  and of the generated controller) -- a rerun into the same folder must be the same campaign, else
  it is refused before anything is written -- and, at the end, the counts and wall time.  It is
  written atomically with a ``checksum`` (the sha256 of the rest); read back, a damaged, truncated
  or edited campaign.json is not trusted: it is reported (``rejected_campaign_json``) and its run
  history is not carried on, and the parts are checked on their own (:mod:`.store`);
* ``spec.toml`` (a copy), ``scenarios/<variant>.toml`` and ``generated/<variant>/`` (generated once
  per run and variant; compiled once per worker process, from the native cache);
* ``parts/``: one file per finished flight (:mod:`.store`); a rerun flies only what is missing; a part
  that does not match the sample the spec gives for its index is flown again and reported
  (``rejected_parts``), never merged;
* ``flights.parquet`` (``flights.csv`` with ``csv``): one row per flight, written when the run
  ends (also after Ctrl-C, with what is finished);
* ``report.md`` and its figures (:mod:`.report`); ``trajectories/`` only with ``keep_trajectories``.

Ctrl-C keeps every finished flight (parts and ``flights.parquet``), says how to resume and raises
:class:`fxtsym.core.interrupt.Interrupted` (exit 130).

Before anything is written: ``workers`` is checked against the machine (:mod:`.resources`), a
``scheduler`` address is parsed, and the scheduler is connected to (within
:data:`~.resources.CONNECT_TIMEOUT_S` seconds), each failure an InputError of one line.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ..core.version import __version__
from ..core import interrupt
from ..core.errors import InputError, excerpt
from ..core.files import OutputFolder, atomic_write
from ..core.interrupt import Interrupted
from . import store
from .resources import check_scheduler_address, check_workers
from .samples import expand, flight_task, reference_at_zero
from .spec import Spec, load_spec
from .variants import bundle_files, bundle_key, variant_toml

__all__ = ["run_campaign", "prepare", "EXTRA_MODULES"]

CAMPAIGN_JSON = "campaign.json"
#: rejected parts listed in campaign.json (the count is always given)
MAX_LISTED = 20
#: what the ``campaign`` extra installs: (module, pip requirement)
EXTRA_MODULES = (("distributed", "dask[distributed]"), ("pyarrow", "pyarrow"), ("tqdm", "tqdm"))


def _require_extra():
    """An InputError naming the missing packages of the ``campaign`` extra, before anything runs."""
    import importlib.util
    missing = [req for mod, req in EXTRA_MODULES if importlib.util.find_spec(mod) is None]
    if missing:
        raise InputError(f"fxtsym campaign needs {', '.join(missing)}: install them with pip install "
                         f"'fxtsym[campaign]' (or: pip install -e '.[campaign]' in a checkout)")


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class Prepared:
    """A campaign checked and expanded, nothing written yet."""

    def __init__(self, spec: Spec):
        from .. import scenarios as S
        self.spec = spec
        self.base = S.load(spec.scenario)
        self.duration = spec.duration if spec.duration is not None else self.base.simulation.duration
        self.converged_within = spec.converged_within if spec.converged_within is not None else self.duration / 2
        self.converged_below = spec.converged_below
        self.texts = {v: variant_toml(spec, v) for v in spec.variants}
        self.samples = expand(spec, self.base)
        self.ref0 = reference_at_zero(self.base)

    def identity(self) -> dict:
        return {"spec": self.spec.as_dict(), "duration": self.duration, "converged_within": self.converged_within,
                "converged_below": self.converged_below,
                "base_scenario_sha256": _sha(self.spec.scenario.read_bytes()),
                "variant_scenarios_sha256": {v: _sha(t.encode()) for v, t in self.texts.items()},
                "samples": len(self.samples)}


def prepare(spec_path) -> Prepared:
    return Prepared(load_spec(spec_path))


#: the largest campaign.json read
MAX_CAMPAIGN_JSON_BYTES = 1 << 24


def _checksum(record: dict) -> str:
    body = {k: v for k, v in record.items() if k != "checksum"}
    return _sha(json.dumps(body, sort_keys=True, default=str, separators=(",", ":")).encode())


def _campaign_text(record: dict) -> str:
    """campaign.json's text: ``record`` with its ``checksum``."""
    rec = json.loads(json.dumps(record, default=str))
    rec["checksum"] = _checksum(rec)
    return json.dumps(rec, indent=1, sort_keys=True) + "\n"


def read_campaign_json(p: Path):
    """(the record of campaign.json, None) if it is a regular file of JSON whose checksum matches; (None, None) if
    there is none; (None, the reason) if it is damaged, truncated or edited."""
    import stat
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return None, None
    except OSError as exc:
        return None, f"cannot be read ({exc.strerror or exc})"
    if not stat.S_ISREG(st.st_mode):
        return None, "is not a regular file"
    if st.st_size > MAX_CAMPAIGN_JSON_BYTES:
        return None, f"is larger than {MAX_CAMPAIGN_JSON_BYTES} bytes"
    try:
        rec = json.loads(p.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return None, "is not complete JSON (damaged or truncated)"
    if not isinstance(rec, dict) or rec.get("checksum") != _checksum(rec):
        return None, "was edited or damaged (its checksum does not match)"
    return rec, None


def _generate(prep: Prepared, folder: OutputFolder, previous: dict | None) -> dict:
    """Each variant's scenario file and generated controller; {variant: {"dir", "manifest", "files"}}."""
    from ..codegen.output import write_tree
    from ..codegen.pipeline import MARKER, plan, render
    scen_dir = folder.subfolder("scenarios")
    gen_root = folder.subfolder("generated")
    scen_dir.mkdir(exist_ok=True)
    gen_root.mkdir(exist_ok=True)
    out = {}
    for v, text in prep.texts.items():
        with tempfile.TemporaryDirectory(prefix="fxtsym-campaign-") as td:
            p = Path(td) / f"{v}.toml"
            p.write_text(text, encoding="utf-8")
            files = render(plan(p))
        manifest = json.loads(files[MARKER])
        ident = {"source_sha256": manifest["source_sha256"],
                 "double": sorted((a["path"], a["sha256"]) for a in manifest["artifacts"]
                                  if a["path"].startswith("double/"))}
        had = (previous or {}).get("controllers", {}).get(v)
        if had is not None and json.loads(json.dumps(ident)) != had:
            raise InputError(f"--out {str(folder.path)!r}: the finished flights of variant {v!r} were flown with "
                             f"another generated controller (fxtsym sources {had['source_sha256'][:12]}, now "
                             f"{ident['source_sha256'][:12]}); rule: resume with the same fxtsym, or use a new folder")
        atomic_write(scen_dir / f"{v}.toml", text.encode("utf-8"))
        write_tree(gen_root / v, files)
        out[v] = {"dir": gen_root / v, "ident": ident}
    return out


def _check_same(folder: OutputFolder, ident: dict):
    """(the previous record or None, the reason campaign.json was not trusted or None)."""
    prev, why = read_campaign_json(folder.path / CAMPAIGN_JSON)
    if prev is None:
        return None, why
    if prev.get("identity") != json.loads(json.dumps(ident)):
        old = prev.get("identity", {}) or {}
        what = [k for k in ident if old.get(k) != json.loads(json.dumps(ident[k]))]
        raise InputError(f"--out {str(folder.path)!r} holds the flights of another campaign ({', '.join(what)} "
                         f"differ); rule: rerun the same spec to resume it, or use a new folder")
    if not isinstance(prev.get("runs", []), list) or not isinstance(prev.get("controllers", {}), dict):
        return None, "does not hold a list of runs and the controllers"
    return prev, None


def _converged(out: dict, within: float) -> bool:
    tc = out.get("t_track_converged")
    return bool(out.get("status") == "ok" and not out.get("diverged") and tc is not None and tc <= within)


def _save_trajectory(tdir: Path, name: str, traj, layout):
    from ..sim.trajectory import trajectory_columns
    buf = io.BytesIO()
    np.savez_compressed(buf, data=np.ascontiguousarray(traj.T), columns=np.array(trajectory_columns(layout)))
    atomic_write(tdir / f"{name}.npz", buf.getvalue())


def run_campaign(spec_path, out, *, scheduler=None, workers=None, csv=False, keep_trajectories=False, force=False,
                 progress=None, report=True, fly=None, on_progress=None) -> dict:
    """Run (or resume) a campaign into ``out``; see the module docstring.  Returns the summary
    (also in ``campaign.json``).  ``fly``/``on_progress``: see :func:`fxtsym.campaigns.runner.run_flights`."""
    t0 = time.perf_counter()
    _require_extra()
    if scheduler is not None and workers is not None:
        raise InputError("--workers applies to the LocalCluster this command starts; rule: with --scheduler the "
                         "existing cluster's workers run the flights (omit --workers)")
    workers = check_workers(workers)
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)
    prep = prepare(spec_path)                       # every check before anything is written or started
    work = None
    try:
        parts = Path(os.path.abspath(os.fspath(out))) / "parts"
        if store.count_parts(parts) < prep.spec.n_flights:
            from .runner import cluster
            work = cluster(scheduler, workers)     # a LocalCluster starts now, in the background
            if scheduler is not None:
                work.client()                      # connect (a few seconds at most) before anything is written
        folder = OutputFolder(out, "campaign", force=force)
        return _run(prep, spec_path, folder, work, scheduler=scheduler, workers=workers, csv=csv,
                    keep_trajectories=keep_trajectories, progress=progress, report=report, fly=fly,
                    on_progress=on_progress, t0=t0)
    finally:
        if work is not None:
            work.close()


def _run(prep, spec_path, folder, work, *, scheduler, workers, csv, keep_trajectories, progress, report, fly,
         on_progress, t0):
    out = folder.path
    spec = prep.spec
    ident = prep.identity()
    previous, untrusted = _check_same(folder, ident)
    folder.write_bytes("spec.toml", Path(spec_path).read_bytes())
    gens = _generate(prep, folder, previous)
    record = {"identity": ident, "controllers": {v: g["ident"] for v, g in gens.items()},
              "fxtsym_version": __version__, "spec_file": str(spec_path)}
    key = store.campaign_key({"identity": ident, "controllers": record["controllers"]})
    by_index = {s["index"]: s for s in prep.samples}
    expected = store.Expected(key, by_index, tuple(spec.variants), prep.duration)
    folder.write_text(CAMPAIGN_JSON, _campaign_text({**record, "state": "running",
                                                     "runs": (previous or {}).get("runs", [])}))
    parts = folder.subfolder("parts")
    parts.mkdir(exist_ok=True)
    tdir = None
    if keep_trajectories:
        tdir = folder.subfolder("trajectories")
        tdir.mkdir(exist_ok=True)
    bundles, keys = {}, {}
    for v, g in gens.items():
        files = bundle_files(g["dir"], prep.texts[v])
        keys[v] = bundle_key(files)
        bundles[keys[v]] = files
    usable, rejected_before = store.scan_parts(parts, expected)
    done = {k for k, r in usable.items() if r.get("status") == "ok"}
    tasks = []
    for s in prep.samples:
        task = None
        for v in spec.variants:
            if (v, s["index"]) in done:
                continue
            task = task or flight_task(s, prep.ref0, prep.duration, prep.converged_below, keep_trajectories)
            tasks.append((f"{v}-{s['index']:07d}", keys[v], {**task, "variant": v}))
    total = len(prep.samples) * len(spec.variants)

    def on_row(name, outcome):
        v, _, idx = name.rpartition("-")
        s = by_index[int(idx)]
        row = {"variant": v, **s, "duration": prep.duration, **{k: x for k, x in outcome.items()
                                                                if k not in ("trajectory", "trajectory_layout")}}
        row["converged"] = _converged(outcome, prep.converged_within)
        if tdir is not None and "trajectory" in outcome:
            _save_trajectory(tdir, name, outcome["trajectory"], outcome["trajectory_layout"])
        store.write_part(parts, row, key)
        stats["flown"] += 1                         # counted as written: also what an interrupted run flew
        stats["failed"] += row.get("status") != "ok"

    stats = {"flown": 0, "failed": 0}
    interrupted = False
    t_fly = time.perf_counter()
    if tasks:
        from .runner import cluster, run_flights
        if work is None:
            work = cluster(scheduler, workers)
        try:
            run_flights(work.client(), bundles, tasks, on_row, progress=progress, total=total,
                        initial=total - len(tasks), fly=fly, on_progress=on_progress)
        except KeyboardInterrupt:
            interrupted = True
        except BaseException as exc:
            with interrupt.deferred():
                folder.write_text(CAMPAIGN_JSON, _campaign_text({
                    **record, "state": "failed", "error": excerpt(f"{type(exc).__name__}: {exc}", 300),
                    "runs": list((previous or {}).get("runs", [])) + [{**stats, "interrupted": False,
                                                                        "failed_run": True}]}))
            raise
        finally:
            work.close()
    fly_s = time.perf_counter() - t_fly
    with interrupt.deferred():
        rows, rejected = store.read_parts(parts, expected)
        tbl = store.table(rows)
        written = store.write_table(folder, tbl, csv)
    n_ok = sum(1 for r in rows if r.get("status") == "ok")
    this_run = {"flown": stats["flown"], "failed": stats["failed"], "skipped": total - len(tasks),
                "flights_wall_s": round(fly_s, 3), "interrupted": interrupted,
                "scheduler": scheduler or f"LocalCluster({workers or 'all cores'})"}
    summary = {**record, "state": "interrupted" if interrupted else "finished", "flights_total": total,
               "flights_finished": n_ok, "flights_failed": len(rows) - n_ok, "flown_this_run": stats["flown"],
               "skipped_this_run": total - len(tasks), "flights_wall_s": fly_s, "files": written,
               "scheduler": this_run["scheduler"], "runs": list((previous or {}).get("runs", [])) + [this_run]}
    this_run["rejected_parts"] = len(rejected_before)
    if rejected_before:
        summary["rejected_parts"] = [{"part": n, "reason": r} for n, r in rejected_before[:MAX_LISTED]]
        summary["rejected_parts_count"] = len(rejected_before)
    if rejected:
        summary["rejected_parts_left"] = [{"part": n, "reason": r} for n, r in rejected[:MAX_LISTED]]
    if untrusted is not None:
        summary["rejected_campaign_json"] = untrusted
    if interrupted:
        summary["partial"] = True
        folder.write_text(CAMPAIGN_JSON, _campaign_text(summary))
        how = f"fxtsym campaign --spec {spec_path} --out {out}" + (f" --scheduler {scheduler}" if scheduler else "")
        raise Interrupted(f"interrupted: {n_ok} of {total} flights are finished and kept in {folder.path} (parts/ "
                          f"and flights.parquet); resume with: {how}", summary)
    if report:
        from .report import write_report
        try:
            summary["report"] = write_report(folder, prep, rows)
        except KeyboardInterrupt:
            summary["partial"] = True
            summary["missing"] = ["report"]
            folder.write_text(CAMPAIGN_JSON, _campaign_text(summary))
            raise Interrupted(f"interrupted while writing the report: the {n_ok} finished flights are in "
                              f"{folder.path / 'flights.parquet'}; rerun the same command to write the report "
                              f"(nothing is flown again)", summary) from None
    summary["wall_s"] = time.perf_counter() - t0
    summary["runs"][-1]["wall_s"] = round(summary["wall_s"], 3)
    folder.write_text(CAMPAIGN_JSON, _campaign_text(summary))
    folder.finish()
    return summary
