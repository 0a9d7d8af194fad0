"""The bandwidths against independent references: closed forms of the phase budget, the closed-form
authority of fxtsym.quadrotor.rotors for '+'/'x', and a linear programme (SciPy) for any geometry."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import linprog

from fxtsym.core.errors import InputError
from fxtsym.gain_design import bandwidth as B
from fxtsym.quadrotor.rotors import hover_authority as closed_form_authority, rotor_positions
from fxtsym.scenarios import load, shipped


def _vehicle(**rot):
    r = dict(layout="+", arm=0.315, thrust_min=0.0, thrust_max=26.6, c_tau_f=0.0244, spin=(1, -1, 1, -1),
             time_constant=0.02, positions=None)
    r.update(rot)
    return SimpleNamespace(mass=4.34, gravity=9.81, inertia=((0.082, 0, 0), (0, 0.0845, 0), (0, 0, 0.1377)),
                           rotors=SimpleNamespace(**r))


def test_rate_limit_closed_forms():
    budget = math.pi / 2 - math.radians(B.RATE_PHASE_MARGIN_DEG)
    # no lag: the delay alone, w = budget f / 1.5
    w, k, lim = B.rate_limit(0.0, 500.0)
    assert w == pytest.approx(budget * 500.0 / 1.5, rel=1e-9) and lim == "control rate" and k == w
    # a very fast controller: the lag alone, atan(w tau) = budget
    w, k, lim = B.rate_limit(0.072, 1e9)
    assert w == pytest.approx(math.tan(budget) / 0.072, rel=1e-6) and lim == "motor lag"
    # the loop k/(s (tau s + 1)) crosses over at w: |L(jw)| = 1
    assert abs(k / (1j * w * (1 + 1j * w * 0.072))) == pytest.approx(1.0, rel=1e-9)
    # in between: the phase at w is the budget (solved independently by brentq)
    from scipy.optimize import brentq
    ref = brentq(lambda x: math.atan(x * 0.02) + 1.5 * x / 500 - budget, 1e-6, 1e4, xtol=1e-12)
    w, _, _ = B.rate_limit(0.02, 500.0)
    assert w == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("layout", ["+", "x"])
def test_authority_equals_the_closed_form(layout):
    v = _vehicle(layout=layout)
    got = B.hover_authority(v)
    rx, ry = rotor_positions(layout, 0.315)
    ref = closed_form_authority(rx, ry, [s * 0.0244 for s in v.rotors.spin], 0.0, 26.6, 4.34 * 9.81)
    for ax in "xyz":
        assert got[ax] == pytest.approx(ref[ax], rel=1e-9)


def _lp_authority(v, axis):
    """max tau_axis with thrust m g, the other torques 0 and every rotor in range: a linear programme."""
    xs, ys, yaw = (np.asarray(a) for a in B.rotor_geometry(v.rotors))
    n = len(xs)
    A = np.vstack([np.ones(n), ys, -xs, yaw])
    best = math.inf
    for sign in (1, -1):
        # variables f (n); maximise sign * (A f)[axis] s.t. the other rows fixed
        rows = [k for k in range(4) if k != axis]
        b = np.array([v.mass * v.gravity, 0, 0, 0])[rows]
        res = linprog(-sign * A[axis], A_eq=A[rows], b_eq=b, bounds=[(v.rotors.thrust_min, v.rotors.thrust_max)] * n)
        assert res.success
        best = min(best, sign * (A[axis] @ res.x))
    return best


def test_authority_of_a_hexacopter_is_at_most_the_lp_optimum():
    ang = np.radians(np.arange(6) * 60.0)
    pos = [[0.3 * math.cos(a), 0.3 * math.sin(a)] for a in ang]
    v = _vehicle(positions=pos, spin=(1, -1, 1, -1, 1, -1), thrust_max=15.0)
    got = B.hover_authority(v)
    for j, ax in ((1, "x"), (2, "y"), (3, "z")):
        lp = _lp_authority(v, j)
        # the pseudo-inverse direction is one feasible allocation: never above the optimum, and for this
        # symmetric hexacopter within a factor 1.5 of it
        assert got[ax] <= lp * (1 + 1e-9)
        assert got[ax] >= lp / 1.5


def test_bandwidths_paper_vehicle_limits():
    v = load(shipped("paper_vehicle_practical")).vehicle
    bw = B.bandwidths(v, 500.0)
    auth = B.hover_authority(v)
    # thrust margin: the collective range with P4's headroom h = min(0.2, 0.5 x 10.64/26.6) = 0.2 of each rotor's
    # range, 21.28 .. 85.12 N, about the hover thrust 42.6 N -> the smaller margin is 21.3 N down
    W = 4.34 * 9.81
    h = min(0.2, 0.5 * min(26.6 - W / 4, W / 4) / 26.6)
    assert B.thrust_headroom(v)[0] == pytest.approx(h, rel=1e-12)
    a = min(4 * 26.6 * (1 - h) - W, W - 4 * 26.6 * h) / 4.34
    assert bw.position <= math.sqrt(a / B.POSITION_REFERENCE_ERROR) * (1 + 1e-12)
    assert bw.attitude <= math.sqrt(min(auth["alpha_x"], auth["alpha_y"]) / B.ATTITUDE_REFERENCE_ANGLE) * (1 + 1e-12)
    assert bw.position <= bw.attitude / B.POSITION_SEPARATION * (1 + 1e-12)
    assert bw.attitude <= bw.rate / B.SEPARATION * (1 + 1e-12)
    # the paper vehicle's roll authority: 2 x 0.315 m x 10.64 N (the room below hover) = 6.70 N m over Iyy = 0.0845 (pitch, the smaller) -> 79.3 rad/s^2 -> 12.6 rad/s
    h = min(26.6 - 4.34 * 9.81 / 4, 4.34 * 9.81 / 4)
    assert bw.attitude == pytest.approx(math.sqrt(2 * 0.315 * h / 0.0845 / 0.5), rel=1e-9)
    assert bw.attitude_limit == "torque authority"
    assert bw.rate_limit in ("motor lag", "control rate")
    assert "limited by the torque authority" in bw.explain("attitude")


def test_the_lag_binds_a_lagged_vehicle_and_the_rate_a_slow_controller():
    slow = B.bandwidths(_vehicle(time_constant=0.0), 50.0)
    assert slow.rate_limit == "control rate"
    lag = B.bandwidths(_vehicle(time_constant=0.15), 1000.0)
    assert lag.rate_limit == "motor lag" and lag.attitude_limit == "motor lag"
    assert lag.rate < slow.rate or lag.rate < B.bandwidths(_vehicle(time_constant=0.0), 1000.0).rate


@pytest.mark.parametrize("rate", [0.0, -1.0, math.inf, math.nan, "500", True])
def test_bad_rate_is_named(rate):
    with pytest.raises(InputError, match="control rate"):
        B.bandwidths(_vehicle(), rate)


def test_no_rotors_and_no_hover_are_named():
    with pytest.raises(InputError, match="no \\[vehicle.rotors\\]"):
        B.bandwidths(SimpleNamespace(rotors=None), 500.0)
    with pytest.raises(InputError, match="hover"):
        B.bandwidths(_vehicle(thrust_max=5.0), 500.0)
