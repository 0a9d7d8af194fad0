"""The n-rotor mixer (fxtsym.quadrotor.mixer) against independent references (issue 18):

* on the '+' and 'x' layouts: the four-rotor mixer before issue 18 (``tests/mixer_v1.py``, a frozen copy), to
  rounding, on feasible, saturated and extreme commands;
* on a hexacopter and a stretched X (centre of mass off the rotors' centroid): a priority allocation written
  here from the mixer's stated definition (its module docstring) with linear programs (scipy.optimize.linprog,
  HiGHS) over the rotor box, restricted, as the mixer is, to the range of the pseudo-inverse (f = t b + B_tau
  tau', the thrusts of least norm); the allocation matrix and its pseudo-inverse are NumPy's, from the
  positions written here.
"""
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import mixer_v1
from fxtsym.quadrotor import mixer as MX
from fxtsym.quadrotor import rotors as R

CT, FMIN, FMAX, KF = 0.0244, 0.5, 26.6, 2e-5
HEXA = [(0.4 * math.cos(math.radians(60 * i)), 0.4 * math.sin(math.radians(60 * i))) for i in range(6)]
STRETCHED = [(0.25, 0.20), (-0.15, 0.20), (-0.15, -0.20), (0.25, -0.20)]     # centre of mass 5 cm behind centre
GEOMETRIES = {"hexa": (HEXA, (1, -1, 1, -1, 1, -1)), "stretched": (STRETCHED, (1, -1, 1, -1))}


def alloc(pos, spin):
    pos = np.asarray(pos, float)
    return np.vstack([np.ones(len(pos)), pos[:, 1], -pos[:, 0], CT * np.asarray(spin, float)])


def new_mixer(xs, ys, spin, B):
    T, tq = ca.SX.sym("T"), ca.SX.sym("tq", 3)
    n = len(xs)
    out = MX.prioritized_mix(T, tq, list(xs), list(ys), [s * CT for s in spin], B.T.ravel().tolist(), FMIN, FMAX, KF)
    F = ca.Function("mix", [T, tq], [out[k] for k, _ in MX.mix_outputs(n)])

    def call(thrust, torque):
        return {k: np.array(v).ravel() for (k, _), v in zip(MX.mix_outputs(n), F(thrust, torque))}
    return call


def old_mixer(xs, ys, spin):
    T, tq = ca.SX.sym("T"), ca.SX.sym("tq", 3)
    out = mixer_v1.prioritized_mix(T, tq, list(xs), list(ys), [s * CT for s in spin], FMIN, FMAX, KF)
    F = ca.Function("mix", [T, tq], [out[k] for k, _ in mixer_v1.MIX_OUTPUTS])

    def call(thrust, torque):
        return {k: np.array(v).ravel() for (k, _), v in zip(mixer_v1.MIX_OUTPUTS, F(thrust, torque))}
    return call


def commands(rng, k, hover, scale):
    """Feasible, saturated and extreme commands: thrust around hover, torques up to several times the authority."""
    out = []
    for _ in range(k):
        mag = rng.choice([0.05, 0.3, 1.0, 3.0, 30.0])
        out.append((hover * rng.uniform(0.0, 3.0), rng.normal(size=3) * scale * mag))
    out += [(1e4, [0, 0, 0]), (-5.0, [0, 0, 0]), (hover, [1e6, -1e6, 1e6]), (hover, [0.0, 0.0, 50.0])]
    return out


@pytest.mark.parametrize("layout,arm", [("+", 0.315), ("x", 0.315), ("x", 0.09)])
def test_the_layouts_give_the_mixer_before_issue_18(layout, arm):
    xs, ys = R.rotor_positions(layout, arm)
    spin = (1, -1, 1, -1)
    B = R.pseudo_inverse(xs, ys, [s * CT for s in spin], closed_form=True)
    new, old = new_mixer(xs, ys, spin, B), old_mixer(xs, ys, spin)
    rng = np.random.default_rng(18)
    for T, tq in commands(rng, 400, 42.6, 4 * arm):
        a, b = new(T, tq), old(T, tq)
        for k in ("rotor_thrust", "rotor_speed", "wrench", "thrust_clip", "roll_pitch_scale", "yaw_scale"):
            tol = 1e-9 * max(1.0, abs(T), float(np.abs(np.clip(tq, -1e6, 1e6)).max()))
            np.testing.assert_allclose(a[k], b[k], rtol=1e-9, atol=tol, err_msg=f"{k} at T={T}, tau={tq}")
        assert a["saturated"][0] == b["saturated"][0]


# ----------------------------------------------------------------------------- the LP reference
class Reference:
    """The priority allocation of the mixer's docstring, written with LPs over the rotor box.

    Rotor thrusts f = t b + r c + s y with b = B e_1, c = B (0, tau_x, tau_y, 0), y = B (0, 0, 0, tau_z)
    (the range of the pseudo-inverse B); every "exists t" / "largest scale" is a linprog."""

    def __init__(self, A):
        self.A = A
        self.B = np.linalg.pinv(A)
        self.b = self.B[:, 0]
        self.n = A.shape[1]

    def _lp(self, objective, cols, fixed, bounds):
        """Optimise objective . z over z (columns ``cols``: rotor thrust per unit of z) with f = fixed + cols z in
        [FMIN, FMAX]; returns (z or None)."""
        Aub = np.vstack([cols, -cols])
        bub = np.concatenate([FMAX - fixed, fixed - FMIN])
        r = linprog(objective, A_ub=Aub, b_ub=bub, bounds=bounds, method="highs")
        return r.x if r.status == 0 else None

    def thrust_range(self, p):
        """[min t, max t] with t b + p in the box (None if empty)."""
        lo = self._lp([1.0], self.b[:, None], p, [(None, None)])
        hi = self._lp([-1.0], self.b[:, None], p, [(None, None)])
        return None if lo is None else (lo[0], hi[0])

    def largest(self, fixed, q, cap):
        """The largest s in [0, cap] such that some t gives t b + fixed + s q in the box."""
        z = self._lp([0.0, -1.0], np.c_[self.b, q], fixed, [(None, None), (0.0, cap)])
        return None if z is None else z[1]

    def mix(self, thrust, torque):
        torque = np.clip(torque, -1e6, 1e6)
        c = self.B[:, 1] * torque[0] + self.B[:, 2] * torque[1]
        y = self.B[:, 3] * torque[2]
        # the collective thrust: clamped to the sums of rotor thrusts anywhere in the box (an LP over all f)
        ones = np.ones(self.n)
        box = [(FMIN, FMAX)] * self.n
        t_min = linprog(ones, bounds=box, method="highs").fun
        t_max = -linprog(-ones, bounds=box, method="highs").fun
        T = min(max(thrust, t_min), t_max)
        # stage 1: thrust and roll/pitch exact, the largest yaw scale in [0, 1]
        z = self._lp([-1.0], y[:, None], T * self.b + c, [(0.0, 1.0)])
        if z is not None:
            return T * self.b + c + z[0] * y
        # stage 2: s_f = clamp of the midpoint of the per-rotor yaw interval (empty here)
        base = T * self.b + c
        lo, hi = [], []
        for i in range(self.n):
            if y[i] > 1e-12:
                lo.append((FMIN - base[i]) / y[i]); hi.append((FMAX - base[i]) / y[i])
            elif y[i] < -1e-12:
                lo.append((FMAX - base[i]) / y[i]); hi.append((FMIN - base[i]) / y[i])
            elif FMIN <= base[i] <= FMAX:
                lo.append(-1e30); hi.append(1e30)
            else:
                lo.append(1e30); hi.append(-1e30)
        s_f = min(max(0.5 * (max(lo) + min(hi)), 0.0), 1.0)
        if self.thrust_range(c + s_f * y) is not None:
            r, s = 1.0, s_f
        elif self.thrust_range(c) is not None:
            r, s = 1.0, self.largest(c, y, s_f)
        else:
            r, s = self.largest(np.zeros(self.n), c, 1.0), 0.0
        p = r * c + s * y
        tlo, thi = self.thrust_range(p)
        return min(max(T, tlo), thi) * self.b + p


@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_against_the_lp_priority_allocation(name):
    pos, spin = GEOMETRIES[name]
    A = alloc(pos, spin)
    ref = Reference(A)
    xs, ys = zip(*pos)
    mix = new_mixer(xs, ys, spin, R.pseudo_inverse(xs, ys, [s * CT for s in spin]))
    rng = np.random.default_rng(7)
    stages = {"exact": 0, "yaw": 0, "rp": 0}
    for T, tq in commands(rng, 300, 42.6, 1.2):
        o = mix(T, tq)
        f = ref.mix(T, np.asarray(tq, float))
        np.testing.assert_allclose(o["rotor_thrust"], f, atol=2e-6, err_msg=f"{name}: T={T}, tau={tq}")
        np.testing.assert_allclose(o["wrench"], A @ o["rotor_thrust"], rtol=1e-12, atol=1e-9)
        stages["exact" if o["yaw_scale"][0] == 1 and o["roll_pitch_scale"][0] == 1 else
               "rp" if o["roll_pitch_scale"][0] < 1 else "yaw"] += 1
    assert min(stages.values()) >= 20, stages          # every stage was exercised


@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_feasible_wrenches_are_made_exactly_by_the_least_norm_thrusts(name):
    pos, spin = GEOMETRIES[name]
    A = alloc(pos, spin)
    xs, ys = zip(*pos)
    mix = new_mixer(xs, ys, spin, R.pseudo_inverse(xs, ys, [s * CT for s in spin]))
    rng = np.random.default_rng(3)
    B = np.linalg.pinv(A)
    done = 0
    for _ in range(400):
        W = A @ rng.uniform(FMIN + 1, FMAX - 1, len(pos))
        f = B @ W
        if not (np.all(f > FMIN + 1e-6) and np.all(f < FMAX - 1e-6)):
            continue                                # feasible, but only with a null-space component
        o = mix(W[0], W[1:])
        np.testing.assert_allclose(o["rotor_thrust"], f, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(o["wrench"], W, rtol=1e-11, atol=1e-11)
        assert o["saturated"][0] == 0
        done += 1
    assert done > 100


@settings(max_examples=200, deadline=None, database=None, derandomize=True)
@given(st.floats(-1e30, 1e30), st.lists(st.floats(-1e30, 1e30), min_size=3, max_size=3),
       st.sampled_from(sorted(GEOMETRIES)))
def test_any_finite_command_stays_in_the_limits(T, tq, name):
    pos, spin = GEOMETRIES[name]
    xs, ys = zip(*pos)
    o = new_mixer(xs, ys, spin, R.pseudo_inverse(xs, ys, [s * CT for s in spin]))(T, tq)
    f = o["rotor_thrust"]
    assert np.all(np.isfinite(f)) and np.all(f >= FMIN - 1e-9) and np.all(f <= FMAX + 1e-9)
    assert all(np.all(np.isfinite(v)) for v in o.values())
