"""The assembled controller step: layout, hostile inputs, the first command against mpmath, hover, a yaw ramp."""
import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fxtsym import scenarios as scenario
from fxtsym.quadrotor import controller as C, plant as PL

from reference import h_ref, phi_ref, tau_ref  # noqa: E402

SCN = scenario.load()
STEP = C.build_step(SCN)
RESET = C.build_reset(SCN)
P = np.array(C.params_vector(SCN))


def _setpoint(t):
    sig = SCN.signals()(np.array(t))
    return np.concatenate([sig[k].ravel() for k in ("p_d", "v_d", "a_d", "psi_d", "psi_d_dot")])


def test_layout_sizes_and_names():
    assert STEP.name_in() == ["params", "state", "setpoint", "meas", "dt"]
    assert STEP.name_out() == ["state_next", "command"]
    for i, kind in enumerate(["params", "state", "setpoint", "meas"]):
        assert STEP.size1_in(i) == C.size(kind)
    assert STEP.size1_out(1) == C.size("command")
    assert [k for k, _ in C.LAYOUT["meas"]] == ["p", "v", "q", "omega"]


@pytest.mark.parametrize("law", ["derived", "paper44"])
def test_first_step_values(law):
    """The whole first command from the paper scenario's initial state, against the law written out here with
    the 50-digit mpmath tau, phi, h of tests/reference.py.  At t = 0: beta = beta_m, beta' = (beta_M - beta_m)
    lambda_beta; the differentiator starts at z0 = e_p, z1 = 0, so e_p' = e_v; u_f = g e3 and psi_d = 0 give
    R_df = I, and R_b = I, so u = u0 and f = m |u0|; omega_d = (-z'_y, z'_x, 0) with z' = gamma (u0 - g e3)/g
    (the tilt rate of u_f/|u_f| along (40)); q_e = 1, e_omega = s_omega = -omega_d and, with omega_d' = 0 on
    the first call, torque = M (-K0 tau(s_omega) - k_eps e_omega / 2).  The law is the scenario's [position] law:
    (20) ("derived": -a_d in f, beta' tau), or (44) as printed ("paper44": no a_d, beta tau), whose step is
    named quav_step_paper44."""
    scn = scenario.replace(SCN, position={"law": law})
    step = C.build_step(scn)
    assert step.name() == ("quav_step" if law == "derived" else "quav_step_paper44")
    # the law given as an argument overrides the scenario's
    step_arg = C.build_step(scenario.replace(SCN, position={"law": "paper44" if law == "derived" else "derived"}), law=law)
    assert step_arg.name() == step.name()
    x0 = np.array(RESET(P)).ravel()
    y = np.concatenate([SCN.initial.p, SCN.initial.v, SCN.initial.q, SCN.initial.omega])
    sp0 = _setpoint(0.0)
    xn, cmd = step(P, x0, sp0, y, 1e-3)
    np.testing.assert_array_equal(np.array(step_arg(P, x0, sp0, y, 1e-3)[1]), np.array(cmd))
    cmd = C.unpack("command", np.array(cmd).ravel())
    xn = C.unpack("state", np.array(xn).ravel())
    pg, ag, v = SCN.position, SCN.attitude, SCN.vehicle
    g, m = v.gravity, v.mass
    with mp.workdps(50):
        b, bd = pg.beta_m, (pg.beta_M - pg.beta_m) * pg.lambda_beta
        e_p = [mp.mpf(y[i]) - sp0[i] for i in range(3)]
        e_v = [mp.mpf(y[3 + i]) - sp0[3 + i] for i in range(3)]
        u0, s = [], []
        for i in range(3):
            si = e_v[i] + b * tau_ref(e_p[i], pg.lambda_x1)
            sg = mp.sign(si)
            f_i = (-sp0[6 + i] if law == "derived" else 0) - (g if i == 2 else 0)
            bt = bd if law == "derived" else b
            u0.append(-(f_i + pg.K_s[i] * sg * h_ref(si, pg.lambda_s)
                        + b * phi_ref(e_p[i], pg.lambda_x1) * (e_v[i] + pg.k_s1 * sg) + bt * tau_ref(e_p[i], pg.lambda_x1)))
            s.append(si)
        thrust = m * mp.sqrt(sum(u * u for u in u0))
        zdot = [ag.gamma * u0[0] / g, ag.gamma * u0[1] / g]
        w_d = [-zdot[1], zdot[0], mp.mpf(0)]
        s_w = [-w for w in w_d]
        torque = [v.inertia[i][i] * (-ag.K0[i] * tau_ref(s_w[i], ag.lambda_omega) - ag.k_eps * s_w[i] / 2)
                  for i in range(3)]
    f = lambda a: np.array([float(z) for z in a])
    np.testing.assert_allclose(cmd["e_p"], f(e_p), rtol=1e-15)
    np.testing.assert_allclose(cmd["e_v"], f(e_v), rtol=1e-15)
    np.testing.assert_allclose(cmd["e_p_dot_hat"], f(e_v), rtol=1e-15)
    np.testing.assert_allclose(cmd["s"], f(s), rtol=1e-13)
    assert cmd["thrust"] == pytest.approx(float(thrust), rel=1e-13)
    np.testing.assert_allclose(cmd["omega_d"], f(w_d), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cmd["e_omega"], f(s_w), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cmd["s_omega"], f(s_w), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cmd["torque"], f(torque), rtol=1e-12)
    np.testing.assert_allclose(cmd["q_e"], [1, 0, 0, 0], atol=1e-15)
    # the state update: t, the exact ZOH of (40), the differentiator's Euler step (sigma = 0), omega_d
    assert xn["initialized"] == 1 and xn["t"] == 1e-3
    u0f = f(u0)
    np.testing.assert_allclose(xn["u_f"], u0f + np.exp(-ag.gamma * 1e-3) * (np.array([0, 0, g]) - u0f), rtol=0, atol=1e-15)
    np.testing.assert_allclose(xn["z0"], f(e_p) + 1e-3 * f(e_v), rtol=1e-15)
    np.testing.assert_array_equal(xn["z1"], 0.0)
    np.testing.assert_allclose(xn["omega_d_prev"], cmd["omega_d"], rtol=0)
    np.testing.assert_array_equal(xn["omega_d_dot"], 0.0)


def test_reset_is_hover():
    x0 = C.unpack("state", np.array(RESET(P)).ravel())
    assert x0["t"] == 0 and x0["initialized"] == 0
    np.testing.assert_array_equal(x0["u_f"], [0, 0, SCN.vehicle.gravity])
    for k in ("z0", "z1", "omega_d_prev", "omega_d_dot"):
        np.testing.assert_array_equal(x0[k], 0.0)


finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(st.lists(finite, min_size=13, max_size=13), st.lists(finite, min_size=11, max_size=11),
       st.sampled_from([1e-4, 1e-3, 1e-2]), st.booleans())
def test_step_is_finite_for_hostile_finite_inputs(meas, setpoint, dt, first):
    x = np.array(RESET(P)).ravel()
    if not first:
        x[-1] = 1.0
    y = np.array(meas)
    xn, cmd = STEP(P, x, np.array(setpoint), y, dt)
    assert np.all(np.isfinite(np.array(xn))) and np.all(np.isfinite(np.array(cmd)))


def test_step_is_finite_at_special_points():
    x = np.array(RESET(P)).ravel()
    sp_ = _setpoint(0.0)
    for y in (np.zeros(13), np.r_[0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0], np.r_[np.zeros(6), 1e-300, 0, 0, 0, np.zeros(3)],
              np.r_[[5e-324] * 13]):
        xn, cmd = STEP(P, x, sp_, y, 1e-3)
        assert np.all(np.isfinite(np.array(cmd))), y


def test_hover_is_an_exact_equilibrium():
    """At the set point, at rest, level, without disturbance: s = 0 and sign(0) = 0, so u0 = g e3 and the command
    is exactly (m g, 0) at every step (2 s), and (31)-(34) give x' = 0 there: the closed loop holds hover exactly."""
    x = np.array(RESET(P)).ravel()
    X = np.r_[0.3, -0.2, 1.0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
    sp_ = np.r_[0.3, -0.2, 1.0, np.zeros(6), 0, 0]
    mg = SCN.vehicle.mass * SCN.vehicle.gravity
    for k in range(2000):
        xn, cmd = STEP(P, x, sp_, X, 1e-3)
        x = np.array(xn).ravel()
        c = C.unpack("command", np.array(cmd).ravel())
        assert c["thrust"] == pytest.approx(mg, rel=1e-15) and np.all(np.abs(c["torque"]) <= 1e-15), k
    xs = C.unpack("state", x)
    assert xs["t"] == pytest.approx(2.0, rel=1e-12)
    np.testing.assert_allclose(xs["u_f"], [0, 0, SCN.vehicle.gravity], rtol=0, atol=1e-15)
    plant = PL.plant_function()
    Mf = np.array(SCN.vehicle.inertia).ravel()
    xdot = np.array(plant(X, mg, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), SCN.vehicle.mass,
                          SCN.vehicle.gravity, Mf)).ravel()
    np.testing.assert_allclose(xdot, 0.0, atol=1e-15)


def test_yaw_ramp_omega_d_dot_and_torque():
    """Hover at the set point while the yaw reference accelerates, psi_d = alpha t^2/2, and the vehicle follows it
    exactly (q = yaw(psi_d), omega = psi_d' e3).  Then u_f stays g e3, R_df = Rz(psi_d), omega_d = psi_d' e3, the raw
    difference of omega_d is alpha, and the filtered omega_d' of the k-th step is alpha (1 - exp(-w_c k dt)) in closed
    form (first call 0); with no attitude error the torque (51) is the rigid-body torque M omega' + omega x M omega
    that makes the body follow (Euler's equation), computed here with a non-diagonal inertia."""
    alpha, dt, n = 0.8, 1e-3, 1500
    Mi = np.array([[0.082, 0.001, -0.002], [0.001, 0.0845, 0.0005], [-0.002, 0.0005, 0.1377]])
    Pm = P.copy()
    Pm[2:11] = Mi.ravel()
    wc = SCN.attitude.omega_d_dot_cutoff
    x = np.array(RESET(Pm)).ravel()
    for k in range(n):
        t = k * dt
        psi, psid = 0.5 * alpha * t * t, alpha * t
        sp_ = np.r_[0, 0, 1.0, np.zeros(6), psi, psid]
        y = np.r_[0, 0, 1.0, 0, 0, 0, math.cos(psi / 2), 0, 0, math.sin(psi / 2), 0, 0, psid]
        xn, cmd = STEP(Pm, x, sp_, y, dt)
        x = np.array(xn).ravel()
        c = C.unpack("command", np.array(cmd).ravel())
        xs = C.unpack("state", x)
        wdd = alpha * (1 - math.exp(-wc * k * dt))
        assert xs["omega_d_dot"][2] == pytest.approx(wdd, rel=1e-9, abs=1e-12), k
        np.testing.assert_allclose(xs["omega_d_dot"][0:2], 0.0, atol=1e-9)
        np.testing.assert_allclose(c["omega_d"], [0, 0, psid], rtol=0, atol=1e-12)
        w = np.array([0, 0, psid])
        want = Mi @ np.array([0, 0, wdd]) + np.cross(w, Mi @ w)
        np.testing.assert_allclose(c["torque"], want, rtol=1e-9, atol=1e-12)
        assert c["thrust"] == pytest.approx(SCN.vehicle.mass * SCN.vehicle.gravity, rel=1e-14)
    assert xs["omega_d_dot"][2] > 0.99 * alpha          # the filter has converged (exp(-7.5) < 1e-3)


def test_plant_function_is_31_34():
    F = PL.plant_function()
    assert F.name() == "quav_plant" and F.name_out() == ["xdot"]
    assert F.name_in() == ["x", "thrust", "torque", "d1", "d2", "d3", "mass", "gravity", "inertia"]
    assert [F.size1_in(i) for i in range(9)] == [13, 1, 3, 3, 3, 3, 1, 1, 9]
    rng = np.random.default_rng(31)
    M = np.array([[0.082, 0.001, -0.002], [0.001, 0.0845, 0.0005], [-0.002, 0.0005, 0.1377]])
    for _ in range(5):
        q = rng.normal(size=4)
        x = np.r_[rng.normal(size=6), q, rng.normal(size=3)]
        f, tq, d1, d2, d3 = 40 + rng.random(), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        out = np.array(F(x, f, tq, d1, d2, d3, 4.34, 9.81, M.ravel())).ravel()
        from scipy.spatial.transform import Rotation
        R = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()        # normalised by SciPy, as (32) does
        w = x[10:13]
        np.testing.assert_allclose(out[0:3], x[3:6] + d1, rtol=1e-15)
        np.testing.assert_allclose(out[3:6], f / 4.34 * R[:, 2] - [0, 0, 9.81] + d2, rtol=1e-13, atol=1e-13)
        eta, eps = q[0], q[1:4]
        np.testing.assert_allclose(out[6:10], 0.5 * np.r_[-eps @ w, eta * w + np.cross(eps, w)], rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(out[10:13], np.linalg.solve(M, tq - np.cross(w, M @ w)) + d3, rtol=1e-12)
