"""The baselines' gains come from the design step (fxtsym.gain_design.baseline_gains on the bandwidths of
fxtsym.gain_design.bandwidth), not from hand-tuning: the shipped scenarios hold exactly what the rules give, and
each rule does what its docstring says (the loops' natural frequency and damping, Hurwitz third-order loops,
the shared limits equal to the flight-ready variant's)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fxtsym import scenarios as S
from fxtsym.gain_design import baseline_gains as BG

RATE = 500.0


@pytest.mark.parametrize("name,variant,section", [("paper_vehicle_cascaded", "cascaded", "cascaded"),
                                                  ("paper_vehicle_geometric_flown", "geometric", "geometric")])
def test_shipped_gains_are_the_design_steps(name, variant, section):
    scn = S.load(S.shipped(name))
    assert scn.simulation.control_rate == RATE
    want = BG.design_gains(scn.vehicle, RATE, variant)
    got = getattr(scn, section)
    for k, v in want.items():
        g = getattr(got, k)
        if isinstance(v, str):
            assert g == v, k
        else:
            np.testing.assert_allclose(np.atleast_1d(g), np.atleast_1d(v), rtol=1e-15, err_msg=k)


def test_shared_limits_are_the_flight_ready_variants_rules():
    """The tilt limit and the headroom of the baselines are those the design step gives the flight-ready variant."""
    from fxtsym.gain_design import design
    v = S.load(S.shipped("paper_vehicle_practical")).vehicle
    pr = design(v).scenario.practical
    assert BG.limits(v) == pytest.approx((pr.max_tilt_deg, pr.thrust_headroom), rel=1e-3)


def test_the_rules_give_the_stated_loops():
    """Position/velocity cascade: s^2 + vel_p s + vel_p pos_p has natural frequency w_p and damping ZETA; with
    the integral, the third-order loops of both baselines are Hurwitz; the geometric attitude loop has natural
    frequency w_a on the larger roll/pitch inertia."""
    from fxtsym.gain_design.bandwidth import bandwidths, hover_authority
    v = S.load(S.shipped("paper_vehicle_practical")).vehicle
    bw = bandwidths(v, RATE)
    c = BG.cascaded_gains(v, bw, hover_authority(v))
    kp, kv, ki = c["pos_p"][0], c["vel_p"][0], c["vel_i"][0]
    assert math.sqrt(kv * kp) == pytest.approx(bw.position, rel=1e-12)
    assert kv / (2 * math.sqrt(kv * kp)) == pytest.approx(BG.ZETA, rel=1e-12)
    assert np.all(np.roots([1, kv, kv * kp + ki, ki * kp]).real < 0)
    g = BG.geometric_gains(v, bw)
    assert np.all(np.roots([1, g["k_v_per_mass"], g["k_x_per_mass"], g["k_i_per_mass"]]).real < 0)
    j = max(v.inertia[0][0], v.inertia[1][1])
    assert math.sqrt(g["k_R"] / j) == pytest.approx(bw.attitude, rel=1e-12)
    assert c["rate_p"] == [bw.rate_pole] * 3 and c["att_p"][:2] == [bw.attitude] * 2
    print(f"bandwidths: {bw.explain('position')}; {bw.explain('attitude')}; {bw.explain('rate')}")


@pytest.mark.parametrize("variant,section,name", [("cascaded", "cascaded", "paper_vehicle_cascaded"),
                                                  ("geometric", "geometric", "paper_vehicle_geometric_flown")])
def test_design_step_designs_the_baselines(variant, section, name):
    """fxtsym.gain_design.design(vehicle, variant=...) gives the baseline's section by the same rules (the shipped
    scenario's, on the paper vehicle at 500 Hz), a rule beside each value, and a file that reads back."""
    import tomllib

    from fxtsym.gain_design import design
    from fxtsym.scenarios.loader import from_dict
    v = S.load(S.shipped("paper_vehicle_practical")).vehicle
    d = design(v, variant=variant)
    assert d.scenario.controller.variant == variant
    assert getattr(d.scenario, section) == getattr(S.load(S.shipped(name)), section)
    assert all((section, k) in d.rules for k in BG.design_gains(v, RATE, variant))
    back = from_dict(tomllib.loads(d.to_toml()))
    assert getattr(back, section) == getattr(d.scenario, section)
