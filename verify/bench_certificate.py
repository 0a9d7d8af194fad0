"""Wall time of the arb positivity certificate of phi_lambda (Lemma 2.3 b)); target <= 10 s per lambda.

Run:  .venv/bin/python verify/bench_certificate.py
"""
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from fxtsym.verification import certificate as C  # noqa: E402
from fxtsym.verification import positivity_brackets as PB  # noqa: E402


def timed(fn, n=3):
    ts, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts), out


def main():
    best, med, cert = timed(lambda: C.certify_phi(3.0))
    print(f"certify_phi(3.0)                 best of 3 {best:.4f} s   median {med:.4f} s   "
          f"positive={cert.positive} boxes={cert.regions['middle']['boxes']} "
          f"(incl. mpmath min report; min={cert.min:.15g} at x={cert.argmin:.15g})")
    best_p, med_p, _ = timed(lambda: C.certify_phi(3.0, with_min=False))
    print(f"certify_phi(3.0, with_min=False) best of 3 {best_p:.4f} s   median {med_p:.4f} s")
    bc, mc, ok = timed(lambda: C.check_certificate(cert.to_dict()))
    print(f"check_certificate                best of 3 {bc:.4f} s   median {mc:.4f} s   ok={ok}")
    bp, mp_, (lo, hi) = timed(lambda: PB.positivity_range(6))
    print(f"positivity_range(6)              best of 3 {bp:.4f} s   median {mp_:.4f} s")
    print(f"  lower end in [{lo.lo!r}, {lo.hi!r}]  (lambda* = {lo.lam_star}, {lo.exact})")
    print(f"  upper end in [{hi.lo!r}, {hi.hi!r}]  (lambda* = {hi.lam_star}, {hi.exact})")
    target = 10.0
    print(f"target <= {target} s for one lambda: {'met' if med <= target else 'MISSED'}")
    return 0 if med <= target else 1


if __name__ == "__main__":
    sys.exit(main())
