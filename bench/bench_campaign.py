"""Campaign throughput: 200 ten-second flights of the paper scenario, 1 kHz control, 10 kHz RK4.

    .venv/bin/python bench/bench_campaign.py [--flights N] [--workers N]

Measured in one run, on the same 200 samples (the paper scenario from the reference moved by a
position error drawn log-uniformly in [1 mm, 10 cm], random directions; every flight runs its
10 s):

1. ``fxtsym campaign`` (:func:`fxtsym.campaigns.run.run_campaign`) on a LocalCluster of ``--workers``
   processes (default 2): the whole command without the report (spec, code generation, cluster
   start, 200 flights, part files, flights.parquet, cluster close), and the flying part alone.
   Target: <= 10 s wall on this 2-core machine.
2. The per-flight public API, one flight after another in this process: ``scenarios.replace`` ->
   ``sim.engine.simulate(backend="c")`` -> ``sim.metrics.metrics``, as of now (the C loop's library
   reused within the process), and as before the library was reused (its sources generated again at each
   call: :func:`fxtsym.sim.cbackend.clear_library_cache` before each, measured on a tenth of the
   flights and scaled).
3. The report of the campaign (a rerun into the same folder: nothing left to fly).

Prints each figure and the ratios.
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from fxtsym import scenarios as S
from fxtsym.campaigns.run import prepare, run_campaign
from fxtsym.campaigns.samples import initial_state
from fxtsym.sim import cbackend
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate
from fxtsym.sim.metrics import metrics

REPO = Path(__file__).resolve().parents[1]

SPEC = """name = "bench_campaign"
scenario = "paper_section4"            # the paper's scenario: ideal actuation, 1 kHz control, RK4 at 0.1 ms
variants = ["paper"]
seed = 2026
duration = 10.0

[[group]]
name = "near_reference"
samples = {n}
position_error = {{ from = 0.001, to = 0.1, distribution = "log_uniform" }}   # m
position_direction = "random"
"""


def public_api(prep, art, samples, clear):
    base = prep.base
    out = []
    t0 = time.perf_counter()
    for s in samples:
        if clear:
            cbackend.clear_library_cache()
        scn = S.replace(base, initial=initial_state(prep.ref0, s))
        out.append(metrics(simulate(scn, art, backend="c")))
    return time.perf_counter() - t0, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    n = a.flights
    print(f"campaign benchmark: {n} flights of 10 s, paper scenario (1 kHz control, 10 kHz RK4), "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start")
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-campaign-") as td:
        td = Path(td)
        spec = td / "bench.toml"
        spec.write_text(SPEC.format(n=n))
        out = td / "out"
        c0 = os.times()
        t0 = time.perf_counter()
        s = run_campaign(spec, out, workers=a.workers, report=False, progress=False)
        wall = time.perf_counter() - t0
        c1 = os.times()
        load_after = os.getloadavg()[0]
        cpu_workers = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
        cpu_client = (c1.user - c0.user) + (c1.system - c0.system)
        assert s["flights_finished"] == n, s
        t0 = time.perf_counter()
        r = run_campaign(spec, out, workers=a.workers, report=True, progress=False)
        report_s = time.perf_counter() - t0
        assert r["flown_this_run"] == 0
        import pyarrow.parquet as pq
        rows = pq.read_table(out / "flights.parquet").to_pylist()

        prep = prepare(spec)
        art = load_artifacts(out / "generated" / "paper")
        samples = prep.samples
        pub_s, pub = public_api(prep, art, samples, clear=False)
        k = max(1, n // 10)
        old_s, old = public_api(prep, art, samples[:k], clear=True)
        old_scaled = old_s * n / k

    # the same flights give the same numbers both ways
    same = all((x["t_track_1cm"] == m["t_track_1cm"]) and math.isclose(x["ep_rms_after_3s"], m["ep_rms_after_3s"],
                                                                       rel_tol=1e-12)
               for x, m in zip(rows, pub))
    print(f"  fxtsym campaign, {a.workers} workers, without the report : {wall:6.2f} s wall "
          f"(flying: {s['flights_wall_s']:.2f} s, incl. cluster start/close)  target <= 10 s: "
          f"{'MET' if wall <= 10.0 else 'MISSED'}")
    print(f"  CPU of that run: {cpu_workers:.2f} s in the workers ({cpu_workers / n * 1e3:.0f} ms per flight, incl. "
          f"their start), {cpu_client:.2f} s in the client; load average {load_after:.2f} after it (the target "
          f"assumes the cores are ours: {a.workers} workers get {a.workers} cores only on an idle machine)")
    print(f"  its report (rerun, nothing to fly)             : {report_s:6.2f} s")
    print(f"  public API per flight, library reused (now)    : {pub_s:6.2f} s ({pub_s / n * 1e3:.0f} ms per flight)")
    print(f"  public API per flight, code generation per call: {old_scaled:6.2f} s (measured on {k} flights, scaled; "
          f"{old_s / k * 1e3:.0f} ms per flight)")
    print(f"  ratio public API (now) / campaign              : {pub_s / wall:5.2f}x")
    print(f"  ratio public API (library not reused) / campaign  : {old_scaled / wall:5.2f}x")
    print(f"  campaign rows equal the public API's metrics   : {same}")
    t1 = np.array([m["t_track_1cm"] if m["t_track_1cm"] is not None else np.nan for m in pub])
    print(f"  (flights: {sum(not m['diverged'] for m in pub)}/{n} without divergence, t_track_1cm median "
          f"{np.nanmedian(t1):.3g} s)")
    return 0 if wall <= 10.0 and same else 1


if __name__ == "__main__":
    raise SystemExit(main())
