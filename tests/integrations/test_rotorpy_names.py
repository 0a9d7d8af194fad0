"""RotorPy from the scenario (issue 18, deliverable 6): RotorPy's trajectories and wind models by name, against
RotorPy's own classes; the RotorPy engine's sim_rate (an integer multiple of the control rate, never a
control period shorter than the simulation step); n rotors and the rotor drag passed through to RotorPy."""
from __future__ import annotations

import math
import os
import tomllib

import numpy as np
import pytest

from conftest import require_module

require_module("rotorpy", "pip install 'fxtsym[rotorpy]' (rotorpy==3.0.0)")
os.environ.setdefault("MPLBACKEND", "Agg")

from rotorpy.trajectories.circular_traj import ThreeDCircularTraj  # noqa: E402
from rotorpy.trajectories.hover_traj import HoverTraj  # noqa: E402
from rotorpy.trajectories.lissajous_traj import TwoDLissajous  # noqa: E402
from rotorpy.wind.default_winds import ConstantWind, SinusoidWind  # noqa: E402

from fxtsym import scenarios as S  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402
from fxtsym.core.errors import InputError, ScenarioError  # noqa: E402
from fxtsym.integrations import load  # noqa: E402
from fxtsym.integrations import rotorpy as RP  # noqa: E402
from fxtsym.integrations.rotorpy_flight import ScenarioTrajectory, fly  # noqa: E402
from fxtsym.sim.artifacts import load_artifacts  # noqa: E402

pytestmark = pytest.mark.rotorpy            # RotorPy's classes, and flights in RotorPy

TEXT = S.shipped("paper_vehicle_practical").read_text()
A, B = TEXT.index("p_d = ["), TEXT.index("\n", TEXT.index("psi_d ="))


def named(traj: str, extra_sim: str = "", wind: str = "", rotors: str | None = None) -> str:
    t = TEXT[:A] + traj + TEXT[B:]
    t = t.replace("control_rate = 500.0", "control_rate = 500.0" + extra_sim)
    if wind:
        t = t.replace("[simulation]", "[simulation]", 1) + "\n[simulation.wind]\n" + wind + "\n"
    if rotors is not None:
        t = t.replace('layout = "+"                             # choice: the paper\'s [25] flies a \'+\' quadrotor\n'
                      'arm = 0.315', rotors[0]).replace("spin = [1, -1, 1, -1]", rotors[1])
    return t


def load_text(text):
    return S.from_dict(tomllib.loads(text), "x.toml")


CASES = [
    ('rotorpy = "hover"\nx0 = [0.5, -1.0, 2.0]', HoverTraj(x0=np.array([0.5, -1.0, 2.0]))),
    ('rotorpy = "circle"\ncenter = [0.0, 0.5, 1.0]\nradius = 1.5\nfreq = 0.3\nyaw_bool = true',
     ThreeDCircularTraj(center=np.array([0.0, 0.5, 1.0]), radius=np.array([1.5, 1.5, 0.0]),
                        freq=np.array([0.3, 0.3, 0.3]), yaw_bool=True)),
    ('rotorpy = "circle3d"\ncenter = [1, 2, 3]\nradius = [1.0, 0.5, 0.2]\nfreq = [0.2, 0.4, 0.1]',
     ThreeDCircularTraj(center=np.array([1, 2, 3.0]), radius=np.array([1.0, 0.5, 0.2]),
                        freq=np.array([0.2, 0.4, 0.1]))),
    ('rotorpy = "lissajous"\nA = 1.0\nB = 0.5\na = 2.0\nb = 1.0\ndelta = 0.3\nheight = 1.2\nx_offset = 0.1',
     TwoDLissajous(A=1.0, B=0.5, a=2.0, b=1.0, delta=0.3, height=1.2, x_offset=0.1)),
]


@pytest.mark.parametrize("text,ref", CASES, ids=["hover", "circle", "circle3d", "lissajous"])
def test_named_trajectories_are_rotorpy_s(text, ref):
    """What the controller reads (x, x', x'', yaw, yaw') equals RotorPy's.  (Not the jerk: RotorPy 3.0.0's
    ThreeDCircularTraj has the sign of its z jerk wrong, +r w^3 cos(w t) for d^3/dt^3 r sin(w t); ours is exact.)"""
    scn = load_text(named(text))
    ours = ScenarioTrajectory(scn)
    for t in np.linspace(0.0, 7.3, 23):
        a, b = ours.update(t), ref.update(t)
        for k in ("x", "x_dot", "x_ddot", "yaw", "yaw_dot"):
            np.testing.assert_allclose(a[k], b[k], rtol=1e-12, atol=1e-12, err_msg=f"{k} at t = {t}")
    assert scn.trajectory.rotorpy[0] in ("hover", "circle", "circle3d", "lissajous")


@pytest.mark.parametrize("text,ref", [
    ("rotorpy = \"ConstantWind\"\nwx = 3.0\nwy = -1.0\ndrag = 0.3", ConstantWind(3.0, -1.0, 0.0)),
    ("rotorpy = \"SinusoidWind\"\namplitudes = [1.0, 2.0, 0.5]\nfrequencies = [0.2, 0.5, 1.0]\nphase = [0, 0.3, 1]\n"
     "drag = 0.3", SinusoidWind(np.array([1.0, 2.0, 0.5]), np.array([0.2, 0.5, 1.0]), np.array([0, 0.3, 1.0]))),
])
def test_named_winds_are_rotorpy_s(text, ref):
    scn = load_text(named('rotorpy = "hover"', wind=text))
    w = RP.ScenarioWind(scn)
    for t in np.linspace(0.0, 9.0, 19):
        np.testing.assert_allclose(w.update(t, np.zeros(3)), ref.update(t, np.zeros(3)), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("text,key,rule", [
    ('rotorpy = "minsnap"', "trajectory.rotorpy", "no closed form"),
    ('rotorpy = "circle"\nradius = "big"', "trajectory.radius", "finite number"),
    ('rotorpy = "circle"\nradius = 1.0\np_d = ["0", "0", "0"]', "trajectory.p_d", "not both"),
    ('rotorpy = "circle"\nspeed = 1.0', "trajectory.speed", "unknown key"),
])
def test_bad_named_trajectories(text, key, rule):
    with pytest.raises(ScenarioError) as ei:
        load_text(named(text))
    assert f"[{key}]" in str(ei.value) and rule in str(ei.value), str(ei.value)


def test_sim_rate_below_the_control_rate_is_refused():
    with pytest.raises(ScenarioError, match=r"\[simulation.sim_rate\].*not shorter than RotorPy's simulation step"):
        load_text(named('rotorpy = "hover"', "\nsim_rate = 250.0"))
    with pytest.raises(ScenarioError, match=r"\[simulation.sim_rate\].*integer multiple"):
        load_text(named('rotorpy = "hover"', "\nsim_rate = 750.0"))
    assert load_text(named('rotorpy = "hover"', "\nsim_rate = 1500.0")).simulation.sim_rate == 1500.0


def test_a_controller_called_less_often_than_its_rate_raises():
    """RotorPy stepping at 250 Hz a controller of 500 Hz: an error, not two steps on one measurement."""
    from conftest import REPO
    ctl = load(REPO / "generated")
    c = RP.FxtsymController(ctl, control_rate=500.0, abstraction="cmd_ctbm")
    flat = {"x": np.zeros(3), "x_dot": np.zeros(3), "x_ddot": np.zeros(3), "yaw": 0.0, "yaw_dot": 0.0}
    state = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3)}
    c.update(0.0, state, flat)
    with pytest.raises(InputError, match="2 control instants are due in one simulator step"):
        c.update(0.004, state, flat)


@pytest.fixture(scope="module")
def hexa(tmp_path_factory):
    d = tmp_path_factory.mktemp("rp_hexa")
    pos = [[round(0.4 * math.cos(math.radians(60 * i)), 12), round(0.4 * math.sin(math.radians(60 * i)), 12)]
           for i in range(6)]
    text = named('rotorpy = "circle"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nfreq = 0.2', "\nsim_rate = 1000.0",
                 rotors=(f"positions = {pos!r}\nk_d = 1.19e-4\nk_z = 2.32e-4", "spin = [1, -1, 1, -1, 1, -1]"))
    text = text.replace('name = "paper_vehicle_practical"', 'name = "hexa"')
    p = d / "hexa.toml"
    p.write_text(text)
    generate(d / "generated", p)
    return S.load(p), load_artifacts(d / "generated")


@pytest.mark.slow
def test_a_hexacopter_on_a_named_circle_at_twice_the_control_rate(hexa):
    """Slow: a 4 s and a 1 s RotorPy flight at 1 kHz (RotorPy's solve_ivp per step: about a minute)."""
    scn, art = hexa
    qp = RP.quad_params_from_scenario(scn)
    assert qp["num_rotors"] == 6 and (qp["k_d"], qp["k_z"]) == (1.19e-4, 2.32e-4)
    fl = fly(scn, art, duration=4.0, rtol=1e-6, atol=1e-8)
    assert fl.exit == "TIMEOUT" and not fl.diverged, fl.message
    assert fl.n == 2000 and fl.info["sim_rate_hz"] == 1000.0 and fl.info["sim_steps_per_control_period"] == 2
    assert fl.info["trajectory"].startswith("RotorPy's circle") and fl.info["rotor_drag"]["k_d"] == 1.19e-4
    np.testing.assert_allclose(np.diff(fl.log[0]), 0.002, atol=1e-12)          # one row per control period
    from fxtsym.sim.engine import _offset
    i, _ = _offset(fl.layout.command, "e_p")
    ep = np.linalg.norm(fl.log[fl.layout.slices()["command"]][i:i + 3], axis=0)
    late = ep[fl.log[0] >= 3.0]
    print(f"hexacopter, RotorPy, circle r 1 m 0.2 Hz, rotor drag on: max |e_p| after 3 s = {late.max() * 1e3:.2f} mm")
    assert late.max() < 0.05
    # the rotor drag acts: without it the flight differs
    off = S.replace(scn, vehicle={"rotors": __import__("dataclasses").replace(scn.vehicle.rotors, k_d=0.0, k_z=0.0)})
    fl0 = fly(off, art, duration=1.0, rtol=1e-6, atol=1e-8)
    assert np.abs(fl0.log[1:4, -1] - fl.log[1:4, 499]).max() > 1e-5
