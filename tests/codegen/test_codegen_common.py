"""Shared fixtures and helpers of the tests/codegen/test_codegen_*.py files (no tests of its own).

Float tolerance (documented in codegen/README.md):

* host float C against the *float32 evaluation* of the same CasADi Function
  (:func:`fxtsym.codegen.emulate.eval_f32`: the Function's instructions in float32, in the
  order of the generated code, with the C library's float functions): **bit for bit**;
* float C (host or QEMU) against the CasADi Function as CasADi evaluates it (in double):
  ``|y - r| <= FLOAT_RTOL * max(|r|, scale) + FLOAT_ATOL`` with FLOAT_RTOL = 1e-4 and
  FLOAT_ATOL = 2^-147 (4 units in the last place of a float subnormal); ``scale`` is 0 for tau
  and h and |tau(x)/x| for phi (phi is a sum of terms of that size which cancel near its
  zeros).  Measured worst case 7e-6 (tau, phi), 6e-6 (h): 1e-4 leaves a factor 10.  Domain:
  |x| <= 1e6, 0.1 <= lam <= 6.3 -- beyond |x| = 1e6 the float results are checked against the
  double reference with the same tolerance where they are representable in float, and must be
  +-FLT_MAX where not (see FLOAT_DOMAIN_NOTE);
* step function, float C against CasADi: every output field (e.g. ``torque``) within
  STEP_FLOAT_RTOL = 2e-4 of the field's norm (measured worst 6e-5 on the 300 inputs of the host test, in
  u_f and omega_d_dot: the law's sensitivity to the float32 rounding of its inputs; 1.4e-4 on 2000 inputs);
* QEMU (newlib libm) against host (glibc libm) float: the same two tolerances (step measured 4e-6).
"""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fxtsym.codegen import build as B  # noqa: E402

FLOAT_RTOL = 1e-4
FLOAT_ATOL = 2.0 ** -147
STEP_FLOAT_RTOL = 2e-4
DOUBLE_RTOL = 1e-12
FLT_MAX = float(np.finfo(np.float32).max)
FLOAT_DOMAIN_NOTE = (
    "the float kernels of (5)/(11) multiply the power |x|^(c tanh x^2) into its factor as exp(k ln|x| / 2) twice, "
    "so no intermediate leaves the float range unless the result does, and they "
    "are accurate wherever the result is representable in float and saturate at +-FLT_MAX beyond")


def require_m4f(need_qemu: bool = True):
    """Skip (or, with CI set, fail) when the Cortex-M4F toolchain or QEMU is missing."""
    missing = B.missing_m4f_tools(need_qemu)
    if missing:
        msg = f"needs the Debian package(s) {', '.join(missing)} (apt-get install {' '.join(missing)})"
        if os.environ.get("CI"):
            pytest.fail(f"CI is set: {msg}")
        pytest.skip(msg)


@pytest.fixture(scope="session")
def gen_dir(tmp_path_factory):
    """A fresh generation of the default scenario (session-wide)."""
    from fxtsym.codegen import generate
    out = tmp_path_factory.mktemp("codegen") / "generated"
    generate(out)
    return out


@pytest.fixture(scope="session")
def host_driver(gen_dir, tmp_path_factory):
    """{precision: host driver executable} (gcc -std=c99 -Wall -Wextra -Werror -pedantic -O2)."""
    d = tmp_path_factory.mktemp("host")
    return {p: B.compile_host(gen_dir, p, d / f"driver_{p}") for p in ("double", "float")}


@pytest.fixture(scope="session")
def controller_fns():
    from fxtsym.quadrotor import controller as C
    from fxtsym.scenarios import load
    sc = load()
    return {p: (C.build_step(sc, p), C.build_reset(sc, p)) for p in ("double", "float")}


def layout_sizes():
    from fxtsym.quadrotor import controller as C
    return {k: C.size(k) for k in C.LAYOUT}


def field_slices(kind):
    from fxtsym.quadrotor import controller as C
    out, i = {}, 0
    for name, n in C.LAYOUT[kind]:
        out[name] = slice(i, i + n)
        i += n
    return out


def default_params():
    from fxtsym.quadrotor import controller as C
    from fxtsym.scenarios import load
    return np.array(C.params_vector(load()), dtype=float)


def random_params(rng, P0, spread, inertia_slice):
    """P0 times factors exp(spread z), |z| <= 1.2, each entry its own, except the inertia: one factor (a
    rigid body's inertia scaled by a random per-entry factor need not be one: the triangle inequality
    and the parameter rules would refuse it)."""
    p = P0 * np.exp(spread * np.clip(rng.standard_normal(P0.size), -1.2, 1.2))
    p[inertia_slice] = P0[inertia_slice] * np.exp(spread * np.clip(rng.standard_normal(), -1.2, 1.2))
    return p


def rules_broken(p, precision="double", lay=None):
    """The first parameter rule (fxtsym.quadrotor.rules) the flat parameter vector p breaks, or None."""
    from fxtsym.quadrotor import controller as C
    from fxtsym.quadrotor import rules as R
    fields = (lay or C.LAYOUT)["params"]
    return R.first_broken(R.for_layout(fields), R.values_of(fields, p), precision)


def random_step_inputs(rng, n, precision="double"):
    """Realistic step inputs: params within x/1.2 of the defaults (the inertia scaled as a whole), moderate
    state/setpoint/measurement."""
    sz = layout_sizes()
    P0 = default_params()
    st = field_slices("state")
    rows = []
    for _ in range(n):
        p = random_params(rng, P0, 0.15, field_slices("params")["inertia"])
        p[field_slices("params")["diff_velocity_aided"]] = float(rng.random() < 0.5)
        x = rng.standard_normal(sz["state"])
        x[st["t"]] = abs(x[st["t"]]) * 5
        x[st["u_f"]] += [0, 0, 9.81]
        x[st["initialized"]] = float(rng.random() < 0.8)
        r = rng.standard_normal(sz["setpoint"])
        y = rng.standard_normal(sz["meas"])
        dt = 10 ** rng.uniform(-4, -1.5)
        v = np.concatenate([p, x, r, y, [dt]])
        if precision == "float":
            v = v.astype(np.float32).astype(float)
        rows.append(v)
    return np.array(rows)


def split_step(v):
    """A flat step record -> (params, state, setpoint, meas, dt) column arrays (N samples as columns)."""
    sz = layout_sizes()
    V = np.atleast_2d(v).T
    idx = np.cumsum([0, sz["params"], sz["state"], sz["setpoint"], sz["meas"]])
    return [V[idx[i]:idx[i + 1]] for i in range(4)] + [V[idx[4]:idx[4] + 1]]


def float_close(y, r, scale=0.0):
    return abs(y - r) <= FLOAT_RTOL * max(abs(r), scale) + FLOAT_ATOL


def step_fields_close(out, ref, rtol, lay=None):
    """Field-wise check: for each state/command field, |out - ref| <= rtol * |ref| (2-norms).

    ``t_lo`` is the rounding error of ``t`` in the working precision (float: up to half a float ulp of
    t; double: about 1e-9 of that), so its scale is |t|."""
    bad = []
    i0 = 0
    from fxtsym.quadrotor import controller as C
    scale = {}
    for kind in ("state", "command"):
        for name, n in (lay or C.LAYOUT)[kind]:
            o, r = out[i0:i0 + n], ref[i0:i0 + n]
            i0 += n
            if kind == "state" and name == "t":
                scale["t_lo"] = abs(float(r[0]))
            err = np.linalg.norm(o - r)
            if not err <= rtol * max(np.linalg.norm(r), scale.get(name, 0.0) if kind == "state" else 0.0, 1e-30):
                bad.append((f"{kind}.{name}", o.tolist(), r.tolist()))
    return bad


def is_finite(values):
    return all(math.isfinite(v) for v in values)
