"""The simulator's truth model (fxtsym.sim.model) against independent references.

The reference plant is (31)-(34) written again here with NumPy and SciPy's rotation class (no
fxtsym code), integrated by ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-13); the analytic
cases (free fall, hover with a constant-torque spin-up about a principal axis) have closed-form
solutions.  The backends of the simulator share the plant and the RK4 step, so comparing them with
each other proves nothing about either; these tests hold the shared pieces against something else.
"""
import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from fxtsym import scenarios
from fxtsym.scenarios import T
from fxtsym.sim import model as SM

SCN = scenarios.load()
M_OFFDIAG = ((0.082, 0.001, -0.002), (0.001, 0.0845, 0.0005), (-0.002, 0.0005, 0.1377))
SCN_FULL = scenarios.replace(SCN, vehicle={"inertia": M_OFFDIAG})
E3 = np.array([0.0, 0.0, 1.0])
RK4 = SM.rk4_step_function(SCN_FULL)


def rot(q):
    """Body-to-inertial rotation of the scalar-first quaternion q (SciPy is scalar-last)."""
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()


def ref_rhs(x, thrust, torque, d, mass, gravity, M, drag=0.0):
    """(31)-(34) as printed, with optional quadratic drag -drag |v - w| (v - w)/m; d = [d1, d2, d3, w]."""
    v, q, w = x[3:6], x[6:10], x[10:13]
    d1, d2, d3, wind = d[0:3], d[3:6], d[6:9], d[9:12]
    p_dot = v + d1
    v_dot = thrust / mass * rot(q) @ E3 - gravity * E3 + d2
    va = v - wind
    v_dot = v_dot - drag / mass * np.linalg.norm(va) * va
    eta, eps = q[0], q[1:4]
    q_dot = 0.5 * np.concatenate([[-eps @ w], eta * w + np.cross(eps, w)])        # q (x) (0, w) / 2
    w_dot = np.linalg.solve(M, torque - np.cross(w, M @ w)) + d3
    return np.concatenate([p_dot, v_dot, q_dot, w_dot])


def dist(t):
    """A smooth disturbance [d1, d2, d3, wind] (12) that exercises every component."""
    return np.array([0.1 * np.sin(t), 0.1 * np.cos(0.5 * t), -0.1 * np.sin(1.5 * t),
                     0.3 + 0.2 * np.cos(t - 2), -0.2 + np.sin(t), 0.4 * np.cos(2 * t),
                     1.2 + 0.5 * np.sin(t / 6), -3.0, -1.0 + 2.0 * np.sin(t / 6),
                     0.0, 0.0, 0.0])


X0 = np.concatenate([[0.4, 0.55, 0.1], [0.3, -0.2, 0.5], [0.9, 0.1, -0.3, 0.2] / np.linalg.norm([0.9, 0.1, -0.3, 0.2]),
                     [0.8, -1.1, 2.0]])
ACT = np.array([47.0, 0.012, -0.02, 0.015])


def rk4_run(x, act, t0, h, n, fn=RK4):
    for i in range(n):
        t = t0 + i * h
        x = np.array(fn(x, act, dist(t), dist(t + h / 2), dist(t + h), h)).ravel()
    return x


def ivp(x, act, t0, t1, mass=4.34, M=np.array(M_OFFDIAG), dfun=dist, drag=0.0):
    sol = solve_ivp(lambda t, y: ref_rhs(y, act[0], act[1:4], dfun(t), mass, 9.81, M, drag), (t0, t1), x,
                    method="DOP853", rtol=1e-13, atol=1e-13)
    assert sol.success
    return sol.y[:, -1]


def test_rk4_step_matches_solve_ivp_to_its_truncation_error():
    # 100 steps of h = 1 ms (0.1 s): RK4's global error is O(h^4); measured 1.5e-13
    x = rk4_run(X0, ACT, 0.3, 1e-3, 100)
    ref = ivp(X0, ACT, 0.3, 0.4)
    assert np.abs(x - ref).max() < 5e-13


def test_rk4_is_fourth_order():
    """Halving h divides the error by 16 (a wrong stage weight or time makes the method first or second order)."""
    ref = ivp(X0, ACT, 0.0, 0.8)
    errs = [np.abs(rk4_run(X0, ACT, 0.0, h, int(round(0.8 / h))) - ref).max() for h in (0.04, 0.02, 0.01)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(13 < r < 19 for r in ratios), (errs, ratios)
    assert errs[2] < 1e-7


def test_rk4_uses_the_three_disturbance_samples_at_their_times():
    """d_a, d_m, d_b weigh 1/6, 4/6, 1/6 of h (Simpson): a disturbance linear in t over the step is integrated exactly."""
    x = np.concatenate([np.zeros(6), [1, 0, 0, 0], np.zeros(3)])
    act = np.array([0.0, 0, 0, 0])
    d = lambda c: np.array([0, 0, 0, c, 2 * c, -c, 0, 0, 0, 0, 0, 0], float)
    h = 0.5
    # d2(t) = (1 + 4t) e (e = (1, 2, -1)) over [0, 0.5]: v(h) = (h + 2h^2) e - g h e3,
    # p(h) = (h^2/2 + 2h^3/3) e - g h^2/2 e3 (a cubic: RK4 is exact)
    out = np.array(RK4(x, act, d(1.0), d(2.0), d(3.0), h)).ravel()
    e = np.array([1.0, 2.0, -1.0])
    np.testing.assert_allclose(out[3:6], (h + 2 * h * h) * e - 9.81 * h * E3, rtol=0, atol=1e-14)
    np.testing.assert_allclose(out[0:3], (h**2 / 2 + 2 * h**3 / 3) * e - 9.81 * h * h / 2 * E3, rtol=0, atol=1e-14)


def test_free_fall_is_exact():
    """No thrust, no torque, no disturbance: p(t) = p0 + v0 t - g t^2/2 e3 (RK4 is exact for a quadratic)."""
    fn = SM.rk4_step_function(SCN)
    assert fn.name_in() == ["x", "act", "d_a", "d_m", "d_b", "h"] and fn.name_out() == ["x_next"]
    x0 = np.concatenate([[1.0, -2.0, 30.0], [0.5, 0.25, 3.0], [1, 0, 0, 0], [0, 0, 0]])
    z = np.zeros(12)
    # called by name, the same step as positionally
    np.testing.assert_array_equal(np.array(fn(x=x0, act=np.zeros(4), d_a=z, d_m=z, d_b=z, h=1e-3)["x_next"]),
                                  np.array(fn(x0, np.zeros(4), z, z, z, 1e-3)))
    x = x0.copy()
    h = 1e-3
    for _ in range(2000):
        x = np.array(fn(x, np.zeros(4), z, z, z, h)).ravel()
    t = 2.0
    np.testing.assert_allclose(x[0:3], x0[0:3] + x0[3:6] * t - 9.81 * t * t / 2 * E3, rtol=0, atol=1e-11)
    np.testing.assert_allclose(x[3:6], x0[3:6] - 9.81 * t * E3, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(x[6:13], x0[6:13])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_hover_with_constant_torque_spin_up(axis):
    """Thrust m g along a fixed z_b... and a constant torque about a principal axis from rest:
    omega = tau/J t exactly, the rotation angle is tau t^2 / (2J); for the yaw axis z_b stays vertical,
    so the vehicle hovers in place; for roll and pitch the thrust tilts, v' = g (R e3 - e3)."""
    fn = SM.rk4_step_function(SCN)
    J = SCN.vehicle.inertia[axis][axis]
    tq = np.zeros(3)
    tq[axis] = 0.01
    m, g = SCN.vehicle.mass, SCN.vehicle.gravity
    x0 = np.concatenate([[0.0, 0.0, 1.0], [0, 0, 0], [1, 0, 0, 0], [0, 0, 0]])
    x = x0.copy()
    h = 1e-3
    z = np.zeros(12)
    n = 1000
    for _ in range(n):
        x = np.array(fn(x, np.r_[m * g, tq], z, z, z, h)).ravel()
    t = n * h
    w = np.zeros(3)
    w[axis] = tq[axis] / J * t
    np.testing.assert_allclose(x[10:13], w, rtol=0, atol=1e-13)
    th = tq[axis] / (2 * J) * t * t
    q = np.zeros(4)
    q[0] = math.cos(th / 2)
    q[1 + axis] = math.sin(th / 2)
    np.testing.assert_allclose(x[6:10], q, rtol=0, atol=1e-10)
    if axis == 2:
        np.testing.assert_allclose(x[0:6], x0[0:6], rtol=0, atol=1e-12)
    else:
        # the tilt angle th(t) = a t^2: v_j(t) = g * integral of sin/cos(a s^2) terms, by quadrature
        from scipy.integrate import quad
        a = tq[axis] / (2 * J)
        sgn = 1.0 if axis == 1 else -1.0                     # pitch tilts z_b to +x, roll to -y
        lat = g * quad(lambda s: math.sin(a * s * s), 0, t, epsabs=1e-14)[0]
        ver = g * quad(lambda s: math.cos(a * s * s) - 1, 0, t, epsabs=1e-14)[0]
        j = 0 if axis == 1 else 1
        assert x[3 + j] == pytest.approx(sgn * lat, abs=1e-10)
        assert x[5] == pytest.approx(ver, abs=1e-10)


def test_period_function_integrates_the_scenario_disturbances():
    """sim_period (nsub RK4 steps, disturbances of the scenario at t + i h and t + i h + h/2) against solve_ivp
    with the scenario's d1, d2/m, M^-1 d3 evaluated by SymPy's lambdify (not the simulator's CasADi path)."""
    sig = SCN_FULL.signals()

    def dfun(t):
        s = sig(np.array(t))
        return np.concatenate([s["d1"], s["d2"], s["d3"], np.zeros(3)]).ravel()

    per = SM.period_function(SCN_FULL, 1e-4, 10)
    x, t = X0.copy(), 2.7
    for k in range(5):
        x_ref = ivp(x, ACT, t + k * 1e-3, t + (k + 1) * 1e-3, dfun=dfun)
        x = np.array(per(x, ACT, t + k * 1e-3)).ravel()
        np.testing.assert_allclose(x, x_ref, rtol=0, atol=5e-13)


def test_wind_drag_against_solve_ivp():
    wind = scenarios.model.Wind(velocity=(sp.Integer(2), 0.5 * sp.sin(T), sp.Float(-1.0)), drag=0.3)
    scn = scenarios.replace(SCN_FULL, simulation={"wind": wind})
    sig = scn.signals()

    def dfun(t):
        s = sig(np.array(t))
        return np.concatenate([s["d1"], s["d2"], s["d3"], [2.0, 0.5 * math.sin(t), -1.0]]).ravel()

    per = SM.period_function(scn, 1e-4, 10)
    x = X0.copy()
    for k in range(3):
        x_ref = ivp(x, ACT, 1.0 + k * 1e-3, 1.0 + (k + 1) * 1e-3, dfun=dfun, drag=0.3)
        x = np.array(per(x, ACT, 1.0 + k * 1e-3)).ravel()
        np.testing.assert_allclose(x, x_ref, rtol=0, atol=5e-13)
    # and the drag is there: without it the state differs by far more than the tolerance
    x_nodrag = ivp(X0, ACT, 1.0, 1.003, dfun=dfun, drag=0.0)
    assert np.abs(x_nodrag - x).max() > 1e-6


def test_disturbance_and_reference_functions_match_the_scenario_signals():
    D = SM.disturbance_function(SCN_FULL)
    Rf = SM.reference_function(SCN_FULL)
    sig = SCN_FULL.signals()
    for t in (0.0, 0.37, 2.5, 9.99):
        s = sig(np.array(t))
        np.testing.assert_allclose(np.array(D(t)).ravel(),
                                   np.concatenate([s["d1"], s["d2"], s["d3"], np.zeros(3)]).ravel(), rtol=1e-14, atol=1e-15)
        spv, d1 = (np.array(v).ravel() for v in Rf(t))
        want = np.concatenate([s["p_d"], s["v_d"], s["a_d"], s["psi_d"], s["psi_d_dot"]]).ravel()
        np.testing.assert_allclose(spv, want, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(d1, s["d1"].ravel(), rtol=1e-14, atol=1e-15)
    # the paper's values at t = 0: d2 = (0.1 + 0.2 cos 2, -0.2, 0)/m, d3 = M^-1 (0.1, -0.3, -0.15)
    d = np.array(D(0.0)).ravel()
    np.testing.assert_allclose(d[3:6], np.array([0.1 + 0.2 * math.cos(-2), -0.2, 0.0]) / 4.34, rtol=1e-14)
    np.testing.assert_allclose(d[6:9], np.linalg.solve(np.array(M_OFFDIAG), [0.1, -0.3, -0.15]), rtol=1e-12)
    # the scaled form (campaigns): d1, d2, d3 times the scale, the wind not; called by its input names
    Ds = SM.disturbance_function(SCN_FULL, scaled=True)
    assert Ds.name_in() == ["t", "scale"] and Ds.name_out() == ["d"]
    ds = np.array(Ds(t=0.37, scale=2.5)["d"]).ravel()
    d37 = np.array(D(0.37)).ravel()
    np.testing.assert_allclose(ds[:9], 2.5 * d37[:9], rtol=1e-15)
    np.testing.assert_array_equal(ds[9:], d37[9:])


def test_measurement_adds_the_noise_sample():
    meas = SM.measure_function(SCN)
    x = X0.copy()
    np.testing.assert_array_equal(np.array(meas(x, np.zeros(12))).ravel(), x)
    nz = np.array([1e-3, -2e-3, 3e-3, 0.01, 0.02, -0.03, 0.02, -0.05, 0.03, 0.1, -0.2, 0.3])
    y = np.array(meas(x, nz)).ravel()
    np.testing.assert_allclose(y[0:6], x[0:6] + nz[0:6], rtol=0, atol=1e-16)
    np.testing.assert_allclose(y[10:13], x[10:13] + nz[9:12], rtol=0, atol=1e-16)
    # q * exp(dtheta/2): the body-frame rotation by the rotation vector dtheta (SciPy)
    qs = (Rotation.from_quat([x[7], x[8], x[9], x[6]]) * Rotation.from_rotvec(nz[6:9])).as_quat()
    want = np.array([qs[3], qs[0], qs[1], qs[2]])
    want = want if want @ y[6:10] > 0 else -want
    np.testing.assert_allclose(y[6:10], want, rtol=0, atol=1e-15)


def test_noise_samples_are_seeded_resumable_and_have_the_stated_deviations():
    assert SM.noise_samples(SCN, 0, 10) is None
    nz = scenarios.model.Noise(p=0.01, v=0.02, q=0.003, omega=0.05, seed=7)
    scn = scenarios.replace(SCN, simulation={"noise": nz})
    a = SM.noise_samples(scn, 0, 40000)
    assert a.shape == (40000, 12)
    # chunked or resumed runs draw the same samples
    np.testing.assert_array_equal(SM.noise_samples(scn, 12345, 100), a[12345:12445])
    np.testing.assert_array_equal(SM.noise_samples(scn, 3, 1), a[3:4])
    other = SM.noise_samples(scenarios.replace(scn, simulation={"noise": scenarios.model.Noise(p=0.01, seed=8)}), 0, 5)
    assert not np.array_equal(other[:, 0:3], a[:5, 0:3])
    sig = np.repeat([0.01, 0.02, 0.003, 0.05], 3)
    # standard normal per component: std within 3% (n = 40000: 1 sigma of the estimate is 0.35%), mean ~ 0,
    # 68.27% within one sigma
    z = a / sig
    assert np.all(np.abs(z.std(axis=0) - 1) < 0.03), z.std(axis=0)
    assert np.all(np.abs(z.mean(axis=0)) < 0.03)
    frac = np.mean(np.abs(z) < 1, axis=0)
    assert np.all(np.abs(frac - 0.6827) < 0.015), frac
    # components are independent: small correlations
    c = np.corrcoef(z.T)
    assert np.abs(c - np.eye(12)).max() < 0.03


def test_initial_state_and_sizes():
    x0 = SM.initial_plant_state(SCN)
    np.testing.assert_array_equal(x0, np.r_[0.4, 0.55, 0.0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    assert SM.plant_size(SCN) == 13 and SM.ND == 12 and SM.NNOISE == 12 and SM.NACT == 4
    assert RK4.size1_in(0) == 13 and RK4.name_in() == ["x", "act", "d_a", "d_m", "d_b", "h"]


def test_quaternion_is_renormalised_after_each_step():
    x = X0.copy()
    x[6:10] *= 1.5                      # a non-unit quaternion in: R(q) uses q/|q|, the step returns |q| = 1
    out = np.array(RK4(x, ACT, dist(0), dist(5e-4), dist(1e-3), 1e-3)).ravel()
    assert abs(np.linalg.norm(out[6:10]) - 1) < 1e-15
    ref = ivp(X0, ACT, 0.0, 1e-3)
    np.testing.assert_allclose(out[0:6], ref[0:6], rtol=0, atol=1e-12)
