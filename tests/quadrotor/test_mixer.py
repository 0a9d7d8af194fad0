"""The mixer (fxtsym.quadrotor.mixer) against an allocation written here from the geometry, and its priority."""
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fxtsym.quadrotor import mixer as MX
from fxtsym.quadrotor import rotors as R

ARM, CT, FMIN, FMAX = 0.315, 0.0244, 0.5, 26.6
SPIN = (1, -1, 1, -1)


def geometry(layout):
    """Rotor (x, y) written out by hand: '+' front/left/back/right, 'x' at the four diagonals."""
    a = ARM / math.sqrt(2)
    pos = {"+": [(ARM, 0), (0, ARM), (-ARM, 0), (0, -ARM)], "x": [(a, a), (-a, a), (-a, -a), (a, -a)]}[layout]
    return [p[0] for p in pos], [p[1] for p in pos]


def wrench(layout, f):
    """[sum f, sum y_i f_i, -sum x_i f_i, sum spin_i c f_i] (torque of +z forces at (x, y, 0) plus rotor drag)."""
    xs, ys = geometry(layout)
    return np.array([sum(f), sum(y * fi for y, fi in zip(ys, f)), -sum(x * fi for x, fi in zip(xs, f)),
                     sum(s * CT * fi for s, fi in zip(SPIN, f))])


def mixer(layout):
    xs, ys = R.rotor_positions(layout, ARM)
    assert np.allclose(xs, geometry(layout)[0], atol=1e-15) and np.allclose(ys, geometry(layout)[1], atol=1e-15)
    T, tq = ca.SX.sym("T"), ca.SX.sym("tq", 3)
    B = R.pseudo_inverse(xs, ys, [s * CT for s in SPIN], closed_form=True)
    out = MX.prioritized_mix(T, tq, xs, ys, [s * CT for s in SPIN], B.T.ravel().tolist(), FMIN, FMAX, 2e-5)
    F = ca.Function("mix", [T, tq], [out[k] for k, _ in MX.MIX_OUTPUTS])

    def call(thrust, torque):
        vals = F(thrust, torque)
        return {k: np.array(v).ravel() for (k, _), v in zip(MX.MIX_OUTPUTS, vals)}
    return call


@pytest.mark.parametrize("layout", ["+", "x"])
def test_feasible_commands_round_trip_exactly(layout):
    mix = mixer(layout)
    rng = np.random.default_rng(1)
    for _ in range(300):
        f = rng.uniform(FMIN + 0.01, FMAX - 0.01, 4)
        W = wrench(layout, f)
        o = mix(W[0], W[1:])
        np.testing.assert_allclose(o["rotor_thrust"], f, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(o["wrench"], W, rtol=1e-12, atol=1e-12)
        assert o["saturated"][0] == 0 and o["roll_pitch_scale"][0] == 1 and o["yaw_scale"][0] == 1
        np.testing.assert_allclose(o["rotor_speed"], np.sqrt(f / 2e-5), rtol=1e-12)


@pytest.mark.parametrize("layout", ["+", "x"])
def test_yaw_is_reduced_first(layout):
    mix = mixer(layout)
    T, rp = 42.6, np.array([1.0, -0.5])
    o = mix(T, [rp[0], rp[1], 5.0])          # 5 N m of yaw is far beyond the ~1 N m available
    assert o["saturated"][0] == 1 and 0 < o["yaw_scale"][0] < 1 and o["roll_pitch_scale"][0] == 1
    np.testing.assert_allclose(o["wrench"][0], T, rtol=1e-12)           # thrust kept
    np.testing.assert_allclose(o["wrench"][1:3], rp, rtol=1e-12)        # roll/pitch kept
    assert 0 < o["wrench"][3] < 5.0
    f = o["rotor_thrust"]
    assert np.all(f >= FMIN - 1e-12) and np.all(f <= FMAX + 1e-12)
    assert np.isclose(f.min(), FMIN) or np.isclose(f.max(), FMAX)      # the yaw used all the room left


def test_roll_pitch_kept_by_shifting_the_collective_thrust_then_scaled():
    mix = mixer("+")
    # roll 8 N m needs 12.7 N of differential thrust on rotors 2 and 4: at T/4 = 10.65 N the low one would be
    # negative, so the collective thrust moves up; the torque is kept
    o = mix(42.6, [8.0, 0.0, 0.0])
    np.testing.assert_allclose(o["wrench"][1:], [8.0, 0.0, 0.0], atol=1e-12)
    assert o["wrench"][0] > 42.6 and o["thrust_clip"][0] < 0 and o["saturated"][0] == 1
    # 20 N m cannot be made at all: scaled down, direction kept, yaw gone
    o = mix(42.6, [20.0, 20.0, 1.0])
    w = o["wrench"]
    assert 0 < o["roll_pitch_scale"][0] < 1 and abs(w[1] - w[2]) < 1e-12 and w[3] == pytest.approx(0.0, abs=1e-12)
    assert np.all(o["rotor_thrust"] <= FMAX + 1e-12) and np.all(o["rotor_thrust"] >= FMIN - 1e-12)


def test_collective_thrust_is_clipped_to_the_rotors_range():
    mix = mixer("x")
    assert mix(1e4, [0, 0, 0])["wrench"][0] == pytest.approx(4 * FMAX)
    assert mix(-5.0, [0, 0, 0])["wrench"][0] == pytest.approx(4 * FMIN)
    assert mix(1e4, [0, 0, 0])["thrust_clip"][0] == pytest.approx(1e4 - 4 * FMAX)


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(st.floats(-1e30, 1e30), st.lists(st.floats(-1e30, 1e30), min_size=3, max_size=3),
       st.sampled_from(["+", "x"]))
def test_any_finite_command_stays_in_the_limits(T, tq, layout):
    o = mixer(layout)(T, tq)
    f = o["rotor_thrust"]
    assert np.all(np.isfinite(f)) and np.all(f >= FMIN - 1e-9) and np.all(f <= FMAX + 1e-9)
    np.testing.assert_allclose(o["wrench"], wrench(layout, f), rtol=1e-9, atol=1e-9)


def test_hover_authority_matches_the_hand_computation():
    xs, ys = geometry("+")
    a = R.hover_authority(xs, ys, [s * CT for s in SPIN], 0.0, FMAX, 42.6)
    h = min(FMAX - 42.6 / 4, 42.6 / 4)
    # '+': roll from rotors 2 and 4 only, +-h each at lever ARM; yaw from all four, +-h each at c_tau_f
    assert a["x"] == pytest.approx(2 * ARM * h) and a["y"] == pytest.approx(2 * ARM * h)
    assert a["z"] == pytest.approx(4 * CT * h)


@pytest.mark.parametrize("layout", ["+", "x"])
def test_the_mixer_is_continuous(layout):
    """No jump of rotor thrust for a small change of the command, saturated or not (no chattering source)."""
    mix = mixer(layout)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(3000):
        T = rng.uniform(0, 130)
        tq = rng.normal(scale=[6, 6, 1.5])
        d = rng.normal(size=4) * 1e-6
        a = mix(T, tq)["rotor_thrust"]
        b = mix(T + d[0], tq + d[1:])["rotor_thrust"]
        worst = max(worst, np.abs(a - b).max() / np.abs(d).max())
    assert worst < 1e3, worst
