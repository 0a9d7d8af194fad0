"""Attitude: (48)-(49) and (53) checked along exact rotation trajectories; omega_d and R_df of (37)-(40)."""
import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from fxtsym.core import so3
from fxtsym.quadrotor import attitude, desired

rng = np.random.default_rng(7)


def _fn(name, ins, outs):
    return ca.Function(name, ins, outs)


def _skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _rand_rot():
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return np.array(_fn("R", [], [so3.quat_to_rot(ca.DM(q))])()["o0"]), q


def test_rot_quat_roundtrip():
    Q = ca.SX.sym("q", 4)
    f = _fn("rq", [Q], [so3.rot_to_quat(so3.quat_to_rot(Q))])
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[0] >= 0 else -q
        np.testing.assert_allclose(np.array(f(q)).ravel(), q, atol=1e-12)
    # near-180-degree rotations (eta ~ 0) use another pivot and stay accurate
    for q in ([0, 1, 0, 0], [1e-9, 0, 0.6, 0.8], [0, 0, 0, 1]):
        q = np.array(q, float) / np.linalg.norm(q)
        out = np.array(f(q)).ravel()
        assert min(np.abs(out - q).max(), np.abs(out + q).max()) < 1e-9


def test_quaternion_conjugate_and_product():
    P, Q = ca.SX.sym("p", 4), ca.SX.sym("q", 4)
    F = _fn("f", [P, Q], [so3.quat_conj(Q), so3.quat_mul(P, Q), so3.quat_to_rot(so3.quat_conj(Q))])
    for _ in range(20):
        p, q = rng.normal(size=4), rng.normal(size=4)
        c, pq, Rc = (np.array(v) for v in F(p, q))
        np.testing.assert_array_equal(c.ravel(), [q[0], -q[1], -q[2], -q[3]])
        # Hamilton product against SciPy's rotation composition (scalar-last there)
        from scipy.spatial.transform import Rotation
        r = (Rotation.from_quat([*p[1:], p[0]]) * Rotation.from_quat([*q[1:], q[0]])).as_quat()
        want = np.r_[r[3], r[0:3]] * np.linalg.norm(p) * np.linalg.norm(q)
        want = want if want @ pq.ravel() > 0 else -want
        np.testing.assert_allclose(pq.ravel(), want, rtol=0, atol=1e-12)
        Rq = np.array(_fn("R", [Q], [so3.quat_to_rot(Q)])(q))
        np.testing.assert_allclose(Rc, Rq.T, rtol=0, atol=1e-12)


def test_quaternion_kinematics_48_49():
    """eta' = -1/2 eps' e_omega, eps' = 1/2 (eta I + S(eps)) e_omega for the quaternion of R_e = R_d' R_b."""
    Rd = ca.SX.sym("Rd", 3, 3); Rb = ca.SX.sym("Rb", 3, 3); wb = ca.SX.sym("wb", 3); wd = ca.SX.sym("wd", 3)
    qe = _fn("qe", [Rd, Rb], [so3.rot_to_quat(Rd.T @ Rb)])
    _, _, e_w = attitude.attitude_error(Rd, Rb, wb, wd)
    ew = _fn("ew", [Rd, Rb, wb, wd], [e_w])
    for _ in range(20):
        Rd0, _ = _rand_rot(); Rb0, _ = _rand_rot()
        wd0, wb0 = rng.normal(size=3), rng.normal(size=3)
        Rd_t = lambda t: Rd0 @ expm(_skew(wd0) * t)      # (47): R_d' = R_d S(omega_d)
        Rb_t = lambda t: Rb0 @ expm(_skew(wb0) * t)      # (33)
        h = 1e-6
        q0 = np.array(qe(Rd0, Rb0)).ravel()
        dq = (np.array(qe(Rd_t(h), Rb_t(h))).ravel() - np.array(qe(Rd_t(-h), Rb_t(-h))).ravel()) / (2 * h)
        e = np.array(ew(Rd0, Rb0, wb0, wd0)).ravel()
        eta, eps = q0[0], q0[1:]
        # central difference with h = 1e-6: rounding eps/h ~ 2e-10 dominates (measured 9e-11)
        np.testing.assert_allclose(dq[0], -0.5 * eps @ e, atol=1e-9)
        np.testing.assert_allclose(dq[1:], 0.5 * (eta * np.eye(3) + _skew(eps)) @ e, atol=1e-9)


def test_torque_51_gives_53():
    """Along (33)-(34) with the torque (51), s_omega' = -K0 tau0 + d3 (53), by central differences."""
    M = np.array([[0.082, 0.001, -0.002], [0.001, 0.0845, 0.0], [-0.002, 0.0, 0.1377]])
    K0 = [67.5, 45.0, 45.0]; k_eps = 15.0; lam = 3.0
    Rd = ca.SX.sym("Rd", 3, 3); Rb = ca.SX.sym("Rb", 3, 3); wb = ca.SX.sym("wb", 3); wd = ca.SX.sym("wd", 3)
    wdd = ca.SX.sym("wdd", 3)
    R_e, q_e, e_w = attitude.attitude_error(Rd, Rb, wb, wd)
    torque, s_w = attitude.attitude_law(ca.DM(M), wb, R_e, q_e, e_w, wd, wdd, k_eps, K0, lam)
    F = _fn("att", [Rd, Rb, wb, wd, wdd], [torque, s_w])
    from fxtsym.core import scalar as S
    tau_f = lambda x: float(_fn("t", [], [S.tau(ca.SX(x), lam, S.CASADI_DOUBLE)])()["o0"])
    for _ in range(10):
        Rd0, _ = _rand_rot(); Rb0, _ = _rand_rot()
        # keep the error rotation well away from 180 degrees (the eta >= 0 branch is continuous there)
        wd0, wdd0, wb0 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3) * 0.5
        d3 = rng.normal(size=3)
        tq, sw0 = (np.array(v).ravel() for v in F(Rd0, Rb0, wb0, wd0, wdd0))
        wdot = np.linalg.solve(M, tq + _skew(M @ wb0) @ wb0) + d3            # (34)
        h = 1e-5

        def state(t):
            # omega_d(t) = wd0 + wdd0 t, R_d' = R_d S(omega_d); omega_b(t) = wb0 + wdot t, R_b' = R_b S(omega_b)
            Rd_t = Rd0 @ expm(_skew(wd0 * t + 0.5 * wdd0 * t * t))
            Rb_t = Rb0 @ expm(_skew(wb0 * t + 0.5 * wdot * t * t))
            return Rd_t, Rb_t, wb0 + wdot * t, wd0 + wdd0 * t

        sp_ = np.array(F(*state(h), wdd0)[1]).ravel(); sm = np.array(F(*state(-h), wdd0)[1]).ravel()
        sdot = (sp_ - sm) / (2 * h)
        expected = -np.array(K0) * np.array([tau_f(x) for x in sw0]) + d3
        # the expm of a time-varying rate is exact to O(h^2) only; tolerance reflects the difference quotient
        np.testing.assert_allclose(sdot, expected, rtol=1e-5, atol=1e-4)


def test_omega_d_is_the_exact_derivative_of_R_df():
    a = ca.SX.sym("a", 3); ad = ca.SX.sym("ad", 3); ps = ca.SX.sym("ps"); psd = ca.SX.sym("psd")
    R = _fn("R", [a, ps], [desired.desired_attitude(a, ps)])
    W = _fn("W", [a, ad, ps, psd], [desired.desired_angular_velocity(a, ad, ps, psd)])
    for _ in range(50):
        u_f = rng.normal(size=3) + np.array([0, 0, 9.81]); u_fd = rng.normal(size=3) * 5
        psi, psid = rng.uniform(-3, 3), rng.normal()
        h = 1e-6
        Rp = np.array(R(u_f + h * u_fd, psi + h * psid)); Rm = np.array(R(u_f - h * u_fd, psi - h * psid))
        R0 = np.array(R(u_f, psi))
        np.testing.assert_allclose(R0.T @ R0, np.eye(3), atol=1e-12)
        assert np.linalg.det(R0) == pytest.approx(1, abs=1e-12)
        np.testing.assert_allclose(R0[:, 2], u_f / np.linalg.norm(u_f), atol=1e-12)    # (37) on u_f
        A = R0.T @ (Rp - Rm) / (2 * h)
        w = np.array([A[2, 1], A[0, 2], A[1, 0]])
        # central difference with h = 1e-6: rounding eps/h ~ 2e-10 dominates (measured 2.1e-10)
        np.testing.assert_allclose(np.array(W(u_f, u_fd, psi, psid)).ravel(), w, atol=2e-9)


def test_desired_attitude_degenerate_inputs_are_finite():
    a = ca.SX.sym("a", 3); ps = ca.SX.sym("ps")
    R = _fn("R", [a, ps], [desired.desired_attitude(a, ps)])
    for u in ([0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 0, -9.81], [1e-300, 0, 0]):
        out = np.array(R(u, 0.0))
        assert np.all(np.isfinite(out))
        np.testing.assert_allclose(out.T @ out, np.eye(3), atol=1e-9)


def test_filter_discretisation_is_exact():
    uf = ca.SX.sym("uf", 3); u = ca.SX.sym("u", 3)
    f = _fn("f", [uf, u], [desired.filter_step(uf, u, desired.filter_decay(15.0, 0.01))])
    from scipy.integrate import solve_ivp
    u0 = np.array([0.3, -1, 9.0]); uf0 = np.array([0, 0, 9.81])
    sol = solve_ivp(lambda t, y: -15.0 * (y - u0), (0, 0.01), uf0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array(f(uf0, u0)).ravel(), sol.y[:, -1], rtol=0, atol=1e-12)   # measured 4.5e-14
