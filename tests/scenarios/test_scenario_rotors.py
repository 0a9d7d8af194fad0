"""[vehicle.rotors], [controller], [practical] and the simulation extras: the shipped practical scenario loads;
every malformed value is refused naming the file, the key and the rule (and the CLI says so in one line, exit 2)."""
import subprocess
import sys

import pytest
import sympy as sp

from fxtsym import scenarios as S
from fxtsym.core.errors import ScenarioError

PRACTICAL = S.shipped("paper_vehicle_practical").read_text()


def test_the_shipped_practical_scenario():
    s = S.load(S.shipped("paper_vehicle_practical"))
    r = s.vehicle.rotors
    assert s.controller.variant == "practical" and s.simulation.control_rate == 500.0
    assert (r.layout, r.arm, r.thrust_min, r.thrust_max, r.c_tau_f, r.time_constant) == ("+", 0.315, 0.0, 26.6,
                                                                                       0.0244, 0.02)
    assert 4 * r.thrust_max == pytest.approx(2.5 * s.vehicle.mass * s.vehicle.gravity, rel=1e-3)
    # the paper's vehicle, trajectory, disturbances and initial state
    p = S.load()
    assert (s.vehicle.mass, s.vehicle.inertia, s.trajectory, s.disturbances, s.initial) == (
        p.vehicle.mass, p.vehicle.inertia, p.trajectory, p.disturbances, p.initial)
    assert (s.position, s.attitude) == (p.position, p.attitude)
    # the differentiator's L is a choice of each scenario (0.3 here, see its comment), not a paper value
    assert s.differentiator.L == 0.3 and (s.differentiator.kind, s.differentiator.lambda0) == (
        p.differentiator.kind, p.differentiator.lambda0)
    assert p.controller.variant == "paper" and p.vehicle.rotors is None and p.practical is None


def test_rotor_speed_parametrisation():
    text = PRACTICAL.replace("k_f = 2.66e-5 ", "").replace("thrust_max = 26.6 ", "k_f = 5.57e-6\nomega_max = 2185.3 ")
    s = S.from_dict(__import__("tomllib").loads(text), "x.toml")
    assert s.vehicle.rotors.thrust_max == pytest.approx(5.57e-6 * 2185.3 ** 2)


CASES = [
    ('layout = "+"', 'layout = "hexa"', "vehicle.rotors.layout", "one of"),
    ("arm = 0.315", "arm = 0.0", "vehicle.rotors.arm", "> 0"),
    ("arm = 0.315", "arm = -1", "vehicle.rotors.arm", "> 0"),
    ("thrust_max = 26.6", "thrust_max = 10.0", "vehicle.rotors.thrust_max", "f_max n > m g"),
    ("thrust_min = 0.0", "thrust_min = 11.0", "vehicle.rotors.thrust_min", "f_min n < m g"),
    ("thrust_min = 0.0", "thrust_min = -1.0", "vehicle.rotors.thrust_min", ">= 0"),
    ("c_tau_f = 0.0244", "c_tau_f = 0.0", "vehicle.rotors.c_tau_f", "> 0"),
    ("spin = [1, -1, 1, -1]", "spin = [1, 1, -1, -1]", "vehicle.rotors", "rank 3 of 4: no rotor thrusts make"),
    ("spin = [1, -1, 1, -1]", "spin = [1, -1, 1, -1, 1, -1]", "vehicle.rotors.spin", "list of 4 values"),
    ('layout = "+"', "positions = [[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0], [0.0, -0.3]]", "vehicle.rotors.arm",
     "not both"),
    ("spin = [1, -1, 1, -1]", "spin = [1, -1, 2, -1]", "vehicle.rotors.spin", "+1 or -1"),
    ("time_constant = 0.02", "time_constant = -0.02", "vehicle.rotors.time_constant", ">= 0"),
    ("time_constant = 0.02", "time_const = 0.02", "vehicle.rotors.time_const", "unknown key"),
    ("k_f = 2.66e-5 ", "omega_max = 100.0 ", "vehicle.rotors.omega_max", "needs k_f"),
    ('variant = "practical"', 'variant = "robust"', "controller.variant", "one of"),
    ("position_boundary = 0.1", "position_boundary = 0.0", "practical.position_boundary", "> 0"),
    ("thrust_headroom = 0.2", "thrust_headroom = 0.6", "practical.thrust_headroom", "< 0.5"),
    ("thrust_headroom = 0.2", "thrust_headroom = 0.45", "practical.thrust_headroom", "hover thrust"),
    ("max_tilt_deg = 35.0", "max_tilt_deg = 95.0", "practical.max_tilt_deg", "(0, 90)"),
    ('desired_input = "direct"', 'desired_input = "fancy"', "practical.desired_input", "one of"),
    ('thrust = "projected"', 'thrust = "max"', "practical.thrust", "one of"),
    ("s_cap = 1.5", "", "practical.s_cap", "missing key"),
]


@pytest.mark.parametrize("old,new,key,rule", CASES)
def test_malformed_values_name_file_key_and_rule(tmp_path, old, new, key, rule):
    assert old in PRACTICAL
    path = tmp_path / "bad.toml"
    path.write_text(PRACTICAL.replace(old, new, 1))
    with pytest.raises(ScenarioError) as ei:
        S.load(path)
    msg = str(ei.value)
    assert str(path) in msg and f"[{key}]" in msg and rule in msg, msg


def test_practical_needs_rotors_and_its_section(tmp_path):
    no_rotors = PRACTICAL[:PRACTICAL.index("[vehicle.rotors]")] + PRACTICAL[PRACTICAL.index("[position]"):]
    p = tmp_path / "a.toml"
    p.write_text(no_rotors)
    with pytest.raises(ScenarioError, match=r"\[controller.variant\] 'practical' needs a \[vehicle.rotors\]"):
        S.load(p)
    no_section = PRACTICAL[:PRACTICAL.index("[practical]")] + PRACTICAL[PRACTICAL.index("[vehicle]"):]
    p.write_text(no_section)
    with pytest.raises(ScenarioError, match=r"\[practical\] missing section"):
        S.load(p)


def test_noise_and_wind_sections(tmp_path):
    text = PRACTICAL.replace("[simulation]\n", "[simulation.noise]\np = 0.01\nomega = 0.02\nseed = 7\n\n"
                                               "[simulation.wind]\nvelocity = [\"1.0\", \"0\", \"0.5*sin(t)\"]\n"
                                               "drag = 0.1\n\n[simulation]\n")
    p = tmp_path / "n.toml"
    p.write_text(text)
    s = S.load(p)
    assert (s.simulation.noise.p, s.simulation.noise.v, s.simulation.noise.omega, s.simulation.noise.seed) == (
        0.01, 0.0, 0.02, 7)
    assert s.simulation.wind.drag == 0.1 and s.simulation.wind.velocity[2] == sp.sin(S.T) / 2
    p.write_text(text.replace("seed = 7", "seed = -7"))
    with pytest.raises(ScenarioError, match=r"\[simulation.noise.seed\] must be an integer"):
        S.load(p)


def test_cli_reports_a_malformed_rotor_value_in_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(PRACTICAL.replace("arm = 0.315", "arm = 0.0", 1))
    r = subprocess.run([sys.executable, "-m", "fxtsym", "verify", "--scenario", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "[vehicle.rotors.arm]" in lines[0] and "Traceback" not in r.stderr
