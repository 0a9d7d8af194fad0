"""Vehicle files: the presets load with the scenario's rules; RotorPy's presets equal the conversion of RotorPy's
own quad_params; bad files are named."""
from __future__ import annotations

import warnings

import pytest

from conftest import require_module
from fxtsym.core.errors import ScenarioError
from fxtsym.scenarios import load, shipped
from fxtsym.scenarios.vehicles import load_vehicle, load_vehicle_file, preset_names, preset_path, vehicle_from_dict


def test_presets_load_and_name_their_source():
    names = preset_names()
    assert {"paper_vehicle", "hummingbird", "crazyflie", "hexacopter", "stretched_x"} <= set(names)
    for n in names:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            vf = load_vehicle_file(n)
        assert vf.source and vf.vehicle.rotors is not None


def test_paper_vehicle_equals_the_practical_scenarios():
    assert load_vehicle("paper_vehicle") == load(shipped("paper_vehicle_practical")).vehicle


@pytest.mark.rotorpy
@pytest.mark.parametrize("preset, module", [("hummingbird", "hummingbird_params"), ("crazyflie", "crazyflie_params")])
def test_rotorpy_presets_equal_rotorpys_quad_params(preset, module):
    require_module("rotorpy", "pip install 'fxtsym[rotorpy]'")
    import importlib

    from fxtsym.integrations.rotorpy import vehicle_from_quad_params
    qp = importlib.import_module(f"rotorpy.vehicles.{module}").quad_params
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        conv = vehicle_from_quad_params(qp)["vehicle"]
        conv["rotors"].update(k_d=qp["k_d"], k_z=qp["k_z"])     # the presets keep RotorPy's rotor drag
        ref = vehicle_from_dict({"name": preset, "source": "x", "vehicle": conv})
        assert load_vehicle(preset) == ref.vehicle
    r = ref.vehicle.rotors
    assert r.thrust_max == pytest.approx(qp["k_eta"] * qp["rotor_speed_max"] ** 2, rel=1e-12)
    assert r.time_constant == qp["tau_m"]


def test_bad_vehicle_files_are_named(tmp_path):
    with pytest.raises(ScenarioError, match="not a vehicle file nor a preset"):
        load_vehicle("no_such_vehicle")
    f = tmp_path / "v.toml"
    f.write_text('name = "v"\nsource = "s"\n[vehicle]\nmass = 1.0\ninertia = [0.01, 0.01, 0.02]\ngravity = 9.81\n')
    with pytest.raises(ScenarioError, match="vehicle.rotors"):
        load_vehicle(f)
    f.write_text('name = "v"\n[vehicle]\nmass = 1.0\ninertia = [0.01, 0.01, 0.02]\ngravity = 9.81\n')
    with pytest.raises(ScenarioError, match="source"):
        load_vehicle(f)
    f.write_text(shipped("paper_vehicle_practical").read_text())
    with pytest.raises(ScenarioError, match="unknown section"):
        load_vehicle(f)
    f.write_text(preset_path("paper_vehicle").read_text().replace("mass = 4.34", "mass = -4.34"))
    with pytest.raises(ScenarioError, match="vehicle.mass"):
        load_vehicle(f)
