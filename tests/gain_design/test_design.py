"""fxtsym.gain_design.design: every preset gives a scenario the loader reads back, each value with its rule; the rules
against closed forms and independent computations (SciPy for mu, the closed-form authority of '+'/'x');
refusals name the requirement and by how much."""
from __future__ import annotations

import dataclasses
import math
import warnings

import pytest
from scipy.optimize import minimize_scalar

from fxtsym.gain_design import DesignError, Requirements, design
from fxtsym.gain_design import rules as R
from fxtsym.quadrotor.rotors import hover_authority, rotor_positions
from fxtsym.scenarios import load
from fxtsym.scenarios.vehicles import load_vehicle, preset_names


def _design(preset, **req):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return design(load_vehicle(preset), Requirements(**req), name=f"{preset}_designed", predict=False)


def _mu(lam):
    """min over x > 0 of x^(lam tanh(x^2)), by SciPy (independent of fxtsym.verification.conditions.mu)."""
    r = minimize_scalar(lambda x: x ** (lam * math.tanh(x * x)), bounds=(0.05, 2.0), method="bounded",
                        options={"xatol": 1e-12})
    return r.fun


@pytest.mark.parametrize("preset", preset_names())
def test_every_preset_designs_and_reads_back(preset, tmp_path):
    # the firmware's Crazyflie 2.1 (THRUST_MAX 0.12 N per motor) has the thrust margin for +-20% of mass, not 30%
    # (its design with 0.3 is refused by 0.06%: the test of refusals below; its shipped scenario uses 0.2)
    d = _design(preset, **({"mass_error": 0.2} if preset == "crazyflie21" else {}))
    f = tmp_path / "s.toml"
    f.write_text(d.to_toml(header="test"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = load(f)
    assert back == dataclasses.replace(d.scenario, source=str(f))
    # every gain and limit of the variant has its rule written beside it
    text = f.read_text()
    for sec, keys in (("practical", ("position_boundary", "thrust_headroom", "max_tilt_deg", "integral_gain",
                                     "integral_limit", "attitude_s_linear", "attitude_rate_linear")),
                      ("position", ("K_s", "beta_M", "beta_m", "lambda_beta")),
                      ("attitude", ("K0", "k_eps", "gamma"))):
        assert (sec, keys[0]) in d.rules
        for k in keys:
            line = next(ln for ln in text.splitlines() if ln.startswith(f"{k} = "))
            assert "  # " in line, f"{sec}.{k} has no rule beside it"
    # (16), (17), (22), (23) and (7) hold by construction
    for axis, c in d.conditions:
        if not c.id.endswith("(8)"):
            assert c.held, (axis, c)


def test_design_is_deterministic():
    assert _design("hexacopter").to_toml("h") == _design("hexacopter").to_toml("h")


def test_K_s_meets_23_against_an_independent_mu():
    d = _design("hummingbird", force=1.0)
    k_s = d.scenario.position.K_s[0]
    assert k_s == pytest.approx(R.K_S_MARGIN * 1.0 / _mu(3.0), rel=1e-6)
    assert k_s > 1.0 / _mu(3.0)


def test_gamma_from_the_crazyflie_lag():
    # hand tuning found that the Crazyflie's 72 ms lag needs gamma ~ 5 rad/s instead of 15
    g = _design("crazyflie").scenario.attitude.gamma
    assert g == pytest.approx(math.tan(math.radians(20.0)) / 0.072, rel=1e-12)
    assert 4.0 < g < 6.0
    assert _design("hummingbird").scenario.attitude.gamma > 2 * g


def test_tilt_and_headroom_from_the_thrust_range():
    s = _design("crazyflie").scenario
    f_max = 2.3e-8 * 2500.0 ** 2
    W = 0.03 * 9.81
    h = min(0.2, 0.5 * min(f_max - W / 4, W / 4) / f_max)
    assert s.practical.thrust_headroom == pytest.approx(h, rel=1e-12)
    assert s.practical.max_tilt_deg == pytest.approx(math.degrees(math.acos(W / (4 * f_max * (1 - h)))), rel=1e-12)


def test_a_torque_beyond_the_authority_is_refused_by_how_much():
    rx, ry = rotor_positions("x", 0.042999999999601836)
    auth = hover_authority(rx, ry, [s * 0.033913043478260865 for s in (1, -1, 1, -1)], 0.0, 2.3e-8 * 2500.0 ** 2,
                           0.03 * 9.81)
    with pytest.raises(DesignError) as e:
        _design("crazyflie", torque=0.02)
    msg = str(e.value)
    assert "\n" not in msg and "torque = 0.02 N m cannot be met" in msg
    assert f"{min(auth['x'], auth['y']):.4g} N m" in msg
    assert f"exceeds it by {0.02 - min(auth['x'], auth['y']):.4g} N m" in msg


def test_the_firmware_crazyflie_lacks_the_margin_for_30_percent_of_mass():
    # 5% of g + 0.3 g = 3.4335 m/s^2 against the vertical margin of its collective range
    with pytest.raises(DesignError, match="force \\+ mass error x g = 3.433 m/s\\^2 cannot be met"):
        _design("crazyflie21")


def test_a_force_beyond_the_thrust_margin_is_refused():
    with pytest.raises(DesignError, match="force \\+ mass error x g = .* cannot be met"):
        _design("paper_vehicle", force=4.0)


def test_wind_on_rotor_drag_raises_K_s():
    still = _design("hummingbird").scenario.position.K_s[0]
    windy = _design("hummingbird", wind=4.0)
    # RotorPy's Hummingbird: 4 k_d omega_hover = 4 x 1.19e-4 x sqrt(0.5 x 9.81/(4 x 5.57e-6)) N/(m/s)
    drag = 4 * 1.19e-4 * math.sqrt(0.5 * 9.81 / (4 * 5.57e-6))
    assert windy.scenario.position.K_s[0] == pytest.approx(
        R.K_S_MARGIN * (0.05 * 9.81 + float(f"{drag * 4.0 / 0.5:.4g}")) / _mu(3.0), rel=1e-3)
    assert windy.scenario.position.K_s[0] > 2 * still


@pytest.mark.parametrize("bad", [dict(control_rate=0.0), dict(mass_error=1.5), dict(wind=math.nan), dict(force=-1.0)])
def test_bad_requirements_are_named(bad):
    with pytest.raises(Exception, match="requirement " + next(iter(bad))):
        Requirements(**bad)


def test_the_crazyflie_design_is_predicted_to_fly_with_its_lag():
    """fxtsym verify's flight prediction of the designed loop (linearised about hover, ZOH, the 72 ms lag)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = design(load_vehicle("crazyflie"), name="cf")
    p = d.prediction
    assert p.stable and p.spectral_radius < 1
    assert p.largest_stable_lag > 0.072 and p.lowest_stable_rate < 500.0
    assert "largest stable motor lag" in d.prediction_lines[0]
