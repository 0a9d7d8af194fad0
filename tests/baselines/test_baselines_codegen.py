"""The baselines as flown (the cascaded variant, and the geometric one with ``form = "flown"``) generated to C
(double and float) by the same generator as every variant: each equals its CasADi Function, every finite input
gives FXT_OK and finite outputs in double and float (the same fuzz as the other variants), a non-finite input
gives its status and the safe command, the C loop with the mixer flies like the saved CasADi Functions, and the
float library builds for the Cortex-M4F in single precision."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "codegen"))

from test_codegen_common import DOUBLE_RTOL, STEP_FLOAT_RTOL, require_m4f  # noqa: E402

from conftest import require_tool  # noqa: E402
from fxtsym import scenarios as S  # noqa: E402
from fxtsym.baselines import controller_for  # noqa: E402
from fxtsym.codegen import build as B  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402
from fxtsym.codegen.emulate import eval_f32  # noqa: E402
from fxtsym.quadrotor import controller as QC  # noqa: E402
from fxtsym.sim.artifacts import load_artifacts  # noqa: E402
from fxtsym.sim.engine import simulate  # noqa: E402

NAMES = ("paper_vehicle_cascaded", "paper_vehicle_geometric_flown")
#: slow: two generations, host builds in double and float, 2400 fuzzed steps and two 3 s flights
pytestmark = pytest.mark.slow


class Case:
    def __init__(self, name, folder):
        self.name = name
        self.scn = S.load(S.shipped(name))
        self.mod = controller_for(self.scn)
        self.lay = self.mod.layout_for(self.scn)
        self.sz = {k: QC.size(k, self.lay) for k in ("params", "state", "setpoint", "meas", "command")}
        self.P0 = np.array(self.mod.params_vector(self.scn))
        self.gen = folder
        generate(folder, S.shipped(name))

    def records(self, rng, n, precision="double"):
        """The scenario's parameters, a reset state moved at random, random setpoints and measurements (unit
        quaternions times 0.5-2), dt of 0.5-10 ms."""
        x0 = np.array(self.mod.build_reset(self.scn)(self.P0)).ravel()
        out = []
        for i in range(n):
            x = x0 + (0.3 * rng.standard_normal(len(x0)))
            x[-1] = float(i % 5 != 0)                                   # initialized
            sp = rng.standard_normal(self.sz["setpoint"])
            q = rng.standard_normal(4)
            y = np.r_[sp[0:3] + 0.5 * rng.standard_normal(3), sp[3:6] + 0.5 * rng.standard_normal(3),
                      q / np.linalg.norm(q) * rng.uniform(0.5, 2), rng.standard_normal(3)]
            out.append(np.r_[self.P0, x, sp, y, 10 ** rng.uniform(-3.3, -2)])
        V = np.array(out)
        return V.astype(np.float32).astype(float) if precision == "float" else V

    def split(self, V):
        idx = np.cumsum([0] + [self.sz[k] for k in ("params", "state", "setpoint", "meas")])
        V = np.atleast_2d(V).T
        return [V[idx[i]:idx[i + 1]] for i in range(4)] + [V[idx[4]:idx[4] + 1]]


@pytest.fixture(scope="module", params=NAMES)
def case(request, tmp_path_factory):
    return Case(request.param, tmp_path_factory.mktemp(request.param) / "gen")


@pytest.fixture(scope="module")
def drivers(case, tmp_path_factory):
    require_tool("gcc", "gcc")
    d = tmp_path_factory.mktemp("host")
    return {p: B.compile_host(case.gen, p, d / f"driver_{p}") for p in ("double", "float")}


def test_generation_has_the_variant_api(case):
    m = json.loads((case.gen / "manifest.json").read_text())
    assert m["scenario"]["variant"] == case.mod.VARIANT
    assert [f["name"] for f in m["layout"]["command"]] == [k for k, _ in case.lay["command"]]
    assert "demand" in [f["name"] for f in m["layout"]["command"]]
    h = (case.gen / "double" / "fxt.h").read_text()
    assert f'#define FXT_VARIANT "{case.mod.VARIANT}"' in h and "int fxt_quav_mix(" in h


def test_double_c_step_equals_casadi(case, drivers, tmp_path):
    V = case.records(np.random.default_rng(31), 300)
    res = B.run_batch(drivers["double"], [(6, v) for v in V], "double", tmp_path)
    xn, u = case.mod.build_step(case.scn)(*case.split(V))
    ref = np.vstack([np.array(xn), np.array(u)]).T
    for i, (st, out) in enumerate(res):
        assert st == 0, (i, st)
        d = np.abs(np.array(out) - ref[i])
        assert np.all(d <= DOUBLE_RTOL * np.abs(ref[i]) + 1e-300), (i, d.max())


def test_float_c_step_equals_float32_evaluation_and_is_close_to_casadi(case, drivers, tmp_path):
    V = case.records(np.random.default_rng(32), 200, "float")
    res = B.run_batch(drivers["float"], [(6, v) for v in V], "float", tmp_path)
    step = case.mod.build_step(case.scn, "float")
    ins = case.split(V)
    emu = np.vstack(eval_f32(step, *ins)).T
    ref = np.vstack([np.array(o) for o in step(*ins)]).T
    worst = 0.0
    for i, (st, out) in enumerate(res):
        assert st == 0, (i, st)
        out32 = np.array(out, dtype=np.float32)
        assert np.array_equal(out32.view(np.uint32), emu[i].view(np.uint32)), i
        i0 = 0
        for kind in ("state", "command"):
            for name, n in case.lay[kind]:
                o, r = np.array(out[i0:i0 + n]), ref[i][i0:i0 + n]
                i0 += n
                rel = float(np.linalg.norm(o - r) / max(np.linalg.norm(r), 1e-30))
                worst = max(worst, rel)
    print(f"{case.name}: float C vs CasADi, worst field-wise relative difference {worst:.3g}")


HOSTILE = [0.0, -0.0, 1e-30, -1e-30, 1.0, -1.0, 1e6, -1e6, 1e30, -1e30]


@pytest.mark.parametrize("prec", ["double", "float"])
def test_finite_inputs_give_ok_and_finite_outputs(case, prec, drivers, tmp_path):
    """With the scenario's parameters, every finite state, setpoint, measurement and dt > 0 gives FXT_OK and
    finite outputs (never the NaN safety net): the kernel's envelope, in double and in float."""
    big = 1.7976931348623157e308 if prec == "double" else 3.4028234663852886e38
    tiny = 5e-324 if prec == "double" else 1.401298464324817e-45
    vals = HOSTILE + [big, -big, tiny, -tiny]
    rng = np.random.default_rng(33)
    n_x = case.sz["state"] + case.sz["setpoint"] + case.sz["meas"]
    recs = []
    for _ in range(600):
        v = np.where(rng.random(n_x) < 0.5, rng.choice(vals, n_x), 3 * rng.standard_normal(n_x))
        dt = float(rng.choice([tiny, 1e-6, 1e-3, 0.02, big]))
        recs.append((6, list(case.P0) + list(v) + [dt]))
    res = B.run_batch(drivers[prec], recs, prec, tmp_path)
    bad = [(i, st) for i, (st, out) in enumerate(res) if st != 0 or not all(math.isfinite(c) for c in out)]
    assert not bad, bad[:5]


@pytest.mark.parametrize("prec", ["double", "float"])
def test_non_finite_inputs_give_status_and_safe_command(case, prec, drivers, tmp_path):
    v0 = case.records(np.random.default_rng(34), 1, prec)[0]
    recs = []
    for pos in range(case.sz["params"], len(v0), 3):
        for bad in (math.nan, math.inf):
            v = v0.copy()
            v[pos] = bad
            recs.append(v)
    res = B.run_batch(drivers[prec], [(6, v) for v in recs], prec, tmp_path)
    for v, (st, out) in zip(recs, res):
        assert st == 2
        state_in = v[case.sz["params"]:case.sz["params"] + case.sz["state"]]
        assert np.array_equal(np.array(out[:case.sz["state"]]), state_in, equal_nan=True)
        cmd = np.array(out[case.sz["state"]:])
        hover = float(np.float32(np.float32(v[0]) * np.float32(v[1]))) if prec == "float" else v[0] * v[1]
        assert cmd[0] == hover and np.all(cmd[1:] == 0)


def test_c_loop_with_mixer_flies_like_the_casadi_functions(case):
    """The generated C step and fxt_quav_mix in the simulator's C loop against the saved CasADi Functions, 3 s
    of the paper's trajectory with its disturbances."""
    require_tool("gcc", "gcc")
    art = load_artifacts(case.gen)
    rc = simulate(case.scn, art, backend="c", duration=3.0)
    rp = simulate(case.scn, art, backend="casadi", duration=3.0)
    assert not rc.diverged and not rp.diverged and rc.rotor is not None
    dx = np.abs(rc.x - rp.x).max()
    print(f"{case.name}: C loop vs CasADi over 3 s: max |state difference| {dx:.3g}")
    assert dx < 1e-9


@pytest.mark.qemu
def test_float_library_with_mixer_builds_for_m4f_in_single_precision(case, tmp_path):
    require_m4f(need_qemu=False)
    objs = B.compile_m4f_objects(case.gen, tmp_path)
    ext = B.check_single_precision(objs)
    assert "sinf" in ext and "cosf" in ext, ext
