"""Zero tests for SymPy expressions too large for simplify(): evaluate at random points, at 50 digits.

The expression is built symbolically (exact derivatives); only the final "is it zero" is decided by
evaluation at many random points, where a nonzero analytic residual would show up as O(1).
"""
import random

import mpmath as mp
import sympy as sp


def is_zero(expr, n=12, seed=0, tol=1e-35, positive=(), sign=None):
    expr = sp.sympify(expr)
    syms = sorted(expr.free_symbols, key=lambda s: s.name)
    rnd = random.Random(seed)
    f = sp.lambdify(syms, expr, "mpmath")
    worst = mp.mpf(0)
    with mp.workdps(50):
        for _ in range(n):
            vals = []
            for s in syms:
                v = mp.mpf(rnd.uniform(0.05, 2.0))
                if not (s.is_positive or s.name in positive) and rnd.random() < 0.5:
                    v = -v
                vals.append(v)
            r = abs(f(*vals))
            worst = max(worst, r)
    return worst < tol, worst
