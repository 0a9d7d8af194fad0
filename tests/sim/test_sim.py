"""The closed-loop simulator: backends agree, python-control interop agrees, divergence and bad input."""
import json
import math
import subprocess
import sys
from pathlib import Path

import control as ct
import numpy as np
import pytest

from fxtsym import scenarios as scenario
from fxtsym.sim.run import run_simulation
from fxtsym.core.errors import InputError
from fxtsym.sim import artifacts as A, engine as E, interop as I
from fxtsym.sim.metrics import metrics, settle_time

from conftest import require_tool

REPO = Path(__file__).resolve().parents[2]
GEN = REPO / "generated"
SCN = scenario.load()


@pytest.fixture(scope="module")
def art():
    return A.load_artifacts(GEN)


def test_backends_agree(art):
    require_tool("gcc", "gcc")
    rc = E.simulate(SCN, art, backend="c", duration=2.0)
    rp = E.simulate(SCN, art, backend="casadi", duration=2.0)
    assert rc.t.size == rp.t.size == 2000
    # both evaluate the same generated operations in the same order: measured 7e-15 (state), 1e-15 (command)
    assert np.abs(rc.x - rp.x).max() <= 1e-11
    assert np.abs(rc.command - rp.command).max() <= 1e-11 * max(1.0, np.abs(rp.command).max())
    assert not rc.diverged and np.all(rc.status == 0)


def test_python_control_interconnect_agrees(art):
    sys_ = I.closed_loop(SCN, art)
    n = 150
    T = np.arange(n + 1) / SCN.simulation.control_rate
    resp = ct.input_output_response(sys_, T, 0, X0=I.initial_state(SCN, art))
    r = E.simulate(SCN, art, backend="casadi", duration=n / SCN.simulation.control_rate)
    Y = np.asarray(resp.outputs).T
    assert np.abs(Y[:n] - r.x).max() <= 1e-13          # measured 1.1e-16: the same Functions, called in a loop
    assert np.abs(Y[n] - r.x_final).max() <= 1e-13


def test_tracking_metrics_on_a_short_run(art):
    """The logged e_p is p - p_d of the logged state and setpoint, t_track_1cm is where its norm last reaches
    1 cm (recomputed here from the state), and the paper's claim (under 3 s) holds on it."""
    r = E.simulate(SCN, art, backend="casadi", duration=4.0)
    m = metrics(r)
    ep = r.x[:, 0:3] - r.setpoint[:, 0:3]
    np.testing.assert_allclose(r.cmd("e_p"), ep, rtol=0, atol=1e-15)
    n = np.linalg.norm(ep, axis=1)
    for thr, key in ((0.01, "t_track_1cm"), (0.05, "t_track_5cm")):
        last = np.flatnonzero(n >= thr)[-1]
        assert m[key] == r.t[last + 1] and n[last + 1:].max() < thr
    assert m["t_track_1cm"] < 3.0 and not m["nan"]


def test_divergence_stops_with_time_and_state_and_keeps_results(tmp_path):
    require_tool("gcc", "gcc")
    text = scenario.default_path().read_text().replace("control_rate = 1000.0", "control_rate = 100.0")
    p = tmp_path / "slow.toml"
    p.write_text(text)
    out = tmp_path / "out"
    m = run_simulation(p, out, backend="c", generated=GEN, progress=False, step_check=False)
    assert m["diverged"] and "diverged at t = " in m["message"] and "p = [" in m["message"]
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["diverged"] is True
    data = np.load(out / "trajectory.npz")["data"]
    assert data.shape[0] >= 5 and np.all(np.isfinite(data[:-1, 1:14]))
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "simulate", "--scenario", str(p), "--out",
                        str(tmp_path / "o2"), "--generated", str(GEN), "--quiet", "--no-step-check"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "diverged at t =" in r.stdout


@pytest.mark.parametrize("kw", [{"duration": 0.0}, {"duration": -1.0}, {"h": 0.0}, {"h": float("nan")},
                                {"control_rate": -5.0}, {"h": 3e-4}])
def test_bad_duration_or_step_is_refused(art, kw):
    with pytest.raises(InputError):
        E.simulate(SCN, art, backend="casadi", **kw)


def test_cli_refuses_nonpositive_duration(tmp_path):
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "simulate", "--duration", "-2", "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "duration" in r.stderr and "Traceback" not in r.stderr


def test_settle_time():
    t = np.arange(6.0)
    assert settle_time(t, [5, 3, 0.5, 2, 0.1, 0.1], 1.0) == 4.0
    assert settle_time(t, [5, 3, 0.5, 0.2, 0.1, 2], 1.0) is None
    assert settle_time(t, [0.1] * 6, 1.0) == 0.0
    assert math.isclose(settle_time(t, [2, 0.5, 0.5, 0.5, 0.5, 0.5], 1.0), 1.0)
