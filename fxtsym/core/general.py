"""Section II.B: fixed-time control of the second-order uncertain system (12)-(13).

    x1' = x2 + d1                          (12)
    x2' = f(x) + g(x) u + d2               (13)

The user supplies f and g, either as SymPy expressions in the symbols ``x1`` and ``x2``
(:meth:`Plant.from_sympy`, the preferred form: g != 0 can then be proved) or as Python
callables that map CasADi SX ``(x1, x2)`` to an SX scalar (:class:`Plant`).

Symbols: ``x1_dot`` is the measured or estimated derivative of x1 (it contains d1, so it
is not x2; Remark 2.1), ``t`` is the time since t_0, and the gains are those of
:class:`SlidingGains`.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field, fields
from typing import Callable

import casadi as ca
import numpy as np
import sympy as sp
from flint import arb, ctx as flint_ctx

from . import scalar as S
from .errors import InputError, PlantError
from .expressions import sympy_to_casadi
from .intervals import UnsupportedExpression, compile_arb

__all__ = ["SlidingGains", "Plant", "Shaping", "sliding_variable", "law20", "sliding_variable_function", "control_law_function"]


@dataclass(frozen=True)
class SlidingGains:
    """Gains of (14), (15), (20), (21).

    k_s, k_s1    gains of the reaching law in (20)
    lambda_s     exponent gain of h in (21)
    lambda_x1    exponent gain of tau in the sliding variable (14)
    beta_m, beta_M, lambda_beta
                 the time-varying gain beta(t) of (15): it rises from beta_m to beta_M
                 at rate lambda_beta (1/s)
    """

    k_s: float
    k_s1: float
    lambda_s: float
    lambda_x1: float
    beta_m: float
    beta_M: float
    lambda_beta: float

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v <= 0:
                raise InputError(f"{f.name}={v!r} breaks the rule: must be a positive finite number")

    def as_dict(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Plant:
    """A plant of the form (12)-(13) with user-supplied f(x) and g(x).

    ``f`` and ``g`` map CasADi symbols (x1, x2) to SX scalars.  ``g_proof`` records how
    g(x) != 0 was established: "proved" (SymPy, for all x), "interval" (proved on the box
    [-sample_box, sample_box]^2 by interval arithmetic, nothing said outside it), "sampled" (no zero
    found on a grid and by local minimisation of |g| from it; evidence, not a proof; callables and
    expressions without an interval translation) or "constant".
    """

    f: Callable
    g: Callable
    name: str = "plant"
    g_proof: str = "sampled"
    f_sym: object = field(default=None, compare=False)
    g_sym: object = field(default=None, compare=False)

    X1 = sp.Symbol("x1", real=True)
    X2 = sp.Symbol("x2", real=True)

    @classmethod
    def from_sympy(cls, f_expr, g_expr, name: str = "plant", sample_box: float = 10.0):
        """Build a plant from SymPy expressions in ``Plant.X1``, ``Plant.X2`` (or any symbols named x1, x2)."""
        f_expr, g_expr = sp.sympify(f_expr), sp.sympify(g_expr)
        subs = {}
        for s in (f_expr.free_symbols | g_expr.free_symbols):
            if s.name == "x1":
                subs[s] = cls.X1
            elif s.name == "x2":
                subs[s] = cls.X2
            else:
                raise PlantError(f"{name}: symbol {s.name!r} in f or g; only x1 and x2 are allowed")
        f_expr, g_expr = f_expr.subs(subs), g_expr.subs(subs)
        proof = _prove_g_nonzero(g_expr, name, sample_box)
        xs = (cls.X1, cls.X2)
        return cls(
            f=lambda a, b: sympy_to_casadi(f_expr, xs, (a, b)),
            g=lambda a, b: sympy_to_casadi(g_expr, xs, (a, b)),
            name=name, g_proof=proof, f_sym=f_expr, g_sym=g_expr,
        )

    def __post_init__(self):
        if self.f_sym is None:  # callables: g != 0 can only be sampled
            object.__setattr__(self, "g_proof", _sample_g_nonzero(self.g, self.name, 10.0))


def _prove_g_nonzero(g_expr, name, box):
    if not g_expr.free_symbols:
        val = float(g_expr)
        if val == 0 or not math.isfinite(val):
            raise PlantError(f"{name}: g(x) = {val!r} breaks the rule g(x) != 0 for all x (Section II.B)")
        return "constant"
    if g_expr.is_positive or g_expr.is_negative:
        return "proved"
    free = sorted(g_expr.free_symbols, key=lambda s: s.name)
    if len(free) == 1:
        try:
            zeros = sp.solveset(g_expr, free[0], sp.Reals)
        except (NotImplementedError, ValueError, TypeError):
            zeros = None
        if zeros is sp.S.EmptySet:
            return "proved"
        if isinstance(zeros, sp.FiniteSet) or (zeros is not None and isinstance(zeros, (sp.Union, sp.ImageSet))):
            pt = next(iter(zeros)) if isinstance(zeros, sp.FiniteSet) else zeros
            raise PlantError(f"{name}: g(x) = {g_expr} vanishes at {free[0].name} in {pt}; "
                             f"(13) needs g(x) != 0 for all x")
    try:
        return _interval_g_nonzero(g_expr, name, box)
    except UnsupportedExpression:
        xs = (Plant.X1, Plant.X2)
        return _sample_g_nonzero(lambda a, b: sympy_to_casadi(g_expr, xs, (a, b)), name, box)


def _refuse(name, a, b, why="changes sign or vanishes near"):
    return PlantError(f"{name}: g(x) {why} x = ({a:g}, {b:g}); (13) needs g(x) != 0 for all x")


def _interval_g_nonzero(g_expr, name, box, max_boxes=20_000, prec=64):
    """g != 0 on the box [-box, box]^2, *proved* by branch and bound on arb enclosures of g (``"interval"``).

    Each box's natural interval extension of g (:func:`fxtsym.core.intervals.compile_arb`) either has the sign
    of g at the box's centre on the whole box, or the box is bisected along its longer side (best first: the
    box where g may reach furthest to the other sign).  A box centre where g has the other sign, is 0 or is undefined refutes g != 0 (PlantError
    naming the point); so does a zero that cannot be excluded down to boxes of relative width 1e-9 or within
    ``max_boxes`` enclosures (|g| is then too small there for the division by g in (20) anyway).  Nothing is
    said outside the box.  Raises UnsupportedExpression for an operation without an arb translation.
    """
    f = compile_arb(g_expr, (Plant.X1, Plant.X2))
    old = flint_ctx.prec
    flint_ctx.prec = prec
    try:
        def centre(a0, a1, b0, b1):
            ma, mb = 0.5 * (a0 + a1), 0.5 * (b0 + b1)
            v = f(arb(ma), arb(mb))
            if not v.is_finite():
                raise _refuse(name, ma, mb, "is not finite (or not defined) at")
            if not (v > 0 or v < 0):
                raise _refuse(name, ma, mb, "vanishes (to working precision) at")
            return 1 if v > 0 else -1

        B = float(box)
        ref = centre(-B, B, -B, B)
        # best first: the box where ref * g may be most negative is refined first, so that a region of the
        # other sign is found (and named) before the search gives up near a zero
        heap = [(-math.inf, 0, (-B, B, -B, B))]
        n = 0
        while heap:
            _, _, (a0, a1, b0, b1) = heapq.heappop(heap)
            n += 1
            G = ref * f(arb.union(arb(a0), arb(a1)), arb.union(arb(b0), arb(b1)))
            if G.is_finite() and G > 0:
                continue
            if centre(a0, a1, b0, b1) != ref:
                raise _refuse(name, 0.5 * (a0 + a1), 0.5 * (b0 + b1))
            if n >= max_boxes or max(a1 - a0, b1 - b0) < 1e-9 * B:
                raise _refuse(name, 0.5 * (a0 + a1), 0.5 * (b0 + b1),
                              "could not be proved nonzero (|g| too close to 0) near")
            key = float(G.lower()) if G.is_finite() else -math.inf
            ma, mb = 0.5 * (a0 + a1), 0.5 * (b0 + b1)
            kids = [(a0, ma, b0, b1), (ma, a1, b0, b1)] if a1 - a0 >= b1 - b0 else [(a0, a1, b0, mb), (a0, a1, mb, b1)]
            for k in kids:
                heapq.heappush(heap, (key, n * 2 + len(heap), k))
        return "interval"
    finally:
        flint_ctx.prec = old


def _sample_g_nonzero(g, name, box, n=81, refine=16):
    """No zero of g found on the box [-box, box]^2 (``"sampled"``: evidence, not a proof): g on an n x n grid has
    one sign, and so does every local minimum of sign(g) g reached by L-BFGS-B from the ``refine`` grid points
    where sign(g) g is smallest (a zero between grid points, e.g. two close roots, shows there)."""
    a, b = ca.SX.sym("x1"), ca.SX.sym("x2")
    gx = g(a, b)
    fn = ca.Function("g", [a, b], [gx])
    grid = np.linspace(-box, box, n)
    X1, X2 = np.meshgrid(grid, grid)
    vals = np.asarray(fn(X1.reshape(1, -1), X2.reshape(1, -1))).ravel()
    if not np.all(np.isfinite(vals)):
        i = int(np.flatnonzero(~np.isfinite(vals))[0])
        raise PlantError(f"{name}: g(x) is not finite at x = ({X1.flat[i]:g}, {X2.flat[i]:g})")
    signs = np.sign(vals)
    if np.any(signs == 0) or np.any(signs != signs[0]):
        i = int(np.flatnonzero(signs != signs[0])[0]) if np.any(signs != signs[0]) else int(np.flatnonzero(signs == 0)[0])
        raise _refuse(name, X1.flat[i], X2.flat[i])
    if vals.size and np.all(vals == vals[0]):
        return "constant"
    from scipy.optimize import minimize
    s0 = float(signs[0])
    jac = ca.Function("dg", [a, b], [ca.gradient(gx, ca.vertcat(a, b))])
    obj = lambda z: s0 * float(fn(z[0], z[1]))
    grad = lambda z: s0 * np.asarray(jac(z[0], z[1]), dtype=float).ravel()
    for i in np.argsort(s0 * vals)[:refine]:
        res = minimize(obj, [X1.flat[i], X2.flat[i]], jac=grad, method="L-BFGS-B", bounds=[(-box, box)] * 2)
        if not np.isfinite(res.fun) or res.fun <= 0:
            raise _refuse(name, res.x[0], res.x[1])
    return "sampled"


def sliding_variable(x1, x1_dot, t, gains: SlidingGains, B=S.CASADI_DOUBLE):
    """s = x1' + beta(t) tau(x1, lambda_x1), eq. (14), with beta of (15)."""
    b = S.beta(t, gains.beta_m, gains.beta_M, gains.lambda_beta, B)
    return x1_dot + b * S.tau(x1, gains.lambda_x1, B)


@dataclass(frozen=True)
class Shaping:
    """Substitutions that turn (20) into a bounded, continuous law (the practical variant; not in the paper).

    ``surface(x1) -> (sigma, sigma')``  replaces (tau(x1, lambda_x1), phi_lambda_x1(x1)) in (14) and (20):
                                        the sliding variable becomes s = x1' + beta sigma(x1), and (20)
                                        keeps cancelling its derivative with sigma' in place of phi
    ``switch(s)``                       replaces sign(s) (e.g. a boundary layer sat(s/eps))
    ``h_arg(s)``                        the argument given to h of (21) (e.g. s clipped to a cap)
    ``reach(x1)``                       the factor of beta k_s1 sign(s) in (20) in place of sigma' (None:
                                        sigma'); the fixed-time variant keeps phi_lambda_x1 there
    """

    surface: Callable
    switch: Callable
    h_arg: Callable
    reach: Callable | None = None


def law20(f_val, g_val, x1, x1_dot, t, gains: SlidingGains, B=S.CASADI_DOUBLE, shaping: Shaping | None = None):
    """The control law (20) and the sliding variable (14).

    u = -g^{-1} [ f + k_s sign(s) h(s) + beta phi_{lambda_x1}(x1) (x1' + k_s1 sign(s)) + beta' tau(x1, lambda_x1) ]

    ``f_val`` and ``g_val`` are f(x) and g(x) already evaluated (so that time-varying
    known terms, as in the quadrotor error system (43), fit the same law).  ``shaping``
    (:class:`Shaping`) gives the practical variant; None is the paper's law exactly.
    Returns (u, s).
    """
    b = S.beta(t, gains.beta_m, gains.beta_M, gains.lambda_beta, B)
    bd = S.beta_dot(t, gains.beta_m, gains.beta_M, gains.lambda_beta, B)
    if shaping is None:
        tau1 = S.tau(x1, gains.lambda_x1, B)
        s = x1_dot + b * tau1
        sg = B.sign(s)
        bracket = (f_val + gains.k_s * sg * S.h(s, gains.lambda_s, B)
                   + b * S.phi(x1, gains.lambda_x1, B) * (x1_dot + gains.k_s1 * sg) + bd * tau1)
        return -bracket / g_val, s
    sigma, dsigma = shaping.surface(x1)
    s = x1_dot + b * sigma
    sg = shaping.switch(s)
    if shaping.reach is None:
        bracket = (f_val + gains.k_s * sg * S.h(shaping.h_arg(s), gains.lambda_s, B)
                   + b * dsigma * (x1_dot + gains.k_s1 * sg) + bd * sigma)
    else:
        bracket = (f_val + gains.k_s * sg * S.h(shaping.h_arg(s), gains.lambda_s, B)
                   + b * (dsigma * x1_dot + shaping.reach(x1) * gains.k_s1 * sg) + bd * sigma)
    return -bracket / g_val, s


_GAIN_NAMES = [f.name for f in fields(SlidingGains)]


class _SymGains:
    """SlidingGains-like holder of CasADi symbols (gains as Function inputs)."""

    def __init__(self):
        for n in _GAIN_NAMES:
            setattr(self, n, ca.SX.sym(n))

    def syms(self):
        return [getattr(self, n) for n in _GAIN_NAMES]


def sliding_variable_function(B=S.CASADI_DOUBLE) -> ca.Function:
    """CasADi Function ``sliding_variable_14(x1, x1_dot, t, <gains>) -> s``."""
    x1, x1d, t = ca.SX.sym("x1"), ca.SX.sym("x1_dot"), ca.SX.sym("t")
    G = _SymGains()
    names = ["lambda_x1", "beta_m", "beta_M", "lambda_beta"]
    s = sliding_variable(x1, x1d, t, G, B)
    return ca.Function("sliding_variable_14", [x1, x1d, t] + [getattr(G, n) for n in names], [s],
                       ["x1", "x1_dot", "t"] + names, ["s"])


def control_law_function(plant: Plant, B=S.CASADI_DOUBLE) -> ca.Function:
    """CasADi Function ``<plant>_law_20(x1, x2, x1_dot, t, <gains>) -> (u, s)`` for a user plant."""
    x1, x2, x1d, t = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("x1_dot"), ca.SX.sym("t")
    G = _SymGains()
    u, s = law20(plant.f(x1, x2), plant.g(x1, x2), x1, x1d, t, G, B)
    return ca.Function(f"{plant.name}_law_20", [x1, x2, x1d, t] + G.syms(), [u, s],
                       ["x1", "x2", "x1_dot", "t"] + _GAIN_NAMES, ["u", "s"])
