"""The step's constants of the parameters and dt: cached in the state, recomputed when stale.

The C library computes 1 - exp(-omega_d_dot_cutoff dt) and exp(-gamma dt) only when the state's
``cache_key`` differs from (dt, omega_d_dot_cutoff, gamma); the step must stay the same function of
its inputs as the CasADi step, which also computes them fresh whenever the key differs.  References:
the CasADi step given a state whose key can never match (so it computes the constants every time),
and the closed forms of the two constants.
"""
from __future__ import annotations

import math
import types

import casadi as ca
import numpy as np
import pytest

from test_codegen_common import (DOUBLE_RTOL, controller_fns, default_params, field_slices, gen_dir,  # noqa: F401
                                 host_driver, layout_sizes, random_step_inputs, split_step)

from fxtsym.codegen import build as B
from fxtsym.codegen import generate
from fxtsym.core.errors import InputError
from fxtsym.quadrotor import controller as C
from fxtsym.scenarios import load

SZ = layout_sizes()
PS, XS = field_slices("params"), field_slices("state")
X0 = SZ["params"]                       # offset of the state in a step record


def _record(p, x, r, y, dt):
    return np.concatenate([p, x, r, y, [dt]])


def _split_out(out):
    return np.array(out[:SZ["state"]]), np.array(out[SZ["state"]:])


def _never_cached(x):
    """The same state with a key no step can match (dt > 0 is required; the key's dt is -1)."""
    x = x.copy()
    x[XS["cache_key"]] = -1.0
    return x


def test_the_constants_are_the_closed_forms():
    sc = load()
    constants, _core, key, valid_range = C.build_step_parts(sc)
    assert key == ("dt", "omega_d_dot_cutoff", "gamma") and valid_range == (0.0, 1.0)
    P = default_params()
    for dt in (1e-4, 1e-3, 0.02, 0.5):
        c = np.array(constants(P, dt)).ravel()
        cut, gam = P[PS["omega_d_dot_cutoff"]][0], P[PS["gamma"]][0]
        # 1 - exp(-x) as the step has always computed it: within an ulp of 1 (absolute), not relative
        assert c[0] == pytest.approx(-math.expm1(-cut * dt), rel=0, abs=2.0 ** -52)
        assert c[1] == pytest.approx(math.exp(-gam * dt), rel=1e-15)


def test_the_step_is_its_parts_whether_the_cache_is_valid_or_not():
    """build_step = core(constants(params, dt)) when the key differs, core(state.cache) when it matches."""
    sc = load()
    step = C.build_step(sc)
    constants, core, _, _ = C.build_step_parts(sc)
    rng = np.random.default_rng(21)
    V = random_step_inputs(rng, 60)
    p, x, r, y, dt = split_step(V)
    fresh = constants(p, dt)
    a = step(p, x, r, y, dt)
    b = core(p, x, r, y, dt, fresh)
    for u, v in zip(a, b):
        assert np.array_equal(np.array(u), np.array(v))
    # a state whose key matches: the cached values are used, even wrong ones inside [0, 1]
    xm = np.array(x)
    xm[XS["cache_key"]] = np.vstack([np.array(dt), p[PS["omega_d_dot_cutoff"]], p[PS["gamma"]]])
    xm[XS["cache"]] = rng.uniform(0.2, 0.8, size=(2, xm.shape[1]))
    a = step(p, xm, r, y, dt)
    b = core(p, xm, r, y, dt, xm[XS["cache"]])
    for u, v in zip(a, b):
        assert np.array_equal(np.array(u), np.array(v))
    assert not np.array_equal(np.array(a[0]), np.array(step(p, _never_cached(xm), r, y, dt)[0]))


def test_c_step_with_changing_dt_and_gains_equals_the_step_computing_the_constants_each_time(
        host_driver, controller_fns, tmp_path):  # noqa: F811
    """A flight whose dt and gains change at run time: every C step (chained through its own states)
    equals the CasADi step given a state whose cache never matches, to 1e-12."""
    step = controller_fns["double"][0]
    rng = np.random.default_rng(22)
    P = default_params()
    x = np.array(controller_fns["double"][1](P)).ravel()
    r = np.zeros(SZ["setpoint"])
    y = np.concatenate([[0.1, -0.2, 0.05], [0.0, 0.1, 0.0], [1.0, 0.02, -0.01, 0.0], [0.01, 0.0, -0.02]])
    plan = [1e-3] * 4 + [2e-3] * 3 + [1e-3] * 3 + [5e-4] * 2
    drv = B.Driver(host_driver["double"], "double")
    try:
        x_ref = x.copy()
        for i, dt in enumerate(plan):
            if i == 8:
                P = P.copy()
                P[PS["gamma"]] *= 1.3                       # a gain changed between steps
            if i == 10:
                P = P.copy()
                P[PS["omega_d_dot_cutoff"]] *= 0.5
            yk = y + 0.01 * rng.standard_normal(y.size)
            st, out = drv.call(6, _record(P, x, r, yk, dt))
            assert st == 0
            xn, u = _split_out(out)
            xr, ur = (np.array(v).ravel() for v in step(P, _never_cached(x_ref), r, yk, dt))
            assert np.all(np.abs(xn - xr) <= DOUBLE_RTOL * np.abs(xr)), (i, xn - xr)
            assert np.all(np.abs(u - ur) <= DOUBLE_RTOL * np.abs(ur)), (i, u - ur)
            # the cache now holds this dt and gains, and the constants' closed forms
            cut, gam = P[PS["omega_d_dot_cutoff"]][0], P[PS["gamma"]][0]
            assert list(xn[XS["cache_key"]]) == [dt, cut, gam]
            assert xn[XS["cache"]][0] == pytest.approx(-math.expm1(-cut * dt), rel=0, abs=2.0 ** -52)
            assert xn[XS["cache"]][1] == pytest.approx(math.exp(-gam * dt), rel=1e-15)
            x, x_ref = xn, xr
    finally:
        drv.close()


def test_c_step_uses_the_cache_when_the_key_matches(host_driver, controller_fns, tmp_path):  # noqa: F811
    """Wrong cached values in [0, 1] under a matching key are used (so the C library does not recompute
    them), exactly as the CasADi step uses them; outside [0, 1], or with any other key, they are not."""
    step = controller_fns["double"][0]
    rng = np.random.default_rng(23)
    recs, refs, used = [], [], []
    for i, v in enumerate(random_step_inputs(rng, 60)):
        v = v.copy()
        p = v[:SZ["params"]]
        v[X0 + XS["cache_key"].start:X0 + XS["cache_key"].stop] = [v[-1], p[PS["omega_d_dot_cutoff"]][0],
                                                                   p[PS["gamma"]][0]]
        inside = i % 3 != 0
        v[X0 + XS["cache"].start:X0 + XS["cache"].stop] = (rng.uniform(0.0, 1.0, 2) if inside else
                                                           [rng.uniform(0, 1), rng.choice([-0.5, 1.5, 1e30])])
        recs.append((6, v))
        used.append(inside)
        xn, u = step(*split_step(v))
        refs.append(np.concatenate([np.array(xn).ravel(), np.array(u).ravel()]))
    res = B.run_batch(host_driver["double"], recs, "double", tmp_path)
    for (op, v), (st, out), ref, inside in zip(recs, res, refs, used):
        assert st == 0
        assert np.all(np.abs(np.array(out) - ref) <= DOUBLE_RTOL * np.abs(ref))
        x, p, dt = v[X0:X0 + SZ["state"]], v[:SZ["params"]], v[-1]
        cache = np.array(out)[XS["cache"]]
        if inside:
            assert np.array_equal(cache, x[XS["cache"]])        # carried over, not recomputed
        else:
            cut, gam = p[PS["omega_d_dot_cutoff"]][0], p[PS["gamma"]][0]
            assert cache[1] == pytest.approx(math.exp(-gam * dt), rel=1e-15)
            assert cache[0] == pytest.approx(-math.expm1(-cut * dt), rel=0, abs=2.0 ** -52)


def test_a_negative_gain_computes_the_constants_every_step(host_driver, controller_fns):  # noqa: F811
    """With gamma < 0 (an unstable filter, but finite) exp(-gamma dt) > 1 is outside the range: the step
    recomputes it every step and equals the step that never caches.  The C API refuses such parameters
    before the kernel (the parameter rule gamma > 0 of (40): FXT_ERR_PARAMS, state unchanged), so the
    kernel's own handling is checked on the step Function."""
    step, reset = controller_fns["double"]
    P = default_params()
    P[PS["gamma"]] = -2.0
    x = np.array(reset(P)).ravel()
    r = np.zeros(SZ["setpoint"])
    y = np.concatenate([[0.1, -0.2, 0.05], [0.0, 0.1, 0.0], [1.0, 0.02, -0.01, 0.0], [0.01, 0.0, -0.02]])
    drv = B.Driver(host_driver["double"], "double")
    try:
        st, out = drv.call(6, _record(P, x, r, y, 1e-3))
        assert st == 7                                        # FXT_ERR_PARAMS
        assert np.array_equal(_split_out(out)[0], x)          # state unchanged
    finally:
        drv.close()
    for _ in range(4):
        xn, u = (np.array(v).ravel() for v in step(P, x, r, y, 1e-3))
        xr, ur = (np.array(v).ravel() for v in step(P, _never_cached(x), r, y, 1e-3))
        assert np.array_equal(xn, xr) and np.array_equal(u, ur)
        assert xn[XS["cache"]][1] == pytest.approx(math.exp(2e-3), rel=1e-15)
        x = xn


def _fake(constants_fn=None, key=None):
    """The paper's controller with its parts replaced, for the generation checks."""
    def parts(sc, prec, law=None):
        c, core, k, rng = C.build_step_parts(sc, prec, law)
        return (constants_fn(sc, prec) if constants_fn else c), core, (key or k), rng
    return types.SimpleNamespace(LAYOUT=C.LAYOUT, build_step=C.build_step, build_reset=C.build_reset,
                                 build_step_parts=parts, default_params=C.default_params, UNITS=C.UNITS)


def test_constants_that_depend_on_a_parameter_outside_the_key_are_refused(tmp_path):
    def leaky(sc, prec):
        p, dt = ca.SX.sym("params", C.size("params")), ca.SX.sym("dt")
        P = C.unpack("params", p)
        out = ca.vertcat(1 - ca.exp(-P["omega_d_dot_cutoff"] * dt), ca.exp(-P["gamma"] * P["mass"] * dt))
        return ca.Function("c", [p, dt], [out], ["params", "dt"], ["constants"])
    with pytest.raises(InputError, match="depend on the parameter 'mass'"):
        generate(tmp_path / "out", controller=_fake(leaky))
    with pytest.raises(InputError, match="cache_key=3"):
        generate(tmp_path / "out", controller=_fake(key=("dt", "gamma")))
    assert not (tmp_path / "out").exists()
