"""fxtsym.core.intervals: arb enclosures of SymPy expressions contain the true values (mpmath, 40 digits)."""
import random

import mpmath as mp
import pytest
import sympy as sp
from flint import arb

from fxtsym.core.intervals import UnsupportedExpression, compile_arb

x, y = sp.symbols("x y", real=True)

EXPRS = [
    x**3 - 2 * x * y + sp.Rational(1, 3),
    sp.sin(x) * sp.cos(y) + sp.tan(x / 4),
    sp.exp(-x**2) / (1 + y**2) - sp.log(2 + x**2),
    sp.tanh(x * y) + sp.sinh(x / 3) - sp.cosh(y / 3) + sp.atan(x - y),
    sp.Abs(x - y) * sp.sign(x) + sp.sqrt(1 + x**2) + (2 + y**2) ** sp.Rational(-3, 2),
    (3 + x**2) ** (y / 5) + sp.E ** (x / 7) + sp.pi * y + sp.Float(0.1) * x - (1 + y**2) ** -2,
    (4 + x**4) ** sp.Rational(1, 3) - 1 / (1 + x**2),
]


def _mp(e):
    return sp.lambdify((x, y), e, "mpmath")


@pytest.mark.parametrize("expr", EXPRS)
def test_enclosures_contain_the_values_on_boxes_and_points(expr):
    f = compile_arb(expr, (x, y))
    ref = _mp(expr)
    rnd = random.Random(3)
    with mp.workdps(40):
        for _ in range(40):
            a, b = sorted(rnd.uniform(-3, 3) for _ in range(2))
            c, d = sorted(rnd.uniform(-3, 3) for _ in range(2))
            X, Y = arb.union(arb(a), arb(b)), arb.union(arb(c), arb(d))
            F = f(X, Y)
            for _ in range(5):
                px, py = rnd.uniform(a, b), rnd.uniform(c, d)
                v = ref(mp.mpf(px), mp.mpf(py))
                assert F.contains(arb(str(v))), (expr, px, py, v, F)
            # a point ball is tight (53-bit arb): radius and error a few units of 1e-16
            v = ref(mp.mpf(a), mp.mpf(c))
            P = f(arb(a), arb(c))
            assert P.rad() < 1e-13 * max(1.0, abs(float(v))) and abs(float(P.mid()) - float(v)) < 1e-13 * max(1, abs(float(v)))


def test_constants_are_exact():
    f = compile_arb(sp.Rational(1, 10) + 0 * x, (x,))
    v = f(arb(0))
    assert v.contains(arb(1) / 10) and v.rad() < 1e-16
    g = compile_arb(sp.Float(0.1) * x, (x,))
    assert g(arb(1)).mid() == arb(0.1).mid() and g(arb(1)).rad() == 0      # the exact binary value of 0.1
    h = compile_arb(sp.pi + sp.E + 0 * x, (x,))
    assert h(arb(0)).contains(arb.pi() + arb.const_e())


def test_unsupported_operations_and_symbols_are_refused():
    with pytest.raises(UnsupportedExpression, match="operation"):
        compile_arb(sp.gamma(x), (x,))
    with pytest.raises(UnsupportedExpression, match=r"symbols \['y'\] besides x$"):
        compile_arb(x + y, (x,))
    z = sp.Symbol("z")
    with pytest.raises(UnsupportedExpression, match=r"symbols \['z'\] besides x, y$"):
        compile_arb(x + y * z, (x, y))
    with pytest.raises(UnsupportedExpression, match="operation"):
        compile_arb(sp.Max(x, y), (x, y))
