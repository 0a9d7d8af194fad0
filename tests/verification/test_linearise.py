"""The linearised sampled-data hover loop (fxtsym.verification.linearise) against independent references.

* the loop algebra (ZOH + a discrete controller with its own state) on a double integrator with a
  first-order lag under a PD law with a filtered derivative: its one-period transition matrix in
  closed form (calculus), python-control's ``c2d`` and finite differences of a period integrated
  by ``solve_ivp``;
* the quadrotor's Phi against finite differences of one period of the loop that flies: the
  generated C controller and mixer (through the binding) and the plant (31)-(34) with rotor lag
  written again here with NumPy/SciPy rotations, integrated by ``solve_ivp``.
"""
import math

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from conftest import require_tool
from fxtsym import scenarios as S
from fxtsym.core.errors import InputError
from fxtsym.verification.linearise import NotLinearisable, close_loop, hover_model, zoh

PRAC_PATH = S.shipped("paper_vehicle_practical")
PRAC = S.load(PRAC_PATH)


# -- the loop algebra on a double integrator with lag -------------------------------------------------------

def _di_closed_form(T, tau, kp, kd, a):
    """x'' = f, f' = (u - f)/tau, u held: the exact one-period map; the controller state c (a filtered
    velocity) c+ = a c + (1 - a) v, u = -kp x - kd c.  State (x, v, f, c)."""
    e = math.exp(-T / tau)
    Ad = np.array([[1, T, tau * T - tau ** 2 * (1 - e)],
                   [0, 1, tau * (1 - e)],
                   [0, 0, e]])
    Bd = np.array([[T ** 2 / 2 - tau * T + tau ** 2 * (1 - e)], [T - tau * (1 - e)], [1 - e]])
    K = np.array([[-kp, 0, 0]])                       # u = K x + (-kd) c
    top = np.hstack([Ad + Bd @ K, Bd * (-kd)])
    bottom = np.array([[0, 1 - a, 0, a]])
    return np.vstack([top, bottom])


def _di_pieces(tau, kp, kd, a):
    A = np.array([[0, 1, 0], [0, 0, 1], [0, 0, -1 / tau]])
    B = np.array([[0], [0], [1 / tau]])
    C = np.eye(3)                                    # y = (x, v, f)
    F, G = np.array([[a]]), np.array([[0, 1 - a, 0]])
    H, D = np.array([[-kd]]), np.array([[-kp, 0, 0]])
    return A, B, C, F, G, H, D


@pytest.mark.parametrize("T,tau,kp,kd,a", [(0.01, 0.02, 40.0, 9.0, 0.3), (0.002, 0.072, 4.0, 3.0, 0.0),
                                           (0.02, 0.005, 100.0, 30.0, 0.8)])
def test_loop_of_a_double_integrator_with_lag_matches_closed_form_c2d_and_a_simulated_period(T, tau, kp, kd, a):
    A, B, C, F, G, H, D = _di_pieces(tau, kp, kd, a)
    Ad, Bd = zoh(A, B, T)
    phi = close_loop(Ad, Bd, C, F, G, H, D)
    ref = _di_closed_form(T, tau, kp, kd, a)
    assert np.allclose(phi, ref, rtol=1e-10, atol=1e-12)
    # python-control's c2d (an independent ZOH)
    sysd = control.c2d(control.ss(A, B, np.eye(3), np.zeros((3, 1))), T, method="zoh")
    assert np.allclose(sysd.A, Ad, atol=1e-12) and np.allclose(sysd.B, Bd, atol=1e-12)
    # finite differences of one period: controller step, then the plant integrated with u held
    def period(z):
        x, c = z[:3], z[3]
        u = -kp * x[0] - kd * c
        sol = solve_ivp(lambda t, s: A @ s + B[:, 0] * u, (0, T), x, rtol=1e-12, atol=1e-14, method="DOP853")
        return np.concatenate([sol.y[:, -1], [a * c + (1 - a) * x[1]]])
    eps = 1e-6
    J = np.column_stack([(period(eps * e) - period(-eps * e)) / (2 * eps) for e in np.eye(4)])
    assert np.allclose(J, phi, atol=1e-7)
    # the spectral radius decides stability: here, against the characteristic polynomial's roots
    ev = np.sort_complex(np.linalg.eigvals(phi))
    roots = np.sort_complex(np.roots(np.poly(ref)))
    assert np.allclose(ev, roots, atol=1e-8)


def test_a_known_unstable_loop_is_unstable_and_a_slow_one_stable():
    """PD on a double integrator with a slow lag: stable for small gains, unstable for large (the closed form
    of the continuous loop s^2 (tau s + 1) + kd s + kp: Routh says stable iff kd > tau kp)."""
    tau, T = 0.05, 0.001
    for kp, kd, stable in ((10.0, 2.0, True), (100.0, 2.0, False), (100.0, 6.0, True)):
        A, B, C, F, G, H, D = _di_pieces(tau, kp, kd, 0.0)
        Ad, Bd = zoh(A, B, T)
        rho = np.abs(np.linalg.eigvals(close_loop(Ad, Bd, C, F, G, H, D))).max()
        assert (rho < 1) == stable == (kd > tau * kp), (kp, kd, rho)


# -- the quadrotor -------------------------------------------------------------------------------------------

def _plant_rhs(z, f_cmd, vehicle, tau):
    """(31)-(34) with rotor lag, written again: z = [p, v, q (scalar first), omega, f (4)]."""
    r = vehicle.rotors
    ang = {"+": (0, 90, 180, 270), "x": (45, 135, 225, 315)}[r.layout]
    xs = [r.arm * math.cos(math.radians(d)) for d in ang]
    ys = [r.arm * math.sin(math.radians(d)) for d in ang]
    f = z[13:17]
    thrust = f.sum()
    torque = np.array([np.dot(ys, f), -np.dot(xs, f), np.dot([s * r.c_tau_f for s in r.spin], f)])
    q = z[6:10] / np.linalg.norm(z[6:10])
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    M = np.array(vehicle.inertia)
    w = z[10:13]
    v_dot = thrust / vehicle.mass * R[:, 2] - np.array([0, 0, vehicle.gravity])
    q_dot = 0.5 * np.concatenate([[-np.dot(q[1:], w)], q[0] * w + np.cross(q[1:], w)])
    w_dot = np.linalg.solve(M, torque - np.cross(w, M @ w))
    return np.concatenate([z[3:6], v_dot, q_dot, w_dot, (f_cmd - f) / tau])


@pytest.fixture(scope="module")
def binding(tmp_path_factory):
    require_tool("gcc", "gcc")
    from fxtsym.codegen import generate
    from fxtsym.integrations import load
    out = tmp_path_factory.mktemp("lin") / "generated"
    generate(out, PRAC_PATH)
    return load(out)


def test_hover_loop_equals_finite_differences_of_the_flying_loop(binding):
    """Phi against one control period of the generated C (step + mixer) and an independent plant (solve_ivp)."""
    model = hover_model(PRAC)
    rate, lag = 250.0, 0.03
    loop = model.loop(rate, lag)
    dt = 1.0 / rate
    v = PRAC.vehicle
    m, g = v.mass, v.gravity
    ctl = binding
    names = loop.names
    t_steady = 100.0

    def period(dx):
        """[p, v, q_v, omega, f] and [u_f, omega_d_prev, omega_d_dot] after one period, from hover + dx."""
        p, vel, qv, w, f = dx[0:3], dx[3:6], dx[6:9], dx[9:12], dx[12:16] + m * g / 4
        uf, wprev, wdot = dx[16:19] + np.array([0, 0, g]), dx[19:22], dx[22:25]
        q = np.concatenate([[1.0], qv])
        q /= np.linalg.norm(q)
        ctl.reset()
        st = ctl.state
        st.t, st.initialized = t_steady, 1.0
        st.u_f, st.omega_d_prev, st.omega_d_dot = uf, wprev, wdot
        st.z0, st.z1 = p, np.zeros(3)          # sigma = z0 - e_p = 0: the differentiator's correction is 0
        meas = {"p": p, "v": vel, "q": q, "omega": w}
        sp = {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0, "psi_d_dot": 0.0}
        ctl.step(sp, meas, dt)
        f_cmd = ctl.mix().rotor_thrust.copy()
        z = np.concatenate([p, vel, q, w, f])
        sol = solve_ivp(lambda t, s: _plant_rhs(s, f_cmd, v, lag), (0, dt), z, method="DOP853", rtol=1e-12,
                        atol=1e-14)
        zn = sol.y[:, -1]
        qn = zn[6:10] / np.linalg.norm(zn[6:10])
        qn = qn * np.sign(qn[0])
        st = ctl.state
        return np.concatenate([zn[0:6], qn[1:4], zn[10:13], zn[13:17] - m * g / 4,
                               st.u_f - np.array([0, 0, g]), st.omega_d_prev, st.omega_d_dot])

    assert len(names) == 25 and names[12] == "rotor_thrust[0]" and names[16] == "u_f[0]"
    base = period(np.zeros(25))
    assert np.abs(base).max() < 1e-9                      # hover is an equilibrium of the flying loop
    eps = 1e-6
    J = np.column_stack([(period(eps * e) - period(-eps * e)) / (2 * eps) for e in np.eye(25)])
    scale = np.maximum(np.abs(loop.phi), 1.0)
    err = np.abs(J - loop.phi) / scale
    assert err.max() < 1e-7, (np.unravel_index(err.argmax(), err.shape), err.max())
    # the eigenvalues themselves
    assert abs(np.abs(np.linalg.eigvals(J)).max() - loop.spectral_radius()) < 1e-6


def test_the_paper_variant_and_the_plain_differentiator_are_refused_with_the_reason():
    paper = S.replace(PRAC, controller={"variant": "paper"})
    with pytest.raises(NotLinearisable, match=r"variant 'paper'.*sign\(s\)"):
        hover_model(paper)
    plain = S.replace(PRAC, differentiator={"kind": "levant"})
    with pytest.raises(NotLinearisable, match=r"kind 'levant'.*levant_velocity_aided"):
        hover_model(plain)


@pytest.mark.parametrize("rate,lag,what", [(-5.0, 0.02, "control_rate=-5.0"), (math.nan, 0.02, "control_rate=nan"),
                                           (500.0, -0.1, "time_constant=-0.1"), (500.0, math.inf, "time_constant=inf")])
def test_bad_rate_or_lag_is_one_line_naming_the_value(rate, lag, what):
    model = hover_model(PRAC)
    with pytest.raises(InputError, match=what) as exc:
        model.loop(rate, lag)
    assert "\n" not in str(exc.value) and "rule" in str(exc.value)


def test_equilibrium_and_determinism():
    model = hover_model(PRAC)
    *_, resid = model.controller(0.002)
    assert resid < 1e-12
    a, b = model.loop(500.0, 0.02), hover_model(PRAC).loop(500.0, 0.02)
    assert np.array_equal(a.phi, b.phi)
    assert np.isfinite(a.phi).all()
