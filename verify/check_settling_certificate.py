#!/usr/bin/env python3
"""Re-check a settling certificate (``settling_certificate.json`` from ``fxtsym verify``) without the rest of fxtsym.

    python verify/check_settling_certificate.py report/verify/settling_certificate.json report/verify/phi_certificate.json

Needs only Python and python-flint.  The checkers are ``fxtsym/verification/settling_checker.py`` and
``fxtsym/verification/checker.py`` (the phi certificate, a premise: phi_lambda_x1 > 0) of this checkout, loaded by
file path.  Exit status: 0 if the certificate is accepted, 1 if not (the reasons on stderr), 2 for a file that
cannot be read as JSON.
"""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1] / "fxtsym" / "verification"


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def main(argv=None) -> int:
    paths = sys.argv[1:] if argv is None else argv
    if len(paths) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    _load("fxt_standalone_checker", HERE / "checker.py")
    chk = _load("fxt_standalone_settling_checker", HERE / "settling_checker.py")
    try:
        cert, phi = (json.loads(Path(p).read_text(encoding="utf-8")) for p in paths)
    except (OSError, ValueError) as exc:
        print(f"cannot read a certificate: {exc}", file=sys.stderr)
        return 2
    fails = chk.settling_failures(cert, phi)
    for f in fails:
        print(f"{paths[0]}: {f}", file=sys.stderr)
    if not fails:
        print(f"{paths[0]}: accepted: T_max = {cert['T_max']!r} s")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
