"""``fxtsym verify``: report files, their shape, exit status and bad input."""
import json
import math

import pytest

from fxtsym.verification import certificate as C
from fxtsym.cli import main
from fxtsym.cli.verify import pipeline_stage
from fxtsym.scenarios import default_path


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    rc = main(["verify", "--out", str(out)])
    return rc, out, json.loads((out / "report.json").read_text())


def test_default_scenario_exits_0_with_the_required_shape(default_run):
    rc, out, r = default_run
    assert rc == 0
    assert {"equations", "phi", "gains"} <= set(r)
    ids = [e["id"] for e in r["equations"]]
    assert [str(i) for i in range(1, 54)] == [i for i in ids if i.isdigit()]
    assert {"s_m", "mu", "g_inf"} <= set(ids)
    for e in r["equations"]:
        assert set(e) == {"id", "status", "detail"}
        assert e["status"] in ("holds", "corrected", "fails", "unverifiable")
    phi = r["phi"]
    assert phi["lambda"] == 3.0 and phi["positive"] is True
    assert phi["min"] == pytest.approx(0.6037045625639, rel=1e-10)
    assert phi["argmin"] == pytest.approx(0.4429960123129, rel=1e-10)
    lo, hi = phi["window"]
    assert lo == pytest.approx(1 / math.tanh(1) - 0.5, rel=1e-15)
    b = phi["window_brackets"]["hi"]
    assert b[0] < hi < b[1] and (b[1] - b[0]) / hi < 1e-6
    assert phi["admissible"] is True
    # the paper's own failures are reported but do not fail the scenario
    st = {e["id"]: e["status"] for e in r["equations"]}
    assert st["9"] == st["25"] == st["g_inf"] == "fails"
    assert r["exit_status"] == 0 and r["failures"] == []
    assert all(g["held"] for g in r["gains"])
    assert any(g["id"] == "Lemma 2.3 b)" for g in r["gains"])
    assert r["disturbance_bounds"]["rigorous"] is True
    assert any(s["id"] == "(24)" and s["value"] > 0 for s in r["settling_times"])


def test_written_certificates_pass_the_independent_checker(default_run):
    _, out, r = default_run
    cert = r["phi"]["certificate"]
    assert cert["rechecked"] is True and cert["summary"]["boxes"] >= 1
    assert C.check_certificate(cert)
    file_cert = json.loads((out / "phi_certificate.json").read_text())
    assert C.check_certificate(file_cert)
    # tampering is detected
    file_cert["lambda"] = 9.0
    assert not C.check_certificate(file_cert)


def test_markdown_has_the_summary_table_first(default_run):
    _, out, _ = default_run
    md = (out / "report.md").read_text()
    s = md.index("## Summary")
    assert s < md.index("## Paper audit")
    table = md[s:].splitlines()[2:6]
    assert table[0].startswith("| check | result |")
    assert "exit status | 0" in md


def test_lambda_outside_the_positivity_range_reports_a_counterexample(tmp_path, capsys):
    rc = main(["verify", "--lambda", "9", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "--lambda 9" in err[0] and "not positive" in err[0]
    r = json.loads((tmp_path / "report.json").read_text())
    phi = r["phi"]
    assert phi["positive"] is False and phi["admissible"] is False
    x = phi["counterexample"]["x"]
    assert x > 0 and phi["counterexample"]["phi_upper"] < 0
    assert C.check_certificate(phi["certificate"])           # the counterexample re-checked
    assert "**NO**" in (tmp_path / "report.md").read_text()


@pytest.mark.parametrize("bad", ["nan", "inf", "-1", "0", "abc", ""])
def test_bad_lambda_is_a_one_line_error(tmp_path, capsys, bad):
    rc = main(["verify", f"--lambda={bad}", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--lambda" in err[0] and "positive finite number" in err[0]


def _scenario(tmp_path, **repl):
    text = default_path().read_text()
    for old, new in repl.items():
        assert old in text, old
        text = text.replace(old, new)
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("old,new", [("K_s = [1.5, 1.5, 1.5]", "K_s = [1.5, -1.0, 1.5]"),
                                     ("K_s = [1.5, 1.5, 1.5]", "K_s = [1.5, nan, 1.5]"),
                                     ("k_s1 = 0.1", "k_s1 = 0.0")])
def test_bad_gain_is_a_one_line_error(tmp_path, capsys, old, new):
    p = _scenario(tmp_path, **{old: new})
    rc = main(["verify", "--scenario", str(p), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and ("K_s" in err[0] or "k_s1" in err[0])


def test_violated_conditions_exit_1_with_the_reason(tmp_path, capsys):
    p = _scenario(tmp_path, **{"lambda_x1 = 3.0 ": "lambda_x1 = 9.0 ", "K_s = [1.5, 1.5, 1.5]": "K_s = [1.5, 0.3, 1.5]"})
    rc = main(["verify", "--scenario", str(p), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1
    assert "position y: (23) k_s > delta_s/mu_s" in err[0] and "lambda_x1 = 9" in err[0]
    r = json.loads((tmp_path / "o" / "report.json").read_text())
    bad = [g for g in r["gains"] if not g["held"]]
    assert {g["id"] for g in bad} == {"(23)", "Lemma 2.3 b)", "design range"}


def test_pipeline_stage(tmp_path):
    res = pipeline_stage(None, tmp_path / "verify", generated=str(tmp_path))     # context of earlier stages is accepted
    assert res["status"] == "ok" and "\n" not in res["detail"]
    assert (tmp_path / "verify" / "report.md").exists() and res["files"]["report.json"].endswith("report.json")
    bad = pipeline_stage(str(tmp_path / "missing.toml"), tmp_path / "v2")
    assert bad["status"] == "error" and "missing.toml" in bad["detail"]
