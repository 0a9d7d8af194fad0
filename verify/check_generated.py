#!/usr/bin/env python3
"""Re-check a folder written by ``fxtsym generate`` without the rest of fxtsym (standard library only).

    python verify/check_generated.py [DIR] [--sources ROOT] [--compile]

Checks, each printed as one line:

* every artifact listed in ``manifest.json`` exists and has the listed sha256, and the folder
  holds no file the manifest does not list;
* ``FXT_SOURCE_SHA256`` in both ``fxt.h`` is the manifest's ``source_sha256``, and that hash is the
  combination of the listed per-source hashes (``path\\0sha\\n`` lines, as the generator hashes them);
* the struct size macros of both ``fxt.h`` equal the sizes of the manifest's ``layout``;
* with ``--sources ROOT`` (a fxtsym checkout): every listed source file under ROOT still has the
  listed sha256, i.e. the folder is up to date with those sources;
* with ``--compile``: both precisions build with ``gcc -std=c99 -Wall -Wextra -Werror -pedantic``.

Exit status 0 if everything holds, 1 otherwise.  DIR defaults to the checkout's generated/.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KIND_MACRO = {"params": "PARAMS", "state": "STATE", "setpoint": "SETPOINT", "meas": "MEASUREMENT",
              "command": "COMMAND"}


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _is_hex64(x) -> bool:
    return isinstance(x, str) and re.fullmatch(r"[0-9a-f]{64}", x) is not None


def _plain_relative(path) -> bool:
    """A relative POSIX path that stays inside the folder (no absolute path, no '..', no backslash)."""
    if not isinstance(path, str) or not path or "\\" in path or "\0" in path or path.startswith("/"):
        return False
    return all(part not in ("", ".", "..") for part in path.split("/"))


def manifest_problem(m) -> str | None:
    """What makes ``m`` (parsed JSON) not a manifest of the shape this script reads, or None."""
    if not isinstance(m, dict):
        return f"the JSON is a {type(m).__name__}, not an object"
    for key in ("artifacts", "sources"):
        rows = m.get(key, [])
        if not isinstance(rows, list):
            return f"{key!r} is not a list"
        for i, row in enumerate(rows):
            if not isinstance(row, dict) or not _plain_relative(row.get("path")) or not _is_hex64(row.get("sha256")):
                return f"{key}[{i}] is not {{path: a relative path inside the folder, sha256: 64 hex digits}}"
    layout = m.get("layout", {})
    if not isinstance(layout, dict):
        return "'layout' is not an object"
    for kind, fields in layout.items():
        if not isinstance(fields, list) or not all(
                isinstance(f, dict) and isinstance(f.get("size"), int) and not isinstance(f.get("size"), bool)
                and f["size"] >= 0 for f in fields):
            return f"layout[{kind!r}] is not a list of fields with a whole size"
    if "source_sha256" in m and not _is_hex64(m["source_sha256"]):
        return "'source_sha256' is not 64 hex digits"
    return None


def _read_text(path: Path) -> str:
    """The text of a file, or '' when it is missing or cannot be read as UTF-8 (the checks then fail)."""
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, ValueError):
        return ""


def _file_sha(path: Path) -> str | None:
    try:
        return _sha(path.read_bytes()) if path.is_file() else None
    except OSError:
        return None


def check(folder: Path, sources: Path | None, compile_: bool) -> list[tuple[bool, str]]:
    out = []
    mf = folder / "manifest.json"
    try:
        m = json.loads(mf.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        return [(False, f"{mf}: cannot read the manifest: {exc}")]
    problem = manifest_problem(m)
    if problem:
        return [(False, f"{mf}: not a generate manifest: {problem}")]
    listed = {a["path"]: a["sha256"] for a in m.get("artifacts", [])}
    bad = [p for p, h in listed.items() if _file_sha(folder / p) != h]
    out.append((not bad, f"{len(listed)} artifacts have the sha256 of the manifest"
                + (f"; wrong or missing: {bad[:5]}" if bad else "")))
    present = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()} - {"manifest.json"}
    extra = sorted(present - set(listed))
    out.append((not extra, "no file beside the listed artifacts" + (f"; unlisted: {extra[:5]}" if extra else "")))

    total = hashlib.sha256()
    for row in m.get("sources", []):
        total.update(f"{row['path']}\0{row['sha256']}\n".encode())
    src_sha = m.get("source_sha256")
    out.append((total.hexdigest() == src_sha, f"source_sha256 {str(src_sha)[:12]} combines the {len(m.get('sources', []))} "
                                              "listed source hashes"))
    for prec in ("double", "float"):
        h = folder / prec / "fxt.h"
        text = _read_text(h)
        mm = re.search(r'#define FXT_SOURCE_SHA256 "([0-9a-f]{64})"', text)
        out.append((bool(mm) and mm.group(1) == src_sha, f"{prec}/fxt.h: FXT_SOURCE_SHA256 is the manifest's"))
        wrong = []
        for kind, fields in m.get("layout", {}).items():
            size = sum(f["size"] for f in fields)
            mm = re.search(rf"#define FXT_QUAV_{KIND_MACRO.get(kind, kind.upper())}_N (\d+)", text)
            if not mm or int(mm.group(1)) != size:
                wrong.append(kind)
        out.append((not wrong, f"{prec}/fxt.h: struct sizes equal the manifest's layout" + (f"; wrong: {wrong}" if wrong else "")))
    if sources is not None:
        stale = [r["path"] for r in m.get("sources", []) if _file_sha(sources / r["path"]) != r["sha256"]]
        out.append((not stale, f"up to date with the sources in {sources}" + (f"; changed: {stale[:5]}" if stale else "")))
    if compile_:
        cc = shutil.which("gcc")
        if cc is None:
            out.append((False, "--compile: gcc not found (Debian package gcc)"))
        else:
            for prec in ("double", "float"):
                with tempfile.TemporaryDirectory() as td:
                    srcs = sorted(str(p) for p in (folder / prec).glob("*.c"))
                    r = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
                                        f"-I{folder / prec}", *srcs], cwd=td, capture_output=True, text=True)
                out.append((r.returncode == 0, f"{prec}: gcc -std=c99 -Wall -Wextra -Werror -pedantic"
                            + ("" if r.returncode == 0 else f": {r.stderr.strip()[:300]}")))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("folder", nargs="?", default=str(ROOT / "generated"))
    ap.add_argument("--sources", default=None, help="a fxtsym checkout whose sources the folder must match")
    ap.add_argument("--compile", action="store_true", help="also compile both precisions with gcc")
    a = ap.parse_args(argv)
    rows = check(Path(a.folder).resolve(), Path(a.sources).resolve() if a.sources else None, a.compile)
    for ok, line in rows:
        print(f"{'ok  ' if ok else 'FAIL'} {line}")
    return 0 if all(ok for ok, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
