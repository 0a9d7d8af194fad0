"""Levant's first-order differentiator (fxtsym.quadrotor.differentiator) against its known behaviour.

Continuous form: z0' = known - lambda1 L^(1/2) |z0 - f|^(1/2) sign(z0 - f) + z1, z1' = -lambda0 L sign(z0 - f);
z1 -> f' - known in finite time when |f''| <= L.  Known facts checked here, at several L:

* homogeneity: (f, known, L) -> (k f, k known, k L) scales the whole discrete trajectory by k, and
  (dt, L, f(t), known) -> (e dt, L/e^2, f(t/e), known/e) maps z0 -> z0, z1 -> z1/e (Levant 1998, sec. 3);
* the z1 update moves by exactly lambda0 L dt per step (while z0 != f);
* after the transient, |z1 - f'| = O(L dt) (Levant 1998, Theorem 2: accuracy mu1 L tau); measured
  1.7-2.8 L dt for the signals below (2.8 where |f''| is far below L), asserted <= 3 L dt and
  >= lambda0 L dt / 2 (the chattering step of z1 cannot be smaller).
"""
import math

import casadi as ca
import numpy as np
import pytest

from fxtsym.quadrotor import differentiator as D

LAM0, LAM1 = 1.1, 1.5


def _roll(n):
    """mapaccum of n differentiator steps: (z, [f; known], dt, L) -> z after each step."""
    z = ca.SX.sym("z", 2)
    u = ca.SX.sym("u", 2)
    dt, L = ca.SX.sym("dt"), ca.SX.sym("L")
    z0n, z1n = D.differentiator_step(z[0], z[1], u[0], u[1], dt, L, LAM0, LAM1)
    one = ca.Function("one", [z, u, dt, L], [ca.vertcat(z0n, z1n)])
    return one.mapaccum("roll", n)


def run(f, known, dt, L, z_init=(0.0, 0.0)):
    n = len(f)
    out = np.array(_roll(n)(np.array(z_init), np.vstack([f, known]), dt, L))
    return out[0], out[1]          # z0, z1 after steps 1..n


def sig(t):
    return np.sin(t) + 0.5 * np.cos(1.3 * t)           # |f''| <= 1.845


def dsig(t):
    return np.cos(t) - 0.65 * np.sin(1.3 * t)


@pytest.mark.parametrize("L", [2.0, 5.0, 20.0, 100.0])
def test_converges_with_accuracy_of_order_L_dt(L):
    dt = 1e-3
    t = np.arange(6000) * dt
    z0, z1 = run(sig(t), np.zeros_like(t), dt, L, (float(sig(0.0)), 0.0))
    err = np.abs(z1 - dsig(t + dt))
    late = t >= 2.0
    assert err[late].max() <= 3.0 * L * dt, err[late].max() / (L * dt)
    assert err[late].max() >= 0.5 * LAM0 * L * dt
    # z0 tracks f to O(L dt^2)
    assert np.abs(z0 - sig(t + dt))[late].max() <= 3.0 * L * dt * dt


@pytest.mark.parametrize("L", [0.3, 3.0, 30.0])
def test_z1_moves_by_lambda0_L_dt_per_step(L):
    dt = 1e-3
    t = np.arange(500) * dt
    _, z1 = run(sig(t), np.zeros_like(t), dt, L, (0.2, 0.0))
    steps = np.abs(np.diff(np.r_[0.0, z1]))
    np.testing.assert_allclose(steps, LAM0 * L * dt, rtol=1e-12)


@pytest.mark.parametrize("k", [0.01, 7.0, 250.0])
def test_amplitude_homogeneity(k):
    dt, L = 1e-3, 4.0
    t = np.arange(3000) * dt
    kn = 0.2 * np.cos(2 * t)
    a0, a1 = run(sig(t), kn, dt, L, (0.3, -0.1))
    b0, b1 = run(k * sig(t), k * kn, dt, k * L, (0.3 * k, -0.1 * k))
    np.testing.assert_allclose(b0, k * a0, rtol=1e-9, atol=1e-12 * k)
    np.testing.assert_allclose(b1, k * a1, rtol=1e-9, atol=1e-12 * k)


@pytest.mark.parametrize("e", [0.1, 3.0])
def test_time_homogeneity(e):
    dt, L = 1e-3, 4.0
    k = np.arange(3000)
    t = k * dt
    kn = 0.2 * np.cos(2 * t)
    a0, a1 = run(sig(t), kn, dt, L, (0.3, -0.1))
    # the same signal on a time axis stretched by e, sampled at the same indices
    b0, b1 = run(sig(t), kn / e, e * dt, L / e**2, (0.3, -0.1 / e))
    np.testing.assert_allclose(b0, a0, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b1, a1 / e, rtol=1e-9, atol=1e-12 / e)


def test_velocity_aided_use_estimates_the_unknown_part():
    """f = integral of a known part + u(t): z1 -> u' (here the mismatched disturbance d1 of (42)); L bounds |u''|."""
    dt, L = 1e-3, 0.2
    t = np.arange(8000) * dt
    known = 0.4 * np.cos(0.8 * t)                 # e.g. the measured e_v
    u = 0.3 * np.sin(0.5 * t)                     # |u''| = 0.075 < L
    f = 0.5 * np.sin(0.8 * t) + u
    _, z1 = run(f, known, dt, L, (0.0, 0.0))
    late = t >= 3.0
    err = np.abs(z1 - 0.15 * np.cos(0.5 * (t + dt)))
    assert err[late].max() <= 3.0 * L * dt
    # the estimate of f' is known + z1
    zs, ks = ca.SX.sym("z"), ca.SX.sym("k")
    out = ca.Function("o", [zs, ks], [D.differentiator_output(zs, ks)])
    assert float(out(0.25, -1.0)) == -0.75
