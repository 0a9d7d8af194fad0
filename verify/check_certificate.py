#!/usr/bin/env python3
"""Re-check a phi certificate (``phi_certificate.json`` from ``fxtsym verify``) without the rest of fxtsym.

    python verify/check_certificate.py report/verify/phi_certificate.json [more.json ...]

Needs only Python and python-flint.  The checker is ``fxtsym/verification/checker.py`` of this
checkout, loaded by file path (the fxtsym package, CasADi and SymPy are not imported); it
recomputes every bound from lambda, eps, R and the box endpoints (or the counterexample) with
code separate from the certifier's.  Exit status: 0 if every certificate's claim is verified,
1 if one is not, 2 for a file that cannot be read as JSON.
"""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

CHECKER = Path(__file__).resolve().parents[1] / "fxtsym" / "verification" / "checker.py"


def load_checker():
    spec = importlib.util.spec_from_file_location("fxt_standalone_checker", CHECKER)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(argv=None) -> int:
    paths = sys.argv[1:] if argv is None else argv
    if not paths:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    checker = load_checker()
    status = 0
    for p in paths:
        try:
            cert = json.loads(Path(p).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            print(f"{p}: cannot read a certificate: {exc}", file=sys.stderr)
            return 2
        if not isinstance(cert, dict):
            print(f"{p}: cannot read a certificate: the JSON is a {type(cert).__name__}, not an object", file=sys.stderr)
            return 2
        ok = checker.check_certificate(cert)
        claim = "phi_lambda > 0 on R" if cert.get("positive") else f"counterexample x = {cert.get('counterexample')!r}"
        print(f"{p}: lambda = {cert.get('lambda')!r}: {claim}: {'VERIFIED' if ok else 'NOT VERIFIED'}")
        if not ok:
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
