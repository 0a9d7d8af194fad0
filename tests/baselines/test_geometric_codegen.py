"""The geometric baseline generated to C (double and float) by the existing generator: it equals its CasADi
Function (tolerances of tests/codegen/test_codegen_common.py), keeps the C API's status rules, and, with
rotors, the C loop (controller and mixer in C) flies the same trajectory as the saved CasADi Functions."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "codegen"))

from test_codegen_common import DOUBLE_RTOL, STEP_FLOAT_RTOL, require_m4f  # noqa: E402

from geometric_cases import LAY, SCN, random_case, split_record, step_record  # noqa: E402

from conftest import require_tool  # noqa: E402
from fxtsym import scenarios as S  # noqa: E402
from fxtsym.baselines import geometric as G  # noqa: E402
from fxtsym.codegen import build as B  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402
from fxtsym.codegen.emulate import eval_f32  # noqa: E402
from fxtsym.quadrotor import controller as QC  # noqa: E402
from fxtsym.sim.artifacts import load_artifacts  # noqa: E402
from fxtsym.sim.engine import simulate  # noqa: E402

SZ = {k: QC.size(k, LAY) for k in LAY}
P0 = np.array(G.params_vector(SCN))


@pytest.fixture(scope="module")
def gen(tmp_path_factory):
    """Fresh generations of the two shipped geometric scenarios (ideal actuation, and rotors)."""
    d = tmp_path_factory.mktemp("geometric")
    out = {}
    for name in ("paper_section4_geometric", "paper_vehicle_geometric"):
        generate(d / name, S.shipped(name))
        out[name] = d / name
    return out


@pytest.fixture(scope="module")
def drivers(gen, tmp_path_factory):
    require_tool("gcc", "gcc")
    d = tmp_path_factory.mktemp("geometric_host")
    return {p: B.compile_host(gen["paper_section4_geometric"], p, d / f"driver_{p}") for p in ("double", "float")}


def records(rng, n, precision="double"):
    V = np.array([step_record(*random_case(rng, first=(i % 8 == 0))) for i in range(n)])
    return V.astype(np.float32).astype(float) if precision == "float" else V


def test_generation_has_the_geometric_api(gen):
    m = json.loads((gen["paper_section4_geometric"] / "manifest.json").read_text())
    assert m["scenario"]["variant"] == "geometric"
    assert [f["name"] for f in m["layout"]["command"]] == [k for k, _ in G.LAYOUT["command"]]
    assert "fxtsym/baselines/geometric.py" in [s["path"] for s in m["sources"]]
    assert "rotor_command" not in m["layout"]
    h = (gen["paper_section4_geometric"] / "double" / "fxt.h").read_text()
    assert '#define FXT_VARIANT "geometric"' in h and "fxt_quav_mix" not in h
    mr = json.loads((gen["paper_vehicle_geometric"] / "manifest.json").read_text())
    assert [f["name"] for f in mr["layout"]["params"]][-len(QC.ROTOR_PARAMS):] == [k for k, _ in QC.ROTOR_PARAMS]
    assert "int fxt_quav_mix(" in (gen["paper_vehicle_geometric"] / "float" / "fxt.h").read_text()


def test_saved_casadi_function_equals_the_built_one(gen):
    art = load_artifacts(gen["paper_section4_geometric"])
    V = records(np.random.default_rng(21), 50)
    saved = art.function("fxt_quav_step_kernel")(*split_record(V))
    built = G.build_step(SCN)(*split_record(V))
    for a, b in zip(saved, built):
        assert np.array_equal(np.array(a), np.array(b))


def test_double_c_step_equals_casadi_to_1e12(drivers, tmp_path):
    V = records(np.random.default_rng(22), 400)
    res = B.run_batch(drivers["double"], [(6, v) for v in V], "double", tmp_path)
    xn, u = G.build_step(SCN)(*split_record(V))
    ref = np.vstack([np.array(xn), np.array(u)]).T
    worst = 0.0
    for i, (st, out) in enumerate(res):
        assert st == 0, (i, st)
        d = np.abs(np.array(out) - ref[i])
        assert np.all(d <= DOUBLE_RTOL * np.abs(ref[i])), (i, d.max())
        worst = max(worst, float((d / np.maximum(np.abs(ref[i]), 1e-300)).max()))
    print(f"double C vs CasADi: worst relative difference {worst:.3g}")


def _fieldwise(out, ref, rtol):
    bad, i0 = [], 0
    for kind in ("state", "command"):
        for name, n in LAY[kind]:
            o, r = out[i0:i0 + n], ref[i0:i0 + n]
            i0 += n
            if not np.linalg.norm(o - r) <= rtol * max(np.linalg.norm(r), 1e-30):
                bad.append((f"{kind}.{name}", o.tolist(), r.tolist()))
    return bad


def test_float_c_step_equals_float32_evaluation_and_is_close_to_casadi(drivers, tmp_path):
    V = records(np.random.default_rng(23), 300, "float")
    res = B.run_batch(drivers["float"], [(6, v) for v in V], "float", tmp_path)
    step = G.build_step(SCN, "float")
    ins = split_record(V)
    emu = np.vstack(eval_f32(step, *ins)).T
    ref = np.vstack([np.array(o) for o in step(*ins)]).T
    worst = 0.0
    for i, (st, out) in enumerate(res):
        assert st == 0, (i, st)
        out32 = np.array(out, dtype=np.float32)
        assert np.array_equal(out32.view(np.uint32), emu[i].view(np.uint32)), i
        assert not _fieldwise(np.array(out), ref[i], STEP_FLOAT_RTOL), (i, _fieldwise(np.array(out), ref[i], STEP_FLOAT_RTOL)[:3])
        i0 = 0
        for kind in ("state", "command"):
            for _, n in LAY[kind]:
                o, r = np.array(out[i0:i0 + n]), ref[i][i0:i0 + n]
                i0 += n
                worst = max(worst, float(np.linalg.norm(o - r) / max(np.linalg.norm(r), 1e-30)))
    print(f"float C vs CasADi: worst field-wise relative difference {worst:.3g} (tolerance {STEP_FLOAT_RTOL})")


def test_reset_and_init(drivers, tmp_path):
    for prec in ("double", "float"):
        (st, out), (st8, out8) = B.run_batch(drivers[prec], [(7, P0), (8, [])], prec, tmp_path)
        ref = np.array(G.build_reset(SCN)(P0)).ravel()
        P = P0.astype(np.float32).astype(float) if prec == "float" else P0
        assert st == 0 and np.array_equal(out, ref)
        assert st8 == 0 and np.array_equal(out8[:len(P)], P) and np.array_equal(out8[len(P):], ref)


HOSTILE = [0.0, -0.0, 1e-30, -1e-30, 1.0, -1.0, 1e6, -1e6, 1e30, -1e30]


@pytest.mark.parametrize("prec", ["double", "float"])
def test_finite_inputs_give_ok_and_finite_outputs(prec, drivers, tmp_path):
    """With the scenario's parameters, every finite state, setpoint, measurement and dt > 0 gives FXT_OK
    (never the NaN safety net, status 6): the kernel's envelope, in double and in float."""
    big = 1.7976931348623157e308 if prec == "double" else 3.4028234663852886e38
    tiny = 5e-324 if prec == "double" else 1.401298464324817e-45
    vals = HOSTILE + [big, -big, tiny, -tiny]
    rng = np.random.default_rng(24)
    n_x = SZ["state"] + SZ["setpoint"] + SZ["meas"]
    recs = []
    for k in range(600):
        v = np.where(rng.random(n_x) < 0.5, rng.choice(vals, n_x), 3 * rng.standard_normal(n_x))
        dt = float(rng.choice([tiny, 1e-6, 1e-3, 0.02, big]))
        recs.append((6, list(P0) + list(v) + [dt]))
    res = B.run_batch(drivers[prec], recs, prec, tmp_path)
    bad = [(i, st) for i, (st, out) in enumerate(res) if st != 0 or not all(math.isfinite(c) for c in out)]
    assert not bad, bad[:5]


@pytest.mark.parametrize("prec", ["double", "float"])
def test_non_finite_inputs_give_status_and_safe_command(prec, drivers, tmp_path):
    v0 = records(np.random.default_rng(25), 1, prec)[0]
    recs = []
    for pos in range(0, len(v0), 4):
        for bad in (math.nan, math.inf, -math.inf):
            v = v0.copy()
            v[pos] = bad
            recs.append(v)
    res = B.run_batch(drivers[prec], [(6, v) for v in recs], prec, tmp_path)
    i_t = 0
    for v, (st, out) in zip(recs, res):
        assert st == 2
        state_in = v[SZ["params"]:SZ["params"] + SZ["state"]]
        assert np.array_equal(np.array(out[:SZ["state"]]), state_in, equal_nan=True)
        cmd = np.array(out[SZ["state"]:])
        m, g = v[0], v[1]
        ok = math.isfinite(m) and math.isfinite(g) and m > 0 and g > 0
        hover = (float(np.float32(np.float32(m) * np.float32(g))) if prec == "float" else m * g) if ok else 0.0
        assert cmd[i_t] == hover and np.all(np.delete(cmd, i_t) == 0)


def test_c_loop_with_mixer_flies_like_the_casadi_functions(gen):
    """Rotors: the generated C step and fxt_quav_mix in the simulator's C loop against the saved CasADi
    Functions (mapaccum), 3 s of the paper's trajectory with its disturbances."""
    require_tool("gcc", "gcc")
    scn = S.load(S.shipped("paper_vehicle_geometric"))
    art = load_artifacts(gen["paper_vehicle_geometric"])
    rc = simulate(scn, art, backend="c", duration=3.0)
    rp = simulate(scn, art, backend="casadi", duration=3.0)
    assert not rc.diverged and not rp.diverged and rc.rotor is not None
    dx = np.abs(rc.x - rp.x).max()
    dr = np.abs(rc.rotor - rp.rotor).max()
    print(f"C loop vs CasADi over 3 s: max |state difference| {dx:.3g}, max |rotor command difference| {dr:.3g} N")
    assert dx < 1e-9 and dr < 1e-7
    assert rc.rotor_cmd("saturated").max() == 0.0


def test_generated_readme_names_the_variant(gen):
    txt = (gen["paper_vehicle_geometric"] / "README.md").read_text()
    assert "## Variant: geometric" in txt and "## Mixer" in txt


@pytest.mark.qemu
def test_float_library_with_mixer_builds_for_m4f_in_single_precision(gen, tmp_path):
    """The rotor scenario's float library (step and mixer) under the Cortex-M4F flags: single precision only."""
    require_m4f(need_qemu=False)
    objs = B.compile_m4f_objects(gen["paper_vehicle_geometric"], tmp_path)
    ext = B.check_single_precision(objs)
    assert {"sinf", "cosf"} <= set(ext) and "expm1f" not in ext, ext   # expm1: the kernels' own (fmath)
