"""The practical variant and the mixer, generated to C: equal to their CasADi Functions, safe for any input.

Generated from fxtsym/scenarios/paper_vehicle_practical.toml (variant "practical", rotors) into a
temporary folder.  Tolerances as for the paper's step (tests/codegen/test_codegen_common.py): double
C against CasADi 1e-12 relative; float C bit-identical to the float32 evaluation of the same
Function and each field within STEP_FLOAT_RTOL of CasADi's double evaluation.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from test_codegen_common import DOUBLE_RTOL, STEP_FLOAT_RTOL, require_m4f, step_fields_close

from fxtsym import scenarios as S
from fxtsym.codegen import build as B
from fxtsym.codegen import generate
from fxtsym.codegen.emulate import eval_f32
from fxtsym.quadrotor import controller as C

SCN = S.load(S.shipped("paper_vehicle_practical"))
LAY = C.layout_for(SCN)
SZ = {k: C.size(k, LAY) for k in LAY}
P0 = np.array(C.params_vector(SCN), dtype=float)


def _slices(kind):
    out, i = {}, 0
    for name, n in LAY[kind]:
        out[name] = slice(i, i + n)
        i += n
    return out


PS, XS, CS, RS = _slices("params"), _slices("state"), _slices("command"), _slices("rotor_command")


@pytest.fixture(scope="module")
def prac_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("practical") / "generated"
    generate(out, S.shipped("paper_vehicle_practical"))
    return out


@pytest.fixture(scope="module")
def drivers(prac_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("prac_host")
    return {p: B.compile_host(prac_dir, p, d / f"driver_{p}") for p in ("double", "float")}


@pytest.fixture(scope="module")
def fns():
    return {p: (C.build_step(SCN, p), C.build_mix(SCN, p)) for p in ("double", "float")}


def random_inputs(rng, n, precision="double"):
    """Step inputs around flight conditions, with errors from 1 cm to 30 m (limits active and not)."""
    rows = []
    for _ in range(n):
        p = P0.copy()
        scale = np.exp(0.1 * rng.standard_normal(P0.size))
        for name in ("mass", "K_s", "K0", "k_eps", "gamma", "beta_M", "position_boundary"):
            p[PS[name]] *= scale[PS[name]]
        p[PS["inertia"]] *= scale[PS["inertia"].start]      # one factor: it stays a rigid body's inertia
        x = 0.3 * rng.standard_normal(SZ["state"])
        x[XS["t"]] = abs(x[XS["t"]]) * 20
        x[XS["u_f"]] += [0, 0, 9.81]
        x[XS["initialized"]] = float(rng.random() < 0.9)
        r = rng.standard_normal(SZ["setpoint"])
        y = rng.standard_normal(SZ["meas"])
        y[0:3] *= 10 ** rng.uniform(-2, 1.5)
        y[6:10] /= np.linalg.norm(y[6:10])
        dt = 10 ** rng.uniform(-3.5, -2)
        v = np.concatenate([p, x, r, y, [dt]])
        if precision == "float":
            v = v.astype(np.float32).astype(float)
        rows.append(v)
    return np.array(rows)


def split(V):
    V = np.atleast_2d(V).T
    idx = np.cumsum([0, SZ["params"], SZ["state"], SZ["setpoint"], SZ["meas"]])
    return [V[idx[i]:idx[i + 1]] for i in range(4)] + [V[idx[4]:idx[4] + 1]]


def test_layout_is_the_paper_s_plus_named_fields():
    paper = C.LAYOUT
    assert LAY["params"][:len(paper["params"])] == list(paper["params"])
    extra = [n for n, _ in LAY["params"][len(paper["params"]):]]
    assert extra == [n for n, _ in C.practical.PARAMS] + [n for n, _ in C.ROTOR_PARAMS]
    assert LAY["command"] == list(paper["command"]) + [("demand", 4)]
    assert LAY["state"] == list(paper["state"])


def test_double_step_and_mixer_agree_with_casadi_to_1e12(drivers, fns, tmp_path):
    rng = np.random.default_rng(11)
    V = random_inputs(rng, 300)
    res = B.run_batch(drivers["double"], [(6, v) for v in V], "double", tmp_path)
    step, mix = fns["double"]
    xn, u = step(*split(V))
    ref = np.vstack([np.array(xn), np.array(u)]).T
    for i, (status, out) in enumerate(res):
        assert status == 0, (i, status)
        assert np.all(np.abs(np.array(out) - ref[i]) <= DOUBLE_RTOL * np.abs(ref[i])), i
    cmds = ref[:, SZ["state"]:]
    recs = [(9, np.concatenate([V[i, :SZ["params"]], cmds[i]])) for i in range(len(V))]
    mres = B.run_batch(drivers["double"], recs, "double", tmp_path / "mix")
    mref = np.array(mix(V[:, :SZ["params"]].T, cmds.T)).T
    for i, (status, out) in enumerate(mres):
        assert status == 0
        assert np.all(np.abs(np.array(out) - mref[i]) <= DOUBLE_RTOL * np.abs(mref[i])), i


def test_float_step_equals_float32_evaluation_and_is_close_to_casadi(drivers, fns, tmp_path):
    rng = np.random.default_rng(12)
    V = random_inputs(rng, 200, "float")
    res = B.run_batch(drivers["float"], [(6, v) for v in V], "float", tmp_path)
    step = fns["float"][0]
    ins = split(V)
    emu = np.vstack(eval_f32(step, *ins)).T
    xn, u = step(*ins)
    ref = np.vstack([np.array(xn), np.array(u)]).T
    for i, (status, out) in enumerate(res):
        assert status == 0
        assert np.array_equal(np.array(out, dtype=np.float32).view(np.uint32), emu[i].view(np.uint32)), i
        bad = step_fields_close(np.array(out), ref[i], STEP_FLOAT_RTOL, LAY)
        assert not bad, (i, bad[:3])


def test_the_command_is_feasible_and_mixing_it_again_changes_nothing(drivers, tmp_path):
    """P8: the step's wrench is one the rotors give, so fxt_quav_mix reproduces it without clipping."""
    rng = np.random.default_rng(13)
    V = random_inputs(rng, 200)
    V[:, :SZ["params"]] = P0                        # the airframe the limits are for
    res = B.run_batch(drivers["double"], [(6, v) for v in V], "double", tmp_path)
    cmds = [np.array(out)[SZ["state"]:] for _, out in res]
    mres = B.run_batch(drivers["double"], [(9, np.concatenate([P0, c])) for c in cmds], "double", tmp_path / "m")
    lo, hi = P0[PS["rotor_thrust_min"]][0], P0[PS["rotor_thrust_max"]][0]
    for c, (status, rc) in zip(cmds, mres):
        rc = np.array(rc)
        f = rc[RS["rotor_thrust"]]
        assert status == 0 and np.all(f >= lo - 1e-9) and np.all(f <= hi + 1e-9)
        wrench = np.concatenate([[c[CS["thrust"]][0]], c[CS["torque"]]])
        assert np.allclose(rc[RS["wrench"]], wrench, rtol=1e-9, atol=1e-9 * (1 + abs(wrench).max()))


SETTINGS = settings(max_examples=150, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.fixture(scope="module")
def asan(prac_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("prac_asan")
    drv = {p: B.Driver(B.compile_host(prac_dir, p, d / f"asan_{p}", sanitize=True), p) for p in ("double", "float")}
    yield drv
    for x in drv.values():
        x.close()


def _finite_vec(width, n):
    big = 1.7976931348623157e308 if width == 64 else 3.4028234663852886e38
    val = st.one_of(st.floats(-10, 10, width=width), st.floats(-big, big, width=width, allow_nan=False,
                                                                allow_infinity=False),
                    st.sampled_from([0.0, -0.0, 1e-30, 1e6, -1e6, big, -big]))
    return st.lists(val, min_size=n, max_size=n)


@pytest.mark.parametrize("prec", ["double", "float"])
def test_fuzz_step_any_finite_input_gives_finite_output(prec, asan):
    width = 64 if prec == "double" else 32
    n = SZ["state"] + SZ["setpoint"] + SZ["meas"]

    @SETTINGS
    @given(_finite_vec(width, n), st.floats(float(np.float32(1e-4)), float(np.float32(0.1)), width=width))
    def run(v, dt):
        status, out = asan[prec].call(6, list(P0) + list(v) + [dt])
        assert status == 0 and all(math.isfinite(x) for x in out)

    run()


@pytest.mark.parametrize("prec", ["double", "float"])
def test_fuzz_mixer_stays_in_the_rotor_limits(prec, asan):
    width = 64 if prec == "double" else 32
    lo, hi = P0[PS["rotor_thrust_min"]][0], P0[PS["rotor_thrust_max"]][0]
    if prec == "float":                  # the limits as the float library holds them
        lo, hi = float(np.float32(lo)), float(np.float32(hi))

    @SETTINGS
    @given(_finite_vec(width, SZ["command"]))
    def run(c):
        status, out = asan[prec].call(9, list(P0) + list(c))
        out = np.array(out)
        assert status == 0 and np.all(np.isfinite(out))
        f = out[RS["rotor_thrust"]]
        assert np.all(f >= lo) and np.all(f <= hi), f

    run()


@pytest.mark.parametrize("prec", ["double", "float"])
def test_mixer_non_finite_command_gives_the_safe_rotor_command(prec, drivers, tmp_path):
    c = np.zeros(SZ["command"])
    recs = []
    for bad in (math.nan, math.inf, -math.inf):
        for field in ("thrust", "torque"):
            v = c.copy()
            v[CS[field].start] = bad
            recs.append((9, np.concatenate([P0, v])))
    res = B.run_batch(drivers[prec], recs, prec, tmp_path)
    hover = SCN.vehicle.mass * SCN.vehicle.gravity / 4
    for status, out in res:
        out = np.array(out)
        assert status == 2
        assert np.allclose(out[RS["rotor_thrust"]], hover, rtol=1e-6)
        assert out[RS["saturated"]][0] == 1.0 and np.all(np.isfinite(out))


@pytest.mark.qemu
def test_m4f_build_is_single_precision_and_small(prac_dir, tmp_path):
    require_m4f(need_qemu=False)
    objs = B.compile_m4f_objects(prac_dir, tmp_path / "m4f")
    B.check_single_precision(objs)
