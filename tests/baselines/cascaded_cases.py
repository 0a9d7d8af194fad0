"""Shared by the tests of the cascaded baseline: its layout on the shipped scenario, packing, random cases."""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from fxtsym import scenarios as S
from fxtsym.baselines import cascaded as C
from fxtsym.quadrotor import controller as QC

SCN = S.load(S.shipped("paper_vehicle_cascaded"))
LAY = C.layout_for(SCN)
BASE = C.default_params(SCN)
VECTORS = ("pos_p", "vel_p", "vel_i", "vel_d", "vel_int_limit", "att_p", "rate_max", "rate_p", "rate_i", "rate_d",
           "rate_int_limit")


def fields(kind, vec):
    return {k: np.atleast_1d(v) for k, v in QC.unpack(kind, np.asarray(vec, float).ravel(), LAY).items()}


def vector(kind, d):
    return np.concatenate([np.atleast_1d(np.asarray(d[k], float)).ravel() for k, _ in LAY[kind]])


def random_params(rng, d_terms=True):
    """The shipped gains each scaled by exp(0.3 N(0, 1)), D gains drawn (so the D paths are exercised), a tilt
    limit of 20-60 degrees, a yaw weight of 0.2-1; the shipped vehicle and rotors."""
    p = {k: np.array(v, float) for k, v in BASE.items()}
    for k in VECTORS + ("vel_max_xy", "vel_max_z", "derivative_cutoff"):
        p[k] = p[k] * np.exp(0.3 * rng.standard_normal(p[k].shape))
    if d_terms:
        p["vel_d"] = rng.uniform(0, 0.3, 3)
        p["rate_d"] = rng.uniform(0, 0.05, 3)
    p["max_tilt"] = np.array([math.radians(rng.uniform(20, 60))])
    p["yaw_weight"] = np.array([rng.uniform(0.2, 1.0)])
    return p


def reference_params(p):
    """The parameters as tests/baselines/cascaded_numpy.py takes them."""
    out = {k: (v if len(v) > 1 else float(v[0])) for k, v in p.items()}
    out["J"] = np.asarray(p["inertia"]).reshape(3, 3)
    out["f_min"], out["f_max"] = float(p["rotor_thrust_min"][0]), float(p["rotor_thrust_max"][0])
    return out


def random_case(rng, scale=1.0, first=False):
    """(params, state, setpoint, meas, dt) dicts; ``scale`` multiplies the errors (large: the limits act)."""
    p = random_params(rng)
    axis = rng.standard_normal(3)
    rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * rng.uniform(0, math.radians(50 * min(1.0, scale))))
    yaw0 = rng.uniform(-math.pi, math.pi)
    rot = Rotation.from_euler("z", yaw0) * rot
    q = rot.as_quat()
    q = np.r_[q[3], q[0:3]] * rng.uniform(0.5, 2.0)            # not normalised: the step normalises
    sp = {"p_d": rng.standard_normal(3), "v_d": rng.standard_normal(3), "a_d": min(1.0, scale) * rng.standard_normal(3),
          "psi_d": yaw0 + min(scale, 3.0) * rng.standard_normal(), "psi_d_dot": min(1.0, scale) * rng.standard_normal()}
    y = {"p": sp["p_d"] + scale * 0.3 * rng.standard_normal(3), "v": sp["v_d"] + scale * 0.3 * rng.standard_normal(3),
         "q": q, "omega": scale * 0.5 * rng.standard_normal(3)}
    k = min(1.0, scale)
    x = {"vel_int": 0.5 * k * rng.standard_normal(3), "rate_int": 0.5 * k * rng.standard_normal(3),
         "v_prev": y["v"] + 0.01 * k * rng.standard_normal(3), "v_dot": k * rng.standard_normal(3),
         "omega_prev": y["omega"] + 0.01 * k * rng.standard_normal(3), "omega_dot": k * rng.standard_normal(3),
         "initialized": 0.0 if first else 1.0}
    dt = 10 ** rng.uniform(-3.3, -2)
    return p, x, sp, y, dt


def record(p, x, sp, y, dt):
    """The flat record params + state + setpoint + meas + [dt] of one step (the C driver's op 6 input)."""
    return np.concatenate([vector("params", p), vector("state", x), vector("setpoint", sp), vector("meas", y), [dt]])


def split_record(V):
    """Records (N x width) -> the step's five inputs as column arrays."""
    sizes = [QC.size(k, LAY) for k in ("params", "state", "setpoint", "meas")]
    idx = np.cumsum([0] + sizes)
    V = np.atleast_2d(V).T
    return [V[idx[i]:idx[i + 1]] for i in range(4)] + [V[idx[4]:idx[4] + 1]]
