"""Exact (SymPy) identities of the scalar building blocks."""
import pytest
import sympy as sp

from fxtsym.core import scalar as S

x = sp.Symbol("x", positive=True)
lam = sp.Symbol("lambda", positive=True)
T1 = sp.tanh(1)


def _zero(expr):
    return sp.simplify(sp.powsimp(sp.expand_power_base(sp.expand(expr), force=True), force=True)) == 0


def test_tau_is_the_reconstructed_printed_shape_of_5():
    # (5) as printed, with the garbled factor read as the exponent 1/2 (1 - 2 tanh(x^2)/tanh(1))
    printed = sp.tanh(sp.sqrt(x)) / T1 * x ** (sp.Rational(1, 2) * (1 - 2 * sp.tanh(x**2) / T1) + lam * sp.tanh(x**2))
    assert _zero(S.tau(x, lam) - printed)


@pytest.mark.slow
def test_phi_is_exact_derivative_of_tau_symbolically():
    """Slow (about 15 s, 20 s under load): SymPy simplifies d tau/dx - phi to 0 symbolically."""
    assert sp.simplify(sp.diff(S.tau(x, lam), x) - S.phi(x, lam)) == 0


def test_phi_equals_11_as_printed():
    tau = S.tau(x, lam)
    printed = (tau / (2 * x)
               + x ** (((lam * T1 - 1) / T1) * sp.tanh(x**2)) / (2 * T1 * sp.cosh(sp.sqrt(x)) ** 2)
               + tau * (lam * T1 - 1) * (2 * x**2 * sp.log(x) + sp.tanh(x**2) * sp.cosh(x**2) ** 2)
               / (x * T1 * sp.cosh(x**2) ** 2))
    assert _zero(S.phi(x, lam) - printed)


@pytest.mark.slow
def test_negative_axis_odd_even():
    """Slow (about 20 s): SymPy proves tau odd and phi even on the negative axis."""
    # tau is odd and phi even: check the definitions on x < 0 against x > 0
    y = sp.Symbol("y", negative=True)
    assert sp.simplify(S.tau(y, lam) + S.tau(-y, lam)) == 0
    assert sp.simplify(S.phi(y, lam) - S.phi(-y, lam)) == 0
    assert sp.simplify(sp.diff(S.tau(y, lam), y) - S.phi(y, lam)) == 0


def test_removable_singularities_limits():
    L = sp.Integer(3)
    assert sp.limit(S.phi(x, L), x, 0, "+") == 1 / T1
    assert sp.limit(S.tau_over_x(x, L), x, 0, "+") == 1 / T1
    assert sp.limit(S.h(x, L), x, 0, "+") == 1
    z = sp.Symbol("z", real=True)
    assert sp.limit(S.sig(z, L), z, 0, "+") == 1
    assert sp.limit(S.sig(z, L), z, 0, "-") == -1
    assert S.sig(sp.Integer(0), L) == 0        # sign(0) h(0) = 0 * 1


def test_tau_normalisation():
    assert sp.simplify(S.tau(sp.Integer(1), lam) - 1) == 0
    assert sp.simplify(S.tau(sp.Integer(-1), lam) + 1) == 0


def test_beta_derivative():
    t, bm, bM, lb = sp.symbols("t beta_m beta_M lambda_beta", positive=True)
    b = S.beta(t, bm, bM, lb)
    paper = (bM - bm) * (1 - sp.exp(-lb * t)) + bm            # (15)
    assert sp.simplify(b - paper) == 0
    assert sp.simplify(sp.diff(b, t) - S.beta_dot(t, bm, bM, lb)) == 0
    assert b.subs(t, 0) == bm
