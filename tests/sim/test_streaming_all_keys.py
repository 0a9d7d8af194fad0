"""Every metric of a streamed (chunked) run equals its whole-run definition, for every key the run reports.

The flight is the practical variant on the paper's vehicle with rotors and motor lag, started 3 m off
so that the mixer saturates and the wrench limit P8 acts (so the rotor and authority metrics are not
trivially 0); 5 s, so that ``ep_rms_after_3s`` has samples.  The reference is written from each
metric's definition on whole arrays (NumPy and SciPy's rotations), independently of
:class:`fxtsym.sim.metrics.Accumulator`, and the accumulator is fed the same log cut at random places.
A key the accumulator reports that the reference does not define fails the test.
"""
import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import require_tool
from fxtsym import scenarios
from fxtsym.codegen import generate
from fxtsym.sim import engine
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.metrics import Accumulator, log_of

PATH = scenarios.shipped("paper_vehicle_practical")
METADATA = {"variant", "nan", "diverged", "message", "wall_s", "backend", "law", "control_rate_hz",
            "integration_step_s"}
SUMS = {"rms_thrust", "rms_torque", "thrust_tv_per_s", "torque_tv_per_s", "ep_rms_after_3s", "ev_plus_d1_rms",
        "ev_rms_last2s", "ep_rms_last2s", "rotor_saturation_fraction", "authority_limited_fraction"}


def settle(t, err, thr):
    err = np.asarray(err)
    if err.size == 0 or not err[-1] < thr:
        return None
    above = np.flatnonzero(~(err < thr))
    return float(t[0]) if above.size == 0 else float(t[above[-1] + 1])


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def reference(r):
    t, nep = r.t, np.linalg.norm(r.cmd("e_p"), axis=1)
    last = t >= t[-1] - 2.0
    q = r.cmd("q_e")
    att = 2 * np.arcsin(np.clip(np.linalg.norm(q[:, 1:4], axis=1), 0, 1))
    thrust, torque = r.cmd("thrust"), r.cmd("torque")
    dur = float(t[-1] - t[0] + r.dt)
    quat = r.x[:, 6:10]                                        # scalar first
    z_b = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).apply([0.0, 0.0, 1.0])
    tilt = np.degrees(np.arccos(np.clip(z_b[:, 2], -1.0, 1.0)))
    demand = r.cmd("demand")
    wrench = np.column_stack([thrust, torque])
    limited = np.abs(demand - wrench).max(axis=1) > 1e-9 * np.maximum(1.0, np.abs(demand).max(axis=1))
    return {
        "t_track_1cm": settle(t, nep, 0.01), "t_track_5cm": settle(t, nep, 0.05),
        "ev_plus_d1_rms": rms(np.linalg.norm(r.cmd("e_v")[last] + r.d1[last], axis=1)),
        "ev_rms_last2s": rms(np.linalg.norm(r.cmd("e_v")[last], axis=1)), "ep_rms_last2s": rms(nep[last]),
        "ep_max_last2s": float(nep[last].max()), "position_settle_5pct_s": settle(t, nep, 0.05 * nep.max()),
        "attitude_settle_5pct_s": settle(t, att, 0.05 * att.max()), "attitude_error_max_rad": float(att.max()),
        "peak_thrust": float(np.abs(thrust).max()), "rms_thrust": rms(thrust), "min_thrust": float(thrust.min()),
        "peak_torque": float(np.abs(torque).max()), "rms_torque": rms(np.linalg.norm(torque, axis=1)),
        "thrust_tv_per_s": float(np.abs(np.diff(thrust)).sum() / dur),
        "torque_tv_per_s": float(np.abs(np.diff(torque, axis=0)).sum() / dur), "simulated_s": dur,
        "ep_rms_after_3s": rms(nep[t >= 3.0]), "max_tilt_deg": float(tilt.max()),
        "rotor_saturation_fraction": float(np.mean(r.rotor_cmd("saturated") > 0.5)),
        "peak_rotor_thrust": float(r.rotor_cmd("rotor_thrust").max()),
        "authority_limited_fraction": float(np.mean(limited)),
    }


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    require_tool("gcc", "gcc")
    scn = scenarios.load(PATH)
    scn = dataclasses.replace(scn, initial=dataclasses.replace(scn.initial, p=(3.4, 0.55, -1.0)))
    out = tmp_path_factory.mktemp("stream_all") / "generated"
    generate(out, PATH)
    return engine.simulate(scn, load_artifacts(out), backend="c", duration=5.0)


def _compare(m, ref):
    for k, v in ref.items():
        if k in SUMS:
            assert m[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
        elif k == "max_tilt_deg":
            assert m[k] == pytest.approx(v, abs=1e-6), k       # acos of 1 - 2(q1^2 + q2^2) vs SciPy's rotation
        else:
            assert m[k] == v, (k, m[k], v)


def test_the_flight_exercises_the_rotor_and_authority_metrics(flight):
    ref = reference(flight)
    assert 0 < ref["rotor_saturation_fraction"] < 1 and 0 < ref["authority_limited_fraction"] < 1
    assert ref["max_tilt_deg"] > 5.0 and ref["t_track_5cm"] is not None


def test_every_key_streamed_in_random_chunks_equals_its_definition(flight):
    r = flight
    ref = reference(r)
    log = log_of(r)
    rng = np.random.default_rng(24)
    for trial in range(6):
        acc = Accumulator(r.dt, r.layout, r.variant)
        if trial == 0:
            cuts = np.arange(1, log.shape[1])                   # one period per chunk
        else:
            cuts = np.sort(rng.choice(np.arange(1, log.shape[1]), size=rng.integers(1, 60), replace=False))
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, log.shape[1]]):
            acc.add(log[:, a:b])
        m = acc.result(h=r.h)
        assert set(m) - METADATA == set(ref), f"keys without a reference: {sorted(set(m) - METADATA - set(ref))}"
        _compare(m, ref)
