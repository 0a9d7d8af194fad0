"""Shared by the tests of the geometric baseline: its layout on the paper's scenario, packing, random cases."""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from fxtsym import scenarios as S
from fxtsym.baselines import geometric as G
from fxtsym.quadrotor import controller as QC

SCN = S.load(S.shipped("paper_section4_geometric"))
LAY = G.layout_for(SCN)


def fields(kind, vec):
    return {k: np.atleast_1d(v) for k, v in QC.unpack(kind, np.asarray(vec, float).ravel(), LAY).items()}


def vector(kind, d):
    return np.concatenate([np.atleast_1d(np.asarray(d[k], float)).ravel() for k, _ in LAY[kind]])


def random_case(rng, first=False):
    """Gains within x/1.25 of [25]'s, a full (non-diagonal) inertia, tilts up to 60 degrees, moderate errors."""
    m = 4.34 * math.exp(0.2 * rng.standard_normal())
    B = rng.standard_normal((3, 3)) * 0.01
    J = np.diag([0.082, 0.0845, 0.1377]) + B @ B.T
    g = lambda v: v * math.exp(0.2 * rng.standard_normal())  # noqa: E731
    p = {"m": m, "g": 9.81, "J": J, "k_x_per_mass": g(16.0), "k_v_per_mass": g(5.6), "k_R": g(8.81),
         "k_Omega": g(2.54), "cutoff": 10 ** rng.uniform(0, 3)}
    axis = rng.standard_normal(3)
    q = Rotation.from_rotvec(axis / np.linalg.norm(axis) * rng.uniform(0, math.radians(60))).as_quat()
    q = np.r_[q[3], q[0:3]] * rng.uniform(0.5, 2.0)            # not normalised: the step normalises
    x = {"a_d_prev": rng.standard_normal(3), "jerk_d": rng.standard_normal(3), "snap_d": 3 * rng.standard_normal(3),
         "psi_d_dot_prev": rng.standard_normal(), "psi_d_ddot": rng.standard_normal(), "first": first}
    sp = {"p_d": rng.standard_normal(3), "v_d": rng.standard_normal(3), "a_d": rng.standard_normal(3),
          "psi_d": rng.uniform(-math.pi, math.pi), "psi_d_dot": rng.standard_normal()}
    y = {"p": sp["p_d"] + 0.3 * rng.standard_normal(3), "v": sp["v_d"] + 0.3 * rng.standard_normal(3), "q": q,
         "omega": rng.standard_normal(3)}
    dt = 10 ** rng.uniform(-4, -2)
    return p, x, sp, y, dt


def params_of(p, model=True):
    v = dict(mass=p["m"], gravity=p["g"], inertia=np.asarray(p["J"]).ravel(), k_x_per_mass=p["k_x_per_mass"],
             k_v_per_mass=p["k_v_per_mass"], k_R=p["k_R"], k_Omega=p["k_Omega"],
             reference_derivative_cutoff=p["cutoff"], desired_rates_model=1.0 if model else 0.0)
    return vector("params", v)


def step_record(p, x, sp, y, dt, model=True):
    """The flat record params + state + setpoint + meas + [dt] of one step (the C driver's op 6 input)."""
    xs = dict(x, initialized=0.0 if x["first"] else 1.0)
    return np.concatenate([params_of(p, model), vector("state", xs), vector("setpoint", sp), vector("meas", y), [dt]])


def split_record(V):
    """Records (N x width) -> the step's five inputs as column arrays."""
    sizes = [QC.size(k, LAY) for k in ("params", "state", "setpoint", "meas")]
    idx = np.cumsum([0] + sizes)
    V = np.atleast_2d(V).T
    return [V[idx[i]:idx[i + 1]] for i in range(4)] + [V[idx[4]:idx[4] + 1]]
