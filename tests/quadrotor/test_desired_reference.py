"""The desired attitude (37)-(40) and omega_d against exactly known attitude trajectories and the definition.

For u_f = n(t) Rz(psi) Ry(theta) e3 (any n > 0) and yaw reference psi, the construction of [23]
(x_c = (cos psi, sin psi, 0), y_bd = z_bd x x_c/|.|, x_bd = y_bd x z_bd) gives exactly
R_df = Rz(psi) Ry(theta) for |theta| < 90 deg, whose body rate is
omega_d = vee(R' R') = (-sin(theta) psi', theta', cos(theta) psi').  These are written from SciPy
rotations and calculus, not from fxtsym.
"""
import math

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fxtsym.quadrotor import desired

a_ = ca.SX.sym("a", 3)
ad_ = ca.SX.sym("ad", 3)
ps_ = ca.SX.sym("ps")
psd_ = ca.SX.sym("psd")
RDF = ca.Function("R", [a_, ps_], [desired.desired_attitude(a_, ps_)])
W = ca.Function("W", [a_, ad_, ps_, psd_], [desired.desired_angular_velocity(a_, ad_, ps_, psd_)])


def zyx(psi, theta):
    return Rotation.from_euler("ZY", [psi, theta]).as_matrix()


def traj(t):
    """An exactly known pitch/yaw trajectory and the magnitude of u_f, with their time derivatives."""
    th, thd = 0.6 * math.sin(1.3 * t), 0.78 * math.cos(1.3 * t)
    psi, psid = 2.0 * t - 0.4, 2.0
    n, nd = 9.81 + math.sin(t), math.cos(t)
    return th, thd, psi, psid, n, nd


def u_f_of(t):
    th, thd, psi, psid, n, nd = traj(t)
    z = zyx(psi, th)[:, 2]
    # d z/dt = Rz(psi) [d/dt Ry(theta) e3] + psi' e3 x z
    z_th = zyx(psi, 0.0) @ np.array([math.cos(th), 0.0, -math.sin(th)])
    zd = thd * z_th + psid * np.cross([0.0, 0.0, 1.0], z)
    return n * z, nd * z + n * zd


@pytest.mark.parametrize("t", [0.0, 0.4, 1.1, 2.9, 5.0])
def test_desired_attitude_is_the_yaw_pitch_rotation(t):
    th, thd, psi, psid, n, nd = traj(t)
    u, ud = u_f_of(t)
    np.testing.assert_allclose(np.array(RDF(u, psi)), zyx(psi, th), rtol=0, atol=1e-14)
    w = np.array(W(u, ud, psi, psid)).ravel()
    np.testing.assert_allclose(w, [-math.sin(th) * psid, thd, math.cos(th) * psid], rtol=0, atol=1e-13)


def test_omega_d_against_finite_differences_of_the_trajectory():
    """The central difference of R_df(t) = Rz(psi(t)) Ry(theta(t)) itself (not of fxtsym's R_df) along t."""
    for t in (0.3, 1.7, 4.2):
        th, thd, psi, psid, n, nd = traj(t)
        u, ud = u_f_of(t)
        k = 1e-5
        Rp = zyx(traj(t + k)[2], traj(t + k)[0])
        Rm = zyx(traj(t - k)[2], traj(t - k)[0])
        A = zyx(psi, th).T @ (Rp - Rm) / (2 * k)
        fd = np.array([A[2, 1], A[0, 2], A[1, 0]])
        np.testing.assert_allclose(np.array(W(u, ud, psi, psid)).ravel(), fd, rtol=0, atol=1e-9)


def test_omega_d_scales_with_the_rates():
    """omega_d is linear in (u_f', psi_d'): doubling both doubles it; u_f' along u_f (pure magnitude change) gives 0."""
    u, ud = u_f_of(0.8)
    psi = traj(0.8)[2]
    w1 = np.array(W(u, ud, psi, 2.0)).ravel()
    w2 = np.array(W(u, 2 * ud, psi, 4.0)).ravel()
    np.testing.assert_allclose(w2, 2 * w1, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(np.array(W(u, 3.0 * u, psi, 0.0)).ravel(), 0.0, atol=1e-14)


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.5])
def test_zero_u_f_gives_the_level_attitude_with_the_yaw_reference(psi):
    """|u_f| = 0: z_bd = e3 (level, thrust up, never down) and x_bd = x_c = (cos psi, sin psi, 0)."""
    for u in ([0.0, 0.0, 0.0], [1e-300, 0.0, 0.0], [0.0, -1e-12, 0.0], [0.0, 0.0, -5e-10]):
        R = np.array(RDF(u, psi))
        np.testing.assert_allclose(R, zyx(psi, 0.0), rtol=0, atol=1e-15)


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.5])
def test_u_f_pointing_down_keeps_the_heading(psi):
    """u_f = -|u| e3 (inverted): z_bd = -e3, and by the construction x_bd = x_c, y_bd = z_bd x x_c."""
    R = np.array(RDF([0.0, 0.0, -9.81], psi))
    xc = np.array([math.cos(psi), math.sin(psi), 0.0])
    np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(R[:, 0], xc, atol=1e-15)
    np.testing.assert_allclose(R[:, 1], np.cross([0, 0, -1.0], xc), atol=1e-15)


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.5])
def test_u_f_parallel_to_the_heading_uses_the_yawed_alternative(psi):
    """u_f along x_c (a 90 degree pitch): z_bd x x_c = 0, so x_c is replaced by its 90 degree yaw rotation
    x_c' = (-sin psi, cos psi, 0): y_bd = z_bd x x_c'/|.| = e3 and x_bd = y_bd x z_bd."""
    xc = np.array([math.cos(psi), math.sin(psi), 0.0])
    for s in (1.0, -1.0):
        R = np.array(RDF(s * 5.0 * xc, psi))
        z = s * xc
        y = np.cross(z, [-math.sin(psi), math.cos(psi), 0.0])
        y /= np.linalg.norm(y)
        np.testing.assert_allclose(R, np.column_stack([np.cross(y, z), y, z]), rtol=0, atol=1e-15)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)


def test_near_the_switch_of_the_heading_guard_the_frame_stays_continuous():
    """Just off the 90-degree pitch (|z_bd x x_c| slightly above the 1e-6 guard) R_df is the regular construction."""
    th = math.pi / 2 - 2e-6
    u = 9.81 * zyx(0.0, th)[:, 2]
    np.testing.assert_allclose(np.array(RDF(u, 0.0)), zyx(0.0, th), rtol=0, atol=1e-9)


def test_filter_rate_and_step_are_40():
    uf, u = ca.SX.sym("uf", 3), ca.SX.sym("u", 3)
    F = ca.Function("f", [uf, u], [desired.filter_rate(uf, u, 15.0), desired.filter_step(uf, u, desired.filter_decay(15.0, 0.002))])
    a, b = np.array([0.1, -0.2, 9.0]), np.array([1.0, 0.5, 10.0])
    r, s = (np.array(v).ravel() for v in F(a, b))
    np.testing.assert_allclose(r, -15.0 * (a - b), rtol=1e-15)
    np.testing.assert_allclose(s, b + math.exp(-0.03) * (a - b), rtol=1e-15)


def test_desired_input_39_and_thrust_38():
    u0 = np.array([0.3, -0.7, 9.9])
    Rdf = zyx(0.4, 0.2)
    Rb = zyx(-0.3, 0.1)
    U0, Rd_, Rb_ = ca.SX.sym("u0", 3), ca.SX.sym("Rd", 3, 3), ca.SX.sym("Rb", 3, 3)
    F = ca.Function("d", [U0, Rd_, Rb_], list(desired.desired_input(U0, Rd_, Rb_, 4.34)))
    u, f = (np.array(v).ravel() for v in F(u0, Rdf, Rb))
    np.testing.assert_allclose(u, Rdf @ (Rb.T @ u0), rtol=0, atol=1e-14)
    assert f[0] == pytest.approx(4.34 * np.linalg.norm(u0), rel=1e-15)      # rotations keep the norm
