"""The practical variant (fxtsym.quadrotor.practical): each deviation is the identity where its limit is not active,
and each limit does what it says, checked against formulas written here."""
import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from fxtsym import scenarios as S
from fxtsym.core import limits as L
from fxtsym.core import scalar as SC
from fxtsym.quadrotor import attitude, controller as C, practical as PR

PRAC = S.load(S.shipped("paper_vehicle_practical"))
rng = np.random.default_rng(21)


def _f(expr_fn, n_in):
    xs = [ca.SX.sym(f"x{i}") for i in range(n_in)]
    out = expr_fn(*xs)
    return ca.Function("f", xs, list(out) if isinstance(out, tuple) else [out])


def test_soft_saturation_matches_its_definition():
    F = _f(lambda x: L.soft_saturation(x, 1.0, 0.5), 1)
    for x in np.concatenate([np.linspace(-20, 20, 4001), [0.0, 1.0, -1.0, 1e300, -1e300]]):
        y, dy = (float(v) for v in F(x))
        a = abs(x)
        ref = x if a <= 1 else math.copysign(1 + 0.5 * math.tanh((a - 1) / 0.5), x)
        dref = 1.0 if a <= 1 else 1 / math.cosh(min((a - 1) / 0.5, 300)) ** 2
        assert y == pytest.approx(ref, abs=1e-15) and dy == pytest.approx(dref, abs=1e-15)
        assert abs(y) < 1.5 + 1e-15
    # the derivative is the derivative: central differences away from the kink of dy at |x| = 1
    for x in (-3.0, -1.3, 0.2, 1.7, 4.0):
        h = 1e-6
        num = (float(F(x + h)[0]) - float(F(x - h)[0])) / (2 * h)
        assert num == pytest.approx(float(F(x)[1]), rel=1e-6, abs=1e-9)   # round-off of the quotient ~1e-10


def test_boundary_layer_is_sign_outside_and_linear_inside():
    F = _f(lambda s: L.boundary_layer(s, 0.1), 1)
    for s in (-5, -0.1, 0.1, 3):
        assert float(F(s)) == math.copysign(1.0, s)
    for s in (-0.05, 0.0, 0.07):
        assert float(F(s)) == pytest.approx(s / 0.1)


def _params(scn=PRAC, **override):
    vals = C.default_params(scn)
    for k, v in override.items():
        vals[k] = [v] * len(vals[k])
    return vals


def test_acceleration_limit():
    P = _params()
    Pn = {k: (v[0] if len(v) == 1 else ca.DM(v)) for k, v in P.items()}
    u = ca.SX.sym("u", 3)
    F = ca.Function("lim", [u], [PR.limit_acceleration(u, Pn)])
    m, h = PRAC.vehicle.mass, PRAC.practical.thrust_headroom
    fmin, fmax = PRAC.vehicle.rotors.thrust_min, PRAC.vehicle.rotors.thrust_max
    uz_min, u_max = 4 * (fmin + h * (fmax - fmin)) / m, 4 * (fmax - h * (fmax - fmin)) / m
    tilt = math.radians(PRAC.practical.max_tilt_deg)
    for _ in range(2000):
        u0 = rng.normal(size=3) * 10 ** rng.uniform(-1, 3) + [0, 0, 9.81]
        out = np.array(F(u0)).ravel()
        assert uz_min - 1e-12 <= out[2] <= u_max + 1e-12
        assert np.linalg.norm(out) <= u_max * (1 + 1e-12)
        assert math.atan2(np.linalg.norm(out[:2]), out[2]) <= tilt + 1e-12
        inside = (uz_min <= u0[2] <= u_max and np.linalg.norm(u0) <= u_max
                  and math.atan2(np.linalg.norm(u0[:2]), u0[2]) <= tilt)
        if inside:
            np.testing.assert_allclose(out, u0, rtol=0, atol=1e-14)
        else:                               # the horizontal direction is kept
            if np.linalg.norm(u0[:2]) > 0 and np.linalg.norm(out[:2]) > 0:
                np.testing.assert_allclose(out[:2] / np.linalg.norm(out[:2]), u0[:2] / np.linalg.norm(u0[:2]),
                                           atol=1e-12)


def _identity_scenario():
    """Practical variant with (38)/(39) kept and limits far away: it must reproduce the paper's step."""
    ro = dataclasses.replace(PRAC.vehicle.rotors, thrust_min=-1e6, thrust_max=1e6, c_tau_f=10.0, arm=10.0)
    pr = dataclasses.replace(PRAC.practical, desired_input="paper39", thrust="norm", thrust_headroom=0.0,
                             max_tilt_deg=89.9, error_linear=50.0, s_cap=1e3, attitude_rate_linear=1e3,
                             attitude_s_linear=1e3)
    return dataclasses.replace(PRAC, vehicle=dataclasses.replace(PRAC.vehicle, rotors=ro), practical=pr)


def test_inside_the_region_the_practical_step_is_the_paper_s_step():
    scn = _identity_scenario()
    paper_scn = dataclasses.replace(scn, controller=S.model.Controller("paper"))
    prac, paper = C.build_step(scn), C.build_step(paper_scn)
    Pp = np.array(C.params_vector(scn))
    Pq = np.array(C.params_vector(paper_scn))
    assert np.array_equal(Pq[:C.size("params")], Pp[:C.size("params")])
    lay = C.layout_for(scn)
    eps = scn.practical.position_boundary
    checked = 0
    for _ in range(400):
        x = 0.2 * rng.normal(size=C.size("state"))
        x[1:4] += [0, 0, 9.81]
        x[-1] = 1.0
        x[0] = abs(x[0]) * 3
        r = rng.normal(size=C.size("setpoint")) * 0.3       # moderate demand: u0 stays well inside the tilt limit
        y = rng.normal(size=C.size("meas")) * 0.3
        y[6:10] = [1, 0.05, -0.03, 0.02]
        dt = 1e-3
        xq, cq = (np.array(v).ravel() for v in paper(Pq, x, r, y, dt))
        xp, cp = (np.array(v).ravel() for v in prac(Pp, np.r_[x, 0.0, 0.0, 0.0], r, y, dt))   # P10's integral: 0
        assert np.array_equal(xp[len(xq):], [0.0, 0.0, 0.0])              # integral_gain = 0: it stays 0
        xp = xp[:len(xq)]
        s = cq[4:7]
        if np.abs(s).min() <= eps:          # inside the boundary layer the law differs, by design (P1)
            continue
        # u of (39) from the filter update u_f+ = u + exp(-gamma dt)(u_f - u); |u| = |u0|, and with the
        # attitude near R_df u ~ u0: skip demands pointing below the horizon (the tilt limit P4 acts there)
        g = math.exp(-scn.attitude.gamma * dt)
        u = (xq[1:4] - g * x[1:4]) / (1 - g)
        if not u[2] > 0.2 * np.linalg.norm(u):
            continue
        checked += 1
        np.testing.assert_allclose(xp, xq, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(cp[:len(cq)], cq, rtol=1e-11, atol=1e-11)
        i = sum(n for name, n in lay["command"][:-1])
        # P8 did not act: demand = command, up to the rounding of A (A^-1 w), relative to the largest component
        np.testing.assert_allclose(cp[i:i + 4], cp[0:4], rtol=0, atol=1e-12 * np.abs(cp[0:4]).max())
    assert checked > 100


def test_P7_keeps_53():
    """With the saturated k_eps eps (P7 active: |k_eps eps| > attitude_rate_linear), s_omega' = -K0 tau0 + d3 still."""
    M = np.array(PRAC.vehicle.inertia)
    K0, k_eps, lam = list(PRAC.attitude.K0), PRAC.attitude.k_eps, PRAC.attitude.lambda_omega
    P = {"k_eps": k_eps, "attitude_rate_linear": 1.0, "attitude_rate_margin": 0.5}
    Rd = ca.SX.sym("Rd", 3, 3); Rb = ca.SX.sym("Rb", 3, 3); wb = ca.SX.sym("wb", 3); wd = ca.SX.sym("wd", 3)
    wdd = ca.SX.sym("wdd", 3)
    R_e, q_e, e_w = attitude.attitude_error(Rd, Rb, wb, wd)
    torque, s_w = attitude.attitude_law(ca.DM(M), wb, R_e, q_e, e_w, wd, wdd, k_eps, K0, lam,
                                        surface=PR.attitude_surface(P))
    F = ca.Function("att", [Rd, Rb, wb, wd, wdd], [torque, s_w, q_e])
    tau_f = ca.Function("tau", [x := ca.SX.sym("x")], [SC.tau(x, lam, SC.CASADI_DOUBLE)])

    def skew(w):
        return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])

    tested = 0
    for _ in range(20):
        Rd0 = expm(skew(rng.normal(size=3)))
        Rb0 = Rd0 @ expm(skew(rng.normal(size=3) * 0.8))      # errors of up to ~90 degrees
        wd0, wdd0, wb0 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3) * 0.5
        d3 = rng.normal(size=3)
        tq, sw0, qe0 = (np.array(v).ravel() for v in F(Rd0, Rb0, wb0, wd0, wdd0))
        if np.linalg.norm(k_eps * qe0[1:]) < 1.6:             # P7 must be active for this test
            continue
        tested += 1
        wdot = np.linalg.solve(M, tq + skew(M @ wb0) @ wb0) + d3
        h = 1e-5

        def state(t):
            return (Rd0 @ expm(skew(wd0 * t + 0.5 * wdd0 * t * t)), Rb0 @ expm(skew(wb0 * t + 0.5 * wdot * t * t)),
                    wb0 + wdot * t, wd0 + wdd0 * t)

        sdot = (np.array(F(*state(h), wdd0)[1]).ravel() - np.array(F(*state(-h), wdd0)[1]).ravel()) / (2 * h)
        expected = -np.array(K0) * np.array([float(tau_f(v)) for v in sw0]) + d3
        np.testing.assert_allclose(sdot, expected, rtol=1e-5, atol=1e-4)
    assert tested >= 5


def test_thrust_projection_P6():
    P = {k: (v[0] if len(v) == 1 else ca.DM(v)) for k, v in _params().items()}
    u0 = ca.SX.sym("u0", 3)
    q = ca.SX.sym("q", 4)
    from fxtsym.core.so3 import quat_to_rot
    F = ca.Function("T", [u0, q], [PR.thrust_command(u0, u0, quat_to_rot(q), P)])
    m = PRAC.vehicle.mass
    lo, hi = (4 * (PRAC.vehicle.rotors.thrust_min + 0.2 * 26.6), 4 * (26.6 - 0.2 * 26.6))
    # upright: m u0_z; upside down: the minimum collective thrust (never push the vehicle downwards)
    assert float(F([0.1, 0.2, 9.81], [1, 0, 0, 0])) == pytest.approx(m * 9.81)
    assert float(F([0, 0, 9.81], [0, 1, 0, 0])) == pytest.approx(lo)
    th = math.radians(60)
    assert float(F([0, 0, 9.81], [math.cos(th / 2), math.sin(th / 2), 0, 0])) == pytest.approx(
        max(lo, min(hi, m * 9.81 * math.cos(th))))


def test_P9_saturates_the_reaching_term_of_53():
    """With P9, tau0 = tau(sat(s_omega)): identity inside, bounded by tau(linear + margin) outside."""
    P = {"attitude_s_linear": 0.5, "attitude_s_margin": 0.5}
    reach = PR.attitude_reach(P)
    F = _f(lambda s: reach(s), 1)
    for s in (-30.0, -2.0, -0.4, 0.0, 0.3, 0.5, 0.9, 7.0, 1e30):
        v = float(F(s))
        if abs(s) <= 0.5:
            assert v == s
        else:
            assert 0.5 < abs(v) <= 1.0 and math.copysign(1, v) == math.copysign(1, s)
            assert v == pytest.approx(math.copysign(0.5 + 0.5 * math.tanh((abs(s) - 0.5) / 0.5), s))


def test_P9_is_applied_inside_the_attitude_law():
    """attitude_law with ``reach``: torque = M (-K0 tau(sat(s_omega)) - k_eps e_omega / 2) at q_e = 1, omega_b = 0,
    omega_d = omega_d' = 0 (so s_omega = e_omega), tau from the 50-digit reference and sat written out; without
    ``reach`` the paper's -K0 tau(s_omega), more than twice as large at |s_omega| = 5 rad/s."""
    from reference import tau_ref
    P = {"attitude_s_linear": 0.5, "attitude_s_margin": 0.5}
    M = np.diag([0.0820, 0.0845, 0.1377])
    K0, k_eps, lam = [45.0, 45.0, 45.0], 2.0, 1.3
    e_w = np.array([5.0, -0.3, 2.0])
    z3 = ca.DM.zeros(3)
    outs = {}
    for name, reach in (("P9", PR.attitude_reach(P)), ("paper", None)):
        tq, s_w = attitude.attitude_law(ca.DM(M), z3, ca.DM.eye(3), ca.DM([1, 0, 0, 0]), ca.DM(e_w), z3, z3, k_eps, K0,
                                        lam, reach=reach)
        outs[name] = (np.array(ca.evalf(tq)).ravel(), np.array(ca.evalf(s_w)).ravel())
    sat = lambda s: s if abs(s) <= 0.5 else math.copysign(0.5 + 0.5 * math.tanh((abs(s) - 0.5) / 0.5), s)
    for name, arg in (("P9", [sat(s) for s in e_w]), ("paper", list(e_w))):
        want = M @ np.array([-K0[i] * float(tau_ref(arg[i], lam)) - 0.5 * k_eps * e_w[i] for i in range(3)])
        np.testing.assert_allclose(outs[name][0], want, rtol=1e-12)
        np.testing.assert_allclose(outs[name][1], e_w, rtol=0)
    assert abs(outs["paper"][0][0]) > 2 * abs(outs["P9"][0][0])
