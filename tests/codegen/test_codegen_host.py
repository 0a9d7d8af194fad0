"""Host C builds of the generated code agree with the CasADi Functions (tolerances: test_codegen_common)."""
from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from test_codegen_common import (DOUBLE_RTOL, FLOAT_DOMAIN_NOTE, FLT_MAX, STEP_FLOAT_RTOL, controller_fns,  # noqa: F401
                                 default_params, field_slices, float_close, gen_dir, host_driver, is_finite,
                                 layout_sizes, random_step_inputs, split_step, step_fields_close)

from fxtsym.codegen import build as B
from fxtsym.codegen.emulate import eval_f32
from fxtsym.core.numeric import scalar_function
from fxtsym.core.scalar import CASADI_DOUBLE, CASADI_FLOAT

NAMES = ("tau", "phi", "h")
TINY = {"double": 5e-324, "float": 1.401298464324817e-45}
NORMAL_MIN = {"double": 2.2250738585072014e-308, "float": 1.1754943508222875e-38}
BIG = {"double": 1.7976931348623157e308, "float": FLT_MAX}


def hostile_x(prec):
    """0, +-subnormals, the guards' switch points, x^2 over/underflow, huge values, near the sign jump."""
    B_ = CASADI_DOUBLE if prec == "double" else CASADI_FLOAT
    nxt = lambda v, d: float(np.nextafter(np.array(v, dtype=np.float64 if prec == "double" else np.float32),  # noqa: E731
                                          np.array(d, dtype=np.float64 if prec == "double" else np.float32)))
    r2 = {"double": 1e-16, "float": 1e-8}[prec]  # r = a^(1/2) where tanh(r)/r is within eps of 1
    yc = math.sqrt(B_.y_cut)                   # where y/cosh(y)^2 is cut to 0 (y = x^2)
    sq_over = math.sqrt(BIG[prec])             # x^2 overflows above
    sq_under = math.sqrt(NORMAL_MIN[prec])     # x^2 becomes subnormal below
    base = [0.0, TINY[prec], 2 * TINY[prec], NORMAL_MIN[prec] / 2, NORMAL_MIN[prec], nxt(NORMAL_MIN[prec], 1),
            sq_under, 1e-20, 1e-9, nxt(r2, 0), r2, nxt(r2, 1), 1e-3, 0.5, nxt(1.0, 0), 1.0, nxt(1.0, 2), 2.0,
            nxt(yc, 0), yc, nxt(yc, 1), 10.0, 1e3, 1e6, sq_over / 2, sq_over, nxt(sq_over, BIG[prec]),
            BIG[prec] / 2, BIG[prec]]
    if prec == "double":
        base += [1e-300, 1e-160, 1e100, 1e200, 1e300]
    xs = sorted({v for b in base for v in (b, -b)} | {-0.0})
    if prec == "float":
        xs = [float(np.float32(v)) for v in xs]
    return xs


LAMS = [0.1, 0.5, 1 / math.tanh(1.0), 1.5, 3.0, 6.0]


def scalar_records(prec, xs, lams):
    return [(k, [x, lam]) for k in range(3) for x in xs for lam in lams]


def test_double_scalars_agree_with_casadi_to_1e12(host_driver, tmp_path):  # noqa: F811
    rng = np.random.default_rng(1)
    rnd = list(np.sign(rng.standard_normal(3000)) * 10 ** rng.uniform(-320, 308, 3000))
    xs = hostile_x("double") + rnd
    lams = LAMS + list(10 ** rng.uniform(-2, 1.3, 4))
    recs = scalar_records("double", xs, lams)
    res = B.run_batch(host_driver["double"], recs, "double", tmp_path)
    for k, name in enumerate(NAMES):
        f = scalar_function(name, "double")
        X = np.array([[x for x in xs for _ in lams]])
        L = np.array([[lam for _ in xs for lam in lams]])
        ref = np.array(f(X, L)).ravel()
        got = np.array([r[1][0] for r in res[k * len(xs) * len(lams):(k + 1) * len(xs) * len(lams)]])
        assert all(r[0] == 0 for r in res)
        assert np.all(np.isfinite(got)), name
        bad = np.abs(got - ref) > DOUBLE_RTOL * np.abs(ref)
        assert not bad.any(), (name, X[0][bad][:5], L[0][bad][:5], got[bad][:5], ref[bad][:5])


def ulp_distance(a, b):
    """Distance in float32 units in the last place (both arrays float32)."""
    def ordered(x):
        i = x.view(np.int32).astype(np.int64)
        return np.where(i < 0, -(i & 0x7FFFFFFF), i)
    return np.abs(ordered(a) - ordered(b))


def test_float_scalars_equal_float32_evaluation_bit_for_bit(host_driver, tmp_path):  # noqa: F811
    """Bit for bit, except where gcc constant-folds a libm call (folded with correctly rounded MPFR
    arithmetic, while glibc's float functions may be 1 ulp off): there at most 2 ulp, and in at
    most 0.1% of the samples."""
    rng = np.random.default_rng(2)
    rnd = [float(np.float32(v)) for v in np.sign(rng.standard_normal(4000)) * 10 ** rng.uniform(-45, 38.5, 4000)]
    xs = hostile_x("float") + rnd
    lams = [float(np.float32(v)) for v in LAMS + list(10 ** rng.uniform(-1, 0.8, 3))]
    recs = scalar_records("float", xs, lams)
    res = B.run_batch(host_driver["float"], recs, "float", tmp_path)
    n = len(xs) * len(lams)
    X = np.array([x for x in xs for _ in lams])
    L = np.array([lam for _ in xs for lam in lams])
    for k, name in enumerate(NAMES):
        got = np.array([r[1][0] for r in res[k * n:(k + 1) * n]], dtype=np.float32)
        emu = eval_f32(scalar_function(name, "float"), X, L)[0][0]
        assert np.all(np.isfinite(got)), name
        d = ulp_distance(got, emu)
        assert d.max() <= 2, (name, X[d > 2][:5], L[d > 2][:5], got[d > 2][:5], emu[d > 2][:5])
        assert np.count_nonzero(d) <= n // 1000, (name, X[d > 0][:10], L[d > 0][:10])


def test_float_scalars_agree_with_casadi_within_documented_tolerance(host_driver, tmp_path):  # noqa: F811
    """float C vs the CasADi Function (evaluated by CasADi, in double) on |x| <= 1e6, 0.1 <= lam <= 6.3."""
    rng = np.random.default_rng(3)
    xs = [x for x in hostile_x("float") if abs(x) <= 1e6]
    xs += [float(np.float32(v)) for v in np.sign(rng.standard_normal(3000)) * 10 ** rng.uniform(-45, 6, 3000)]
    lams = [float(np.float32(v)) for v in LAMS + list(10 ** rng.uniform(-1, 0.8, 3))]
    recs = scalar_records("float", xs, lams)
    res = B.run_batch(host_driver["float"], recs, "float", tmp_path)
    n = len(xs) * len(lams)
    X = np.array([[x for x in xs for _ in lams]])
    L = np.array([[lam for _ in xs for lam in lams]])
    tox = np.abs(np.array(scalar_function("tau", "double")(X, L)).ravel() / np.where(X == 0, 1, X).ravel())
    tox[X.ravel() == 0] = 1 / math.tanh(1.0)
    for k, name in enumerate(NAMES):
        ref = np.array(scalar_function(name, "float")(X, L)).ravel()
        got = [r[1][0] for r in res[k * n:(k + 1) * n]]
        scale = tox if name == "phi" else np.zeros(n)
        bad = [i for i in range(n) if not float_close(got[i], ref[i], scale[i])]
        assert not bad, (name, [(X[0][i], L[0][i], got[i], ref[i]) for i in bad[:5]])


def test_float_scalars_outside_the_domain_are_accurate_or_saturate(host_driver, tmp_path):  # noqa: F811
    """|x| > 1e6 in float: the result is the double reference where that is representable in float
    (no intermediate leaves the float range unless the result does), else +-FLT_MAX.  Hostile
    points plus 400 log-uniform ones up to FLT_MAX (they include the edge where phi or tau is just
    representable while the power |x|^(c tanh x^2) alone is not)."""
    rng = np.random.default_rng(7)
    xs = [x for x in hostile_x("float") if abs(x) > 1e6] + [float(np.float32(v)) for v in (1e7, -3e9, 1e12, 1e20, 1e30)]
    xs += [float(np.float32(v)) for v in np.sign(rng.standard_normal(400)) * 10 ** rng.uniform(6, 38.53, 400)]
    xs = [x for x in xs if abs(x) <= FLT_MAX]
    recs = scalar_records("float", xs, LAMS)
    res = B.run_batch(host_driver["float"], recs, "float", tmp_path)
    n = len(xs) * len(LAMS)
    X = np.array([[x for x in xs for _ in LAMS]])
    L = np.array([[lam for _ in xs for lam in LAMS]])
    for k, name in enumerate(NAMES):
        ref = np.array(scalar_function(name, "double")(X, L)).ravel()
        got = [r[1][0] for r in res[k * n:(k + 1) * n]]
        for i in range(n):
            assert res[k * n + i][0] == 0 and math.isfinite(got[i]) and abs(got[i]) <= FLT_MAX
            if abs(ref[i]) >= FLT_MAX:
                assert abs(got[i]) == FLT_MAX and np.sign(got[i]) == np.sign(ref[i]), (name, X[0][i], got[i])
            else:
                assert float_close(got[i], ref[i], 0.0), (name, X[0][i], L[0][i], got[i], ref[i])
    (st, (y,)), = B.run_batch(host_driver["float"], [(1, [1e30, 3.0])], "float", tmp_path)
    ref = float(scalar_function("phi", "double")(float(np.float32(1e30)), 3.0))
    assert ref < 2e36 and abs(y - ref) <= 1e-4 * ref


def test_scalar_wrappers_check_their_inputs(host_driver, tmp_path):  # noqa: F811
    for prec in ("double", "float"):
        recs = [(3, [0.5, 1.5]), (4, [0.0, 1.5]), (5, [0.0, 2.0]),
                (3, [math.nan, 1.5]), (4, [math.inf, 1.5]), (5, [1.0, -math.inf]),
                (3, [1.0, 0.0]), (4, [1.0, -1.0])]
        res = B.run_batch(host_driver[prec], recs, prec, tmp_path)
        assert [r[0] for r in res] == [0, 0, 0, 2, 2, 2, 4, 4]
        # phi(0) = 1/tanh(1) and h(0) = 1 exactly (to the last bit of the precision)
        want = 1 / math.tanh(1.0) if prec == "double" else float(np.float32(1 / math.tanh(1.0)))
        assert res[1][1][0] == pytest.approx(want, rel=2.3e-16 if prec == "double" else 6e-8) and res[2][1][0] == 1.0
        assert all(r[1] == [0.0] for r in res[3:])


def test_double_step_agrees_with_casadi_to_1e12(host_driver, controller_fns, tmp_path):  # noqa: F811
    rng = np.random.default_rng(4)
    V = random_step_inputs(rng, 400)
    res = B.run_batch(host_driver["double"], [(6, v) for v in V], "double", tmp_path)
    step = controller_fns["double"][0]
    xn, u = step(*split_step(V))
    ref = np.vstack([np.array(xn), np.array(u)]).T
    for i, (st, out) in enumerate(res):
        assert st == 0, (i, st)
        out = np.array(out)
        assert np.all(np.abs(out - ref[i]) <= DOUBLE_RTOL * np.abs(ref[i])), (i, out - ref[i])


def test_double_reset_and_init(host_driver, controller_fns, tmp_path):  # noqa: F811
    P = default_params()
    (st, out), (st8, out8) = B.run_batch(host_driver["double"], [(7, P), (8, [])], "double", tmp_path)
    ref = np.array(controller_fns["double"][1](P)).ravel()
    assert st == 0 and np.array_equal(out, ref)
    assert st8 == 0 and np.array_equal(out8[:len(P)], P) and np.array_equal(out8[len(P):], ref)


def test_float_step_equals_float32_evaluation_and_is_close_to_casadi(host_driver, controller_fns, tmp_path):  # noqa: F811
    rng = np.random.default_rng(5)
    V = random_step_inputs(rng, 300, "float")
    res = B.run_batch(host_driver["float"], [(6, v) for v in V], "float", tmp_path)
    step = controller_fns["float"][0]
    ins = split_step(V)
    emu = np.vstack(eval_f32(step, *ins)).T
    xn, u = step(*ins)
    ref = np.vstack([np.array(xn), np.array(u)]).T
    for i, (st, out) in enumerate(res):
        assert st == 0, (i, st)
        out32 = np.array(out, dtype=np.float32)
        assert np.array_equal(out32.view(np.uint32), emu[i].view(np.uint32)), i
        bad = step_fields_close(np.array(out), ref[i], STEP_FLOAT_RTOL)
        assert not bad, (i, bad[:3])


@pytest.mark.parametrize("prec", ["double", "float"])
def test_non_finite_inputs_give_status_and_safe_command(prec, host_driver, tmp_path):  # noqa: F811
    sz = layout_sizes()
    rng = np.random.default_rng(6)
    v0 = random_step_inputs(rng, 1, prec)[0]
    n_in = sz["params"] + sz["state"] + sz["setpoint"] + sz["meas"]
    recs = []
    for pos in list(range(0, n_in + 1, 3)) + [n_in]:        # a sample of positions, and dt
        for bad in (math.nan, math.inf, -math.inf):
            v = v0.copy()
            v[pos] = bad
            recs.append((6, v))
    for dt in (0.0, -0.0, -1e-3):
        v = v0.copy()
        v[-1] = dt
        recs.append((6, v))
    res = B.run_batch(host_driver[prec], recs, prec, tmp_path)
    ps, cs = field_slices("params"), field_slices("command")
    state_in = slice(sz["params"], sz["params"] + sz["state"])
    for (op, v), (st, out) in zip(recs, res):
        assert st == (3 if math.isfinite(v[-1]) and v[-1] <= 0 else 2), (st, v)
        out = np.array(out)
        assert np.array_equal(out[:sz["state"]], v[state_in], equal_nan=True), "state must not change on error"
        cmd = out[sz["state"]:]
        assert is_finite(cmd)
        m, g = v[ps["mass"]][0], v[ps["gravity"]][0]
        hover = m * g if (math.isfinite(m) and math.isfinite(g) and m > 0 and g > 0) else 0.0
        if prec == "float":
            hover = float(np.float32(np.float32(m) * np.float32(g))) if hover else 0.0
        assert cmd[cs["thrust"]][0] == pytest.approx(hover, rel=1e-15)
        rest = np.delete(cmd, cs["thrust"])
        assert np.all(rest == 0)


def test_library_exports_only_fxt_symbols_and_uses_no_heap(gen_dir, tmp_path):  # noqa: F811
    for prec in ("double", "float"):
        for src in ("fxt.c", "fxt_kernels.c"):
            obj = tmp_path / f"{prec}_{src}.o"
            subprocess.run(["gcc", *B.HOST_CFLAGS, "-I", str(gen_dir / prec), "-c", str(gen_dir / prec / src),
                            "-o", str(obj)], check=True)
            nm = subprocess.run(["nm", "-g", "--defined-only", str(obj)], capture_output=True, text=True,
                                check=True).stdout
            names = [ln.split()[-1] for ln in nm.splitlines() if ln.strip()]
            assert names and all(n.startswith("fxt_") for n in names), [n for n in names if not n.startswith("fxt_")]
            und = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout
            assert not any(w in und for w in ("malloc", "calloc", "realloc", "free")), und
            data = subprocess.run(["size", "-A", str(obj)], capture_output=True, text=True, check=True).stdout
            for sec in (".data", ".bss"):
                sizes = [int(ln.split()[1]) for ln in data.splitlines() if ln.startswith(sec + " ")]
                assert sum(sizes) == 0, (prec, src, sec)   # no static mutable state
