"""The geometric baseline's step (fxtsym.baselines.geometric) against a hand-written NumPy transcription of
Lee, Leok and McClamroch's equations in fxtsym's frame (lee_numpy.py), and its behaviour on hostile inputs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from geometric_cases import LAY, SCN, fields, params_of, random_case, vector
from lee_numpy import lee_step

from fxtsym import scenarios as S
from fxtsym.baselines import controller_for, controller_module
from fxtsym.baselines import geometric as G
from fxtsym.quadrotor import controller as QC

STEP = G.build_step(SCN)
RESET = G.build_reset(SCN)
P0 = np.array(G.params_vector(SCN))


def run_step(p, x, sp, y, dt, model=True):
    xs = dict(x, initialized=0.0 if x["first"] else 1.0)
    out = STEP(params_of(p, model), vector("state", xs), vector("setpoint", sp), vector("meas", y), dt)
    return fields("state", out[0]), fields("command", out[1])


def close(a, b, rtol):
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    return np.linalg.norm(a - b) <= rtol * max(np.linalg.norm(b), 1.0)


@pytest.mark.parametrize("model", [True, False])
def test_step_equals_hand_written_lee_at_random_states(model):
    rng = np.random.default_rng(11 if model else 12)
    worst = 0.0
    for i in range(300):
        p, x, sp, y, dt = random_case(rng, first=(i % 10 == 0))
        xs, cmd = run_step(p, x, sp, y, dt, model)
        rx, rc = lee_step(p, x, sp, y, dt, desired_rates_model=model)
        for k, v in list(rc.items()):
            assert close(cmd[k], v, 1e-9), (i, k, cmd[k], v)
            worst = max(worst, np.linalg.norm(np.atleast_1d(cmd[k]) - v) / max(np.linalg.norm(v), 1.0))
        for k, v in rx.items():
            assert close(xs[k], v, 1e-9), (i, k, xs[k], v)
    assert worst < 1e-9


def test_omega_c_is_not_trivial_in_the_random_cases():
    """Guard against a vacuous comparison: the feed-forward terms are of order 1 in these cases."""
    rng = np.random.default_rng(13)
    mags = []
    for _ in range(50):
        p, x, sp, y, dt = random_case(rng)
        _, rc = lee_step(p, x, sp, y, dt)
        mags.append((np.linalg.norm(rc["omega_d"]), np.linalg.norm(rc["omega_d_dot"])))
    mags = np.array(mags)
    assert np.median(mags[:, 0]) > 0.1 and np.median(mags[:, 1]) > 1.0


def test_hover_at_the_setpoint_gives_weight_and_zero_torque():
    x0 = np.array(RESET(P0)).ravel()
    sp = np.r_[0, 0, 1.0, np.zeros(6), 0.3, 0]
    y = np.r_[0, 0, 1.0, 0, 0, 0, math.cos(0.15), 0, 0, math.sin(0.15), 0, 0, 0]      # yaw 0.3 rad
    xn, cmd = STEP(P0, x0, sp, y, 1e-3)
    c = fields("command", cmd)
    assert c["thrust"][0] == pytest.approx(4.34 * 9.81, rel=1e-14)
    assert np.abs(c["torque"]).max() < 1e-12 and np.abs(c["e_R"]).max() < 1e-12
    np.testing.assert_allclose(c["q_e"], [1, 0, 0, 0], atol=1e-12)
    assert fields("state", xn)["initialized"][0] == 1.0


def test_registry_and_protocol():
    assert controller_for(SCN) is G and controller_module("geometric") is G
    assert G.variant_of(SCN) == "geometric"
    assert STEP.name_in() == ["params", "state", "setpoint", "meas", "dt"]
    assert STEP.name_out() == ["state_next", "command"]
    assert LAY["setpoint"] == QC.LAYOUT["setpoint"] and LAY["meas"] == QC.LAYOUT["meas"]
    for name in ("thrust", "torque", "e_p", "e_v", "q_e", "e_omega", "omega_d"):
        assert name in dict(LAY["command"]), name
    assert G.build_mix(SCN) is None
    rot = S.load(S.shipped("paper_vehicle_geometric"))
    lay = G.layout_for(rot)
    assert lay["params"][-len(QC.ROTOR_PARAMS):] == list(QC.ROTOR_PARAMS) and "rotor_command" in lay
    assert G.build_mix(rot) is not None
    with pytest.raises(ValueError, match="no position-law variant"):
        G.build_step(SCN, law="paper44")


finite = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1.0, -1.0, 1e6, -1e6, 1e300, -1e300, 1.7976931348623157e308,
          -1.7976931348623157e308]


def test_step_is_finite_for_hostile_finite_inputs():
    """Every finite state, setpoint, measurement and dt > 0 gives a finite step (the envelope), including
    a zero commanded force (free fall asked for) and a 90-degree pitch (b3c parallel to b1d)."""
    rng = np.random.default_rng(14)
    ns, nsp, ny = QC.size("state", LAY), QC.size("setpoint", LAY), QC.size("meas", LAY)
    rows = []
    for _ in range(400):
        xs = rng.choice(finite, ns) * (rng.random(ns) < 0.5) + rng.standard_normal(ns)
        rows.append((xs, rng.choice(finite, nsp), rng.choice(finite, ny), float(rng.choice([1e-300, 1e-6, 1e-3, 1e300]))))
    # exact special points: A = 0 (e_p, e_v chosen so that -k_x e_p - k_v e_v + m g e3 = 0), A along x
    kx = 16.0 * 4.34
    z = np.zeros(3)
    for ep, ad in ((np.r_[0, 0, 4.34 * 9.81 / kx], z), (np.r_[0, 0, 0], np.r_[5.0, 0, -9.81])):
        sp = np.r_[-ep, z, ad, 0, 0]
        rows.append((np.array(RESET(P0)).ravel(), sp, np.r_[z, z, 1, 0, 0, 0, z], 1e-3))
    for xs, sp, y, dt in rows:
        xn, cmd = STEP(P0, xs, sp, y, dt)
        assert np.all(np.isfinite(np.array(xn))) and np.all(np.isfinite(np.array(cmd))), (xs, sp, y, dt)
