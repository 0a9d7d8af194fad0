"""P10, the practical variant's integral action (fxtsym.quadrotor.practical): off by default and then the step
is unchanged bit for bit; with it, the law is the practical law plus -xi (checked on the thrust upright), the
state follows xi' = k_I^2 clamp(s, +-s_cap) written here, and stays within +-integral_limit for any input."""
import dataclasses

import casadi as ca
import numpy as np

from fxtsym import scenarios as S
from fxtsym.quadrotor import controller as C

PRAC = S.load(S.shipped("paper_vehicle_practical"))
ON = dataclasses.replace(PRAC, practical=dataclasses.replace(PRAC.practical, integral_gain=2.0, integral_limit=6.0))


def _io(scn):
    lay = C.layout_for(scn)
    step = C.build_step(scn)
    P = np.array(C.params_vector(scn))
    X0 = np.array(C.build_reset(scn)(P)).ravel()
    return lay, step, P, X0


def _vec(kind, lay, **fields):
    out = []
    for name, n in lay[kind]:
        v = np.ravel(fields.get(name, np.zeros(n)))
        out += list(v if v.size == n else np.broadcast_to(v, n))
    return np.array(out, float)


def _field(kind, lay, vec, name):
    vec = np.array(vec, dtype=float)
    i = 0
    for f, n in lay[kind]:
        if f == name:
            return np.ravel(vec)[i:i + n]
        i += n
    raise KeyError(name)


def test_the_state_has_the_integral_and_reset_clears_it():
    lay, _, P, X0 = _io(ON)
    assert ("integral", 3) in lay["state"] and ("integral_gain", 1) in lay["params"]
    np.testing.assert_array_equal(_field("state", lay, X0, "integral"), 0.0)


def test_off_by_default_the_step_is_unchanged():
    """integral_gain = 0 (the shipped scenario): from reset the integral state stays exactly 0, so u0 - xi = u0."""
    rng = np.random.default_rng(4)
    lay, step, P, X0 = _io(PRAC)
    for _ in range(50):
        X = X0.copy()
        sp = _vec("setpoint", lay, p_d=rng.normal(0, 1, 3), v_d=rng.normal(0, 1, 3))
        y = _vec("meas", lay, p=rng.normal(0, 1, 3), v=rng.normal(0, 1, 3), q=[1, 0, 0, 0])
        Xn, cmd = step(P, X, sp, y, 0.002)
        np.testing.assert_array_equal(_field("state", lay, Xn, "integral"), 0.0)


def test_the_term_is_subtracted_from_u0_and_integrates_s():
    lay, step, P, X0 = _io(ON)
    m = ON.vehicle.mass
    rng = np.random.default_rng(5)
    dt, k, cap, lim = 0.002, 2.0, ON.practical.s_cap, 6.0
    for _ in range(40):
        sp = _vec("setpoint", lay, p_d=[0, 0, 1.0])
        y = _vec("meas", lay, p=[0, 0, 1.0] + rng.normal(0, 0.02, 3), v=rng.normal(0, 0.05, 3), q=[1, 0, 0, 0])
        X = X0.copy()
        Xn0, c0 = step(P, X, sp, y, dt)
        xi = np.array([0.0, 0.0, rng.uniform(-3, 3)])
        i = [j for j, (f, n) in enumerate(lay["state"]) if f == "integral"][0]
        off = sum(n for _, n in lay["state"][:i])
        X[off:off + 3] = xi
        Xn1, c1 = step(P, X, sp, y, dt)
        # upright (z_b = e3) and inside every limit: thrust = m (u0_z - xi_z), the demand before the mixer
        d0, d1 = _field("command", lay, c0, "demand")[0], _field("command", lay, c1, "demand")[0]
        assert abs((d0 - d1) - m * xi[2]) <= 1e-9 * abs(d0)
        s = _field("command", lay, c1, "s")
        want = np.clip(xi + dt * k * k * np.clip(s, -cap, cap), -lim, lim)
        np.testing.assert_allclose(_field("state", lay, Xn1, "integral"), want, rtol=1e-14, atol=1e-15)


def test_the_integral_stays_within_its_limit_for_any_input():
    lay, step, P, X0 = _io(ON)
    rng = np.random.default_rng(6)
    X = X0.copy()
    for k in range(300):
        sp = _vec("setpoint", lay, p_d=rng.normal(0, 10 ** rng.uniform(-1, 3), 3))
        y = _vec("meas", lay, p=rng.normal(0, 1, 3), v=rng.normal(0, 10, 3), q=[1, 0, 0, 0])
        if k % 50 == 0:
            X = X0.copy()
        Xn, _ = step(P, X, sp, y, 0.01 if k % 2 else 1e300)
        xi = _field("state", lay, Xn, "integral")
        Xn = np.array(Xn, dtype=float).ravel()
        assert np.all(np.isfinite(Xn)) and np.all(np.abs(xi) <= 6.0)
        X = Xn.copy()
        i = sum(n for f, n in lay["state"][:[f for f, _ in lay["state"]].index("integral")])
        X[i:i + 3] = rng.choice([-1e30, 1e30, 3.0], 3) if k % 7 == 0 else X[i:i + 3]
