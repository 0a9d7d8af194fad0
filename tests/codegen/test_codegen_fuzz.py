"""Hypothesis fuzz of fxt_quav_step built with -fsanitize=address,undefined (via the stdin driver).

Properties of the C API, for every input (NaN, +-Inf, subnormals, huge values, negative dt):
  * no sanitizer report (the driver would die and the test fail);
  * the status is FXT_ERR_NONFINITE (2) iff an input is NaN/Inf, else FXT_ERR_DT (3) iff dt <= 0, else
    FXT_ERR_PARAMS (7) iff the parameters break a rule of fxtsym.quadrotor.rules (evaluated in Python in the
    record's precision);
  * the command is always finite; on a nonzero status the state is unchanged and the command is
    the safe command (hover thrust mass*gravity if finite and positive, else 0; everything else 0);
  * inside the physical envelope (see envelope()) the status is FXT_OK with finite outputs;
  * on FXT_OK, every output the C does not check (the manifest's ``output_checks``: those the interval analysis
    of fxtsym.codegen.ranges bounds) lies within the bounds the analysis gives.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from test_codegen_common import default_params, field_slices, gen_dir, layout_sizes, rules_broken  # noqa: F401

from fxtsym.codegen import build as B

SZ = layout_sizes()
N_IN = SZ["params"] + SZ["state"] + SZ["setpoint"] + SZ["meas"]
SETTINGS = settings(max_examples=250, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.fixture(scope="module")
def asan_drivers(gen_dir, tmp_path_factory):  # noqa: F811
    d = tmp_path_factory.mktemp("asan")
    drivers = {p: B.Driver(B.compile_host(gen_dir, p, d / f"asan_{p}", sanitize=True), p) for p in ("double", "float")}
    for p, drv in drivers.items():
        drv.bounds = _bounds(gen_dir, p)
    yield drivers
    for drv in drivers.values():
        drv.close()     # raises if a sanitizer made the driver exit nonzero


def _bounds(gen, prec):
    """[(index in the driver's output: next state then command, lo, hi)] of the step outputs the C does not
    check, from the manifest (the interval analysis' bounds)."""
    man = json.loads((gen / "manifest.json").read_text())
    art = next(a for a in man["artifacts"] if a["path"] == f"{prec}/fxt.c")
    base = {"state": 0, "command": SZ["state"]}
    out = []
    for label, (lo, hi) in art["output_checks"]["step"]["bounded"].items():
        kind, member = label.split(".", 1)
        name, idx = member[:-1].split("[")
        out.append((base[kind] + field_slices(kind)[name].start + int(idx), lo, hi))
    assert out
    return out


def fl(lo, hi, width):
    """st.floats on [lo, hi] with the bounds rounded to the width (float32 needs exact bounds)."""
    if width == 32:
        lo, hi = float(np.float32(lo)), float(np.float32(hi))
    return st.floats(lo, hi, width=width)


def hostile(width):
    tiny = 5e-324 if width == 64 else 1.401298464324817e-45
    big = 1.7976931348623157e308 if width == 64 else 3.4028234663852886e38
    return st.sampled_from([0.0, -0.0, tiny, -tiny, 1e-30, -1e-30, 1.0, -1.0, 1e6, -1e6, big, -big,
                            math.nan, math.inf, -math.inf])


def value(width):
    return st.one_of(fl(-10, 10, width), st.floats(width=width), hostile(width))


def vectors(width):
    return st.lists(value(width), min_size=N_IN + 1, max_size=N_IN + 1)


def mixed(width):
    """Mostly-realistic records with a few hostile entries (so both branches are exercised)."""
    P0 = default_params()
    n = N_IN + 1

    @st.composite
    def build(draw):
        v = np.concatenate([P0, np.zeros(n - P0.size)])
        v[P0.size:] = draw(st.lists(fl(-3, 3, width), min_size=n - P0.size, max_size=n - P0.size))
        v[-1] = draw(fl(1e-4, 0.05, width))
        for _ in range(draw(st.integers(0, 3))):
            v[draw(st.integers(P0.size, n - 1))] = draw(value(width))
        return list(v)
    return build()


def check_record(drv, v, prec):
    v = [float(np.float32(x)) if prec == "float" else float(x) for x in v]
    st_, out = drv.call(6, v)
    finite_in = all(math.isfinite(x) for x in v)
    dt = v[-1]
    expect = 0 if finite_in and dt > 0 else (2 if not finite_in else 3)
    if expect == 0 and rules_broken(v[:SZ["params"]], prec) is not None:
        expect = 7
    state_in = v[SZ["params"]:SZ["params"] + SZ["state"]]
    cmd = out[SZ["state"]:]
    assert all(math.isfinite(c) for c in cmd), (st_, cmd)
    if st_ == 0:
        assert expect == 0 and all(math.isfinite(x) for x in out[:SZ["state"]])
        outside = [(i, out[i], lo, hi) for i, lo, hi in drv.bounds if not lo <= out[i] <= hi]
        assert not outside, outside
        return st_
    # a nonzero status: 2/3 as expected, or 6 (the kernel's NaN safety net) -- which finite inputs
    # reach only through unphysical parameters (e.g. a mass of 1e300: the thrust overflows)
    params_default = np.array_equal(np.array(v[:SZ["params"]]), default_params().astype(
        np.float32 if prec == "float" else float).astype(float))
    assert st_ == expect or (expect == 0 and st_ == 6 and not params_default), (st_, expect)
    assert np.array_equal(np.array(out[:SZ["state"]]), np.array(state_in), equal_nan=True)
    ps, cs = field_slices("params"), field_slices("command")
    m, g = v[ps["mass"].start], v[ps["gravity"].start]
    ok = math.isfinite(m) and math.isfinite(g) and m > 0 and g > 0 and math.isfinite(m * g)
    hover = (float(np.float32(np.float32(m) * np.float32(g))) if prec == "float" else m * g) if ok else 0.0
    if not math.isfinite(hover):
        hover = 0.0
    assert cmd[cs["thrust"].start] == hover
    assert all(c == 0 for i, c in enumerate(cmd) if i != cs["thrust"].start)
    return st_


@pytest.mark.parametrize("prec", ["double", "float"])
def test_fuzz_any_input(prec, asan_drivers):
    width = 64 if prec == "double" else 32

    @SETTINGS
    @given(v=st.one_of(vectors(width), mixed(width)))
    def run(v):
        check_record(asan_drivers[prec], v, prec)
    run()


def envelope(width):
    """The physical envelope: gains within x/1.25 of the scenario's (the inertia scaled as a whole, so that it
    stays a rigid body's), errors, velocities, rates
    and filter states within +-3 (SI units) of hover, any nonzero quaternion, t in [0, 100] s,
    dt in [1e-4, 0.02] s.  (The paper's law grows like |e_p|^9 -- a 10 m position error asks
    for 1e9 N -- so the float kernels overflow for errors of a few hundred metres.)"""
    P0 = default_params()
    sx, sy = field_slices("state"), field_slices("meas")

    def box(n, lo, hi):
        return st.lists(fl(lo, hi, width), min_size=n, max_size=n)

    @st.composite
    def build(draw):
        p = [x * draw(fl(0.8, 1.25, width)) for x in P0]
        ji = field_slices("params")["inertia"]
        k = draw(fl(0.8, 1.25, width))
        p[ji] = [x * k for x in P0[ji]]
        p[field_slices("params")["diff_velocity_aided"].start] = float(draw(st.booleans()))
        x = draw(box(SZ["state"], -3, 3))
        x[sx["t"].start] = draw(fl(0, 100, width))
        x[sx["u_f"].start + 2] += 9.81
        x[sx["initialized"].start] = float(draw(st.booleans()))
        r = draw(box(SZ["setpoint"], -3, 3))
        y = draw(box(SZ["meas"], -3, 3))
        q = sy["q"]
        if all(abs(c) < 1e-3 for c in y[q]):
            y[q.start] = 1.0
        dt = draw(fl(1e-4, 0.02, width))
        return p + x + r + y + [dt]
    return build()


@pytest.mark.parametrize("prec", ["double", "float"])
def test_fuzz_envelope_gives_ok(prec, asan_drivers):
    width = 64 if prec == "double" else 32

    @SETTINGS
    @given(v=envelope(width))
    def run(v):
        assert check_record(asan_drivers[prec], v, prec) == 0
    run()


@pytest.mark.parametrize("prec", ["double", "float"])
def test_kernel_finite_inputs_never_give_nan(asan_drivers, prec):
    """With the scenario's parameters, finite state, setpoint, measurement and dt > 0 always give
    FXT_OK (never the NaN safety net, status 6): the kernel clamps its inputs to ENVELOPE."""
    big = 1.7976931348623157e308 if prec == "double" else 3.4028234663852886e38
    P0 = list(default_params())
    sl = field_slices("state")
    st0 = [0.0] * SZ["state"]
    st0[sl["u_f"].start + 2] = 9.81
    st0[sl["initialized"].start] = 1.0
    sp = [0.0] * SZ["setpoint"]
    y = [0.0] * SZ["meas"]
    y[field_slices("meas")["q"].start] = 1.0
    bad = []
    cases = [(t, scale, dt) for t in (-1000.0, 0.0, big) for scale in (1.0, 1e30, big, -big, 1e-45)
             for dt in (1e-3, 1e-40 if prec == "double" else 1.5e-45, big)]
    for t, scale, dt in cases:
        s = list(st0)
        s[sl["t"].start] = t
        for k in ("u_f", "z0", "z1", "omega_d_prev", "omega_d_dot"):
            s[sl[k].start] = scale
        yy = [scale] * len(y)
        rr = [-scale] * len(sp)
        v = P0 + s + rr + yy + [dt]
        v = [float(np.float32(x)) if prec == "float" else x for x in v]
        status, out = asan_drivers[prec].call(6, v)
        if status != 0 or not all(math.isfinite(c) for c in out):
            bad.append((t, scale, dt, status))
        bad += [(t, scale, dt, i, out[i]) for i, lo, hi in asan_drivers[prec].bounds if not lo <= out[i] <= hi]
    assert not bad, bad
