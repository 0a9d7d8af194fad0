"""A campaign's rows on disk: one crash-safe part file per finished flight, then one Parquet file.

* ``parts/<variant>-<index>.json`` (``.failed.json`` for a flight that could not be flown) is
  written by the client as each flight arrives: to a temporary name, then renamed, so a part either
  is complete or does not exist, whatever kills the process.  (No fsync: after a crash of the
  machine itself a part may be damaged; a damaged part is not counted as finished, its flight is
  flown again.)  Writing the same part twice (a flight recomputed after a worker died) is harmless.
* :func:`finished` lists the flights that need not run again (a rerun into the same folder skips
  them; failed flights are flown again and their ``.failed.json`` replaced);
* :func:`table` reads every part into one pyarrow Table of :data:`COLUMNS`, sorted by sample index
  then variant; :func:`write_table` writes it as Parquet (and CSV on request) to a temporary name
  and renames it.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import re
from pathlib import Path

from ..core.files import atomic_write
from .flight import OUTCOME_KEYS
from .samples import INPUT_COLUMNS

__all__ = ["COLUMNS", "part_name", "write_part", "finished", "read_parts", "table", "write_table", "TMP_PREFIX"]

TMP_PREFIX = ".part-tmp-"
_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)-(\d{7})(\.failed)?\.json$")

#: (name, arrow type) of every column of flights.parquet, in order
COLUMNS = ([("variant", "string")] + [(c, {"index": "int64", "group": "string", "rep": "int64", "seed": "int64"}
                                          .get(c, "float64")) for c in INPUT_COLUMNS]
           + [("duration", "float64"), ("status", "string"), ("failure_reason", "string"), ("converged", "bool"),
              ("diverged", "bool"), ("diverged_at", "float64"), ("diverge_message", "string")]
           + [(k, "float64") for k in OUTCOME_KEYS if k not in ("status", "failure_reason", "diverged", "diverged_at",
                                                                 "diverge_message")])


def part_name(variant: str, index: int, failed: bool = False) -> str:
    return f"{variant}-{index:07d}{'.failed' if failed else ''}.json"


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        return _clean(v.item())
    return v


def write_part(parts: Path, row: dict):
    """Write one flight's row atomically (module docstring: renamed when complete, no fsync)."""
    failed = row.get("status") != "ok"
    name = part_name(row["variant"], int(row["index"]), failed)
    data = json.dumps({k: _clean(row.get(k)) for k, _ in COLUMNS}, sort_keys=True, allow_nan=False).encode()
    atomic_write(parts / name, data, prefix=TMP_PREFIX)
    if not failed:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(parts / part_name(row["variant"], int(row["index"]), True))


def _scan(parts: Path, clean: bool = True):
    out = []
    if not parts.is_dir() or parts.is_symlink():
        return out
    for e in os.scandir(parts):
        if e.name.startswith(TMP_PREFIX):          # left by a crash during a write: never complete
            if clean:
                with contextlib.suppress(OSError):
                    os.unlink(e.path)
            continue
        m = _PART.match(e.name)
        if m and e.is_file(follow_symlinks=False):
            out.append((m.group(1), int(m.group(2)), bool(m.group(3)), Path(e.path)))
    return out


def _load(path: Path, v: str, i: int):
    """The row of a part, or None if it is not a complete part of flight (v, i)."""
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(row, dict) or row.get("variant") != v or row.get("index") != i:
        return None
    return row


def finished(parts: Path, clean: bool = True) -> set:
    """{(variant, index)} of the flights with a complete, successful part (each is read: a part damaged by a
    crash of the machine does not count).  ``clean``: remove leftovers of interrupted writes."""
    return {(v, i) for v, i, failed, p in _scan(parts, clean) if not failed and _load(p, v, i) is not None}


def read_parts(parts: Path, variants) -> list[dict]:
    """Every row (a successful part wins over a failed one), sorted by index, then the spec's variant order."""
    order = {v: k for k, v in enumerate(variants)}
    rows = {}
    for v, i, failed, path in _scan(parts):
        if v not in order or (failed and (v, i) in rows):
            continue
        row = _load(path, v, i)
        if row is None:
            continue                                # not ours or damaged: flown again on the next run
        if not failed or (v, i) not in rows:
            rows[(v, i)] = row
    return [rows[k] for k in sorted(rows, key=lambda k: (k[1], order[k[0]]))]


def table(rows):
    import pyarrow as pa
    types = {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_()}
    schema = pa.schema([(n, types[t]) for n, t in COLUMNS])
    return pa.Table.from_pylist([{n: r.get(n) for n, _ in COLUMNS} for r in rows], schema=schema)


def write_table(folder, tbl, csv: bool = False) -> list[str]:
    """flights.parquet (and flights.csv) into ``folder`` (an :class:`fxtsym.core.files.OutputFolder`)."""
    import pyarrow.parquet as pq
    names = ["flights.parquet"]
    with folder.open("flights.parquet", "wb") as fh:
        pq.write_table(tbl, fh, compression="zstd")
    if csv:
        import pyarrow.csv as pcsv
        with folder.open("flights.csv", "wb") as fh:
            pcsv.write_csv(tbl, fh)
        names.append("flights.csv")
    return names
