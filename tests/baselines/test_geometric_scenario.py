"""The [geometric] scenario section: the shipped values, and malformed gains give one-line errors naming the
file, the key and the rule (through the loader and through the command line)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from fxtsym import scenarios as S
from fxtsym.core.errors import ScenarioError

GEO = S.shipped("paper_section4_geometric").read_text()


def test_shipped_geometric_scenarios():
    ideal = S.load(S.shipped("paper_section4_geometric"))
    rot = S.load(S.shipped("paper_vehicle_geometric"))
    paper, prac = S.load(), S.load(S.shipped("paper_vehicle_practical"))
    for s in (ideal, rot):
        assert s.controller.variant == "geometric"
        g = s.geometric
        assert (g.k_x_per_mass, g.k_v_per_mass, g.k_R, g.k_Omega) == (16.0, 5.6, 8.81, 2.54)     # [25]
        assert g.desired_rates == "model" and g.reference_derivative_cutoff > 0
    # the paper's scenario apart from the controller, and the practical airframe apart from the controller
    for a, b in ((ideal, paper), (rot, prac)):
        for sec in ("vehicle", "trajectory", "disturbances", "initial", "simulation"):
            assert getattr(a, sec) == getattr(b, sec), sec
    assert ideal.vehicle.rotors is None and rot.vehicle.rotors is not None
    assert paper.geometric is None


CASES = [
    ("k_x_per_mass = 16.0", "k_x_per_mass = -16.0", "geometric.k_x_per_mass", "must be > 0"),
    ("k_v_per_mass = 5.6", 'k_v_per_mass = "5.6 m"', "geometric.k_v_per_mass", "must be a number"),
    ("k_R = 8.81", "k_R = nan", "geometric.k_R", "must be finite"),
    ("k_Omega = 2.54", "k_Omega = 0.0", "geometric.k_Omega", "must be > 0"),
    ("k_Omega = 2.54", "k_Omega = true", "geometric.k_Omega", "must be a number"),
    ("k_R = 8.81", "k_r = 8.81", "geometric.k_r", "unknown key"),
    ("reference_derivative_cutoff = 200.0", "reference_derivative_cutoff = -1.0",
     "geometric.reference_derivative_cutoff", "must be >= 0"),
    ('desired_rates = "model"', 'desired_rates = "exact"', "geometric.desired_rates", "must be one of 'model', 'zero'"),
    ("k_x_per_mass = 16.0", "", "geometric.k_x_per_mass", "missing key"),
    ('variant = "geometric"', 'variant = "lee"', "controller.variant", "must be one of"),
]


@pytest.mark.parametrize("old,new,key,rule", CASES)
def test_malformed_gains_name_file_key_rule(tmp_path, old, new, key, rule):
    old, new = "\n" + old, "\n" + new          # the key's own line, not a comment mentioning it
    assert old in GEO
    path = tmp_path / "g.toml"
    path.write_text(GEO.replace(old, new, 1))
    with pytest.raises(ScenarioError) as ei:
        S.load(path)
    msg = str(ei.value)
    assert str(path) in msg and f"[{key}]" in msg and rule in msg and "\n" not in msg, msg


def test_variant_geometric_needs_the_section(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(GEO[:GEO.index("\n[geometric]\n")])
    with pytest.raises(ScenarioError, match=r"\[geometric\] missing section"):
        S.load(path)
    path.write_text(GEO[:GEO.index("\n[geometric]\n")].replace('name = "', 'geometric = 3\nname = "', 1))
    with pytest.raises(ScenarioError, match=r"\[geometric\] must be a table"):
        S.load(path)


def test_cli_reports_malformed_gains_in_one_line(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(GEO.replace("\nk_R = 8.81", "\nk_R = -8.81", 1))
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "generate", "--scenario", str(path), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and f"{path}: [geometric.k_R] must be > 0" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
