"""The files of a campaign: each variant's scenario, and the crash-safe rows.

* the TOML writer round-trips every shipped scenario (tomllib reads back the same data);
* a variant's scenario is the base scenario with only ``[controller]``, the name, the duration and the
  variant's own section changed (compared as loaded Scenarios);
* part files: a part is complete or absent, a damaged part is not a finished flight, a successful part
  replaces a failed one, leftovers of interrupted writes are removed; the table has one row per flight
  in (index, variant) order, with the column types of the schema, and reads back from Parquet.
"""
import dataclasses
import json
import tomllib

import pytest

from fxtsym import scenarios as S
from fxtsym.campaigns import store
from fxtsym.campaigns.run import prepare
from fxtsym.campaigns.variants import dump_toml
from fxtsym.scenarios.loader import from_dict

from conftest import require_campaign_extra

SHIPPED = ["paper_section4", "paper_vehicle_practical", "paper_vehicle_geometric", "paper_section4_geometric"]


@pytest.mark.parametrize("name", SHIPPED)
def test_toml_writer_round_trips_the_shipped_scenarios(name):
    data = tomllib.loads(S.shipped(name).read_text())
    assert tomllib.loads(dump_toml(data, "a comment\non two lines")) == data


SPEC = '''name = "c"
scenario = "paper_vehicle_practical"
variants = ["paper", "practical", "geometric"]
seed = 1
duration = 3.0
[variant_sections]
geometric = "paper_vehicle_geometric"
[[group]]
name = "g"
'''


def test_variant_scenarios_change_only_the_controller(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(SPEC)
    prep = prepare(p)
    base = S.load(S.shipped("paper_vehicle_practical"))
    geo = S.load(S.shipped("paper_vehicle_geometric"))
    for v, text in prep.texts.items():
        scn = from_dict(tomllib.loads(text), v)
        assert scn.controller.variant == v and scn.name == f"c_{v}"
        assert scn.simulation.duration == 3.0
        for f in dataclasses.fields(base):
            if f.name in ("name", "source", "controller", "simulation", "geometric"):
                continue
            assert getattr(scn, f.name) == getattr(base, f.name), (v, f.name)
        assert dataclasses.replace(scn.simulation, duration=base.simulation.duration) == base.simulation
        assert scn.geometric == (geo.geometric if v == "geometric" else None)


def _sample(i):
    return {"index": i, "group": "g", "rep": 0, "seed": 2 ** 62 + i, "position_error": 0.1 * i}


KEY = "0" * 64
EXPECTED = store.Expected(KEY, {i: _sample(i) for i in range(4)}, ("a", "b"), 3.0)


def _row(v, i, status="ok", **kw):
    r = {"variant": v, **_sample(i), "duration": 3.0, "status": status,
         "failure_reason": "" if status == "ok" else "worker died", "converged": status == "ok",
         "diverged": False, "t_track_1cm": 0.5 + i}
    r.update(kw)
    return r


def test_parts_are_atomic_resumable_and_consolidated(tmp_path):
    require_campaign_extra()
    parts = tmp_path / "parts"
    parts.mkdir()
    for i in (2, 0, 1):
        for v in ("b", "a"):
            store.write_part(parts, _row(v, i), KEY)
    store.write_part(parts, _row("a", 3, status="failed"), KEY)
    assert store.finished(parts, EXPECTED) == {(v, i) for v in "ab" for i in range(3)}
    # a damaged part (a crash of the machine) does not count; a leftover temporary file is removed
    (parts / store.part_name("b", 1)).write_text('{"variant": "b", "ind')
    (parts / (store.TMP_PREFIX + "x")).write_text("partial")
    assert (("b", 1) in store.finished(parts, EXPECTED, clean=False)) is False
    assert (parts / (store.TMP_PREFIX + "x")).exists()
    store.finished(parts, EXPECTED)
    assert not (parts / (store.TMP_PREFIX + "x")).exists()
    # a successful part replaces the failed one
    store.write_part(parts, _row("a", 3), KEY)
    assert not (parts / store.part_name("a", 3, failed=True)).exists()
    rows, rejected = store.read_parts(parts, EXPECTED)
    assert rejected == [(store.part_name("b", 1), "is not complete JSON (damaged or truncated)")]
    assert [(r["variant"], r["index"]) for r in rows] == [("a", 0), ("b", 0), ("a", 1), ("a", 2), ("b", 2), ("a", 3)]
    tbl = store.table(rows)
    assert tbl.num_rows == 6 and tbl.column_names == [n for n, _ in store.COLUMNS]
    assert str(tbl.schema.field("seed").type) == "int64" and tbl.column("seed").to_pylist()[0] == 2 ** 62
    assert str(tbl.schema.field("converged").type) == "bool"

    class Folder:                 # the part of OutputFolder that write_table uses
        def __init__(self, path):
            self.path = path

        def open(self, name, mode="wb"):
            return open(self.path / name, mode)

    import pyarrow.parquet as pq
    store.write_table(Folder(tmp_path), tbl, csv=True)
    back = pq.read_table(tmp_path / "flights.parquet")
    assert back.equals(tbl)
    assert (tmp_path / "flights.csv").read_text().splitlines()[0].startswith('"variant","index"')


def test_parts_hold_json_only(tmp_path):
    parts = tmp_path / "parts"
    parts.mkdir()
    store.write_part(parts, _row("a", 0, t_track_1cm=float("nan")), KEY)
    data = json.loads((parts / store.part_name("a", 0)).read_text())
    assert data["t_track_1cm"] is None and set(data) == {n for n, _ in store.COLUMNS} | {"_campaign", "_sha256"}
