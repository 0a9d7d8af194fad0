"""The campaign engine's limits: a bad ``--scheduler`` is refused in one line within seconds and
before anything is written; ``--workers`` is bounded by the machine; the run history counts what an
interrupted run flew; an error quotes a short excerpt of a huge bad value; and the spec reader is fuzzed
(any spec: a Spec, or one SpecError line).

References: the wall clock, the file system (what exists after), the part files on disk, the length of
stderr; not the code under test.
"""
import json
import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import require_campaign_extra, require_tool
from fuzz import FUZZ

CLI = [sys.executable, "-m", "fxtsym.cli"]

SPEC = '''name = "tiny"
scenario = "paper_section4"
variants = ["paper"]
seed = 3
duration = 0.1

[[group]]
name = "g"
position_error = { values = [0.1, 0.2, 0.3, 0.4] }
'''


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def spec(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(SPEC)
    return p


@pytest.mark.parametrize("address", ["not an address", "tcp://", "inproc://nothing", "tcp://127.0.0.1:0",
                                     "tcp://127.0.0.1:99999", "tcp://h:1/x", "FREE", "x" * 5000])
def test_a_bad_scheduler_is_one_line_within_seconds_and_nothing_is_written(tmp_path, spec, address):
    require_campaign_extra()
    if address == "FREE":
        address = f"tcp://127.0.0.1:{_free_port()}"          # nothing listens there
    out = tmp_path / "out"
    t0 = time.monotonic()
    r = subprocess.run(CLI + ["campaign", "--spec", str(spec), "--out", str(out), "--scheduler", address],
                       capture_output=True, text=True, timeout=120)
    took = time.monotonic() - t0
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "--scheduler" in lines[0] and "rule:" in lines[0] and len(lines[0]) < 600
    assert not out.exists()                                   # nothing written, not even the folder
    assert took < 15, took


def test_workers_beyond_the_machine_are_refused_naming_the_limit(tmp_path, spec):
    require_campaign_extra()
    from fxtsym.campaigns.resources import max_workers
    limit, why = max_workers()
    out = tmp_path / "out"
    r = subprocess.run(CLI + ["campaign", "--spec", str(spec), "--out", str(out), "--workers", "1000"],
                       capture_output=True, text=True, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr[-2000:]
    assert f"at most {limit} worker processes" in lines[0] and why in lines[0]
    assert not out.exists()
    assert 1 <= limit <= 2 * (os.cpu_count() or 1)


@pytest.mark.dask
def test_an_interrupted_run_records_what_it_flew(tmp_path, spec):
    require_tool("gcc", "gcc")
    require_campaign_extra()
    from fxtsym.campaigns.run import run_campaign
    from fxtsym.core.interrupt import Interrupted

    def stop_after_two(done, client):
        if done == 2:
            raise KeyboardInterrupt

    out = tmp_path / "out"
    with pytest.raises(Interrupted):
        run_campaign(spec, out, workers=1, report=False, progress=False, on_progress=stop_after_two)
    parts = [p for p in (out / "parts").iterdir() if p.name.endswith(".json")]
    c = json.loads((out / "campaign.json").read_text())
    assert len(parts) >= 2 and c["runs"][-1]["flown"] == len(parts) == c["flown_this_run"]
    s = run_campaign(spec, out, workers=1, report=False, progress=False)
    assert [r["flown"] for r in s["runs"]] == [len(parts), 4 - len(parts)]


def test_a_huge_bad_value_is_quoted_as_a_short_excerpt(tmp_path):
    require_campaign_extra()
    from fxtsym.campaigns.spec import SpecError, load_spec
    p = tmp_path / "huge.toml"
    p.write_text(SPEC.replace("[0.1, 0.2, 0.3, 0.4]", "[" + ", ".join(["0.5"] * 100_001) + "]"))
    with pytest.raises(SpecError) as ei:
        load_spec(p)
    msg = str(ei.value)
    assert "group[0].position_error.values" in msg and "100001 entries" in msg and len(msg) < 400, msg[:500]
    p.write_text(SPEC.replace('name = "g"', 'name = "' + "g-" * 50_000 + '"'))
    with pytest.raises(SpecError) as ei:
        load_spec(p)
    assert len(str(ei.value)) < 400


# ----------------------------------------------------------------------------- the spec, fuzzed
def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml(x)}" for k, x in v.items()) + "}"


BASE = {"name": "f", "scenario": "paper_section4", "variants": ["paper"], "seed": 3, "duration": 0.1,
        "group": [{"name": "g", "position_error": {"values": [0.1, 0.2]}, "tilt_deg": 10,
                   "velocity_direction": {"count": 2}, "yaw_error_deg": {"from": 0, "to": 10, "distribution": "uniform"}}]}
PATHS = [("name",), ("scenario",), ("variants",), ("seed",), ("duration",), ("group",), ("group", 0, "name"),
         ("group", 0, "position_error"), ("group", 0, "position_error", "values"), ("group", 0, "tilt_deg"),
         ("group", 0, "velocity_direction"), ("group", 0, "velocity_direction", "count"),
         ("group", 0, "yaw_error_deg", "to"), ("group", 0, "yaw_error_deg", "distribution"), ("group", 0, "samples"),
         ("converged_below",), ("variant_sections",), ("extra_key",)]
leaf = st.one_of(st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.floats(), st.text(max_size=12),
                 st.sampled_from(["paper", "random", "log", "uniform", "../x.toml", "/etc/passwd", "", "x" * 2000]))
value = st.recursive(leaf, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
    st.sampled_from(["from", "to", "count", "values", "spacing", "distribution", "x"]), inner, max_size=3),
    max_leaves=8)


@FUZZ
@given(edits=st.lists(st.tuples(st.sampled_from(PATHS), value), min_size=1, max_size=3))
def test_fuzz_the_spec(tmp_path_factory, edits):
    """A valid spec with a few values replaced by anything TOML holds: a Spec, or a SpecError of one short line."""
    require_campaign_extra()
    import copy
    from fxtsym.campaigns.spec import Spec, SpecError, load_spec
    data = copy.deepcopy(BASE)
    for path, v in edits:
        d = data
        try:
            for k in path[:-1]:
                d = d[k]
            d[path[-1]] = v
        except (KeyError, IndexError, TypeError):
            continue
    text = "\n".join(f"{json.dumps(k)} = {_toml(v)}" for k, v in data.items()) + "\n"
    p = tmp_path_factory.mktemp("spec") / "s.toml"
    p.write_text(text)
    try:
        spec = load_spec(p)
    except SpecError as exc:
        msg = str(exc)
        assert "\n" not in msg and len(msg) < 600, msg[:800]
        return
    assert isinstance(spec, Spec) and spec.n_flights >= 1
