r"""Rigorous enclosures of sup |f(t)| over a time horizon, for SymPy expressions in t.

The scenario's signals (trajectory, disturbances) are SymPy expressions in ``t``
(:data:`fxtsym.scenarios.T`).  :func:`sup_abs` returns an interval ``[lower, upper]`` that is
*proved* to contain ``sup_{0 <= t <= H} |f(t)|``:

* the expression (and its exact SymPy derivative) is compiled to a function on arb balls
  (python-flint ball arithmetic, outward rounding), :func:`compile_arb`;
* ``[0, H]`` is covered by boxes whose endpoints are binary64 numbers; on a box X the range of
  f is enclosed by the natural interval extension f(X) and by the mean-value form
  f(m) + f'(X)(X - m), and the tighter upper end of |.| is used (both are sound);
* ``upper`` = the largest box upper bound, ``lower`` = the largest proved lower bound of
  |f(m)| at a box midpoint m (a value attained, so sup >= lower); boxes whose upper bound
  exceeds ``lower`` by more than the tolerance are bisected (best first) until
  ``upper - lower <= rtol * max(lower, atol/rtol)`` or the budget of box evaluations is spent
  (then the enclosure is still valid, only wider, and ``converged`` is False).

Constants are exact: the scenario loader parses numbers as rationals, which become arb balls
of the exact rational; pi and e are arb constants.  Anything the compiler does not know
raises :class:`UnsupportedExpression` (the caller then falls back to an estimate and says so).
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import sympy as sp
from flint import arb

from ..core.intervals import UnsupportedExpression, compile_arb as _compile
from .checker import arb_precision

__all__ = ["UnsupportedExpression", "compile_arb", "Enclosure", "sup_abs"]


def compile_arb(expr, sym):
    """A function arb -> arb enclosing ``expr`` (a SymPy expression in ``sym``) on a ball
    (:func:`fxtsym.core.intervals.compile_arb`).

    The ball passed for ``sym`` is the time box; its negative part is discarded (time is >= 0
    on every horizon used here), so sqrt(t), log(t) are not spoiled by outward rounding at 0.
    """
    f = _compile(expr, (sym,))

    def call(t: arb) -> arb:
        return f(t.nonnegative_part())
    return call


@dataclass(frozen=True)
class Enclosure:
    """``lower <= sup_{[0, H]} |f| <= upper``, proved; ``argmax`` is where ``lower`` was attained."""

    lower: float
    upper: float
    argmax: float
    boxes: int
    evaluations: int
    converged: bool

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _up(x: arb) -> float:
    v = float(x.upper())
    return math.nextafter(v, math.inf) if math.isfinite(v) else math.inf


def _down(x: arb) -> float:
    v = float(x.lower())
    return math.nextafter(v, -math.inf) if math.isfinite(v) else -math.inf


def _box(lo: float, hi: float) -> arb:
    return arb.union(arb(lo), arb(hi))


def sup_abs(expr, sym, horizon: float, *, rtol: float = 1e-10, atol: float = 1e-14,
            n0: int = 64, max_evals: int = 40_000, prec: int = 64) -> Enclosure:
    """Proved enclosure of sup_{0 <= t <= horizon} |expr(t)| (see the module docstring).

    ``upper`` is rounded up to the next binary64 number above the arb bound, so a disturbance
    bound ``delta = upper`` satisfies ``|d(t)| < delta`` strictly, as Section II requires.
    Raises :class:`UnsupportedExpression` if the expression cannot be compiled.
    """
    H = float(horizon)
    if not (math.isfinite(H) and H > 0):
        raise ValueError(f"horizon={horizon!r} must be a positive finite number")
    expr = sp.sympify(expr)
    f = compile_arb(expr, sym)
    try:
        df = compile_arb(sp.diff(expr, sym), sym)
    except UnsupportedExpression:       # no derivative enclosure: natural extension only
        df = None
    with arb_precision(prec):
        n_eval = 0

        def upper_on(lo, hi):
            nonlocal n_eval
            n_eval += 1
            X = _box(lo, hi)
            ub = math.inf
            nat = f(X)
            if nat.is_finite():
                ub = _up(abs(nat))
            m = 0.5 * (lo + hi)
            d = df(X) if df is not None else arb.nan()
            if d.is_finite():
                mv = f(arb(m)) + d * (X - m)
                if mv.is_finite():
                    ub = min(ub, _up(abs(mv)))
            return ub

        def lower_at(t):
            v = f(arb(t))
            return _down(abs(v)) if v.is_finite() else -math.inf

        best, arg = -math.inf, 0.0
        for t in (0.0, H):
            v = lower_at(t)
            if v > best:
                best, arg = v, t
        edges = [H * k / n0 for k in range(n0)] + [H]
        heap = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            ub = upper_on(lo, hi)
            heapq.heappush(heap, (-ub, lo, hi))
            m = 0.5 * (lo + hi)
            v = lower_at(m)
            if v > best:
                best, arg = v, m
        converged = False
        while heap:
            ub = -heap[0][0]
            if ub - best <= rtol * max(best, atol / rtol):
                converged = True
                break
            if n_eval >= max_evals:
                break
            _, lo, hi = heapq.heappop(heap)
            m = 0.5 * (lo + hi)
            if not (lo < m < hi):           # cannot split further: keep the box as is
                heapq.heappush(heap, (-ub, lo, hi))
                break
            for a, b in ((lo, m), (m, hi)):
                heapq.heappush(heap, (-upper_on(a, b), a, b))
                c = 0.5 * (a + b)
                v = lower_at(c)
                if v > best:
                    best, arg = v, c
            v = lower_at(m)
            if v > best:
                best, arg = v, m
        upper = -heap[0][0] if heap else best
        lower = max(best, 0.0)
        return Enclosure(lower=lower, upper=max(upper, lower), argmax=arg, boxes=len(heap),
                         evaluations=n_eval, converged=converged)
