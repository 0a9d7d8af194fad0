"""Wall times of `fxtsym verify`: the phi certificate for one lambda (target <= 10 s) and the whole
command (target <= 60 s), on this machine.

Run:  .venv/bin/python verify/bench_verify.py [--lambda L] [--runs N]

The whole command is timed as a fresh process (``python -m fxtsym verify --out <tmp>``), so
interpreter start-up and imports are included; nothing is cached between runs (no disk cache).
Exit status 0 iff both targets are met.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from fxtsym.verification import certificate as C  # noqa: E402
from fxtsym.verification import positivity_brackets as PB  # noqa: E402

CERT_TARGET = 10.0
VERIFY_TARGET = 60.0


def timed(fn, n):
    ts, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts), max(ts), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lambda", dest="lam", type=float, default=3.0)
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args(argv)
    print(f"machine: {os.cpu_count()} logical cores; python {sys.version.split()[0]}")

    best, med, worst, cert = timed(lambda: C.certify_phi(a.lam), a.runs)
    print(f"phi certificate, lambda = {a.lam:g} (certify_phi incl. mpmath min): best {best:.3f} s  median {med:.3f} s  "
          f"max {worst:.3f} s  -> {cert.status}, {cert.regions['middle']['boxes']} boxes")
    bc, mc, _, ok = timed(lambda: C.check_certificate(cert.to_dict()), a.runs)
    print(f"independent re-check (check_certificate):              best {bc:.3f} s  median {mc:.3f} s  -> {ok}")
    bp, mpr, _, _ = timed(lambda: PB.admissible_design_range(6), 1)
    print(f"positivity window + design range (6 digits):           {bp:.3f} s")

    times = []
    rc = None
    for _ in range(max(1, min(a.runs, 3))):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "fxtsym", "verify", "--lambda", repr(a.lam), "--out", tmp],
                               cwd=ROOT, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT})
            times.append(time.perf_counter() - t0)
            rc = p.returncode
    print(f"whole `fxtsym verify --lambda {a.lam:g}` (fresh process): best {min(times):.2f} s  median "
          f"{statistics.median(times):.2f} s  max {max(times):.2f} s  (exit status {rc})")
    ok_cert = worst <= CERT_TARGET
    ok_all = max(times) <= VERIFY_TARGET
    print(f"target phi certificate <= {CERT_TARGET:g} s: {'met' if ok_cert else 'MISSED'}; "
          f"target whole verify <= {VERIFY_TARGET:g} s: {'met' if ok_all else 'MISSED'}")
    return 0 if ok_cert and ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
