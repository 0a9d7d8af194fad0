"""``fxtsym verify``'s flight prediction: the section of report.md/report.json and the warning on stderr."""
import json

import pytest

from conftest import require_module
from fxtsym import scenarios as S
from fxtsym.cli import main


@pytest.mark.slow
def test_the_stock_crazyflie_is_warned_about_and_the_report_says_why(tmp_path, capsys):
    """Slow (about 45 s): a full ``fxtsym verify`` (audit and certificate included) on a Crazyflie scenario."""
    require_module("rotorpy", "pip install 'fxtsym[rotorpy]'")
    from rotorpy.vehicles.crazyflie_params import quad_params
    from fxtsym.integrations.rotorpy import replace_vehicle, vehicle_from_quad_params
    text = S.shipped("paper_vehicle_practical").read_text().replace("thrust_headroom = 0.2 ", "thrust_headroom = 0.05 ")
    scn = tmp_path / "cf.toml"
    scn.write_text(replace_vehicle(text, vehicle_from_quad_params(quad_params)["vehicle"], name="crazyflie"))
    out = tmp_path / "out"
    main(["verify", "--scenario", str(scn), "--out", str(out)])       # exit 1: the paper's disturbances are too big
    err = capsys.readouterr().err
    assert "fxtsym verify: warning: predicted unstable at hover" in err
    assert "motor lag 72 ms is above the largest stable lag" in err
    fp = json.loads((out / "report.json").read_text())["flight_prediction"]
    assert fp["applicable"] and fp["stable"] is False and fp["spectral_radius"] > 1
    assert 0.03 < fp["largest_stable_lag_s"] < 0.072 and fp["time_constant_s"] == pytest.approx(0.072)
    assert len(fp["eigenvalues"]) == 25
    md = (out / "report.md").read_text()
    assert "| flight prediction at hover | **UNSTABLE**" in md and "## Will it fly?" in md


@pytest.mark.slow
def test_the_paper_scenario_reports_why_it_is_not_predicted(tmp_path, capsys):
    """Slow (about 45 s): a full ``fxtsym verify`` of the default scenario (the paper's law, no rotors)."""
    out = tmp_path / "out"
    assert main(["verify", "--out", str(out)]) == 0
    fp = json.loads((out / "report.json").read_text())["flight_prediction"]
    assert fp["applicable"] is False and "sign(s)" in fp["reason"]
    assert "warning: predicted" not in capsys.readouterr().err
    assert "Not predicted: variant 'paper'" in (out / "report.md").read_text()
