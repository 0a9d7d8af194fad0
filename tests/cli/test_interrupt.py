"""Ctrl-C keeps finished work: SIGINT sent by PID to a child process running simulate or verify.

The command stops at its next safe point, writes what is finished (metrics.json / report.json
marked partial, complete files only), says so in one line and exits with 130, without a traceback.
"""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import REPO, require_tool

from fxtsym.core.files import TMP_PREFIX
from fxtsym.verification.checker import check_certificate

CLI = [sys.executable, "-m", "fxtsym.cli"]


def _wait_for(pred, proc, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return False


def test_sigint_during_simulate_writes_the_finished_part(tmp_path):
    require_tool("gcc", "gcc")
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + ["simulate", "--duration", "3000", "--out", str(out), "--generated",
                                   str(REPO / "generated"), "--no-figures"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen = b""
    end = time.monotonic() + 120
    while b"%" not in seen and time.monotonic() < end and proc.poll() is None:
        seen += os.read(proc.stderr.fileno(), 4096)          # the progress bar: the flight is running
    assert b"%" in seen, seen
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    err = (seen + stderr).decode()
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    last = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()][-1]
    assert last.startswith("fxtsym simulate: interrupted after") and "partial" in last
    m = json.loads((out / "metrics.json").read_text())
    assert m["partial"] is True and "the flight" in m["missing"]
    assert 0 < m["simulated_s"] < 3000
    data = np.load(out / "trajectory.npz")["data"]                   # a complete, valid NPZ (CRC checked)
    assert data.shape[0] == int(round(m["simulated_s"] * 100)) and np.all(np.isfinite(data))
    assert abs(data[-1, 0] - (m["simulated_s"] - 0.01)) < 1e-6
    assert not [p for p in out.iterdir() if p.name.startswith(TMP_PREFIX)]


def test_sigint_during_verify_writes_the_finished_part(tmp_path):
    out = tmp_path / "v"
    proc = subprocess.Popen(CLI + ["verify", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    assert _wait_for(lambda: (out / ".fxtsym-output.json").exists(), proc), proc.communicate()
    time.sleep(1.0)                  # inside the certificate, the positivity range or the audit
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr[-2000:]
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fxtsym verify: interrupted during") and "partial" in lines[0]
    rep = json.loads((out / "report.json").read_text())
    assert rep["partial"] is True and rep["interrupted_during"]
    assert "exit_status" not in rep                      # no verdict from an unfinished run
    if "phi_certificate" in rep["finished"]:
        assert check_certificate(json.loads((out / "phi_certificate.json").read_text()))
    assert "partial: interrupted" in (out / "report.md").read_text()
    assert not [p for p in out.iterdir() if p.name.startswith(TMP_PREFIX)]


@pytest.mark.parametrize("second", [False, True])
def test_interrupt_module_defers_only_inside_a_region(second):
    from fxtsym.core import interrupt
    prev = interrupt.install()
    try:
        with interrupt.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            assert interrupt.requested()
            if second:
                with pytest.raises(KeyboardInterrupt):
                    os.kill(os.getpid(), signal.SIGINT)
                    time.sleep(0.05)
        interrupt.clear()
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
    finally:
        signal.signal(signal.SIGINT, prev)
        interrupt.clear()


def test_run_keeps_the_finished_stages_when_a_stage_is_interrupted(tmp_path, monkeypatch, capsys):
    """``fxtsym run``: the stage that was interrupted keeps its own finished part; the summary lists
    the stages done, is marked partial, and the exit status is 130."""
    from fxtsym.cli import main, run as run_cmd
    from fxtsym.core.interrupt import Interrupted
    calls = []

    def fake(name):
        def stage(scn, out, **kw):
            calls.append(name)
            if name == "verify":
                raise Interrupted("interrupted during the paper audit; the finished parts are in X")
            return {"status": "ok", "detail": f"{name} done"}
        return stage

    monkeypatch.setattr(run_cmd, "_stage", fake)
    out = tmp_path / "report"
    assert main(["run", "--out", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted during the verify stage" in err[0]
    assert calls == ["generate", "verify"]                       # simulate did not start
    s = json.loads((out / "summary.json").read_text())
    assert s["partial"] is True and s["stages"]["generate"]["status"] == "ok"
    assert s["stages"]["verify"]["status"] == "interrupted" and "simulate" not in s["stages"]
    assert "Interrupted during the verify stage" in (out / "summary.md").read_text()
