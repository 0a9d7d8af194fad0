"""A campaign's rows on disk: one crash-safe part file per finished flight, then one Parquet file.

* ``parts/<variant>-<index>.json`` (``.failed.json`` for a flight that could not be flown) is
  written by the client as each flight arrives: to a temporary name, then renamed, so a part either
  is complete or does not exist, whatever kills the process.  (No fsync: after a crash of the
  machine itself a part may be damaged; a damaged part is not counted as finished, its flight is
  flown again.)  Writing the same part twice (a flight recomputed after a worker died) is harmless.
* a part carries its identity and integrity: the row (its :data:`COLUMNS`, the sample's inputs among
  them), ``_campaign`` (:func:`campaign_key`: the sha256 of the campaign's identity -- the spec's values,
  the base and variant scenarios, the generated controllers) and ``_sha256`` (of the row, :func:`row_sha256`).
  Data read back is checked, never trusted (:func:`check_part`): a part is used only if it is a regular
  file of at most :data:`MAX_PART_BYTES` holding exactly those keys, of this campaign, with its checksum,
  and with the inputs the spec gives for its index and variant.  Any other part (copied from a campaign with
  another seed, edited, another sample's row relabelled, damaged) is *rejected*: not counted, not merged,
  flown again and reported;
* :func:`finished` lists the flights that need not run again (a rerun into the same folder skips
  them; failed flights are flown again and their ``.failed.json`` replaced);
* :func:`table` reads every part into one pyarrow Table of :data:`COLUMNS`, sorted by sample index
  then variant; :func:`write_table` writes it as Parquet (and CSV on request) to a temporary name
  and renames it.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

from ..core.files import atomic_write
from .flight import OUTCOME_KEYS
from .samples import INPUT_COLUMNS

__all__ = ["COLUMNS", "part_name", "write_part", "finished", "read_parts", "table", "write_table", "TMP_PREFIX",
           "Expected", "campaign_key", "row_sha256", "check_part", "scan_parts", "MAX_PART_BYTES", "count_parts"]

TMP_PREFIX = ".part-tmp-"
#: the largest part file read (a row is about 2 KB)
MAX_PART_BYTES = 1 << 16
#: the keys a part holds besides the row's COLUMNS
KEY_CAMPAIGN, KEY_SHA = "_campaign", "_sha256"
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


def _canonical(obj, allow_nan: bool = False) -> bytes:
    return json.dumps(obj, sort_keys=True, allow_nan=allow_nan, separators=(",", ":")).encode()


def campaign_key(identity) -> str:
    """The sha256 of a campaign's identity (any JSON value, NaN included: the spec's values, scenarios,
    controllers)."""
    return hashlib.sha256(_canonical(json.loads(json.dumps(identity, default=str)), allow_nan=True)).hexdigest()


def row_sha256(row: dict) -> str:
    """The sha256 of a row's :data:`COLUMNS` (as JSON, after NaN/inf -> null)."""
    return hashlib.sha256(_canonical({k: _clean(row.get(k)) for k, _ in COLUMNS})).hexdigest()


@dataclass(frozen=True)
class Expected:
    """What a part of this campaign must hold: ``key`` (:func:`campaign_key`), ``samples`` ({index: sample dict
    of the spec}), ``variants`` (the spec's), ``duration`` (s)."""
    key: str
    samples: dict
    variants: tuple
    duration: float


def write_part(parts: Path, row: dict, key: str):
    """Write one flight's row atomically (module docstring: renamed when complete, no fsync), with the campaign's
    ``key`` and the row's checksum."""
    failed = row.get("status") != "ok"
    name = part_name(row["variant"], int(row["index"]), failed)
    body = {k: _clean(row.get(k)) for k, _ in COLUMNS}
    body[KEY_CAMPAIGN] = key
    body[KEY_SHA] = row_sha256(row)
    data = json.dumps(body, sort_keys=True, allow_nan=False).encode()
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


def _read(path: Path):
    """The JSON of a part (a regular file, not a link, at most MAX_PART_BYTES), or the reason it is unusable."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        return None, f"cannot be opened ({exc.strerror or exc})"
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            return None, "is not a regular file"
        data = fh.read(MAX_PART_BYTES + 1)
    if len(data) > MAX_PART_BYTES:
        return None, f"is larger than {MAX_PART_BYTES} bytes"
    try:
        return json.loads(data.decode("utf-8")), None
    except (ValueError, RecursionError):
        return None, "is not complete JSON (damaged or truncated)"


def check_part(data, v: str, i: int, expected: Expected) -> str | None:
    """None if ``data`` (a part's JSON) is the row of flight (``v``, ``i``) of the campaign ``expected``
    describes; else the reason it is not (module docstring)."""
    if not isinstance(data, dict):
        return "is not a JSON object"
    keys = {n for n, _ in COLUMNS} | {KEY_CAMPAIGN, KEY_SHA}
    if set(data) != keys:
        odd = sorted(set(data) ^ keys)
        return f"does not hold the keys of a part ({', '.join(map(str, odd[:3]))}{' ...' if len(odd) > 3 else ''})"
    if data[KEY_CAMPAIGN] != expected.key:
        return "belongs to another campaign (its _campaign is not this spec's identity)"
    row = {n: data[n] for n, _ in COLUMNS}
    try:
        sha = row_sha256(row)
    except (TypeError, ValueError):
        return "holds values that are not JSON numbers or text"
    if data[KEY_SHA] != sha:
        return "was edited or damaged (its _sha256 does not match its row)"
    if row["variant"] != v or row["index"] != i or isinstance(row["index"], bool):
        return f"holds the row of {row['variant']!r} #{row['index']!r}, not its own name's"
    sample = expected.samples.get(i)
    if sample is None or v not in expected.variants:
        return "is not a flight of this spec"
    for c in INPUT_COLUMNS:
        want = _clean(sample.get(c))
        if row[c] != want or type(row[c]) is not type(want):
            return f"holds {c} = {row[c]!r}, the spec gives {want!r} for sample {i}"
    if row["duration"] != _clean(expected.duration):
        return f"holds duration = {row['duration']!r}, the spec gives {expected.duration!r}"
    return None


def count_parts(parts: Path) -> int:
    """The number of successful parts by their names (unchecked: to decide early whether flights remain)."""
    return sum(1 for _v, _i, failed, _p in _scan(parts, clean=False) if not failed)


def scan_parts(parts: Path, expected: Expected, clean: bool = True):
    """({(variant, index): row} of every usable part -- a successful one wins over a failed one --, [(part name,
    reason)] of every rejected one).  ``clean``: remove leftovers of interrupted writes."""
    rows, failed_rows, rejected = {}, {}, []
    for v, i, failed, path in sorted(_scan(parts, clean), key=lambda t: t[3].name):
        if v not in expected.variants:
            continue                                # another variant's file: not this campaign's, left alone
        data, why = _read(path)
        if why is None:
            why = check_part(data, v, i, expected)
        if why is not None:
            rejected.append((path.name, why))
            continue
        row = {n: data[n] for n, _ in COLUMNS}
        if failed:
            failed_rows[(v, i)] = row
        else:
            rows[(v, i)] = row
    for k, row in failed_rows.items():
        rows.setdefault(k, row)
    return rows, rejected


def finished(parts: Path, expected: Expected, clean: bool = True) -> set:
    """{(variant, index)} of the flights with a usable, successful part (each is read and checked: a damaged or
    foreign part does not count).  ``clean``: remove leftovers of interrupted writes."""
    rows, _ = scan_parts(parts, expected, clean)
    return {k for k, r in rows.items() if r.get("status") == "ok"}


def read_parts(parts: Path, expected: Expected) -> tuple[list[dict], list]:
    """(every usable row, sorted by index, then the spec's variant order; the rejected parts [(name, reason)])."""
    order = {v: k for k, v in enumerate(expected.variants)}
    rows, rejected = scan_parts(parts, expected)
    return [rows[k] for k in sorted(rows, key=lambda k: (k[1], order[k[0]]))], rejected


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
