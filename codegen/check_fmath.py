#!/usr/bin/env python3
"""Exhaustive check of the float kernels' own exp, expm1 and log (fxtsym/codegen/fmath.py).

    python codegen/check_fmath.py [--stride N] [exp] [expm1] [log]

Renders the functions' C (fxtsym.codegen.fmath.c_source), builds codegen/drivers/fxt_fmath_check.c with the
host gcc and scans every float bit pattern (every N-th with --stride) of each function's domain, against
the double C library: prints the largest error in ulp of the exact result and where, and whether it is
within fmath.ULP_BOUNDS.  About a minute per function with stride 1 (2^32 patterns); exit status 1 if a
bound is exceeded.  The test suite (tests/codegen/test_codegen_fmath.py) runs a random sample instead.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from fxtsym.codegen import emit, fmath  # noqa: E402
from fxtsym.codegen.build import HOST_CC  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("functions", nargs="*", default=["exp", "expm1", "log"], choices=["exp", "expm1", "log"])
    ap.add_argument("--stride", type=int, default=1, help="check every N-th float bit pattern (default 1: all)")
    args = ap.parse_args(argv)
    ok = True
    with tempfile.TemporaryDirectory(prefix="fxt-fmath-") as tmp:
        src = Path(tmp, "fxt_fmath.c")
        src.write_text(fmath.c_source(emit.float_literal))
        exe = Path(tmp, "fxt_fmath_check")
        subprocess.run([HOST_CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2",
                        f'-DFXT_FMATH_SOURCE="{src}"', str(HERE / "drivers" / "fxt_fmath_check.c"), "-lm",
                        "-o", str(exe)], check=True)
        for fn in args.functions:
            out = subprocess.run([str(exe), "scan", fn, str(args.stride)], check=True, capture_output=True,
                                 text=True).stdout.strip()
            worst = float(out.split()[1])
            within = worst <= fmath.ULP_BOUNDS[fn]
            ok &= within
            print(f"{fn:<6} {out}  (bound {fmath.ULP_BOUNDS[fn]:g} ulp: {'OK' if within else 'EXCEEDED'})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
