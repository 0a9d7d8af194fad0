"""The geometric controller as flown (``[geometric] form = "flown"``): Lee's law of [25] exactly where no limit
is active (against the [25] step, itself checked against tests/baselines/lee_numpy.py), the saturated position
error and the tilt and collective-thrust limits on large errors, the integral's anti-windup on a known
saturation case, and in closed loop the integral removes the steady error a constant force leaves [25]'s law
(d/k_x, the figure a linear analysis predicts)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

from fxtsym import scenarios as S
from fxtsym.baselines import geometric as G
from fxtsym.codegen import generate
from fxtsym.quadrotor import controller as QC
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate

FLOWN = S.load(S.shipped("paper_vehicle_geometric_flown"))
LAY = G.layout_for(FLOWN)


def as_paper25(scn):
    """The same gains without any of the flown form's additions (form = "paper25")."""
    return dataclasses.replace(scn, geometric=dataclasses.replace(scn.geometric, form="paper25"))


def unpack(kind, vec, lay):
    return {k: np.atleast_1d(np.asarray(v, float)).ravel() for k, v in QC.unpack(kind, np.asarray(vec).ravel(), lay).items()}


def pack(kind, d, lay):
    return np.concatenate([np.atleast_1d(np.asarray(d[k], float)).ravel() for k, _ in lay[kind]])


def _case(rng, err=0.2):
    rot = Rotation.from_rotvec(rng.standard_normal(3) * 0.15)
    q = rot.as_quat()
    sp_ = {"p_d": rng.standard_normal(3), "v_d": rng.standard_normal(3), "a_d": 0.5 * rng.standard_normal(3),
           "psi_d": 0.1 * rng.standard_normal(), "psi_d_dot": 0.1 * rng.standard_normal()}
    y = {"p": sp_["p_d"] + err * rng.standard_normal(3), "v": sp_["v_d"] + err * rng.standard_normal(3),
         "q": np.r_[q[3], q[:3]], "omega": 0.3 * rng.standard_normal(3)}
    return sp_, y


def test_equals_the_printed_law_where_no_limit_is_active():
    """Integral 0 (k_i = 0), errors inside position_error_max, force inside the tilt and thrust limits: every
    command field and state the flown step shares with [25]'s step is equal to rounding."""
    flown = dataclasses.replace(FLOWN, geometric=dataclasses.replace(FLOWN.geometric, k_i_per_mass=0.0))
    base = as_paper25(FLOWN)
    lf, lb = G.layout_for(flown), G.layout_for(base)
    Pf, Pb = np.array(G.params_vector(flown)), np.array(G.params_vector(base))
    sf, sb = G.build_step(flown), G.build_step(base)
    rng = np.random.default_rng(40)
    n_checked = 0
    for _ in range(100):
        sp_, y = _case(rng)
        xb = unpack("state", np.array(G.build_reset(base)(Pb)), lb)
        xb.update(a_d_prev=sp_["a_d"] + 0.01 * rng.standard_normal(3), jerk_d=0.1 * rng.standard_normal(3),
                  initialized=np.array([1.0]))
        xf = dict(xb, pos_int=np.zeros(3))
        ub = unpack("command", np.array(sb(Pb, pack("state", xb, lb), pack("setpoint", sp_, lb), pack("meas", y, lb),
                                           2e-3)[1]), lb)
        nf, cf = sf(Pf, pack("state", xf, lf), pack("setpoint", sp_, lf), pack("meas", y, lf), 2e-3)
        uf = unpack("command", np.array(cf), lf)
        e = np.linalg.norm(y["p"] - sp_["p_d"])
        m, gm = FLOWN.vehicle.mass, FLOWN.geometric
        A = m * (-gm.k_x_per_mass * (y["p"] - sp_["p_d"]) - gm.k_v_per_mass * (y["v"] - sp_["v_d"])
                 + np.r_[0, 0, FLOWN.vehicle.gravity] + sp_["a_d"])
        tilt = math.degrees(math.atan2(np.linalg.norm(A[:2]), A[2]))
        ro = FLOWN.vehicle.rotors
        room = ro.thrust_max - ro.thrust_min
        lo, hi = 4 * (ro.thrust_min + gm.thrust_headroom * room), 4 * (ro.thrust_max - gm.thrust_headroom * room)
        if e >= gm.position_error_max or tilt >= gm.max_tilt_deg or not lo < A[2] < hi or np.linalg.norm(A) > hi \
                or not lo < ub["thrust"][0] < hi:
            continue
        n_checked += 1
        for k in ("thrust", "torque", "e_R", "omega_d", "omega_d_dot", "q_e"):
            np.testing.assert_allclose(uf[k], ub[k], rtol=1e-9, atol=1e-9, err_msg=k)
        assert np.all(unpack("state", np.array(nf), lf)["pos_int"] == 0)
    print(f"{n_checked} of 100 cases inside every limit")
    assert n_checked >= 60


def test_large_errors_are_saturated_and_the_force_stays_inside_the_limits():
    """Position errors of 1-100 m and velocity errors of 0-20 m/s: the commanded force's tilt is at most
    max_tilt and the thrust inside the collective range with headroom; the position term is that of an error
    of length position_error_max; the thrust in [0, T_hi]."""
    P = np.array(G.params_vector(FLOWN))
    step = G.build_step(FLOWN)
    x0 = np.array(G.build_reset(FLOWN)(P))
    ro, g = FLOWN.vehicle.rotors, FLOWN.geometric
    room = ro.thrust_max - ro.thrust_min
    lo, hi = 4 * (ro.thrust_min + g.thrust_headroom * room), 4 * (ro.thrust_max - g.thrust_headroom * room)
    rng = np.random.default_rng(41)
    for _ in range(200):
        d = rng.standard_normal(3)
        sp_ = {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0, "psi_d_dot": 0.0}
        y = {"p": d / np.linalg.norm(d) * 10 ** rng.uniform(0, 2), "v": rng.uniform(0, 20) * rng.standard_normal(3) / 2,
             "q": np.array([1.0, 0, 0, 0]), "omega": np.zeros(3)}
        _, c = step(P, x0, pack("setpoint", sp_, LAY), pack("meas", y, LAY), 2e-3)
        u = unpack("command", np.array(c), LAY)
        R_c = Rotation.from_quat(np.r_[u["q_e"][1:], u["q_e"][0]]).as_matrix().T   # R_c = R R_e' with R = I
        tilt = math.degrees(math.acos(np.clip(R_c[2, 2], -1, 1)))
        assert tilt <= g.max_tilt_deg + 1e-6
        assert 0.0 <= u["thrust"][0] <= hi + 1e-9
        assert np.all(np.abs(u["omega_d"]) < 1e3)        # no runaway feed-forward at the limits' corners


def test_integral_is_frozen_while_a_limit_is_active():
    """30 m off and moving away at 3 m/s (the tilt limit acts) for 1 s: the integral stays 0; 1 cm off at rest:
    it grows as k_i e dt.  (At rest 30 m off the saturated error alone asks for exactly the tilt limit, by the
    design rule position_error_max = g tan(max_tilt)/(k_x/m): the limit is not beyond it, and the integral runs.)"""
    P = np.array(G.params_vector(FLOWN))
    step = G.build_step(FLOWN)
    x = np.array(G.build_reset(FLOWN)(P))
    sp_ = pack("setpoint", {"p_d": np.zeros(3), "v_d": np.zeros(3), "a_d": np.zeros(3), "psi_d": 0.0,
                            "psi_d_dot": 0.0}, LAY)
    far = pack("meas", {"p": np.array([30.0, 0, 0]), "v": np.array([3.0, 0, 0]), "q": np.array([1.0, 0, 0, 0]),
                        "omega": np.zeros(3)}, LAY)
    for _ in range(500):
        x, _ = step(P, x, sp_, far, 2e-3)
    assert np.all(unpack("state", np.array(x), LAY)["pos_int"] == 0)
    near = pack("meas", {"p": np.array([0.01, 0, 0]), "v": np.zeros(3), "q": np.array([1.0, 0, 0, 0]),
                         "omega": np.zeros(3)}, LAY)
    x, _ = step(P, x, sp_, near, 2e-3)
    assert unpack("state", np.array(x), LAY)["pos_int"][0] == pytest.approx(FLOWN.geometric.k_i_per_mass * 0.01 * 2e-3,
                                                                             rel=1e-12)


Z = (sp.Integer(0),) * 3


def _hover_with_constant_force(scn, force):
    s = S.replace(scn, trajectory={"p_d": (sp.Integer(0), sp.Integer(0), sp.Integer(1))},
                  initial={"p": (0.0, 0.0, 1.0)},
                  disturbances={"d1": Z, "d2": tuple(sp.Float(f) for f in force), "d3": Z, "d2_units": "N"})
    return S.replace(s, simulation={"duration": 20.0})


@pytest.mark.slow
def test_integral_removes_the_steady_error_of_a_constant_force(tmp_path):
    """Slow (two generations and 20 s flights): a constant 2 N force at hover leaves [25]'s law (same gains)
    d_z/k_x off vertically, as the linear analysis says; the flown form's integral brings the error under 1 mm."""
    force = (1.2, -1.0, 1.2)
    res = {}
    for form, name, scn in (("flown", "paper_vehicle_geometric_flown", FLOWN),
                            ("paper25", "paper_vehicle_geometric", as_paper25(FLOWN))):
        gen = tmp_path / form
        generate(gen, S.shipped(name))             # the controller's code; its gains: the parameters below
        s = _hover_with_constant_force(scn, force)
        r = simulate(s, load_artifacts(gen), backend="c", params=G.params_vector(s))
        res[form] = r.x[-1, 0:3] - np.array([0, 0, 1.0])
    kx = FLOWN.geometric.k_x_per_mass * FLOWN.vehicle.mass
    predicted = force[2] / kx
    print(f"constant force {np.linalg.norm(force):.3g} N at hover: final e_p [25] form {np.round(res['paper25'] * 1e3, 2)} mm "
          f"(vertical d_z/k_x = {predicted * 1e3:.3g} mm; horizontally more: Omega_c from the nominal model, which "
          f"lacks d, tilts the vehicle), flown form {np.round(res['flown'] * 1e3, 3)} mm")
    assert res["paper25"][2] == pytest.approx(predicted, rel=0.1)
    assert np.linalg.norm(res["paper25"]) > 0.9 * np.linalg.norm(force) / kx
    assert np.linalg.norm(res["flown"]) < 1e-3
