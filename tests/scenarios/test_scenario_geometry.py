"""[vehicle.rotors] positions (n >= 4 rotors anywhere) and [practical] integral_gain/limit (issue 18): what the
loader accepts, and what it refuses with one line naming the key and the rule.  The references are
independent of fxtsym's rules: NumPy's rank and pseudo-inverse of an allocation written here."""
import math
import tomllib

import numpy as np
import pytest

from fxtsym import scenarios as S
from fxtsym.core.errors import ScenarioError
from fxtsym.quadrotor.controller import rotor_param_values

PRACTICAL = S.shipped("paper_vehicle_practical").read_text()
PLUS = 'layout = "+"                             # choice: the paper\'s [25] flies a \'+\' quadrotor\narm = 0.315'


def _hexa(r=0.4):
    return [[r * math.cos(math.radians(60 * i)), r * math.sin(math.radians(60 * i))] for i in range(6)]


def _with(positions, spin, extra=""):
    assert PLUS in PRACTICAL
    text = PRACTICAL.replace(PLUS, f"positions = {positions!r}{extra}").replace(
        "spin = [1, -1, 1, -1]", f"spin = {spin!r}")
    return text


def _load(text):
    return S.from_dict(tomllib.loads(text), "x.toml")


def _alloc(pos, spin, c):
    pos = np.asarray(pos, float)
    return np.vstack([np.ones(len(pos)), pos[:, 1], -pos[:, 0], c * np.asarray(spin, float)])


def test_a_hexacopter_loads_with_its_pseudo_inverse():
    s = _load(_with(_hexa(), [1, -1, 1, -1, 1, -1]))
    r = s.vehicle.rotors
    assert r.n == 6 and r.layout is None and r.arm is None and len(r.positions) == 6
    vals = rotor_param_values(s.vehicle)
    A = _alloc(_hexa(), r.spin, r.c_tau_f)
    B = np.reshape(vals["rotor_pinv"], (4, 6)).T
    np.testing.assert_allclose(B, np.linalg.pinv(A), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(A @ B, np.eye(4), atol=1e-12)


def test_a_stretched_x_with_the_centre_of_mass_off_centre_loads():
    pos = [[0.25, 0.20], [-0.15, 0.20], [-0.15, -0.20], [0.25, -0.20]]     # centre of mass 5 cm behind the centroid
    s = _load(_with(pos, [1, -1, 1, -1]))
    vals = rotor_param_values(s.vehicle)
    A = _alloc(pos, [1, -1, 1, -1], s.vehicle.rotors.c_tau_f)
    B = np.reshape(vals["rotor_pinv"], (4, 4)).T
    np.testing.assert_allclose(B, np.linalg.inv(A), rtol=1e-10, atol=1e-12)
    # the rear rotors carry more of the hover thrust than the front ones (torque balance about y)
    assert B[1, 0] > B[0, 0] and B[0, 0] * 0.25 + B[1, 0] * (-0.15) == pytest.approx(0.0, abs=1e-12)


def test_the_layouts_give_the_closed_form_which_is_the_pseudo_inverse():
    for layout, arm in (("+", 0.315), ("x", 0.2)):
        s = _load(PRACTICAL.replace(PLUS, f'layout = "{layout}"\narm = {arm}'))
        vals = rotor_param_values(s.vehicle)
        A = _alloc(np.c_[vals["rotor_x"], vals["rotor_y"]], s.vehicle.rotors.spin, s.vehicle.rotors.c_tau_f)
        np.testing.assert_allclose(np.reshape(vals["rotor_pinv"], (4, 4)).T, np.linalg.inv(A), rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("pos,spin,why", [
    ([[0.3, 0.0], [0.1, 0.0], [-0.1, 0.0], [-0.3, 0.0]], [1, -1, 1, -1], "rank 3 of 4"),          # all on the x axis
    (_hexa(), [1, 1, 1, 1, 1, 1], "rank 3 of 4"),                                               # no yaw
    ([[0.3, 0.3], [0.1, 0.1], [-0.1, -0.1], [-0.3, -0.3], [0.2, 0.2]], [1, -1, 1, -1, 1], "rank 3 of 4"),  # diagonal
])
def test_a_geometry_that_cannot_make_every_torque_is_refused(pos, spin, why):
    A = _alloc(pos, spin, 0.0244)
    if why.startswith("rank 3"):
        assert np.linalg.matrix_rank(A) == 3            # the reference: NumPy's rank
    with pytest.raises(ScenarioError) as ei:
        _load(_with(pos, spin))
    msg = str(ei.value)
    assert msg.count("\n") == 0 and "[vehicle.rotors]" in msg and why in msg, msg


def test_an_ill_conditioned_geometry_is_refused_with_its_condition():
    # four rotors close to the diagonal x = y: roll and pitch nearly the same torque (a narrow but symmetric X
    # is not ill conditioned: its rows stay orthogonal; that is authority, fxtsym verify's airframe check)
    pos = [[0.3, 0.32], [-0.3, -0.28], [0.1, 0.1], [-0.1, -0.1]]
    A = _alloc(pos, [1, -1, 1, -1], 0.0244)
    B = np.linalg.pinv(A)
    cond = math.sqrt(np.sum(np.sum(A * A, axis=1) * np.sum(B * B, axis=0)) / 4)
    assert np.linalg.matrix_rank(A) == 4 and cond > 10
    with pytest.raises(ScenarioError) as ei:
        _load(_with(pos, [1, -1, 1, -1]))
    assert "well conditioned" in str(ei.value) and f"condition {cond:.4g}" in str(ei.value)


@pytest.mark.parametrize("positions,spin,key,rule", [
    ([[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0]], [1, -1, 1], "vehicle.rotors.positions", "4 to 16 rows"),
    ([[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0], [0.0, -0.3]], [1, -1, 1, -1, 1, -1], "vehicle.rotors.spin",
     "list of 4 values"),
    ([[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0], [0.0]], [1, -1, 1, -1], "vehicle.rotors.positions[3]", "row [x, y]"),
    ([[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0], [0.3, 0.0]], [1, -1, 1, -1], "vehicle.rotors.positions[3]", "distinct"),
    ([[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0], [0.0, "a"]], [1, -1, 1, -1], "vehicle.rotors.positions[3]", "row [x, y]"),
])
def test_malformed_positions(positions, spin, key, rule):
    with pytest.raises(ScenarioError) as ei:
        _load(_with(positions, spin))
    assert f"[{key}]" in str(ei.value) and rule in str(ei.value), str(ei.value)


def test_the_hover_thrust_of_every_rotor_must_fit():
    # a stretched X whose rear rotors would need more than thrust_max at hover (centre of mass far behind)
    pos = [[0.6, 0.2], [-0.05, 0.2], [-0.05, -0.2], [0.6, -0.2]]
    B = np.linalg.inv(_alloc(pos, [1, -1, 1, -1], 0.0244))
    assert 4.34 * 9.81 * B[:, 0].max() > 26.6 * (1 - 2 * 0.2)      # beyond the collective range of the rotors
    with pytest.raises(ScenarioError) as ei:
        _load(_with(pos, [1, -1, 1, -1]))
    assert "hover thrust" in str(ei.value)


def test_rotor_drag_keys():
    s = _load(_with(_hexa(), [1, -1, 1, -1, 1, -1], "\nk_d = 1.19e-4\nk_z = 2.32e-4"))
    assert (s.vehicle.rotors.k_d, s.vehicle.rotors.k_z) == (1.19e-4, 2.32e-4)
    with pytest.raises(ScenarioError, match=r"\[vehicle.rotors.k_d\].*>= 0"):
        _load(_with(_hexa(), [1, -1, 1, -1, 1, -1], "\nk_d = -1.0"))


def test_integral_keys_default_to_off_and_are_checked():
    s = _load(PRACTICAL)
    assert (s.practical.integral_gain, s.practical.integral_limit) == (0.0, 0.0)
    on = PRACTICAL.replace('thrust = "projected"', 'thrust = "projected"\nintegral_gain = 0.5\nintegral_limit = 2.0')
    s = _load(on)
    assert (s.practical.integral_gain, s.practical.integral_limit) == (0.5, 2.0)
    for bad, key, rule in (("integral_gain = -0.5", "practical.integral_gain", ">= 0"),
                           ("integral_limit = 0.0", "practical.integral_limit", "when integral_gain > 0")):
        text = on.replace(bad.split(" = ")[0] + " = " + ("0.5" if "gain" in bad else "2.0"), bad)
        with pytest.raises(ScenarioError) as ei:
            _load(text)
        assert f"[{key}]" in str(ei.value) and rule in str(ei.value), str(ei.value)
