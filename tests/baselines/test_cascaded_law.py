"""The cascaded baseline's step (its CasADi Function) against the independent NumPy transcription of PX4's
structure (tests/baselines/cascaded_numpy.py), a closed-loop linear case with known poles, and the anti-windup
of each integral on a known saturation case."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import cascaded_numpy as ref
from cascaded_cases import BASE, LAY, SCN, fields, random_case, record, reference_params, split_record, vector
from fxtsym.baselines import cascaded as C

STEP = C.build_step(SCN)
RESET = C.build_reset(SCN)


def run(p, x, sp, y, dt):
    xn, u = STEP(*split_record(record(p, x, sp, y, dt)))
    return fields("state", np.array(xn)), fields("command", np.array(u))


def allocation_feasible(p, wrench):
    """The exact rotor thrusts of a wrench on the '+' airframe (rotors at 0, 90, 180, 270 degrees, written here
    from the scenario's arm, spin and c_tau_f), and whether they are inside [f_min, f_max]."""
    ro = SCN.vehicle.rotors
    ang = np.radians([0, 90, 180, 270])
    x, y = ro.arm * np.cos(ang), ro.arm * np.sin(ang)
    A = np.vstack([np.ones(4), y, -x, np.array(ro.spin) * ro.c_tau_f])
    f = np.linalg.solve(A, wrench)
    return bool(np.all(f >= ro.thrust_min - 1e-9) and np.all(f <= ro.thrust_max + 1e-9))


def close(a, b, tol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


def test_the_rotor_geometry_the_test_assumes_is_the_scenarios():
    ang = np.radians([0, 90, 180, 270])
    assert np.allclose(BASE["rotor_x"], SCN.vehicle.rotors.arm * np.cos(ang), atol=1e-12)
    assert np.allclose(BASE["rotor_y"], SCN.vehicle.rotors.arm * np.sin(ang), atol=1e-12)


@pytest.mark.parametrize("scale", [0.02, 0.3, 1.0, 10.0])
def test_step_equals_the_numpy_transcription_of_px4(scale):
    """Random gains, attitudes, errors (x10: the velocity, tilt and thrust limits act) and filter states; where
    the rotors can realise the demanded wrench the command is that wrench and every state and command field
    equals the reference's; elsewhere every field before the rate integral does."""
    rng = np.random.default_rng(int(scale * 100))
    n_feasible = n_limited = 0
    for i in range(150):
        p, x, sp, y, dt = random_case(rng, scale, first=(i % 10 == 0))
        xn, u = run(p, x, sp, y, dt)
        X = {k: np.asarray(v) for k, v in x.items()}
        X["first"] = x["initialized"] < 0.5
        rxn, ru = ref.step(reference_params(p), X, sp, y, dt)
        feasible = allocation_feasible(p, ru["demand"])
        for k in ("demand", "vel_sp", "acc_sp", "omega_d", "e_omega", "q_e", "e_p", "e_v"):
            assert close(u[k], ru[k]), (i, k, u[k], ru[k])
        for k in ("vel_int", "v_prev", "v_dot", "omega_prev", "omega_dot"):
            assert close(xn[k], rxn[k]), (i, k, xn[k], rxn[k])
        if feasible:
            n_feasible += 1
            assert close(xn["rate_int"], rxn["rate_int"]), (i, xn["rate_int"], rxn["rate_int"])
            assert close(np.r_[u["thrust"], u["torque"]], ru["demand"]), i
        n_limited += int(np.linalg.norm(ru["acc_sp"][:2]) > 9.81 * math.tan(float(p["max_tilt"][0])))
    print(f"scale {scale}: {n_feasible} of 150 cases inside the rotors' limits, {n_limited} with the tilt limit active")
    if scale <= 0.02:
        assert n_feasible >= 25
    if scale >= 10:
        assert n_limited >= 50


def _vertical_flight(z0, duration, dt=0.002):
    """Level hover on the z axis with the wrench applied exactly (z'' = T/m - g, exact zero-order hold)."""
    p = {k: np.array(v, float) for k, v in BASE.items()}
    x = {k: np.array(v) for k, v in fields("state", np.array(RESET(vector("params", p)))).items()}
    sp = {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0, "psi_d_dot": 0.0}
    z, vz, out = z0, 0.0, []
    m, g = SCN.vehicle.mass, SCN.vehicle.gravity
    for _ in range(int(round(duration / dt))):
        y = {"p": np.array([0, 0, z]), "v": np.array([0, 0, vz]), "q": np.array([1.0, 0, 0, 0]), "omega": np.zeros(3)}
        x, u = run(p, x, sp, y, dt)
        a = float(u["thrust"][0]) / m - g
        z, vz = z + vz * dt + 0.5 * a * dt * dt, vz + a * dt
        out.append(z)
    return np.array(out), x, p


def test_vertical_loop_has_the_poles_of_its_gains():
    """Small vertical error, no limit active: z follows s^3 + k_v s^2 + (k_v k_p + k_i) s + k_i k_p = 0
    (position P around a velocity PI), to the 2 ms zero-order hold's effect."""
    kp, kv, ki = (float(BASE[k][2]) for k in ("pos_p", "vel_p", "vel_i"))
    dt, T = 0.002, 6.0
    zs, _, _ = _vertical_flight(0.05, T, dt)
    A = np.array([[0, 1, 0], [-kv * kp, -kv, 1], [-ki * kp, -ki, 0]], float)   # (z, z', I)
    lin = np.array([(expm(A * dt * (k + 1)) @ np.array([0.05, 0.0, 0.0]))[0] for k in range(len(zs))])
    poles = np.linalg.eigvals(np.array([[0, 1, 0], [0, 0, 1], [-ki * kp, -(kv * kp + ki), -kv]]))
    err = np.abs(zs - lin).max()
    print(f"vertical poles {np.sort_complex(poles)}; max |z - linear model| = {err * 1e3:.3g} mm of 50 mm")
    assert np.all(poles.real < 0)
    assert err < 0.02 * 0.05
    assert abs(zs[-1]) < 0.01 * 0.05 * 10


def test_vertical_integral_does_not_wind_up_while_the_thrust_is_clamped():
    """20 m below the setpoint (the thrust at its collective maximum, the error pushing up): the vertical
    velocity integral stays 0 (PX4's conditional integration), where a plain integral would grow."""
    p = {k: np.array(v, float) for k, v in BASE.items()}
    x = {k: np.array(v) for k, v in fields("state", np.array(RESET(vector("params", p)))).items()}
    sp = {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0, "psi_d_dot": 0.0}
    y = {"p": np.array([0, 0, -20.0]), "v": np.zeros(3), "q": np.array([1.0, 0, 0, 0]), "omega": np.zeros(3)}
    for _ in range(200):
        x, u = run(p, x, sp, y, 0.002)
    _, t_hi = (4 * (SCN.vehicle.rotors.thrust_min + 0.2 * 26.6), 4 * (26.6 - 0.2 * 26.6))
    assert u["demand"][0] == pytest.approx(t_hi, rel=1e-12)
    assert x["vel_int"][2] == 0.0
    plain = 200 * 0.002 * BASE["vel_i"][2] * BASE["vel_max_z"][0]
    print(f"vertical integral after 0.4 s clamped: 0 (a plain integral: {plain:.3g} m/s^2)")


def test_horizontal_integral_is_held_by_tracking_anti_windup_not_by_its_clamp():
    """10 m off in x (speed and tilt limits act): PX4's tracking anti-windup e - (2/k_v)(a_sp - a_made) holds the
    integral at its fixed point I* = a_made - k_v e/2 (e = -vel_max_xy, a_made = -g tan(max_tilt) at hover
    thrust), inside vel_int_limit, where a plain integral would reach the clamp.  (I* has the sign opposite to
    the error: PX4's gain 2/k_v over-corrects, and the transcription keeps it.)"""
    p = {k: np.array(v, float) for k, v in BASE.items()}
    x = {k: np.array(v) for k, v in fields("state", np.array(RESET(vector("params", p)))).items()}
    sp = {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0, "psi_d_dot": 0.0}
    y = {"p": np.array([10.0, 0, 0]), "v": np.zeros(3), "q": np.array([1.0, 0, 0, 0]), "omega": np.zeros(3)}
    for _ in range(5000):
        x, u = run(p, x, sp, y, 0.002)
    lim = BASE["vel_int_limit"][0]
    kv, e = BASE["vel_p"][0], -BASE["vel_max_xy"][0]
    i_star = -SCN.vehicle.gravity * math.tan(BASE["max_tilt"][0]) - kv * e / 2
    print(f"x integral after 10 s at the limits: {x['vel_int'][0]:.6g} m/s^2 (fixed point {i_star:.6g}, clamp {lim:.3g})")
    assert x["vel_int"][0] == pytest.approx(i_star, rel=1e-4)     # converging at 2 vel_i/vel_p = 1.25 1/s
    assert abs(i_star) < lim


def test_rate_integral_stops_in_the_direction_the_rotors_saturate():
    """A roll-rate error whose torque exceeds the rotors' roll authority: the roll integral does not grow
    towards the saturation; with the opposite, feasible error it grows."""
    p = {k: np.array(v, float) for k, v in BASE.items()}
    x = {k: np.array(v) for k, v in fields("state", np.array(RESET(vector("params", p)))).items()}
    x["initialized"] = np.array([1.0])
    sp = {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0, "psi_d_dot": 0.0}
    y = {"p": np.zeros(3), "v": np.zeros(3), "q": np.array([1.0, 0, 0, 0]), "omega": np.array([-5.0, 0, 0])}
    x["omega_prev"] = y["omega"].copy()
    xn, u = run(p, x, sp, y, 0.002)
    assert u["demand"][1] > u["torque"][0] + 1.0          # saturated: asked for more roll torque than given
    assert xn["rate_int"][0] == 0.0
    y["omega"] = np.array([-0.05, 0, 0])
    x["omega_prev"] = y["omega"].copy()
    xn, u = run(p, x, sp, y, 0.002)
    assert u["demand"][1] == pytest.approx(u["torque"][0], rel=1e-12)
    assert xn["rate_int"][0] > 0.0


def test_reset_clears_integrals_and_filters():
    x = fields("state", np.array(RESET(vector("params", {k: np.array(v) for k, v in BASE.items()}))))
    assert all(np.all(v == 0) for v in x.values())
    assert [k for k, _ in LAY["state"]][-1] == "initialized"
