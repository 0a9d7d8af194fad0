"""SymPy expressions compiled to functions on arb balls (python-flint ball arithmetic, outward rounding).

:func:`compile_arb` turns an expression in a few symbols into a function of as many arb balls whose
result is *proved* to contain the expression's values on those balls (the natural interval
extension).  Constants are exact: rationals and the exact binary value of a SymPy Float become arb
balls of that number; pi and e are arb constants.  Anything without a rigorous arb translation
raises :class:`UnsupportedExpression`.

Used by the plant check of Section II.B (g(x) != 0 on a box, :mod:`fxtsym.core.general`) and by the
disturbance bounds of :mod:`fxtsym.verification.bounds`.
"""
from __future__ import annotations

import sympy as sp
from flint import arb, fmpq

__all__ = ["UnsupportedExpression", "compile_arb"]


class UnsupportedExpression(ValueError):
    """The expression uses an operation that has no rigorous arb translation here."""


def _const(e):
    if e.is_Integer:
        return lambda *a: arb(int(e))
    if e.is_Rational:
        q = fmpq(int(e.p), int(e.q))
        return lambda *a: arb(q)
    if e.is_Float:
        r = sp.Rational(e)            # the exact binary value of the Float
        q = fmpq(int(r.p), int(r.q))
        return lambda *a: arb(q)
    if e is sp.pi:
        return lambda *a: arb.pi()
    if e is sp.E:
        return lambda *a: arb.const_e()
    raise UnsupportedExpression(f"constant {e!r}")


_UNARY = {
    sp.sin: lambda a: a.sin(),
    sp.cos: lambda a: a.cos(),
    sp.tan: lambda a: a.tan(),
    sp.exp: lambda a: a.exp(),
    sp.log: lambda a: a.log(),
    sp.tanh: lambda a: a.tanh(),
    sp.sinh: lambda a: a.sinh(),
    sp.cosh: lambda a: a.cosh(),
    sp.atan: lambda a: a.atan(),
    sp.Abs: lambda a: abs(a),
    sp.sign: lambda a: a.sgn(),
}


def compile_arb(expr, syms):
    """A function ``f(*balls) -> arb`` enclosing ``expr`` (SymPy, in the symbols ``syms``) on the given balls."""
    expr = sp.sympify(expr)
    syms = tuple(syms)
    index = {s: i for i, s in enumerate(syms)}

    def build(e):
        if e in index:
            i = index[e]
            return lambda *a: a[i]
        if e.is_Number or e in (sp.pi, sp.E):
            return _const(e)
        if e.free_symbols - set(syms):
            raise UnsupportedExpression(f"symbols {sorted(map(str, e.free_symbols - set(syms)))} besides "
                                        f"{', '.join(map(str, syms))}")
        if e.is_Add or e.is_Mul:
            fs = [build(a) for a in e.args]
            add = e.is_Add

            def fold(*a, fs=fs, add=add):
                s = fs[0](*a)
                for f in fs[1:]:
                    s = s + f(*a) if add else s * f(*a)
                return s
            return fold
        if e.is_Pow:
            b, x = e.args
            fb = build(b)
            if x.is_Integer:
                n = int(x)
                if n >= 0:
                    return lambda *a: fb(*a) ** n
                return lambda *a: 1 / (fb(*a) ** (-n))
            if x.is_Rational and x.q <= 64:
                p, q = int(x.p), int(x.q)
                root = (lambda v: v.sqrt()) if q == 2 else (lambda v: v.root(q))
                if p >= 0:
                    return lambda *a: root(fb(*a)) ** p
                return lambda *a: 1 / (root(fb(*a)) ** (-p))
            fx = build(x)                                        # (SymPy writes E**x as exp(x))
            return lambda *a: (fx(*a) * fb(*a).log()).exp()      # b > 0 required (nan otherwise)
        fn = _UNARY.get(e.func)
        if fn is not None and len(e.args) == 1:
            fa = build(e.args[0])
            return lambda *a: fn(fa(*a))
        raise UnsupportedExpression(f"operation {e.func.__name__} in {e}")

    return build(expr)
