"""The generated README: its Python example runs as written, and its conventions are stated.

The example (README.md, "The `.casadi` Functions") is extracted from generated/README.md and run in that
folder; its command is compared with the C library's (through the binding: compiled C, not CasADi)."""
from __future__ import annotations

import os
import re

import numpy as np
import pytest

from conftest import REPO

GEN = REPO / "generated"


def _example() -> str:
    text = (GEN / "README.md").read_text()
    part = text.split("### The `.casadi` Functions", 1)[1]
    m = re.search(r"```python\n(.*?)```", part, re.S)
    assert m, "no python block after '### The `.casadi` Functions'"
    return m.group(1)


def test_the_readme_example_runs_and_matches_the_c(monkeypatch, capsys):
    code = _example()
    assert 15 <= len(code.strip().splitlines()) <= 30
    monkeypatch.chdir(GEN)
    ns = {}
    exec(compile(code, "README.md example", "exec"), ns)
    out = capsys.readouterr().out
    assert out.startswith("thrust") and "torque" in out
    from fxtsym.integrations import load
    ctl = load(GEN)
    ctl.reset()
    sp = ctl.new("setpoint").update(p_d=[0, 0, 1], v_d=[0, 0, 0], a_d=[0, 0, 0], psi_d=0, psi_d_dot=0)
    y = ctl.new("meas").update(p=[0, 0, 0.9], v=[0, 0, 0], q=[1, 0, 0, 0], omega=[0, 0, 0])
    for _ in range(3):
        cmd = ctl.step(sp, y, ctl.dt)
    for name in ctl.command.names:
        assert np.allclose(ns["cmd"][name], np.ravel(getattr(cmd, name)), rtol=1e-12, atol=1e-15), name
    assert cmd.thrust > ctl.params.mass * ctl.params.gravity          # 10 cm below the setpoint: push up
    assert os.getcwd() == str(GEN)


@pytest.mark.parametrize("words", [
    "z up", "z_b along the thrust", "`e_p = p - p_d`", "scalar first", "from body to world", "in body coordinates",
    "in desired-frame coordinates", "the time since the last reset", "default_params", "## Parameter rules",
    "`FXT_ERR_PARAMS` | 7",
])
def test_the_readme_states_the_conventions(words):
    assert words in (GEN / "README.md").read_text()
