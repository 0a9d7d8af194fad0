"""The baselines as flown in other code, through the same integrations as every variant: the Python binding of
the generated C (its step equals the CasADi Function, its mixer the shared mixer) and RotorPy (the cascaded and
the flown geometric controller fly the paper's vehicle with RotorPy's rotor model)."""
from __future__ import annotations

import os

import numpy as np
import pytest

from conftest import require_module, require_tool
from fxtsym import scenarios as S
from fxtsym.baselines import controller_for
from fxtsym.codegen import generate
from fxtsym.integrations import load
from fxtsym.quadrotor import controller as QC
from fxtsym.sim.artifacts import load_artifacts

NAMES = ("paper_vehicle_cascaded", "paper_vehicle_geometric_flown")


@pytest.fixture(scope="module", params=NAMES)
def gen(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "generated"
    generate(out, S.shipped(request.param))
    return request.param, out


def test_binding_step_equals_the_casadi_function(gen):
    require_tool("gcc", "gcc")
    name, folder = gen
    scn = S.load(S.shipped(name))
    mod = controller_for(scn)
    lay = mod.layout_for(scn)
    ctl = load(folder)
    ctl.reset()
    P = np.array(mod.params_vector(scn))
    x = np.array(mod.build_reset(scn)(P)).ravel()
    step = mod.build_step(scn)
    rng = np.random.default_rng(50)
    for _ in range(20):
        sp = np.r_[0.1 * rng.standard_normal(9), 0.1 * rng.standard_normal(2)]
        q = np.r_[1.0, 0.05 * rng.standard_normal(3)]
        y = np.r_[sp[0:3] + 0.05 * rng.standard_normal(3), sp[3:6] + 0.05 * rng.standard_normal(3),
                  q / np.linalg.norm(q), 0.1 * rng.standard_normal(3)]
        cmd = ctl.step(sp, y, 0.002)
        xn, u = step(P, x, sp, y, 0.002)
        x = np.array(xn).ravel()
        ref = QC.unpack("command", np.array(u).ravel(), lay)
        for k, _ in lay["command"]:
            np.testing.assert_allclose(np.atleast_1d(getattr(cmd, k)), np.atleast_1d(np.asarray(ref[k], float)).ravel(),
                                       rtol=1e-12, atol=1e-12, err_msg=k)
        rc = ctl.mix(cmd)
        assert np.all(np.asarray(rc.rotor_thrust) >= 0) and np.all(np.asarray(rc.rotor_thrust) <= 26.6 + 1e-12)


@pytest.mark.slow
@pytest.mark.rotorpy
def test_rotorpy_flies_the_baseline_with_rotor_dynamics(gen):
    """Slow: a 5 s RotorPy flight per baseline.  RotorPy's rotor model (speed lag, limits), the paper's trajectory and disturbances, 5 s: no divergence, no
    controller error, |e_p| < 15 cm after 3 s (the baselines track the paper's disturbances to 5-10 cm)."""
    require_module("rotorpy", "pip install 'fxtsym[rotorpy]' (rotorpy==3.0.0)")
    os.environ.setdefault("MPLBACKEND", "Agg")
    from fxtsym.integrations.rotorpy_flight import fly, metrics_of
    name, folder = gen
    scn = S.load(S.shipped(name))
    fl = fly(scn, load_artifacts(folder), duration=5.0)
    m = metrics_of(fl)
    from fxtsym.sim.engine import _offset
    i, _ = _offset(fl.layout.command, "e_p")
    ep = np.linalg.norm(fl.log[fl.layout.slices()["command"]][i:i + 3], axis=0)
    late = ep[fl.log[0] >= 3.0]
    print(f"{name} in RotorPy: max |e_p| after 3 s = {late.max() * 1e3:.1f} mm, largest tilt {m['max_tilt_deg']:.3g} deg")
    assert fl.exit == "TIMEOUT" and not fl.diverged and fl.info["controller_errors"] == 0
    assert late.max() < 0.15
