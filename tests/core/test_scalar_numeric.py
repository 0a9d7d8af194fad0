"""Numeric evaluation: CasADi vs SymPy agreement, accuracy against 50-digit mpmath, hostile inputs."""
import math

import casadi as ca
import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

import fxtsym
from fxtsym.core import scalar as S
from fxtsym.core.errors import InputError

from reference import h_ref, phi_ref, tau_ref  # noqa: E402

REFS = {"tau": tau_ref, "phi": phi_ref, "h": h_ref}
FUNCS = {"tau": fxtsym.tau, "phi": fxtsym.phi, "h": fxtsym.h}

rng = np.random.default_rng(20261213)
HOSTILE = np.array([0.0, -0.0, 1e-300, -1e-300, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-310, -1e-310,
                    1e-16, 1e-8, -1e-8, 0.5830804965, 1.0, -1.0,
                    # cosh(x^2) overflows a double for x^2 > 710.48, cosh(sqrt|x|) never in range
                    26.6, 26.65, 26.66, -26.7, math.sqrt(710.0), math.sqrt(711.0), 27.0, 100.0, 999.99, 1e3, -1e3])
GRID = np.concatenate([np.linspace(-1e3, 1e3, 401), rng.uniform(-3, 3, 300), 10 ** rng.uniform(-300, 3, 100),
                       -(10 ** rng.uniform(-300, 3, 100)), HOSTILE])


@pytest.mark.parametrize("name", ["tau", "phi", "h"])
@pytest.mark.parametrize("lam", [3.0, 2.0, 5.0])
def test_accuracy_against_mpmath(name, lam):
    got = FUNCS[name](GRID, lam)
    assert got.dtype == np.float64 and got.shape == GRID.shape
    bad = []
    for xv, g in zip(GRID, got):
        r = REFS[name](xv, lam)
        if not abs(mp.mpf(g) - r) <= mp.mpf(1e-12) * abs(r) + mp.mpf(1e-300):
            bad.append((xv, g, r))
    assert not bad, bad[:5]


@pytest.mark.parametrize("lam", [0.1, 1.5, 6.0])
def test_accuracy_against_mpmath_up_to_the_double_range(lam):
    # |x| up to 1e308: where the power |x|^(c tanh x^2) alone leaves the double range but tau or phi
    # does not (small lambda: it underflows; large: it overflows), the result must still be accurate;
    # where the true value exceeds DBL_MAX, the result is +-DBL_MAX
    xs = np.concatenate([10 ** np.random.default_rng(5).uniform(3, 308.25, 80), [1.7976931348623157e308]])
    big = mp.mpf(np.finfo(float).max)
    for name in ("tau", "phi", "h"):
        got = FUNCS[name](xs, lam)
        for xv, g in zip(xs, got):
            r = REFS[name](xv, lam)
            if abs(r) > big:
                assert abs(g) == np.finfo(float).max, (name, xv, g)
            else:
                assert abs(mp.mpf(g) - r) <= mp.mpf(1e-12) * abs(r) + mp.mpf(1e-300), (name, xv, g, r)


def _calls(*outs):
    """Transcendental calls of an SX Function of ``outs`` built with CSE, as in the step."""
    x, lam = ca.SX.sym("x"), ca.SX.sym("lam")
    f = ca.Function("f", [x, lam], [o(x, lam) for o in outs], {"cse": True})
    names = {ca.OP_EXP: "exp", ca.OP_EXPM1: "expm1", ca.OP_LOG: "log", ca.OP_LOG1P: "log1p", ca.OP_TANH: "tanh",
             ca.OP_POW: "pow", ca.OP_COSH: "cosh", ca.OP_SINH: "sinh"}
    ops = [names[f.instruction_id(k)] for k in range(f.n_instructions()) if f.instruction_id(k) in names]
    return {n: ops.count(n) for n in sorted(set(ops))}


def test_tau_and_phi_of_one_argument_share_their_transcendental_calls():
    # one log |x|, one exp(-2x^2) (tanh x^2 and x^2/cosh^2 x^2), one expm1(-2|x|^(1/2)) (tanh, tanh/r and
    # 1/cosh^2 of r), one exponential for the power |x|^(c tanh x^2), whether tau, phi or both are needed
    for B in (S.CASADI_DOUBLE, S.CASADI_FLOAT):
        both = _calls(lambda x, lam: S.tau(x, lam, B), lambda x, lam: S.phi(x, lam, B))
        assert both == {"exp": 2, "expm1": 1, "log": 1}, both
        assert _calls(lambda x, lam: S.tau(x, lam, B)) == both
        assert _calls(lambda x, lam: S.h(x, lam, B)) == {"exp": 2, "log": 1}
        # beta and beta' of (15): one exponential of -lambda_beta t
        assert _calls(lambda t, lb: S.beta(t, 1.0, 5.0, lb, B), lambda t, lb: S.beta_dot(t, 1.0, 5.0, lb, B)) == {"exp": 1}


def test_sympy_and_casadi_forms_agree():
    xs = sp.Symbol("x", real=True)
    ls = sp.Symbol("lam", positive=True)
    pts = np.concatenate([rng.uniform(-4, 4, 120), [0.25, -0.7, 1.3, 2.9]])
    for name, fn in (("tau", S.tau), ("phi", S.phi), ("h", S.h)):
        f_mp = sp.lambdify((xs, ls), fn(xs, ls, S.SYMPY), "mpmath")
        x = ca.SX.sym("x"); lam = ca.SX.sym("lam")
        f_ca = ca.Function("f", [x, lam], [fn(x, lam, S.CASADI_DOUBLE)])
        for lam_v in (3.0, 2.2):
            for xv in pts:
                with mp.workdps(30):
                    ref = f_mp(mp.mpf(xv), mp.mpf(lam_v))
                got = float(f_ca(xv, lam_v))
                assert abs(got - ref) <= 1e-13 * abs(ref) + 1e-300, (name, xv, got, ref)


def test_phi_is_numerical_derivative_of_tau():
    # central differences at 30 digits of the mpmath tau agree with phi (the numeric side of (11) = dtau/dx)
    for xv in [-2.5, -0.9, -0.3, 0.05, 0.58, 1.0, 1.7, 4.0]:
        with mp.workdps(50):
            hh = mp.mpf("1e-15")
            d = (tau_ref(mp.mpf(xv) + hh, 3) - tau_ref(mp.mpf(xv) - hh, 3)) / (2 * hh)
        assert abs(float(fxtsym.phi(xv, 3.0)) - float(d)) <= 1e-12 * abs(float(d))


def test_exact_values_at_removable_singularities():
    assert fxtsym.phi(0.0, 3.0) == pytest.approx(1 / math.tanh(1), rel=1e-15)
    assert fxtsym.h(0.0, 3.0) == 1.0
    assert fxtsym.tau(0.0, 3.0) == 0.0
    assert fxtsym.tau(1.0, 3.0) == pytest.approx(1.0, rel=1e-15)


def test_shapes_and_scalars():
    assert fxtsym.tau(0.5, 3).shape == ()
    a = np.linspace(-1, 1, 12).reshape(3, 4)
    assert fxtsym.phi(a, 3).shape == (3, 4)
    assert fxtsym.h([], 3).shape == (0,)


@settings(max_examples=400, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False), st.sampled_from([1.0, 2.0, 3.0, 7.5]))
def test_finite_for_every_finite_double(x, lam):
    for f in FUNCS.values():
        assert np.isfinite(f(x, lam))


def test_saturation_of_unrepresentable_values():
    # tau(1e300) ~ 1e300^2.19 exceeds DBL_MAX: documented saturation at +-DBL_MAX, never inf
    assert fxtsym.tau(1e300, 3.0) == np.finfo(float).max
    assert fxtsym.tau(-1e300, 3.0) == -np.finfo(float).max
    assert fxtsym.h(1e200, 3.0) == np.finfo(float).max


@pytest.mark.parametrize("bad", [0, -1, float("nan"), float("inf"), "abc", None])
def test_bad_lambda_is_refused(bad):
    with pytest.raises(InputError, match="lam"):
        fxtsym.tau(1.0, bad)


def test_nonfinite_x_is_refused():
    with pytest.raises(InputError, match="finite"):
        fxtsym.phi([1.0, float("nan")], 3.0)
