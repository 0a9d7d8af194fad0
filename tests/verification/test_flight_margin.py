"""The flight prediction (fxtsym.verification.flight_margin): margins by bisection, warnings, and against flights.

The flights are fxtsym's own simulator running the generated C (rotors with lag, the mixer), an
independent path from the linearisation: hover at the origin from a 1 mm offset along x, y, z and a
1 mrad tilt, no disturbance; "converged" means no divergence and max |e_p| over the last 2 s of 12 s
at most the initial |e_p| and below half its max over [4, 6] s, or below the differentiator's floor
max(1e-6 m, 2 L dt^2) (the criterion of bench/bench_flight_prediction.py).
"""
import dataclasses
import math

import numpy as np
import pytest
import sympy as sp

from conftest import require_module, require_tool
from fxtsym import scenarios as S
from fxtsym.verification.flight_margin import (FlightPrediction, LAG_CEILING, REL_TOL, predict, predict_model,
                                         report_section)
from fxtsym.verification.linearise import hover_model

PRAC_PATH = S.shipped("paper_vehicle_practical")
PRAC = S.load(PRAC_PATH)


def _crazyflie_text(gamma=None):
    require_module("rotorpy", "pip install 'fxtsym[rotorpy]'")
    from rotorpy.vehicles.crazyflie_params import quad_params
    from fxtsym.integrations.rotorpy import replace_vehicle, vehicle_from_quad_params
    text = PRAC_PATH.read_text().replace("thrust_headroom = 0.2 ", "thrust_headroom = 0.05 ")
    if gamma is not None:
        text = text.replace("gamma = 15.0 ", f"gamma = {gamma!r} ")
    return replace_vehicle(text, vehicle_from_quad_params(quad_params)["vehicle"], name="crazyflie")


@pytest.fixture(scope="module")
def crazyflie(tmp_path_factory):
    d = tmp_path_factory.mktemp("cf")
    out = {}
    for g in (15.0, 5.0):
        p = d / f"cf_{g:g}.toml"
        p.write_text(_crazyflie_text(g))
        with pytest.warns(Warning):                       # RotorPy's inertia: the triangle inequality within 2%
            out[g] = (p, S.load(p))
    return out


def test_margins_are_where_the_spectral_radius_crosses_one():
    model = hover_model(PRAC)
    p = predict_model(model)
    assert isinstance(p, FlightPrediction) and p.stable and p.spectral_radius < 1
    rate, lag = p.control_rate, p.time_constant
    L = p.largest_stable_lag
    assert 0 < L < LAG_CEILING
    assert model.loop(rate, L * (1 - 2 * REL_TOL)).spectral_radius() < 1 <= model.loop(rate, L * (1 + 2 * REL_TOL)).spectral_radius()
    # every lag below the margin is stable (a dense scan: the margin is the first crossing)
    assert all(model.loop(rate, x).spectral_radius() < 1 for x in np.linspace(0, L * 0.999, 40))
    R = p.lowest_stable_rate
    assert 0 < R < rate
    assert model.loop(R * (1 + 2 * REL_TOL), lag).spectral_radius() < 1 <= model.loop(R * (1 - 2 * REL_TOL), lag).spectral_radius()
    assert all(model.loop(x, lag).spectral_radius() < 1 for x in np.geomspace(R * 1.001, 20000, 40))
    assert p.warnings == ()
    d = p.to_dict()
    assert len(d["eigenvalues"]) == 25 and d["stable"] is True and d["largest_stable_lag_s"] == L


def test_the_prediction_is_deterministic():
    a, b = predict(PRAC), predict(PRAC)
    assert a == b


def test_the_stock_crazyflie_is_flagged_and_gamma_5_is_not(crazyflie):
    p15 = predict(crazyflie[15.0][1])
    assert p15.time_constant == pytest.approx(0.072) and not p15.stable
    assert p15.largest_stable_lag < 0.072
    text = " ".join(p15.warnings)
    assert "predicted unstable" in text and "above the largest stable lag" in text
    p5 = predict(crazyflie[5.0][1])
    assert p5.stable and p5.largest_stable_lag > 0.072 and p5.warnings == ()


def test_report_section_refuses_the_paper_variant_with_the_reason():
    sec = report_section(S.load())                       # the paper's own scenario: variant "paper"
    assert sec["applicable"] is False and "sign(s)" in sec["reason"] and sec["warnings"] == []
    sec = report_section(PRAC)
    assert sec["applicable"] is True and sec["stable"] is True


# -- against flights ------------------------------------------------------------------------------------------

def _hover(scn, lag):
    Z = (sp.Integer(0),) * 3
    rotors = dataclasses.replace(scn.vehicle.rotors, time_constant=lag)
    return S.replace(scn, vehicle={"rotors": rotors}, trajectory={"p_d": Z, "psi_d": sp.Integer(0)},
                     disturbances={"d1": Z, "d2": Z, "d3": Z},
                     initial={"p": (0.001, 0.001, 0.001), "v": (0.0, 0.0, 0.0), "omega": (0.0, 0.0, 0.0),
                              "q": (math.cos(0.0005), math.sin(0.0005), 0.0, 0.0)})


def _converged(scn, art, rate, lag, duration=12.0):
    from fxtsym.sim.engine import simulate
    dt = 1.0 / rate
    r = simulate(_hover(scn, lag), art, backend="c", duration=duration, control_rate=rate, h=dt / max(1, round(dt / 1e-4)))
    if r.diverged:
        return False
    ep = np.linalg.norm(r.cmd("e_p"), axis=1)
    late = ep[r.t >= r.t[-1] - 2.0].max()
    mid = ep[(r.t >= 4.0) & (r.t < 6.0)].max()
    floor = max(1e-6, 2 * scn.differentiator.L * dt * dt)
    return bool(late <= ep[0] and (late < floor or late < 0.5 * mid))


def _generated(path, tmp):
    from fxtsym.codegen import generate
    from fxtsym.sim.artifacts import load_artifacts
    generate(tmp, path)
    return load_artifacts(tmp)


@pytest.mark.slow
def test_flights_on_either_side_of_the_lag_and_rate_margins_agree(tmp_path):
    """Slow (about a minute): generates the practical controller and flies four 12 s flights."""
    require_tool("gcc", "gcc")
    art = _generated(PRAC_PATH, tmp_path / "gen")
    p = predict(PRAC)
    rate = p.control_rate
    assert _converged(PRAC, art, rate, 0.8 * p.largest_stable_lag)
    assert not _converged(PRAC, art, rate, 1.25 * p.largest_stable_lag)
    # the rate margin, at a lag (0.9 x the lag margin at 500 Hz) where the loop is stable down to some rate
    lag = 0.9 * p.largest_stable_lag
    q = predict(PRAC, time_constant=lag)
    assert q.stable and 0 < q.lowest_stable_rate < rate
    assert _converged(PRAC, art, 1.5 * q.lowest_stable_rate, lag)
    assert not _converged(PRAC, art, 0.6 * q.lowest_stable_rate, lag)


@pytest.mark.slow
def test_the_stock_crazyflie_does_not_hold_hover_and_gamma_5_does(crazyflie, tmp_path):
    """Slow (about a minute): generates two Crazyflie controllers and flies them at the stock 72 ms lag."""
    require_tool("gcc", "gcc")
    for g, expect in ((15.0, False), (5.0, True)):
        path, scn = crazyflie[g]
        art = _generated(path, tmp_path / f"gen{g:g}")
        assert predict(scn).stable is expect
        assert _converged(scn, art, 500.0, 0.072) is expect


# -- beyond the linear region: the describing function of P9 --------------------------------------------------

@pytest.mark.parametrize("a", [0.6, 1.0, 3.0, 20.0])
def test_describing_gain_of_a_near_hard_saturation_is_the_textbook_one(a):
    """w -> 0: the ideal saturation at r, N(a) = (2/pi)(asin(r/a) + (r/a) sqrt(1 - (r/a)^2))."""
    from fxtsym.verification.flight_margin import describing_gain
    r = 0.5
    x = r / a
    textbook = 2 / math.pi * (math.asin(x) + x * math.sqrt(1 - x * x))
    assert describing_gain(a, r, 1e-9) == pytest.approx(textbook, rel=1e-7)
    assert describing_gain(0.4, r, 0.5) == 1.0
    # large amplitude: the first harmonic of a square wave of height r + w
    assert describing_gain(1e5, r, 0.5) == pytest.approx(4 * (r + 0.5) / (math.pi * 1e5), rel=1e-3)


def test_limit_cycle_amplitude_inverts_the_describing_gain():
    from fxtsym.verification.flight_margin import describing_gain, limit_cycle_amplitude
    for c in (0.9, 0.5, 0.1):
        a = limit_cycle_amplitude(c, 0.5, 0.5)
        assert describing_gain(a, 0.5, 0.5) == pytest.approx(c, rel=1e-7)
    assert limit_cycle_amplitude(0.0, 0.5, 0.5) == math.inf and math.isnan(limit_cycle_amplitude(math.nan, 0.5, 0.5))


def test_reaching_gain_margin_is_where_a_scenario_with_scaled_k0_crosses_one():
    """c* against hover models built from scenarios whose K0 is c* K0 (not the parameter override)."""
    p = predict(PRAC)
    c = p.reaching_gain_margin
    assert 0 < c < 1
    K0 = np.array(PRAC.attitude.K0)
    rho = [hover_model(S.replace(PRAC, attitude={"K0": tuple(K0 * f)})).loop().spectral_radius()
           for f in (c * (1 + 2 * REL_TOL), c * (1 - 2 * REL_TOL))]
    assert rho[0] < 1 <= rho[1]
    assert p.limit_cycle_s_omega > PRAC.practical.attitude_s_linear


@pytest.mark.slow
def test_large_perturbations_above_the_threshold_end_in_a_limit_cycle(tmp_path):
    """Slow (about a minute): two 12 s flights of the practical controller at 0.85 x its lag margin."""
    require_tool("gcc", "gcc")
    from fxtsym.sim.engine import simulate
    art = _generated(PRAC_PATH, tmp_path / "gen")
    lag = 0.85 * predict(PRAC).largest_stable_lag
    p = predict(PRAC, time_constant=lag)
    assert p.stable and any("limit cycle" in w for w in p.warnings)
    a = p.limit_cycle_s_omega
    outcomes = {}
    for off in (0.005, 0.05):
        scn = S.replace(_hover(PRAC, lag), initial={"p": (off,) * 3, "q": (math.cos(off / 2), math.sin(off / 2), 0.0, 0.0)})
        r = simulate(scn, art, backend="c", duration=12.0, h=1e-4)
        s0 = float(np.abs(r.cmd("s_omega")[0]).max())
        ep = np.linalg.norm(r.cmd("e_p"), axis=1)
        outcomes[off] = (s0, bool(ep[r.t >= 10].max() < 1e-3))
    assert outcomes[0.005][0] < a and outcomes[0.005][1]          # below the threshold: back to hover
    assert outcomes[0.05][0] > a and not outcomes[0.05][1]        # above it: a limit cycle (or worse)
