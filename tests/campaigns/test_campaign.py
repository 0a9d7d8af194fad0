"""``fxtsym campaign`` on a real Dask LocalCluster (no mock).

A reduced spec (14 samples x the three variants on the paper's vehicle with rotors, 3.5 s flights) is
flown once through the command line (module fixture) and then:

* again with 1 worker instead of 2: the same rows, bit for bit;
* rows are what the public simulator API gives for the same inputs (``scenarios.replace`` +
  ``sim.engine.simulate``, with the controller's mass and inertia scaled by hand in its parameter
  vector; the settling times and RMS by the full-array formulas on the true error), including model
  mismatch, noise, disturbance scale and control rate;
* resumed after parts were lost: only the missing flights fly, the table is the same;
* on an existing scheduler (a LocalCluster the test starts) with a worker killed by PID during the run:
  every flight still finishes, with the same rows; a flight that kills its worker at every attempt is
  recorded as failed with the reason, the others are unaffected;
* interrupted by SIGINT (Ctrl-C): exit 130, the finished rows are kept (parts and flights.parquet), the
  message says how to resume, no worker process survives, and the rerun finishes the rest.
"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, require_campaign_extra, require_tool

pytestmark = pytest.mark.dask            # every test here starts a Dask LocalCluster (the `make test-fast` tier leaves it out)

CLI = [sys.executable, "-m", "fxtsym.cli"]

SPEC = '''name = "reduced"
scenario = "paper_vehicle_practical"
variants = ["paper", "practical", "geometric"]
seed = 11
duration = 3.5
converged_below = 0.1
converged_within = 3.0

[variant_sections]
geometric = "paper_vehicle_geometric"

[[group]]
name = "position"
position_error = { from = 0.01, to = 3.0, count = 3, spacing = "log" }
position_direction = { count = 2 }

[[group]]
name = "other"
samples = 2
velocity_error = { from = 0.0, to = 5.0, distribution = "uniform" }
velocity_direction = "random"
tilt_deg = 60
mass_error_pct = { values = [-15, 15] }
inertia_error_pct = 20
disturbance_scale = 2.0
noise_p = 0.002
noise_omega = 0.01
control_rate = { values = [250, 500] }
'''
N_FLIGHTS = (3 * 2 + 2 * 2 * 2) * 3


def _table(out):
    import pyarrow.parquet as pq
    return pq.read_table(Path(out) / "flights.parquet")


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The reduced campaign through the command line, 2 workers, from an empty working folder."""
    require_tool("gcc", "gcc")
    require_campaign_extra()
    d = tmp_path_factory.mktemp("campaign")
    spec = d / "reduced.toml"
    spec.write_text(SPEC)
    cwd = d / "cwd"
    cwd.mkdir()
    r = subprocess.run(CLI + ["campaign", "--spec", str(spec), "--out", str(d / "a"), "--workers", "2"],
                       capture_output=True, text=True, cwd=cwd, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return {"dir": d, "spec": spec, "out": d / "a", "stdout": r.stdout, "stderr": r.stderr, "cwd": cwd}


def test_command_writes_rows_report_and_nothing_else(flown):
    out = flown["out"]
    assert list(flown["cwd"].iterdir()) == [], "the command wrote into the working folder"
    assert "Traceback" not in flown["stderr"]
    assert "flight/s" not in flown["stderr"] and "%|" not in flown["stderr"], "a progress bar without a terminal"
    tbl = _table(out)
    assert tbl.num_rows == N_FLIGHTS
    rows = tbl.to_pylist()
    assert {(r["variant"], r["index"]) for r in rows} == {(v, i) for v in ("paper", "practical", "geometric")
                                                          for i in range(14)}
    assert all(r["status"] == "ok" for r in rows), [r["failure_reason"] for r in rows if r["status"] != "ok"]
    c = json.loads((out / "campaign.json").read_text())
    assert c["state"] == "finished" and c["flights_finished"] == N_FLIGHTS and c["flown_this_run"] == N_FLIGHTS
    rep = (out / "report.md").read_text()
    for heading in ("## Answers", "## Success rate per variant and per region", "## Settling time against the "
                    "initial error", "## Region of convergence", "## The same flights side by side"):
        assert heading in rep
    for fig in ("fig_settling.png", "fig_success_position.png", "fig_success_other.png", "fig_side_by_side.png",
                "fig_tracking.png"):
        assert (out / fig).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", fig
    assert not (out / "trajectories").exists()
    for v in ("paper", "practical", "geometric"):
        assert (out / "generated" / v / "manifest.json").is_file()
        assert f'variant = "{v}"' in (out / "scenarios" / f"{v}.toml").read_text()
    assert "flights finished" in flown["stdout"] and "practical" in flown["stdout"]


def test_same_rows_whatever_the_number_of_workers(flown, tmp_path):
    """1 worker instead of 2, and the trajectories kept: the same rows."""
    from fxtsym.campaigns.run import run_campaign
    s = run_campaign(flown["spec"], tmp_path / "b", workers=1, report=False, progress=False, keep_trajectories=True)
    assert s["flown_this_run"] == N_FLIGHTS
    assert _table(tmp_path / "b").equals(_table(flown["out"]))
    trajs = sorted((tmp_path / "b" / "trajectories").glob("*.npz"))
    assert len(trajs) == N_FLIGHTS
    z = np.load(tmp_path / "b" / "trajectories" / "practical-0000004.npz")
    cols = list(z["columns"])
    row = next(r for r in _table(flown["out"]).to_pylist() if r["variant"] == "practical" and r["index"] == 4)
    t = z["data"][:, 0]
    assert np.allclose(np.diff(t), 0.01) and t[0] == 0.0                     # 100 Hz rows
    ep = np.linalg.norm(z["data"][:, [cols.index(f"e_p_{i}") for i in range(3)]], axis=1)
    assert abs(ep[0] - row["position_error"]) < 1e-9


def test_rows_equal_the_public_simulator_api(flown):
    """Each input reaches the flight: the rows equal simulate() + metrics() on the same inputs."""
    from fxtsym import scenarios as S
    from fxtsym.baselines import controller_for
    from fxtsym.campaigns.samples import initial_state, reference_at_zero
    from fxtsym.scenarios.model import Noise
    from fxtsym.sim.artifacts import load_artifacts
    from fxtsym.sim.engine import simulate
    from fxtsym.sim.metrics import metrics, settle_time
    out = flown["out"]
    rows = _table(out).to_pylist()
    picks = [r for r in rows if (r["group"] == "other" and r["variant"] in ("practical", "geometric"))
             or (r["group"] == "position" and r["index"] == 4 and r["variant"] == "practical")]
    assert len(picks) == 17
    for r in picks:
        scn = S.load(out / "scenarios" / f"{r['variant']}.toml")
        art = load_artifacts(out / "generated" / r["variant"])
        init = initial_state(reference_at_zero(scn), r)
        scn = S.replace(scn, initial=init, simulation={"noise": Noise(p=r["noise_p"], v=r["noise_v"], q=r["noise_q"],
                                                                         omega=r["noise_omega"], seed=r["seed"])})
        P = np.array(controller_for(scn).params_vector(scn))
        names = [n for n, k in art.fields("params") for _ in range(k)]
        P[[i for i, n in enumerate(names) if n == "mass"]] *= 1 + r["mass_error_pct"] / 100
        P[[i for i, n in enumerate(names) if n == "inertia"]] *= 1 + r["inertia_error_pct"] / 100
        res = simulate(scn, art, backend="c", control_rate=r["control_rate"], h=r["integration_step"], params=P,
                       disturbance_scale=r["disturbance_scale"])
        m = metrics(res)
        for k in ("peak_thrust", "peak_torque", "rotor_saturation_fraction", "max_tilt_deg"):
            assert r[k] == m[k], (r["variant"], r["index"], k, r[k], m[k])
        assert r["diverged"] == m["diverged"]
        # the true tracking error (plant minus reference), by the full-array formulas
        ep = np.linalg.norm(res.x[:, 0:3] - res.setpoint[:, 0:3], axis=1)
        for k, thr in (("t_track_1cm", 0.01), ("t_track_5cm", 0.05)):
            assert r[k] == settle_time(res.t, ep, thr), (r["variant"], r["index"], k)
        assert math.isclose(r["ep_rms_after_3s"], float(np.sqrt(np.mean(ep[res.t >= 3.0] ** 2))), rel_tol=1e-12)
        assert r["ep_max"] == float(ep.max()) and r["ep_final"] == float(ep[-1])
        if r["noise_p"] == 0:
            assert r["t_track_1cm"] == m["t_track_1cm"]                 # the controller's e_p is the true one
        else:
            assert np.abs(res.cmd("e_p") - (res.x[:, 0:3] - res.setpoint[:, 0:3])).max() > 1e-4
        if r["group"] == "other":
            assert r["control_rate"] in (250.0, 500.0) and r["mass_error_pct"] in (-15.0, 15.0)


def test_resume_flies_only_what_is_missing(flown, tmp_path):
    from fxtsym.campaigns.run import run_campaign
    c = tmp_path / "c"
    shutil.copytree(flown["out"], c)
    lost = sorted((c / "parts").iterdir())[::9]
    for p in lost:
        p.unlink()
    (c / "flights.parquet").unlink()
    s = run_campaign(flown["spec"], c, workers=2, report=False, progress=False)
    assert s["flown_this_run"] == len(lost) > 0 and s["skipped_this_run"] == N_FLIGHTS - len(lost)
    assert _table(c).equals(_table(flown["out"]))


def test_resume_refuses_another_campaign(flown, tmp_path):
    from fxtsym.campaigns.run import run_campaign
    from fxtsym.core.errors import InputError
    c = tmp_path / "c"
    shutil.copytree(flown["out"], c)
    other = tmp_path / "other.toml"
    other.write_text(SPEC.replace("seed = 11", "seed = 12"))
    with pytest.raises(InputError, match="holds the flights of another campaign"):
        run_campaign(other, c, report=False, progress=False)


def kill_own_worker_at_index_5(key, task):
    """A task function that SIGKILLs the worker running it for sample 5 of the practical variant (at every
    attempt)."""
    if task["index"] == 5 and task["variant"] == "practical":
        os.kill(os.getpid(), signal.SIGKILL)
    from fxtsym.campaigns.flight import fly
    return fly(key, task)


@pytest.fixture
def external_cluster(tmp_path):
    require_campaign_extra()
    import dask
    from distributed import LocalCluster
    with dask.config.set({"temporary-directory": str(tmp_path / "scratch"),
                          "distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                          silence_logs=50, memory_limit=0)
    try:
        yield cl
    finally:
        cl.close()


def test_a_killed_worker_loses_only_its_flight(flown, tmp_path, external_cluster):
    from fxtsym.campaigns.run import run_campaign
    killed = []

    def kill_one(done, client):
        if done == 3 and not killed:
            pids = client.run(os.getpid)
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    s = run_campaign(flown["spec"], tmp_path / "k", scheduler=external_cluster.scheduler_address, report=False,
                     progress=False, on_progress=kill_one)
    assert killed
    assert s["flights_finished"] == N_FLIGHTS and s["flights_failed"] == 0
    assert _table(tmp_path / "k").equals(_table(flown["out"]))


def test_a_flight_that_kills_every_worker_is_recorded_failed(flown, tmp_path, external_cluster):
    from fxtsym.campaigns.run import run_campaign
    s = run_campaign(flown["spec"], tmp_path / "p", scheduler=external_cluster.scheduler_address, report=False,
                     progress=False, fly=kill_own_worker_at_index_5)
    rows = _table(tmp_path / "p").to_pylist()
    bad = [r for r in rows if r["status"] != "ok"]
    assert [(r["variant"], r["index"]) for r in bad] == [("practical", 5)]
    assert "worker died" in bad[0]["failure_reason"], bad[0]["failure_reason"]
    assert s["flights_failed"] == 1 and s["flights_finished"] == N_FLIGHTS - 1
    ref = {(r["variant"], r["index"]): r for r in _table(flown["out"]).to_pylist()}
    assert all(r == ref[(r["variant"], r["index"])] for r in rows if r["status"] == "ok")
    assert [p.name for p in (tmp_path / "p" / "parts").glob("*.failed.json")] == ["practical-0000005.failed.json"]


def test_ctrl_c_keeps_finished_rows_and_says_how_to_resume(flown, tmp_path):
    import psutil
    spec = tmp_path / "long.toml"
    spec.write_text(SPEC.replace('name = "other"\nsamples = 2', 'name = "other"\nsamples = 15').replace(
        "duration = 3.5", "duration = 1.0").replace("converged_within = 3.0", "converged_within = 1.0"))
    total = 3 * (6 + 60)
    out = tmp_path / "i"
    proc = subprocess.Popen(CLI + ["campaign", "--spec", str(spec), "--out", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    end = time.monotonic() + 180
    children = []
    while time.monotonic() < end and proc.poll() is None:
        parts = out / "parts"
        if parts.is_dir() and len(list(parts.glob("*.json"))) >= 6:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()[1].decode()[-3000:]
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) >= 2
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    err = stderr.decode()
    assert proc.returncode == 130, err[-3000:]
    assert "Traceback" not in err
    last = [ln for ln in err.splitlines() if ln.strip()][-1]
    assert last.startswith("fxtsym campaign: interrupted: ") and f"resume with: fxtsym campaign --spec {spec}" in last
    gone, alive = psutil.wait_procs(children, timeout=10)
    assert not alive, [p.pid for p in alive]
    n_parts = len(list((out / "parts").glob("*.json")))
    tbl = _table(out)
    assert tbl.num_rows == n_parts and 6 <= n_parts < total
    c = json.loads((out / "campaign.json").read_text())
    assert c["partial"] is True and c["flights_finished"] == n_parts
    from fxtsym.campaigns.run import run_campaign
    s = run_campaign(spec, out, workers=2, report=False, progress=False)
    assert s["flown_this_run"] == total - n_parts and s["flights_finished"] == total
    first = {(r["variant"], r["index"]): r for r in tbl.to_pylist()}
    after = {(r["variant"], r["index"]): r for r in _table(out).to_pylist()}
    assert all(after[k] == v for k, v in first.items())


def test_cli_errors_are_one_line(tmp_path):
    require_campaign_extra()
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.replace("seed = 11", "seed = -3"))
    r = subprocess.run(CLI + ["campaign", "--spec", str(bad), "--out", str(tmp_path / "o")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [f"fxtsym campaign: error: {bad}: [seed] must be an integer in [0, 2^63), "
                                             f"got -3"]
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("x")
    good = tmp_path / "good.toml"
    good.write_text(SPEC)
    r = subprocess.run(CLI + ["campaign", "--spec", str(good), "--out", str(foreign)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "mine.txt" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in foreign.iterdir()) == ["mine.txt"]
    r = subprocess.run(CLI + ["campaign", "--spec", str(good), "--out", str(tmp_path / "o2"), "--workers", "0"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "at least 1 worker" in r.stderr
