"""Campaign parts carry their identity and integrity, checked on resume, never trusted.

End to end, on a real LocalCluster with real (short) flights: part files copied in from a campaign with
another seed, a part whose JSON is valid but whose numbers were edited, a part holding another sample's row
relabelled, and a truncated ``campaign.json`` -- each is flown again and reported, never merged; the
reference is the table of the untouched campaign (and the spec's own seeds).  Unit level, the store's check
against hand-made samples, and a Hypothesis fuzz of part files: any mutation of a valid part is either
rejected or leaves its row exactly as it was.
"""
import json
import shutil
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import require_campaign_extra, require_tool
from fuzz import FUZZ

from fxtsym.campaigns import store

SPEC = '''name = "tiny"
scenario = "paper_section4"
variants = ["paper"]
seed = SEED
duration = 0.1

[[group]]
name = "g"
position_error = { values = [0.1, 0.2, 0.3] }
'''


def _table(out):
    import pyarrow.parquet as pq
    return pq.read_table(Path(out) / "flights.parquet").to_pylist()


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    """Two finished campaigns of the same spec with seeds 1 and 2."""
    require_tool("gcc", "gcc")
    require_campaign_extra()
    from fxtsym.campaigns.run import run_campaign
    d = tmp_path_factory.mktemp("integrity")
    out = {}
    for seed in (1, 2):
        spec = d / f"s{seed}.toml"
        spec.write_text(SPEC.replace("SEED", str(seed)))
        run_campaign(spec, d / f"o{seed}", workers=1, report=False, progress=False)
        out[seed] = {"spec": spec, "out": d / f"o{seed}", "rows": _table(d / f"o{seed}")}
    assert [r["seed"] for r in out[1]["rows"]] != [r["seed"] for r in out[2]["rows"]]
    return out


def _resume(case, tmp_path, edit):
    """A copy of campaign 2's folder, ``edit``ed, resumed; (summary, rows)."""
    from fxtsym.campaigns.run import run_campaign
    out = tmp_path / "o"
    shutil.copytree(case[2]["out"], out, symlinks=True)
    edit(out)
    s = run_campaign(case[2]["spec"], out, workers=1, report=False, progress=False)
    return s, _table(out)


def _same_rows(a, b):
    keys = ("variant", "index", "seed", "position_error", "status", "rms_position_after_3s", "t_track_1cm")
    return [{k: r.get(k) for k in keys} for r in a] == [{k: r.get(k) for k in keys} for r in b]


@pytest.mark.dask
@pytest.mark.slow
def test_parts_of_a_campaign_with_another_seed_are_flown_again(two, tmp_path):
    """Slow with the other three (about 40 s together): two real campaigns and four resumes on a LocalCluster."""
    def copy_in(out):
        for p in (two[1]["out"] / "parts").iterdir():
            shutil.copy(p, out / "parts" / p.name)
    s, rows = _resume(two, tmp_path, copy_in)
    assert _same_rows(rows, two[2]["rows"])                 # the spec's own seeds, not the copied ones
    assert s["flown_this_run"] == 3 and s["rejected_parts_count"] == 3
    assert all("another campaign" in r["reason"] for r in s["rejected_parts"])


@pytest.mark.dask
@pytest.mark.slow
def test_an_edited_part_is_flown_again(two, tmp_path):
    def edit(out):
        p = out / "parts" / store.part_name("paper", 1)
        data = json.loads(p.read_text())
        data["t_track_1cm"] = 0.001                         # valid JSON, a better number
        p.write_text(json.dumps(data))
    s, rows = _resume(two, tmp_path, edit)
    assert _same_rows(rows, two[2]["rows"])
    assert s["flown_this_run"] == 1 and "edited" in s["rejected_parts"][0]["reason"]


@pytest.mark.dask
@pytest.mark.slow
def test_another_samples_row_relabelled_is_flown_again(two, tmp_path):
    def relabel(out):
        src = json.loads((out / "parts" / store.part_name("paper", 0)).read_text())
        src["index"] = 2
        src["_sha256"] = store.row_sha256(src)              # even with a checksum that matches
        (out / "parts" / store.part_name("paper", 2)).write_text(json.dumps(src))
    s, rows = _resume(two, tmp_path, relabel)
    assert _same_rows(rows, two[2]["rows"])
    assert s["flown_this_run"] == 1 and "the spec gives" in s["rejected_parts"][0]["reason"]


@pytest.mark.dask
@pytest.mark.slow
def test_a_truncated_campaign_json_is_reported_not_trusted(two, tmp_path):
    def truncate(out):
        p = out / "campaign.json"
        p.write_bytes(p.read_bytes()[:200])
    s, rows = _resume(two, tmp_path, truncate)
    assert _same_rows(rows, two[2]["rows"]) and s["flown_this_run"] == 0
    assert "not complete JSON" in s["rejected_campaign_json"]
    from fxtsym.campaigns.run import read_campaign_json
    rec, why = read_campaign_json(tmp_path / "o" / "campaign.json")
    assert why is None and rec["state"] == "finished"     # written whole again, with its checksum


# ----------------------------------------------------------------------------- unit level and fuzz
def _sample(i):
    return {"index": i, "group": "g", "rep": 0, "seed": 7 + i, "position_error": 0.25 * i}


KEY = "ab" * 32


def _expected(duration=2.0, key=KEY, samples=None):
    return store.Expected(key, samples or {i: _sample(i) for i in range(3)}, ("paper",), duration)


def _row(i):
    return {"variant": "paper", **_sample(i), "duration": 2.0, "status": "ok", "failure_reason": None,
            "converged": True, "diverged": False, "t_track_1cm": 0.5, "rms_position_after_3s": 1e-3}


def _part(tmp_path, i=1, key=KEY):
    parts = tmp_path / "parts"
    parts.mkdir(exist_ok=True)
    store.write_part(parts, _row(i), key)
    return parts, parts / store.part_name("paper", i)


def test_a_part_is_checked_against_the_sample_of_its_index(tmp_path):
    parts, p = _part(tmp_path)
    rows, rejected = store.scan_parts(parts, _expected())
    assert list(rows) == [("paper", 1)] and rejected == []
    other = _expected(samples={1: {**_sample(1), "position_error": 0.3}})
    assert store.scan_parts(parts, other)[1][0][1].startswith("holds position_error = 0.25")
    assert "duration" in store.scan_parts(parts, _expected(3.0))[1][0][1]
    assert "another campaign" in store.scan_parts(parts, _expected(key="0" * 64))[1][0][1]
    p.unlink()
    p.symlink_to(tmp_path / "elsewhere.json")
    (tmp_path / "elsewhere.json").write_text(json.dumps(_row(1)))
    assert store.scan_parts(parts, _expected())[0] == {}


mutation = st.one_of(
    st.tuples(st.just("set"), st.sampled_from([n for n, _ in store.COLUMNS] + ["_campaign", "_sha256"]),
              st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(allow_nan=False), st.text(max_size=5))),
    st.tuples(st.just("drop"), st.sampled_from([n for n, _ in store.COLUMNS] + ["_campaign", "_sha256"]), st.none()),
    st.tuples(st.just("add"), st.text(min_size=1, max_size=5), st.integers()),
    st.tuples(st.just("truncate"), st.integers(0, 2000), st.none()),
    st.tuples(st.just("byte"), st.integers(0, 2000), st.integers(0, 255)),
)


@FUZZ
@given(muts=st.lists(mutation, min_size=1, max_size=3))
def test_fuzz_part_files(tmp_path_factory, muts):
    """Any edit of a valid part: rejected with a reason, or accepted with its row exactly the one written."""
    tmp = tmp_path_factory.mktemp("part")
    parts, p = _part(tmp)
    original = store.scan_parts(parts, _expected())[0][("paper", 1)]
    raw = p.read_bytes()
    for kind, a, b in muts:
        if kind in ("truncate", "byte"):
            if kind == "truncate":
                raw = raw[:a]
            elif raw:
                raw = raw[:a % len(raw)] + bytes([b]) + raw[a % len(raw) + 1:]
            continue
        try:
            data = json.loads(raw)
        except ValueError:
            continue
        if not isinstance(data, dict):
            continue
        if kind == "set":
            data[a] = b
        elif kind == "drop":
            data.pop(a, None)
        else:
            data[a] = b
        raw = json.dumps(data).encode()
    p.write_bytes(raw)
    rows, rejected = store.scan_parts(parts, _expected())
    if rows:
        assert rows == {("paper", 1): original} and rejected == []
    else:
        assert len(rejected) == 1 and rejected[0][0] == p.name and rejected[0][1]
