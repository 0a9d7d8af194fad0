"""The simulator with n rotors at any positions and motor lag (issue 18): the truth model against an independent
rigid-body model (NumPy, SciPy's rotations, solve_ivp), and a hexacopter and a stretched X flown by the
practical variant through the generated C (both backends)."""
import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from conftest import require_tool
from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.sim import engine as E
from fxtsym.sim import model as M
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.metrics import metrics

PRACTICAL = S.shipped("paper_vehicle_practical").read_text()
PLUS = 'layout = "+"                             # choice: the paper\'s [25] flies a \'+\' quadrotor\narm = 0.315'
HEXA = [[round(0.4 * math.cos(math.radians(60 * i)), 12), round(0.4 * math.sin(math.radians(60 * i)), 12)]
        for i in range(6)]
STRETCHED = [[0.25, 0.20], [-0.15, 0.20], [-0.15, -0.20], [0.25, -0.20]]
AIRFRAMES = {"hexa": (HEXA, [1, -1, 1, -1, 1, -1]), "stretched": (STRETCHED, [1, -1, 1, -1])}


def text(name):
    pos, spin = AIRFRAMES[name]
    return (PRACTICAL.replace(PLUS, f"positions = {pos!r}").replace("spin = [1, -1, 1, -1]", f"spin = {spin!r}")
            .replace('name = "paper_vehicle_practical"', f'name = "{name}"'))


def scenario(name, **sections):
    s = S.from_dict(tomllib.loads(text(name)), f"{name}.toml")
    return S.replace(s, **sections) if sections else s


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_truth_model_against_an_independent_rigid_body(name):
    """Constant, unequal rotor commands from a tilted, spinning start: the RK4 truth model (1e-4 s) and
    solve_ivp (DOP853, 1e-12) of the equations written here agree over 0.3 s."""
    scn = scenario(name, disturbances={"d1": (0, 0, 0), "d2": (0, 0, 0), "d3": (0, 0, 0)})
    pos, spin = AIRFRAMES[name]
    ro = scn.vehicle.rotors
    n, m, g, tau = len(spin), scn.vehicle.mass, scn.vehicle.gravity, ro.time_constant
    J = np.array(scn.vehicle.inertia)
    r = np.c_[np.asarray(pos, float), np.zeros(n)]
    k = ro.c_tau_f * np.asarray(spin, float)
    rng = np.random.default_rng(2)
    fc = rng.uniform(8.0, 14.0, n)
    q0 = Rotation.from_rotvec([0.2, -0.1, 0.3])
    x0 = np.concatenate([[0.1, -0.2, 0.3], [0.5, 0.0, -0.2], np.r_[q0.as_quat()[3], q0.as_quat()[:3]],
                         [0.3, -0.4, 0.5], rng.uniform(9.0, 12.0, n)])
    assert M.plant_size(scn) == 13 + n and M.act_size(scn) == n

    def rhs(t, x):
        v, qs, w, f = x[3:6], x[6:10], x[10:13], x[13:]
        R = Rotation.from_quat([qs[1], qs[2], qs[3], qs[0]]).as_matrix()
        torque = sum(np.cross(r[i], [0, 0, f[i]]) for i in range(n)) + np.array([0, 0, k @ f])
        wq = np.r_[0.0, w]
        a, b = qs, wq
        qdot = 0.5 * np.r_[a[0] * b[0] - a[1:] @ b[1:], a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])]
        return np.concatenate([v, R[:, 2] * f.sum() / m - [0, 0, g], qdot,
                               np.linalg.solve(J, torque - np.cross(w, J @ w)), (fc - f) / tau])
    ref = solve_ivp(rhs, (0, 0.3), x0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    rk4 = M.rk4_step_function(scn)
    x = x0.copy()
    d = np.zeros(M.ND)
    for _ in range(3000):
        x = np.array(rk4(x, fc, d, d, d, 1e-4)).ravel()
    ref[6:10] /= np.linalg.norm(ref[6:10])
    np.testing.assert_allclose(x, ref, atol=1e-8)


@pytest.fixture(scope="module", params=sorted(AIRFRAMES))
def flown(request, tmp_path_factory):
    require_tool("gcc", "gcc")
    tmp = tmp_path_factory.mktemp(f"sim_{request.param}")
    path = tmp / f"{request.param}.toml"
    path.write_text(text(request.param))
    generate(tmp / "generated", path)
    return request.param, S.load(path), load_artifacts(tmp / "generated")


def test_the_practical_variant_flies_it_with_rotors_and_lag(flown):
    name, scn, art = flown
    r = E.simulate(scn, art, backend="c")
    m = metrics(r)
    assert not m["diverged"] and np.all(r.status == 0)
    assert m["t_track_5cm"] is not None and m["t_track_5cm"] <= 3.0, m["t_track_5cm"]
    assert m["ep_rms_after_3s"] <= 0.005, m["ep_rms_after_3s"]
    f = r.rotor_cmd("rotor_thrust")
    n = len(AIRFRAMES[name][1])
    assert f.shape[1] == n and r.rotor_state.shape[1] == n
    assert f.min() >= scn.vehicle.rotors.thrust_min and f.max() <= scn.vehicle.rotors.thrust_max
    rp = E.simulate(scn, art, backend="casadi", duration=1.0)
    rc = E.simulate(scn, art, backend="c", duration=1.0)
    assert np.abs(rc.x - rp.x).max() <= 1e-9 and np.abs(rc.rotor_state - rp.rotor_state).max() <= 1e-8
