"""P10 in flight (issue 18): the paper's vehicle with rotors and lag, a controller mass 30% below the plant's and
a constant 4 m/s wind pushing 2 m/s^2: the practical law alone leaves a steady error of decimetres, with the
integral it stays under 1 cm, and the thrust is the static one.  (bench/bench_integral.py: all of -30 .. +30%.)"""
import dataclasses

import numpy as np
import sympy as sp

from conftest import require_tool
from fxtsym import scenarios as S
from fxtsym.baselines import controller_for
from fxtsym.codegen import generate
from fxtsym.sim import engine as E
from fxtsym.sim.artifacts import load_artifacts

TEXT = S.shipped("paper_vehicle_practical").read_text()
WIND, PUSH, MASS_ERROR = 4.0, 2.0, -0.30


def _flight(tmp_path, gain):
    path = tmp_path / f"i{gain}.toml"
    path.write_text(TEXT.replace('thrust = "projected"', f'thrust = "projected"\nintegral_gain = {gain}\n'
                                 f'integral_limit = {6.0 if gain else 0.0}'))
    scn = S.load(path)
    zero = (sp.Integer(0),) * 3
    scn = dataclasses.replace(
        scn, trajectory=S.model.Trajectory((sp.Integer(0), sp.Integer(0), sp.Integer(1)), sp.Integer(0)),
        disturbances=dataclasses.replace(scn.disturbances, d1=zero, d2=zero, d3=zero),
        initial=dataclasses.replace(scn.initial, p=(0.0, 0.0, 0.0)),
        simulation=dataclasses.replace(scn.simulation, duration=15.0, wind=S.model.Wind(
            (sp.Float(WIND), sp.Integer(0), sp.Integer(0)), PUSH * scn.vehicle.mass / WIND ** 2)))
    generate(tmp_path / f"g{gain}", path)
    P = np.array(controller_for(scn).params_vector(scn), dtype=float)
    P[0] *= 1 + MASS_ERROR                        # "mass" is the first parameter
    assert controller_for(scn).layout_for(scn)["params"][0][0] == "mass"
    return scn, E.simulate(scn, load_artifacts(tmp_path / f"g{gain}"), backend="c", params=P)


def test_integral_holds_the_steady_error_under_1_cm(tmp_path):
    require_tool("gcc", "gcc")
    scn, off = _flight(tmp_path, 0.0)
    _, on = _flight(tmp_path, 2.0)
    last = off.t >= off.t[-1] - 3.0
    e_off = np.linalg.norm(off.cmd("e_p"), axis=1)[last].max()
    e_on = np.linalg.norm(on.cmd("e_p"), axis=1)[last].max()
    assert e_off > 0.1 and e_on < 0.01, (e_off, e_on)
    # steady state, whatever the controller's mass: the thrust balances the weight and the wind's push,
    # T = m |g e3 + push e1| (statics); the demand is the thrust asked for, made as asked (no saturation)
    m, g = scn.vehicle.mass, scn.vehicle.gravity
    demand = on.cmd("demand")[last, 0]
    np.testing.assert_allclose(demand.mean(), m * np.hypot(g, PUSH), rtol=2e-3)
