"""fxtsym.sim.metrics on hand-made signals whose every metric is known in closed form."""
import math

import numpy as np
import pytest

from fxtsym.quadrotor import controller as C
from fxtsym.sim.engine import LogLayout, SimResult
from fxtsym.sim.metrics import claims_table, metrics, settle_time

DT = 1e-3
N = 6000                                   # 6 s
T = np.arange(N) * DT
U = np.array([0.6, 0.0, 0.8])              # |e_p| is spread over two axes: a norm over the wrong axis shows


def _set(cmd, name, values):
    i = 0
    for n, k in C.LAYOUT["command"]:
        if n == name:
            cmd[:, i:i + k] = np.asarray(values).reshape(N, k)
            return
        i += k
    raise KeyError(name)


def make_result(**over):
    """A run whose |e_p| is 0.1 m until 0.5 s, 0.03 m until 1.5 s, 8 mm after, with one 12 mm spike at t = 2.2 s;
    e_v = -d1 + r with |r| = 2 mm from 3.5 s on; thrust 40 + 2 sin(2 pi t); a roll tilt 0.3 sin^2(pi t/6);
    an attitude error angle a(t) = 0.2 exp(-t)."""
    nep = np.where(T < 0.5, 0.1, np.where(T < 1.5, 0.03, 0.008))
    nep[T.searchsorted(2.2)] = 0.012
    e_p = nep[:, None] * U
    d1 = np.column_stack([0.1 * np.sin(T), 0.1 * np.cos(0.5 * T), -0.1 * np.sin(1.5 * T)])
    r = np.where(T[:, None] >= 3.5, np.array([0.0012, -0.0016, 0.0]), np.array([0.05, 0.0, 0.0]))
    e_v = -d1 + r
    thrust = 40 + 2 * np.sin(2 * np.pi * T)
    torque = np.column_stack([0.01 * np.cos(2 * np.pi * T), np.zeros(N), np.full(N, -0.02)])
    a = 0.2 * np.exp(-T)
    q_e = np.column_stack([np.cos(a / 2), np.zeros(N), np.sin(a / 2), np.zeros(N)])
    tilt = 0.3 * np.sin(np.pi * T / 6) ** 2
    x = np.zeros((N, 13))
    x[:, 6] = np.cos(tilt / 2)
    x[:, 7] = np.sin(tilt / 2)
    lay = LogLayout(13, tuple(C.LAYOUT["command"]), 11)
    cmd = np.zeros((N, lay.nc))
    for name, v in (("e_p", e_p), ("e_v", e_v), ("thrust", thrust), ("torque", torque), ("q_e", q_e)):
        _set(cmd, name, v)
    kw = dict(t=T, x=x, command=cmd, setpoint=np.zeros((N, 11)), d1=d1, x_final=x[-1], dt=DT, h=1e-4,
              backend="casadi", law="derived", wall_s=1.0, layout=lay)
    kw.update(over)
    return SimResult(**kw), dict(nep=nep, thrust=thrust, torque=torque, a=a, tilt=tilt)


def test_tracking_times_are_the_known_crossings():
    m = metrics(make_result()[0])
    assert m["t_track_1cm"] == pytest.approx(2.201, abs=1e-12)     # after the 12 mm spike at 2.2 s
    assert m["t_track_5cm"] == pytest.approx(0.5, abs=1e-12)       # 0.1 m until 0.5 s
    assert m["position_settle_5pct_s"] is None                     # 5% of the 0.1 m peak is 5 mm: never below
    r, s = make_result()
    cmd = r.command.copy()
    _set(cmd, "e_p", np.where(T[:, None] < 4.2, s["nep"][:, None], 0.004) * U)
    m = metrics(make_result(command=cmd)[0])
    assert m["position_settle_5pct_s"] == pytest.approx(4.2, abs=1e-12)
    assert m["t_track_1cm"] == pytest.approx(2.201, abs=1e-12)


def test_velocity_and_position_statistics_of_the_last_two_seconds():
    m = metrics(make_result()[0])
    assert m["ev_plus_d1_rms"] == pytest.approx(0.002, rel=1e-12)
    last = T >= T[-1] - 2.0
    d1 = np.column_stack([0.1 * np.sin(T), 0.1 * np.cos(0.5 * T), -0.1 * np.sin(1.5 * T)])[last]
    ev = -d1 + np.array([0.0012, -0.0016, 0.0])
    assert m["ev_rms_last2s"] == pytest.approx(math.sqrt(np.mean(np.sum(ev**2, axis=1))), rel=1e-12)
    assert m["ep_rms_last2s"] == pytest.approx(0.008, rel=1e-12)
    assert m["ep_max_last2s"] == pytest.approx(0.008, rel=1e-12)
    assert m["ep_rms_after_3s"] == pytest.approx(0.008, rel=1e-12)


def test_command_statistics():
    m = metrics(make_result()[0])
    assert m["peak_thrust"] == pytest.approx(42.0, abs=1e-5)
    assert m["min_thrust"] == pytest.approx(38.0, abs=1e-5)
    # six whole periods of 40 + 2 sin: mean square 1600 + 2
    assert m["rms_thrust"] == pytest.approx(math.sqrt(1602.0), rel=1e-9)
    # total variation of 2 sin(2 pi t) over 6 periods = 6 * 8, per second of the 6 s run
    # (the run's last sample is t = 5.999 s, so the last 1 ms of the sixth period is missing)
    assert m["thrust_tv_per_s"] == pytest.approx((48.0 - 2 * abs(math.sin(2 * math.pi * T[-1]))) / 6.0, rel=1e-9)
    assert m["peak_torque"] == pytest.approx(0.02, rel=1e-12)
    # |torque|^2 = 1e-4 cos^2 + 4e-4: mean 0.5e-4 + 4e-4
    assert m["rms_torque"] == pytest.approx(math.sqrt(4.5e-4), rel=1e-9)
    # total variation: the x component only (6 periods * 4 * 0.01)
    assert m["torque_tv_per_s"] == pytest.approx(0.24 / 6.0, rel=1e-5)


def test_attitude_metrics():
    r, s = make_result()
    m = metrics(r)
    assert m["attitude_error_max_rad"] == pytest.approx(0.2, rel=1e-12)
    # 0.2 exp(-t) < 0.01 from t = ln 20 on
    assert m["attitude_settle_5pct_s"] == pytest.approx(math.ceil(math.log(20) / DT) * DT, abs=1.5 * DT)
    # the tilt's maximum 0.3 rad is reached at t = 3 s
    assert m["max_tilt_deg"] == pytest.approx(math.degrees(0.3), rel=1e-9)


def test_run_facts_and_flags():
    r, _ = make_result()
    m = metrics(r)
    assert not m["nan"] and not m["diverged"]
    assert m["simulated_s"] == pytest.approx(6.0, rel=1e-12)
    assert m["control_rate_hz"] == pytest.approx(1000.0) and m["integration_step_s"] == 1e-4
    assert m["rotor_saturation_fraction"] is None and m["authority_limited_fraction"] is None
    x = r.x.copy()
    x[10, 3] = np.nan
    assert metrics(make_result(x=x)[0])["nan"]
    cmd = r.command.copy()
    cmd[5, 0] = np.inf
    assert metrics(make_result(command=cmd)[0])["nan"]
    assert metrics(make_result(diverged=True, message="diverged at t = 1 s")[0])["nan"]


def test_never_tracked_is_none():
    r, s = make_result()
    cmd = r.command.copy()
    _set(cmd, "e_p", np.where(T[:, None] < 5.999, 0.005, 0.02) * U)      # the last sample is above 1 cm
    m = metrics(make_result(command=cmd)[0])
    assert m["t_track_1cm"] is None and m["t_track_5cm"] == 0.0
    assert "never" in claims_table(m) and "does not hold" in claims_table(m)


def test_claims_table_reports_the_measured_values():
    m = metrics(make_result()[0])
    tab = claims_table(m)
    assert "| Tracking in under 3 s (|e_p| stays < 1 cm after) | 2.201 s | holds |" in tab
    assert "| Tracking in under 3 s (|e_p| stays < 5 cm after) | 0.5 s | holds |" in tab


def test_settle_time_threshold_is_strict():
    t = np.arange(5.0)
    assert settle_time(t, [2.0, 1.0, 0.5, 0.5, 0.5], 1.0) == 2.0        # err < thr, not <=
    assert settle_time(t, [2.0, 0.5, 1.0, 0.5, 0.5], 1.0) == 3.0
    assert settle_time(t, [0.5, 0.5, 0.5, 0.5, 1.0], 1.0) is None
    assert settle_time(t, [], 1.0) is None
    assert settle_time(t + 7.0, [0.1] * 5, 1.0) == 7.0                 # the first sample's time, not 0


def test_claims_table_rows():
    m = metrics(make_result()[0])
    base = claims_table(m).splitlines()
    m.update(attitude_time_constant_s=0.05, position_time_constant_s=0.4, attitude_faster=True)
    rows = claims_table(m).splitlines()
    ev = f"{m['ev_rms_last2s']:.4g}"
    assert rows == [
        "| claim | measured | verdict |",
        "|---|---|---|",
        "| Tracking in under 3 s (|e_p| stays < 1 cm after) | 2.201 s | holds |",
        "| Tracking in under 3 s (|e_p| stays < 5 cm after) | 0.5 s | holds |",
        "| RMS |e_p| after 3 s / largest tilt | 0.008 m / 17.19 deg |  |",
        f"| e_v tends to -d1: RMS |e_v + d1| over the last 2 s | 0.002 m/s | (RMS |e_v| = {ev} m/s, |d1| ~ 0.1 m/s) |",
        "| Attitude faster than position (time to 1/e after a 0.1 rad tilt / a 0.1 m offset at hover) | attitude 0.05 s, "
        "position 0.4 s | holds |",
        "| Peak / RMS thrust | 42 N / 40.02 N |  |",
        "| Peak / RMS torque | 0.02 N m / 0.02121 N m |  |",
        "| Chattering: total variation per second | thrust 7.998 N/s, torque 0.04 N m/s |  |",
        "| NaN or divergence | no |  |",
    ]
    assert base[6] == ("| Attitude faster than position (time to 1/e after a 0.1 rad tilt / a 0.1 m offset at hover) | "
                       "attitude never, position never | not measured |")
    m.update(attitude_faster=False, nan=True, message="diverged at t = 1 s")
    rows = claims_table(m).splitlines()
    assert rows[6].endswith("| does not hold |") and rows[-1] == "| NaN or divergence | yes | diverged at t = 1 s |"
    m.update(rotor_saturation_fraction=0.25, peak_rotor_thrust=12.5)
    assert claims_table(m).splitlines()[-2] == "| Rotors: share of periods the mixer clipped / peak rotor thrust | 0.25 / 12.5 N |  |"


def test_runs_with_no_sample_or_one_sample():
    r, _ = make_result()
    lay = r.layout
    empty = SimResult(t=np.zeros(0), x=np.zeros((0, 13)), command=np.zeros((0, lay.nc)), setpoint=np.zeros((0, 11)),
                      d1=np.zeros((0, 3)), x_final=r.x[0], dt=DT, h=1e-4, backend="c", law="derived", wall_s=0.0,
                      diverged=True, message="diverged at t = 0 s", layout=lay)
    m = metrics(empty)
    for k in ("t_track_1cm", "t_track_5cm", "ev_plus_d1_rms", "peak_thrust", "rms_thrust", "rms_torque",
              "thrust_tv_per_s", "torque_tv_per_s", "ep_rms_after_3s", "max_tilt_deg", "attitude_settle_5pct_s"):
        assert m[k] is None, k
    assert m["nan"] and m["simulated_s"] == 0.0
    one = SimResult(t=r.t[:1], x=r.x[:1], command=r.command[:1], setpoint=r.setpoint[:1], d1=r.d1[:1], x_final=r.x[1],
                    dt=DT, h=1e-4, backend="c", law="derived", wall_s=0.0, layout=lay)
    m = metrics(one)
    assert m["thrust_tv_per_s"] is None and m["torque_tv_per_s"] is None
    assert m["peak_thrust"] == pytest.approx(40.0) and m["simulated_s"] == pytest.approx(DT)
