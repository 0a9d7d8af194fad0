"""RotorPy integration (fxtsym.integrations.rotorpy, rotorpy_flight): conventions, quad_params, and three flights.

* ideal actuation (the wrench applied directly, RotorPy's rigid body and integrator) reproduces fxtsym's own
  simulator on the paper scenario: |e_p| within 1 mm over 10 s (and, as a control that the comparison can
  fail, not without the scenario's disturbances);
* the practical controller flies the paper's vehicle with RotorPy's rotor model (speed lag, limits): no
  divergence, |e_p| < 5 cm after 3 s;
* the paper's law on the same airframe diverges (reported: the flight's end and why are asserted and printed).

Needs the optional extra fxtsym[rotorpy]: skipped, naming it, without it; failing under CI.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO, require_module

require_module("rotorpy", "pip install 'fxtsym[rotorpy]' (rotorpy==3.0.0)")
os.environ.setdefault("MPLBACKEND", "Agg")

from scipy.spatial.transform import Rotation  # noqa: E402

from fxtsym import scenarios as S  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402
from fxtsym.integrations import load  # noqa: E402
from fxtsym.integrations import rotorpy as RP  # noqa: E402
from fxtsym.integrations.rotorpy_flight import fly, metrics_of  # noqa: E402
from fxtsym.quadrotor.rotors import allocation_numeric  # noqa: E402
from fxtsym.sim.artifacts import load_artifacts  # noqa: E402
from fxtsym.sim.engine import simulate  # noqa: E402

pytestmark = pytest.mark.rotorpy            # every test here flies in RotorPy (the `make test-fast` tier leaves it out)

GEN = REPO / "generated"
PRACTICAL = S.shipped("paper_vehicle_practical")


@pytest.fixture(scope="module")
def prac(tmp_path_factory):
    out = tmp_path_factory.mktemp("rp_practical") / "generated"
    generate(out, PRACTICAL)
    return S.load(PRACTICAL), load_artifacts(out)


@pytest.fixture(scope="module")
def paper_on_rotors(tmp_path_factory):
    d = tmp_path_factory.mktemp("rp_paper_rotors")
    p = d / "paper_on_rotors.toml"
    text = PRACTICAL.read_text()
    assert 'variant = "practical"' in text
    p.write_text(text.replace('variant = "practical"', 'variant = "paper"').replace(
        'name = "paper_vehicle_practical"', 'name = "paper_on_rotors"'))
    generate(d / "generated", p)
    return S.load(p), load_artifacts(d / "generated")


def _ep(log, lay):
    from fxtsym.sim.engine import _offset
    i, _ = _offset(lay.command, "e_p")
    return log[lay.slices()["command"]][i:i + 3]


# ----------------------------------------------------------------------------- conventions and parameters
def test_quaternion_and_frames_are_mapped():
    """RotorPy's [x, y, z, w] (SciPy's convention, body to world) becomes fxtsym's (w, x, y, z): the rotation
    matrices agree (SciPy as the reference), the body rates and positions pass unchanged."""
    ctl = load(GEN)
    c = RP.FxtsymController(ctl, abstraction="cmd_ctbm")
    rng = np.random.default_rng(2)
    for _ in range(20):
        rot = Rotation.from_rotvec(rng.standard_normal(3))
        state = {"x": rng.standard_normal(3), "v": rng.standard_normal(3), "q": rot.as_quat(),
                 "w": rng.standard_normal(3)}
        c._measure(state)
        q = ctl.meas.q
        w, x, y, z = q
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        assert np.allclose(R, rot.as_matrix(), atol=1e-12)
        assert np.array_equal(ctl.meas.p, state["x"]) and np.array_equal(ctl.meas.omega, state["w"])


def test_update_returns_the_plotter_keys_and_holds_the_command_between_control_instants():
    ctl = load(GEN)
    c = RP.FxtsymController(ctl, control_rate=500.0, abstraction="cmd_ctbm")
    flat = {"x": np.array([0.0, 0.0, 1.0]), "x_dot": np.zeros(3), "x_ddot": np.zeros(3), "yaw": 0.0, "yaw_dot": 0.0}
    state = {"x": np.array([0.0, 0.0, 0.9]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3)}
    outs = [c.update(k * 1e-3, state, flat) for k in range(6)]                  # RotorPy at 1 kHz
    for o in outs:
        assert {"cmd_q", "cmd_motor_speeds", "cmd_moment", "cmd_thrust", "cmd_w", "cmd_motor_thrusts"} <= set(o)
    assert ctl.time == pytest.approx(3 * 2e-3)                                   # stepped at 0, 2, 4 ms
    assert outs[0]["cmd_thrust"] == outs[1]["cmd_thrust"] != outs[2]["cmd_thrust"] == outs[3]["cmd_thrust"]
    assert outs[0]["cmd_thrust"] > 4.34 * 9.81                                  # below the setpoint: push up
    outs[0]["cmd_moment"][0] = 99.0                                             # RotorPy keeps the dicts
    assert outs[1]["cmd_moment"][0] != 99.0
    # level vehicle, level desired attitude (psi_d = 0): cmd_q is the identity
    assert np.allclose(outs[0]["cmd_q"], [0, 0, 0, 1], atol=1e-9)


def test_quad_params_from_a_scenario_and_back(prac):
    scn, _ = prac
    qp = RP.quad_params_from_scenario(scn)
    r = scn.vehicle.rotors
    assert qp["k_eta"] == r.k_f and qp["k_m"] == pytest.approx(r.c_tau_f * r.k_f) and qp["tau_m"] == r.time_constant
    assert qp["rotor_speed_max"] == pytest.approx(math.sqrt(r.thrust_max / r.k_f))
    back = RP.vehicle_from_quad_params(qp)
    v = back["vehicle"]
    assert v["mass"] == scn.vehicle.mass and v["inertia"] == [scn.vehicle.inertia[i][i] for i in range(3)]
    ro = v["rotors"]
    assert (ro["layout"], ro["spin"], ro["time_constant"]) == (r.layout, list(r.spin), r.time_constant)
    assert ro["arm"] == pytest.approx(r.arm) and ro["c_tau_f"] == pytest.approx(r.c_tau_f)
    assert ro["k_f"] * ro["omega_max"] ** 2 == pytest.approx(r.thrust_max)
    assert back["rotor_order"] == ["r1", "r2", "r3", "r4"] and back["not_represented"] == {}


@pytest.mark.parametrize("name", ["hummingbird_params", "crazyflie_params"])
def test_rotorpy_stock_airframes_become_scenarios_with_the_same_allocation(name, tmp_path):
    """RotorPy's own allocation matrix (f_to_TM of its Multirotor) equals fxtsym's for the converted vehicle,
    rotors matched in the returned order; the stock Crazyflie's inertia (Izz 1.05% over Ixx + Iyy) is accepted
    with a warning."""
    import importlib
    from rotorpy.vehicles.multirotor import Multirotor
    qp = importlib.import_module(f"rotorpy.vehicles.{name}").quad_params
    d = RP.vehicle_from_quad_params(qp)
    text = RP.replace_vehicle(PRACTICAL.read_text().replace("thrust_headroom = 0.2 ", "thrust_headroom = 0.05 "),
                              d["vehicle"], name=name)
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    import warnings
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        scn = S.load(p)
    assert any("triangle inequality" in str(x.message) for x in w) == (name == "crazyflie_params")
    from fxtsym.quadrotor.controller import rotor_param_values
    rv = rotor_param_values(scn.vehicle)
    A = allocation_numeric(rv["rotor_x"], rv["rotor_y"], rv["rotor_yaw"])
    veh = Multirotor(qp)
    cols = [list(qp["rotor_pos"]).index(k) for k in d["rotor_order"]]
    assert np.allclose(A, veh.f_to_TM[:, cols], rtol=1e-9, atol=1e-12)
    assert RP.rotor_order(qp, rv["rotor_x"], rv["rotor_y"]) == [d["rotor_order"].index(k) for k in qp["rotor_pos"]]


def test_airframe_mismatch_is_refused(prac):
    scn, art = prac
    qp = RP.quad_params_from_scenario(scn)
    bad = dict(qp, rotor_directions=-qp["rotor_directions"])
    with pytest.raises(Exception, match="rotor_yaw"):
        RP.FxtsymController(load(art.folder), quad_params=bad)
    moved = dict(qp, rotor_pos={k: 1.5 * v for k, v in qp["rotor_pos"].items()})
    with pytest.raises(Exception, match="not one of the controller's rotors"):
        RP.FxtsymController(load(art.folder), quad_params=moved)


# ----------------------------------------------------------------------------- flights
def test_ideal_actuation_reproduces_fxtsym_s_simulator_on_the_paper_scenario():
    scn, art = S.load(), load_artifacts(GEN)
    ref = simulate(scn, art, backend="c", duration=10.0)
    fl = fly(scn, art, duration=10.0)
    assert fl.exit == "TIMEOUT" and not fl.diverged and fl.n == ref.t.size == 10000
    assert fl.info["ideal_actuation"] and fl.info["sim_rate_hz"] == 1000.0
    assert np.allclose(fl.log[0], ref.t, rtol=0, atol=1e-12)
    d = np.abs(np.linalg.norm(_ep(fl.log, fl.layout), axis=0) - np.linalg.norm(ref.cmd("e_p"), axis=1))
    print(f"ideal actuation: max | |e_p|_RotorPy - |e_p|_fxtsym | over 10 s = {d.max():.3g} m "
          f"(RotorPy {fl.wall_s:.1f} s wall)")
    assert d.max() <= 1e-3
    m = metrics_of(fl)
    assert m["t_track_1cm"] == pytest.approx(1.483, abs=1e-9)                   # the before-stop figure
    # the comparison can fail: RotorPy's plant without the scenario's disturbances d1, d2, d3
    short = fly(scn, art, duration=1.5, disturbances=False)
    d2 = np.abs(np.linalg.norm(_ep(short.log, short.layout), axis=0)
                - np.linalg.norm(ref.cmd("e_p")[:short.n], axis=1))
    print(f"  without the disturbances in RotorPy: {d2.max():.3g} m after 1.5 s")
    assert d2.max() > 1e-2


def test_practical_controller_flies_the_paper_vehicle_with_rotor_dynamics(prac):
    scn, art = prac
    fl = fly(scn, art, duration=5.0)
    assert fl.exit == "TIMEOUT" and not fl.diverged and fl.info["abstraction"] == "cmd_motor_speeds"
    assert not fl.info["ideal_actuation"] and fl.info["controller_errors"] == 0
    t = fl.log[0]
    ep = np.linalg.norm(_ep(fl.log, fl.layout), axis=0)
    late = ep[t >= 3.0]
    m = metrics_of(fl)
    print(f"practical in RotorPy (rotor lag 20 ms): max |e_p| after 3 s = {late.max() * 1e3:.2f} mm, "
          f"t_track_1cm = {m['t_track_1cm']} s, largest tilt {m['max_tilt_deg']:.3g} deg")
    assert np.all(np.isfinite(fl.log)) and late.max() < 0.05
    # the rotors lag: the actual thrusts (k_eta w^2 of RotorPy's rotor states) differ from the mixer's commands
    sl = fl.layout.slices()
    actual, commanded = fl.log[14:18], fl.log[sl["rotor"]][0:4]
    assert np.abs(actual - commanded).max() > 0.1


def test_the_paper_law_on_the_same_airframe_diverges(paper_on_rotors):
    scn, art = paper_on_rotors
    fl = fly(scn, art, duration=5.0)
    m = metrics_of(fl)
    print(f"the paper's law on the rotor airframe in RotorPy: {fl.message or 'no divergence'}; flown "
          f"{m['simulated_s']:.3g} s, largest tilt {m['max_tilt_deg']:.3g} deg, mixer clipped "
          f"{100 * m['rotor_saturation_fraction']:.0f}% of the periods")
    assert fl.diverged and fl.exit in ("OVER_SPEED", "OVER_SPIN", "STOPPED", "ERROR"), fl.message
    assert m["rotor_saturation_fraction"] > 0.5


def test_cli_engine_rotorpy_writes_the_simulator_s_files(tmp_path, capsys):
    from fxtsym.cli import main
    from fxtsym.sim.run import run_simulation
    out = tmp_path / "rp"
    assert main(["simulate", "--engine", "rotorpy", "--duration", "0.3", "--quiet", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    ref = tmp_path / "fx"
    m2 = run_simulation(None, ref, duration=0.3, step_check=False, progress=False)
    missing = set(m2) - set(m) - {"attitude_time_constant_s", "position_time_constant_s", "attitude_faster",
                                  "response_experiment"}
    assert not missing, missing
    assert m["engine"] == "rotorpy" and m["rotorpy"]["rotorpy_version"] == "3.0.0" and m["backend"] == "rotorpy"
    assert sorted(p.name for p in out.iterdir() if p.suffix == ".png") == sorted(
        p.name for p in ref.iterdir() if p.suffix == ".png")
    assert (out / "trajectory.npz").is_file() and (out / "claims.md").is_file()
    # the output-folder rule: a folder holding someone else's file is refused, the file kept
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert main(["simulate", "--engine", "rotorpy", "--duration", "0.1", "--quiet", "--out", str(other)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and (other / "notes.txt").read_text() == "mine"
    assert main(["simulate", "--engine", "rotorpy", "--sweeps", "--out", str(tmp_path / "s")]) == 2


def test_cli_without_rotorpy_names_the_extra(tmp_path):
    code = ("import sys; sys.modules['rotorpy'] = None\nfrom fxtsym.cli import main\n"
            f"sys.exit(main(['simulate', '--engine', 'rotorpy', '--out', {str(tmp_path / 'o')!r}]))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 2 and "pip install 'fxtsym[rotorpy]'" in r.stderr and "Traceback" not in r.stderr


def test_the_example_script_runs(tmp_path):
    r = subprocess.run([sys.executable, str(REPO / "examples" / "rotorpy_hummingbird.py"), "--duration", "1",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "exit: TIMEOUT" in r.stdout and "|x - x_des|" in r.stdout


def test_sigint_keeps_the_finished_part_of_a_rotorpy_flight(tmp_path):
    """SIGINT (sent by PID) during a RotorPy flight: the rows flown are written, metrics.json is marked partial,
    one line, exit 130."""
    import signal
    import time
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "fxtsym.cli", "simulate", "--engine", "rotorpy", "--duration", "600",
                             "--no-figures", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen = b""
    end = time.monotonic() + 120
    while b"%" not in seen and time.monotonic() < end and proc.poll() is None:
        seen += os.read(proc.stderr.fileno(), 4096)                # the progress bar: the flight is running
    assert b"%" in seen, seen
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    err = (seen + stderr).decode()
    assert proc.returncode == 130 and "Traceback" not in err, err[-2000:]
    last = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()][-1]
    assert last.startswith("fxtsym simulate: interrupted after") and "partial" in last
    m = json.loads((out / "metrics.json").read_text())
    assert m["partial"] is True and 0 < m["simulated_s"] < 600 and m["engine"] == "rotorpy"
    data = np.load(out / "trajectory.npz")["data"]
    assert data.shape[0] == math.ceil(m["simulated_s"] * 1000 / 10 - 1e-9) and np.all(np.isfinite(data))


def test_measurement_noise_is_not_dropped_silently(tmp_path):
    from fxtsym.core.errors import ScenarioWarning
    from fxtsym.integrations.rotorpy_flight import RotorPyRun
    p = tmp_path / "noisy.toml"
    text = S.default_path().read_text()
    assert "integration_step = 1e-4" in text
    p.write_text(text.replace("integration_step = 1e-4", "integration_step = 1e-4\n\n[simulation.noise]\np = 0.001", 1))
    with pytest.warns(ScenarioWarning, match=r"\[simulation.noise\] the RotorPy engine does not model"):
        run = RotorPyRun(S.load(p), load_artifacts(GEN), duration=0.01)
    assert run.run().info["measurement_noise"] == "ignored (not modelled)"
