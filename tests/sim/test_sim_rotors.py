"""The simulator with rotors, motor lag, noise and wind, and the practical variant flown through generated code."""
import dataclasses
import math

import numpy as np
import pytest

from conftest import require_tool
from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.sim import engine as E
from fxtsym.sim import model as M
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.metrics import metrics

PRAC_PATH = S.shipped("paper_vehicle_practical")
PRAC = S.load(PRAC_PATH)


@pytest.fixture(scope="module")
def art(tmp_path_factory):
    out = tmp_path_factory.mktemp("prac_sim") / "generated"
    generate(out, PRAC_PATH)
    return load_artifacts(out)


def test_practical_scenario_tracks_with_rotors_and_lag(art):
    require_tool("gcc", "gcc")
    r = E.simulate(PRAC, art, backend="c")
    m = metrics(r)
    assert not m["diverged"] and np.all(r.status == 0)
    assert m["t_track_5cm"] is not None and m["t_track_5cm"] <= 3.0
    assert m["ep_rms_after_3s"] <= 0.005
    f = r.rotor_cmd("rotor_thrust")
    ro = PRAC.vehicle.rotors
    assert f.min() >= ro.thrust_min and f.max() <= ro.thrust_max
    # the actual rotor thrusts lag the commands: after a step they are strictly between
    assert r.rotor_state is not None and np.abs(r.rotor_state[1:] - f[:-1]).max() > 0


def test_backends_agree_with_noise_and_wind(art):
    require_tool("gcc", "gcc")
    scn = dataclasses.replace(PRAC, simulation=dataclasses.replace(
        PRAC.simulation, noise=S.model.Noise(p=0.002, v=0.01, q=0.003, omega=0.01, seed=5),
        wind=S.model.Wind(velocity=(S.T * 0 + 1, S.T * 0, S.T * 0), drag=0.2)))
    rc = E.simulate(scn, art, backend="c", duration=1.0)
    rp = E.simulate(scn, art, backend="casadi", duration=1.0)
    assert rc.t.size == rp.t.size == 500
    assert np.abs(rc.x - rp.x).max() <= 1e-9 and np.abs(rc.rotor_state - rp.rotor_state).max() <= 1e-8
    r0 = E.simulate(PRAC, art, backend="c", duration=1.0)
    assert np.abs(r0.x - rc.x).max() > 1e-4                  # noise and wind do act
    r2 = E.simulate(scn, art, backend="c", duration=1.0)
    assert np.array_equal(r2.x, rc.x)                         # seeded: the same run twice


def test_noise_samples_have_the_stated_deviations_and_do_not_depend_on_chunking():
    scn = dataclasses.replace(PRAC, simulation=dataclasses.replace(
        PRAC.simulation, noise=S.model.Noise(p=0.01, v=0.02, q=0.03, omega=0.04, seed=9)))
    z = M.noise_samples(scn, 0, 20000)
    sd = z.std(axis=0)
    np.testing.assert_allclose(sd, np.repeat([0.01, 0.02, 0.03, 0.04], 3), rtol=0.03)
    assert np.abs(z.mean(axis=0)).max() < 4 * 0.04 / math.sqrt(20000)
    np.testing.assert_array_equal(M.noise_samples(scn, 1234, 100), z[1234:1334])
    assert M.noise_samples(PRAC, 0, 10) is None


def test_motor_lag_is_a_first_order_lag():
    """Constant rotor commands, vehicle level at rest: each rotor thrust follows f_c + (f0 - f_c) exp(-t/tau),
    and the vertical velocity is the integral of (sum f)/m - g (both in closed form)."""
    scn = S.replace(PRAC, disturbances={"d1": (0, 0, 0), "d2": (0, 0, 0), "d3": (0, 0, 0)})
    rk4 = M.rk4_step_function(scn)
    tau, m, g = PRAC.vehicle.rotors.time_constant, PRAC.vehicle.mass, PRAC.vehicle.gravity
    f0 = m * g / 4
    fc = np.array([12.0, 12.0, 12.0, 12.0])                 # equal: no torque, pure climb
    x = np.concatenate([[0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0], [f0] * 4])
    h, n = 1e-4, 1000
    d = np.zeros(M.ND)
    for _ in range(n):
        x = np.array(rk4(x, fc, d, d, d, h)).ravel()
    t = n * h
    f_exact = fc + (f0 - fc) * math.exp(-t / tau)
    np.testing.assert_allclose(x[13:17], f_exact, rtol=1e-12)
    # v_z(t) = int_0^t (4 f(s)/m - g) ds
    vz = (4 * fc[0] / m - g) * t + 4 * (f0 - fc[0]) / m * tau * (1 - math.exp(-t / tau))
    assert x[5] == pytest.approx(vz, rel=1e-9)
    assert np.abs(x[[0, 1, 3, 4, 10, 11, 12]]).max() < 1e-15


def test_quadratic_drag_against_its_formula():
    scn = dataclasses.replace(PRAC, simulation=dataclasses.replace(
        PRAC.simulation, wind=S.model.Wind(velocity=(S.T * 0 + 2, S.T * 0, S.T * 0), drag=0.3)))
    scn = S.replace(scn, disturbances={"d1": (0, 0, 0), "d2": (0, 0, 0), "d3": (0, 0, 0)})
    rk4 = M.rk4_step_function(scn)
    f0 = PRAC.vehicle.mass * PRAC.vehicle.gravity / 4
    v = np.array([0.5, -1.0, 0.2])
    x = np.concatenate([[0, 0, 0], v, [1, 0, 0, 0], [0, 0, 0], [f0] * 4])
    d = np.zeros(M.ND)
    d[9:12] = [2.0, 0, 0]
    h = 1e-7
    xn = np.array(rk4(x, [f0] * 4, d, d, d, h)).ravel()
    vdot = (xn[3:6] - v) / h
    va = v - [2.0, 0, 0]
    expected = -0.3 / PRAC.vehicle.mass * np.linalg.norm(va) * va
    np.testing.assert_allclose(vdot, expected, rtol=1e-5, atol=1e-8)


def test_a_paper_artifact_refuses_a_rotor_scenario():
    with pytest.raises(Exception, match="does not match scenario"):
        E.simulate(PRAC, load_artifacts(S.default_path().parents[2] / "generated"), backend="casadi", duration=0.01)


def test_simulate_writes_the_rotor_metrics_and_figure(art, tmp_path):
    require_tool("gcc", "gcc")
    from fxtsym.sim.run import run_simulation
    m = run_simulation(PRAC_PATH, tmp_path / "o", backend="c", duration=2.0, generated=art.folder, progress=False,
                       step_check=False)
    assert "rotors.png" in m["figures"] and (tmp_path / "o" / "rotors.png").is_file()
    for k in ("rotor_saturation_fraction", "peak_rotor_thrust", "ep_rms_after_3s", "max_tilt_deg",
              "authority_limited_fraction"):
        assert k in m
    assert m["variant"] == "practical" and 0 <= m["rotor_saturation_fraction"] <= 1
    cols = list(np.load(tmp_path / "o" / "trajectory.npz")["columns"])
    assert "mix_rotor_thrust_0" in cols and "x_rotor_thrust_3" in cols and "demand_0" in cols


def test_authority_limited_fraction_in_chunks_is_its_definition(art):
    """The share of periods whose commanded wrench (thrust, torque) differs from the demand of the law (before the
    limits of P4/P8), computed from the logged columns here, equals the metric accumulated in any chunking; from a
    3.6 m error the limits act in some periods but not all, so a count that kept only the last chunk would differ."""
    from fxtsym.sim.metrics import Accumulator, log_of
    scn = S.replace(PRAC, initial={"p": (3.0, -2.0, 1.0)})
    r = E.simulate(scn, art, backend="casadi", duration=1.5)
    demand = r.cmd("demand")
    w = np.column_stack([r.cmd("thrust"), r.cmd("torque")])
    limited = np.abs(demand - w).max(axis=1) > 1e-9 * np.maximum(1.0, np.abs(demand).max(axis=1))
    want = limited.sum() / limited.size
    assert 0.05 < want < 0.95
    assert metrics(r)["authority_limited_fraction"] == want
    log = log_of(r)
    rng = np.random.default_rng(4)
    for _ in range(3):
        acc = Accumulator(r.dt, r.layout, r.variant)
        cuts = np.sort(rng.choice(np.arange(1, log.shape[1]), size=12, replace=False))
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, log.shape[1]]):
            acc.add(log[:, a:b])
        res = acc.result(h=r.h)
        assert res["authority_limited_fraction"] == want and res["diverged"] is False
