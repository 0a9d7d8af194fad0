"""Streaming: the metrics computed on the fly from every
period equal the full-array formulas, the trajectory on disk is the decimated run, memory does
not grow with the duration, and an oversized output is refused up front with the estimate."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO, require_tool

from fxtsym import scenarios as scenario
from fxtsym.core.files import OutputFolder
from fxtsym.sim import artifacts as A, engine as E
from fxtsym.sim.metrics import Accumulator, _RelativeSettle, metrics
from fxtsym.sim.run import run_simulation
from fxtsym.sim.trajectory import TrajectoryLog

GEN = REPO / "generated"
SCN = scenario.load()


# --- the reference: the metrics as fxtsym 0.1.0 defined them, on whole arrays ----------------------

def ref_settle(t, err, thr):
    err = np.asarray(err)
    if err.size == 0 or not err[-1] < thr:
        return None
    above = np.flatnonzero(~(err < thr))
    return float(t[0]) if above.size == 0 else float(t[above[-1] + 1])


def ref_metrics(r):
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    t, nep = r.t, np.linalg.norm(r.cmd("e_p"), axis=1)
    last = t >= t[-1] - 2.0
    q = r.cmd("q_e")
    att = 2 * np.arcsin(np.clip(np.linalg.norm(q[:, 1:4], axis=1), 0, 1))
    thrust, torque = r.cmd("thrust"), r.cmd("torque")
    dur = float(t[-1] - t[0] + r.dt)
    return {
        "t_track_1cm": ref_settle(t, nep, 0.01), "t_track_5cm": ref_settle(t, nep, 0.05),
        "ev_plus_d1_rms": rms(np.linalg.norm(r.cmd("e_v")[last] + r.d1[last], axis=1)),
        "ev_rms_last2s": rms(np.linalg.norm(r.cmd("e_v")[last], axis=1)), "ep_rms_last2s": rms(nep[last]),
        "ep_max_last2s": float(nep[last].max()), "position_settle_5pct_s": ref_settle(t, nep, 0.05 * nep.max()),
        "attitude_settle_5pct_s": ref_settle(t, att, 0.05 * att.max()), "attitude_error_max_rad": float(att.max()),
        "peak_thrust": float(np.abs(thrust).max()), "rms_thrust": rms(thrust), "min_thrust": float(thrust.min()),
        "peak_torque": float(np.abs(torque).max()), "rms_torque": rms(np.linalg.norm(torque, axis=1)),
        "thrust_tv_per_s": float(np.abs(np.diff(thrust)).sum() / dur),
        "torque_tv_per_s": float(np.abs(np.diff(torque, axis=0)).sum() / dur), "simulated_s": dur,
    }


SUMS = {"rms_thrust", "rms_torque", "thrust_tv_per_s", "torque_tv_per_s"}


def _compare(m, ref):
    for k, v in ref.items():
        if k in SUMS:
            assert m[k] == pytest.approx(v, rel=1e-12, abs=0), k
        else:
            assert m[k] == v, (k, m[k], v)          # exactly: settle times, maxima, last-2-s values


@pytest.fixture(scope="module")
def run3():
    return E.simulate(SCN, A.load_artifacts(GEN), backend="casadi", duration=3.0)


def test_metrics_in_chunks_equal_the_full_array_formulas(run3):
    r = run3
    log = np.vstack([r.t[None, :], r.x.T, r.command.T, r.setpoint.T, r.d1.T])
    ref = ref_metrics(r)
    _compare(metrics(r), ref)
    rng = np.random.default_rng(1)
    for _ in range(5):
        acc = Accumulator(r.dt, r.layout)
        cuts = np.sort(rng.choice(np.arange(1, log.shape[1]), size=rng.integers(1, 40), replace=False))
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, log.shape[1]]):
            acc.add(log[:, a:b])
        _compare(acc.result(h=r.h), ref)


def test_relative_settle_is_exact_on_adversarial_signals():
    rng = np.random.default_rng(7)
    signals = [np.linspace(5, 0, 3000), np.linspace(0, 5, 3000), rng.random(3000), np.r_[rng.random(1000), np.zeros(5)],
               np.abs(np.sin(np.arange(3000) / 50.0)) * np.exp(-np.arange(3000) / 800.0), np.full(100, 2.0)]
    for err in signals:
        t = np.arange(err.size) * 1e-3 + 0.25
        for _ in range(4):
            rs = _RelativeSettle(0.05)
            cuts = np.sort(rng.choice(np.arange(1, err.size), size=rng.integers(1, 30), replace=False))
            for a, b in zip(np.r_[0, cuts], np.r_[cuts, err.size]):
                rs.add(t[a:b], err[a:b])
            want = ref_settle(t, err, 0.05 * err.max()) if err.max() > 0 else None
            assert rs.result() == want


def test_default_flight_keeps_its_metrics_and_the_log_is_the_decimated_run(tmp_path):
    require_tool("gcc", "gcc")
    art = A.load_artifacts(GEN)
    full = E.simulate(SCN, art, backend="c")                       # every period in memory
    m = run_simulation(None, tmp_path / "o", backend="c", generated=GEN, progress=False, figures_on=False)
    _compare(m, ref_metrics(full))
    assert round(m["t_track_1cm"], 3) == 1.483 and not m["diverged"]        # the before-stop check
    data = np.load(tmp_path / "o" / "trajectory.npz")["data"]
    want = np.column_stack([full.t, full.x, full.command, full.setpoint, full.d1])[::10]
    assert data.shape == want.shape and np.array_equal(data, want)
    h = m["rk4_step_halving"]
    half = E.simulate(SCN, art, backend="c", h=full.h / 2)
    assert h["max_position_diff_m"] == float(np.abs(full.x[:, 0:3] - half.x[:, 0:3]).max())
    assert h["max_position_diff_first_0.1s_m"] == float(np.abs(full.x[:100, 0:3] - half.x[:100, 0:3]).max())


def test_trajectory_log_streams_rows_of_the_stride(tmp_path):
    folder = OutputFolder(tmp_path / "f", "simulate")
    log = TrajectoryLog(folder, stride=7, csv=True)
    rows = np.arange(57 * 100, dtype=float).reshape(57, 100)
    for a, b in ((0, 13), (13, 14), (14, 80), (80, 100)):
        log.add(rows[:, a:b])
    assert log.close(np.arange(13.0)) == ["trajectory.npz", "trajectory.csv"]
    z = np.load(tmp_path / "f" / "trajectory.npz")
    assert np.array_equal(z["data"], rows[:, ::7].T) and np.array_equal(z["x_final"], np.arange(13.0))
    assert np.allclose(np.loadtxt(tmp_path / "f" / "trajectory.csv", delimiter=",", skiprows=1), rows[:, ::7].T)


RSS = r"""
import json, resource, sys
from fxtsym.cli import main
rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def _rss(tmp_path, duration, extra=()):
    out = tmp_path / f"o{duration}"
    r = subprocess.run([sys.executable, "-c", RSS, "simulate", "--duration", str(duration), "--out", str(out),
                        "--generated", str(GEN), "--quiet", "--no-figures", "--no-step-check", *extra],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_memory_does_not_grow_with_the_duration(tmp_path):
    """RSS of a 300 s flight against a 5 s one, in subprocesses: fxtsym 0.1.0 kept ~2 MB per simulated second."""
    require_tool("gcc", "gcc")
    short, long_ = _rss(tmp_path, 5), _rss(tmp_path, 300)
    assert short["rc"] == 0 and long_["rc"] == 0
    assert long_["rss_mb"] - short["rss_mb"] < 60, (short, long_)


def test_an_oversized_trajectory_is_refused_up_front_with_the_estimate(tmp_path):
    out = tmp_path / "big"
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "simulate", "--duration", "500", "--log-rate", "full",
                        "--max-output-mb", "50", "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip()
    assert "\n" not in line and "about 228 MB" in line and "--max-output-mb 50" in line
    assert not out.exists()
    assert math.isclose(500_000 * 57 * 8 / 1e6, 228, rel_tol=1e-3)


def test_stays_below_in_two_chunks_cut_anywhere():
    """The time after which err stays below thr, fed in two chunks cut at every position (including right after
    the last sample above thr, where the answer is the first time of the next chunk), against the definition:
    t[j + 1] for the last j with err[j] >= thr, t[0] if there is none, None if err ends above thr."""
    from fxtsym.sim.metrics import StaysBelow
    t = np.arange(12) * 0.1 + 2.0
    for err in (np.array([1, 1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.0]), np.zeros(12), np.r_[np.zeros(11), 1.0],
                np.r_[1.0, np.zeros(11)]):
        above = np.flatnonzero(err >= 0.5)
        want = None if err[-1] >= 0.5 else (float(t[above[-1] + 1]) if above.size else float(t[0]))
        for cut in range(1, 12):
            acc = StaysBelow(0.5)
            acc.add(t[:cut], err[:cut])
            acc.add(t[cut:], err[cut:])
            assert acc.result() == want, (err, cut)
