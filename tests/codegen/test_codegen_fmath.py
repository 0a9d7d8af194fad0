"""The float kernels' own exp, expm1 and log (fxtsym.codegen.fmath): the C equals the NumPy model bit for
bit, and both are within the stated ulp bounds of the exact function (on a sample of every float here;
codegen/check_fmath.py checks every float of the domains)."""
from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from fxtsym.codegen import emit, fmath
from fxtsym.codegen.build import CODEGEN_DIR, HOST_CC

F32 = np.float32
FLT_MIN = 1.1754943508222875e-38


@pytest.fixture(scope="module")
def checker(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmath")
    (d / "fxt_fmath.c").write_text(fmath.c_source(emit.float_literal))
    exe = d / "fxt_fmath_check"
    subprocess.run([HOST_CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2",
                    f'-DFXT_FMATH_SOURCE="{d / "fxt_fmath.c"}"', str(CODEGEN_DIR / "drivers" / "fxt_fmath_check.c"),
                    "-lm", "-o", str(exe)], check=True, capture_output=True, text=True)
    return exe


def _sample(rng, n=200_000):
    """Random bit patterns (every float equally likely), hostile points (0, +-subnormals, FLT_MIN, the
    clamps and the reductions' switch points, +-inf, FLT_MAX) and their neighbours."""
    bits = rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32)
    pts = [0.0, -0.0, 1.4e-45, FLT_MIN, 1.0, 2.0, 0.5, math.sqrt(0.5), math.sqrt(2.0), math.log(2) / 2,
           -math.log(2) / 2, 88.0, 88.72, 88.7228, 89.0, -20.0, -87.33, -103.9, -104.0, -150.0, 1e-30, 3.4e38,
           math.inf, -math.inf, 1.0e7, -17.33, 0.34657359]
    hostile = np.array(pts + [-p for p in pts], dtype=F32)
    near = np.concatenate([hostile.view(np.uint32).astype(np.int64) + d for d in (-2, -1, 1, 2)]).astype(np.uint32)
    return np.concatenate([bits, hostile.view(np.uint32), near]).view(F32)


def test_c_equals_numpy_model_bit_for_bit(checker, tmp_path):
    x = _sample(np.random.default_rng(19))
    f = tmp_path / "x.txt"
    f.write_text("".join(f"{b:08x}\n" for b in x.view(np.uint32)))
    out = subprocess.run([str(checker), "eval", str(f)], check=True, capture_output=True, text=True).stdout.split()
    got = np.array([int(v, 16) for v in out], dtype=np.uint64).astype(np.uint32).reshape(-1, 3)
    pos = np.isfinite(x) & (x >= F32(FLT_MIN)) | (x == np.inf)
    for j, model in enumerate((fmath.expf, fmath.expm1f)):
        want = model(x)
        same = (got[:, j] == want.view(np.uint32)) | (np.isnan(want) & np.isnan(got[:, j].view(F32)))
        assert same.all(), (model.__name__, x[~same][:5])
    assert np.array_equal(got[pos, 2], fmath.logf(x[pos]).view(np.uint32))


def _ulp(ref):
    a = np.abs(ref)
    e = np.floor(np.log2(np.where(a < FLT_MIN, FLT_MIN, a)))
    return np.where(a < FLT_MIN, 2.0 ** -149, 2.0 ** (e - 23))


@pytest.mark.parametrize("name, lo, hi", [("exp", -104.0, 88.72), ("expm1", -20.0, 88.0), ("log", FLT_MIN, 3.4e38)])
def test_within_the_stated_ulp_bound(name, lo, hi):
    """Against double NumPy (< 1 double ulp): on random floats of the domain and the hostile points."""
    x = _sample(np.random.default_rng(20), 1_000_000)
    x = x[np.isfinite(x) & (x >= F32(lo)) & (x <= F32(hi))]
    model = {"exp": fmath.expf, "expm1": fmath.expm1f, "log": fmath.logf}[name]
    ref = {"exp": np.exp, "expm1": np.expm1, "log": np.log}[name](x.astype(np.float64))
    err = np.abs(model(x).astype(np.float64) - ref) / _ulp(ref)
    assert err.max() <= fmath.ULP_BOUNDS[name], (name, x[np.argmax(err)], err.max())


def test_special_values():
    assert fmath.expf(F32(89)) == np.inf and fmath.expf(F32(1e30)) == np.inf and fmath.expf(F32(-np.inf)) == 0
    assert fmath.expf(F32(-104)) == 0 and 0 < fmath.expf(F32(-100)) < FLT_MIN
    assert np.isnan(fmath.expf(F32(np.nan))) and np.isnan(fmath.expm1f(F32(np.nan)))
    assert fmath.expm1f(F32(-1e30)) == -1 and fmath.expm1f(F32(0)) == 0 and fmath.expm1f(F32(1e-30)) == F32(1e-30)
    assert fmath.logf(F32(1)) == 0 and fmath.logf(F32(np.inf)) == F32(128 * math.log(2))


def test_float_kernels_call_their_own_functions_only_on_their_domain():
    """Every logf argument is fmax(v, FLT_MIN); anything else is refused when the code is generated."""
    src = "a1=casadi_fmax(a0,a2);\n  a1=fxt__logf(a1);\n"
    with pytest.raises(ValueError, match="fxt__logf"):
        emit._check_log_arguments(src)
    emit._check_log_arguments("  a2=1.1754944e-38F;\n" + src)
    with pytest.raises(ValueError, match="fxt__logf"):
        emit._check_log_arguments("  a2=1.0e-39F;\n" + src)
