"""fxtsym design on the command line: the file written (and read back by the loader), the refusals as one line with
exit status 2, and the output-file rule (never over a file fxtsym design did not write)."""
from __future__ import annotations

import warnings

import pytest

from conftest import require_module
from fxtsym.cli import main
from fxtsym.scenarios import load


def _run(capsys, *argv):
    rc = main(["design", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_design_writes_a_scenario_the_loader_reads(tmp_path, capsys):
    f = tmp_path / "hb.toml"
    rc, out, err = _run(capsys, "--vehicle", "hummingbird", "--rate", "400", "--disturbance", "wind=2", "--out", str(f))
    assert rc == 0, err
    assert f.read_text().startswith("# written by fxtsym design")
    s = load(f)
    assert s.simulation.control_rate == 400.0 and s.controller.variant == "practical"
    assert "wrote" in out
    # a second run replaces its own file
    rc, _, err = _run(capsys, "--vehicle", "hummingbird", "--out", str(f))
    assert rc == 0, err


def test_a_file_fxtsym_did_not_write_is_kept(tmp_path, capsys):
    f = tmp_path / "mine.toml"
    f.write_text("precious\n")
    rc, _, err = _run(capsys, "--vehicle", "paper_vehicle", "--out", str(f))
    assert rc == 2 and f.read_text() == "precious\n"
    assert len(err.strip().splitlines()) == 1 and "did not write it" in err
    rc, _, err = _run(capsys, "--vehicle", "paper_vehicle", "--out", str(f), "--force")
    assert rc == 0 and f.read_text().startswith("# written by fxtsym design")
    rc, _, err = _run(capsys, "--vehicle", "paper_vehicle", "--out", str(tmp_path))
    assert rc == 2 and "is a folder" in err
    rc, _, err = _run(capsys, "--vehicle", "paper_vehicle", "--out", str(tmp_path / "no" / "x.toml"))
    assert rc == 2 and "does not exist" in err


@pytest.mark.parametrize("argv, words", [
    (["--vehicle", "crazyflie", "--disturbance", "torque=0.02"], "requirement torque = 0.02 N m cannot be met"),
    (["--vehicle", "paper_vehicle", "--disturbance", "force=4"], "cannot be met"),
    (["--vehicle", "paper_vehicle", "--disturbance", "gust=4"], "KEY one of force, torque, wind, drag"),
    (["--vehicle", "paper_vehicle", "--model-error", "mass=2"], "requirement mass_error = 2.0"),
    (["--vehicle", "paper_vehicle", "--rate", "fast"], "--rate 'fast' is not a number"),
    (["--vehicle", "no_such_thing"], "not a vehicle file nor a preset"),
    (["--vehicle", "hummingbird", "--strict", "--disturbance", "torque=0.5"], "(8)"),
])
def test_refusals_are_one_line_exit_2(tmp_path, capsys, argv, words):
    f = tmp_path / "x.toml"
    rc, _, err = _run(capsys, *argv, "--out", str(f))
    errors = [ln for ln in err.splitlines() if "error:" in ln]
    assert rc == 2 and len(errors) == 1 and words in errors[0], err
    assert not f.exists()


@pytest.mark.rotorpy
def test_rotorpy_vehicle_by_name(tmp_path, capsys):
    require_module("rotorpy", "pip install 'fxtsym[rotorpy]'")
    f = tmp_path / "cf.toml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc, out, err = _run(capsys, "--vehicle", "rotorpy:crazyflie", "--out", str(f))
        assert rc == 0, err
        s = load(f)
    assert s.vehicle.mass == 0.03 and s.vehicle.rotors.time_constant == 0.072
    rc, _, err = _run(capsys, "--vehicle", "rotorpy:nothing", "--out", str(f))
    assert rc == 2 and "RotorPy has no vehicle 'nothing'" in err


@pytest.mark.slow
def test_shipped_designed_scenarios_equal_a_fresh_design(tmp_path, capsys):
    """campaigns/designed/*.toml are `fxtsym design --vehicle P --out ...` with no hand edit (byte for byte).

    Slow (about a minute): five designs, each with its flight prediction (a linearisation of the loop)."""
    from conftest import REPO
    shipped = sorted((REPO / "campaigns" / "designed").glob("*.toml"))
    assert {p.stem for p in shipped} >= {"paper_vehicle", "hummingbird", "crazyflie", "hexacopter", "stretched_x"}
    for p in shipped:
        f = tmp_path / p.name
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rc, _, err = _run(capsys, "--vehicle", p.stem, "--out", str(f))
        assert rc == 0, err
        assert f.read_bytes() == p.read_bytes(), f"{p} differs from a fresh design: regenerate it"
