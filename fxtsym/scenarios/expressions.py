"""The time signals of a scenario: a bounded expression language in t, parsed without eval, checked once.

Grammar (Python syntax over the characters ``[0-9A-Za-z_+-*/(). ]``, parsed by :mod:`ast`, never
evaluated): numbers (decimal, exact), ``t``,
``pi``, ``e``, the operators ``+ - * / **`` and parentheses, and the one-argument functions of
:data:`FUNCS`.  Everything else (attribute access such as ``t.exp``, subscripts, keywords, other
names, strings, complex numbers) is refused.  Bounds, so that no expression can exhaust time or
memory: at most :data:`MAX_CHARS` characters, :data:`MAX_NODES` syntax nodes, functions nested at
most :data:`MAX_DEPTH` deep; an exponent is a constant of magnitude at most :data:`MAX_EXPONENT` and powers
nest at most :data:`MAX_POWER_NESTING` deep (no towers); a number literal is finite in binary64
and at most :data:`MAX_LITERAL` in magnitude (``1e999`` is refused).

:func:`check_signal` then checks what the pipeline will need: the derivatives it takes (v_d and
a_d from p_d, d1' from d1, psi_d' from psi_d) exist in closed form, with no DiracDelta,
Heaviside or sign (``abs(t - 1)`` in p_d is refused); and the expression and those derivatives
are real, finite and at most :data:`MAX_MAGNITUDE` in magnitude on a grid of the horizon.

Errors are :class:`ExpressionError` with the rule broken; the loader adds the file and the key.
"""
from __future__ import annotations

import ast
import re

import numpy as np
import sympy as sp

#: the time symbol of scenario expressions (re-exported by :mod:`.model`)
T = sp.Symbol("t", real=True)

__all__ = ["ExpressionError", "parse", "check_signal", "FUNCS", "MAX_CHARS", "MAX_NODES", "MAX_DEPTH",
           "MAX_EXPONENT", "MAX_POWER_NESTING", "MAX_LITERAL", "MAX_MAGNITUDE", "GRID_POINTS"]

FUNCS = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt,
         "tanh": sp.tanh, "sinh": sp.sinh, "cosh": sp.cosh, "atan": sp.atan, "abs": sp.Abs}
CONSTS = {"pi": sp.pi, "e": sp.E, "t": T}

MAX_CHARS = 1000
MAX_NODES = 300
MAX_DEPTH = 20
MAX_EXPONENT = 64
MAX_POWER_NESTING = 2
MAX_LITERAL = 1e15
#: bound of |signal| and of its derivatives over the horizon
MAX_MAGNITUDE = 1e6
#: samples of the horizon in the numeric check
GRID_POINTS = 2001

_CHARS = re.compile(r"^[0-9A-Za-z_+\-*/(). ]*$")
_DECIMAL = re.compile(r"^(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_FORBIDDEN_ATOMS = (sp.DiracDelta, sp.Heaviside, sp.sign, sp.Derivative, sp.Subs, sp.Piecewise)


class ExpressionError(ValueError):
    """An expression breaks a rule; the message is the rule (the loader names file and key)."""


def _literal(node, text):
    seg = ast.get_source_segment(text, node) or ""
    seg = seg.strip()
    if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
        raise ExpressionError(f"{seg or node.value!r} is not a real number literal")
    if not _DECIMAL.match(seg):
        raise ExpressionError(f"number {seg!r}: only decimal numbers (like 2, 0.5, 1e-3) are allowed")
    v = float(seg)
    if not np.isfinite(v):
        raise ExpressionError(f"number {seg!r} is not finite in binary64")
    if abs(v) > MAX_LITERAL:
        raise ExpressionError(f"number {seg!r} exceeds {MAX_LITERAL:g} in magnitude")
    return sp.Rational(seg)


def parse(text) -> sp.Expr:
    """A SymPy expression in :data:`~fxtsym.scenarios.model.T` from ``text``, or ExpressionError."""
    if not isinstance(text, str):
        raise ExpressionError(f"must be an expression string in t, got {text!r}")
    if len(text) > MAX_CHARS:
        raise ExpressionError(f"expression of {len(text)} characters; at most {MAX_CHARS}")
    if not text.strip():
        raise ExpressionError("expression is empty")
    if not _CHARS.match(text) or "__" in text:
        raise ExpressionError(f"expression {_short(text)} has characters outside [0-9A-Za-z_+-*/(). ] (or '__')")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        raise ExpressionError(f"cannot parse expression {text!r}: {exc.__class__.__name__}") from None
    src = text.strip()
    count = [0]

    def build(node, depth, pows):
        count[0] += 1
        if count[0] > MAX_NODES:
            raise ExpressionError(f"expression {_short(text)} has more than {MAX_NODES} terms and operations")
        if depth > MAX_DEPTH:
            raise ExpressionError(f"expression {_short(text)} nests functions deeper than {MAX_DEPTH}")
        if isinstance(node, ast.Constant):
            return _literal(node, src)
        if isinstance(node, ast.Name):
            if node.id in CONSTS:
                return CONSTS[node.id]
            raise ExpressionError(f"unknown name {node.id!r} in {_short(text)} (allowed: t, pi, e, "
                                  f"{', '.join(sorted(FUNCS))})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = build(node.operand, depth, pows)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
            a, b = build(node.left, depth, pows), build(node.right, depth, pows)
            if isinstance(node.op, ast.Add):
                return a + b
            if isinstance(node.op, ast.Sub):
                return a - b
            if isinstance(node.op, ast.Mult):
                return a * b
            if b == 0:
                raise ExpressionError(f"division by zero in {_short(text)}")
            return a / b
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            if pows >= MAX_POWER_NESTING:
                raise ExpressionError(f"powers nest more than {MAX_POWER_NESTING} deep in {_short(text)}")
            ex = build(node.right, depth, MAX_POWER_NESTING)          # no power inside an exponent
            if ex.free_symbols or not ex.is_Rational:
                raise ExpressionError(f"exponent {ast.get_source_segment(src, node.right)!r} in {_short(text)}: "
                                      f"an exponent must be a constant number (write exp(y*log(x)) for x**y)")
            if abs(ex) > MAX_EXPONENT:
                raise ExpressionError(f"exponent {ex} in {_short(text)} exceeds {MAX_EXPONENT} in magnitude")
            base = build(node.left, depth, pows + 1)
            if base == 0 and ex < 0:
                raise ExpressionError(f"0 to a negative power in {_short(text)}")
            return base ** ex
        if isinstance(node, ast.Call):
            if isinstance(node.func, ast.Attribute):
                raise ExpressionError(f"attribute access {ast.get_source_segment(src, node.func)!r} in {_short(text)} "
                                      f"is not allowed (write exp(t), not t.exp())")
            name = node.func.id if isinstance(node.func, ast.Name) else None
            if name not in FUNCS:
                what = ast.get_source_segment(src, node.func) or "?"
                raise ExpressionError(f"unknown name {what!r} in {_short(text)} (allowed functions: "
                                      f"{', '.join(sorted(FUNCS))})")
            if len(node.args) != 1 or node.keywords or isinstance(node.args[0], ast.Starred):
                raise ExpressionError(f"{name}() takes exactly one argument, in {_short(text)}")
            return FUNCS[name](build(node.args[0], depth + 1, pows))
        if isinstance(node, ast.Attribute):
            raise ExpressionError(f"attribute access {ast.get_source_segment(src, node)!r} in {_short(text)} is not "
                                  f"allowed (write exp(t), not t.exp)")
        raise ExpressionError(f"{type(node).__name__} is not allowed in {_short(text)} (numbers, t, pi, e, "
                              f"+ - * / ** and the functions {', '.join(sorted(FUNCS))})")

    ex = build(tree.body, 0, 0)
    ex = sp.sympify(ex)
    if not isinstance(ex, sp.Expr) or ex.free_symbols - {T}:
        raise ExpressionError(f"expression {_short(text)} must depend on t only")
    if ex.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I):
        raise ExpressionError(f"expression {_short(text)} is not a finite real expression")
    return ex


def _short(text, n=60):
    text = str(text)
    return repr(text if len(text) <= n else text[:n] + "...")


def derivatives(ex, order):
    """(ex, ex', ..., ex^(order)) exactly; ExpressionError if one has no closed form without distributions."""
    out = [ex]
    for k in range(1, order + 1):
        d = sp.diff(out[-1], T)
        bad = [a for a in _FORBIDDEN_ATOMS if d.has(a)]
        if bad:
            name = bad[0].__name__
            raise ExpressionError(f"its derivative of order {k} contains {name} (the expression is not {order} times "
                                  f"differentiable, e.g. abs(t - 1) at t = 1); use a smooth expression")
        out.append(d)
    return tuple(out)


def check_signal(ex, order: int, horizon: float, what: str):
    """Check the signal and its first ``order`` derivatives (see the module docstring); ``what``
    names the derivatives in the messages, e.g. ("p_d", "v_d", "a_d")."""
    ds = derivatives(ex, order)
    ts = np.linspace(0.0, float(horizon), GRID_POINTS)
    for k, d in enumerate(ds):
        label = what[k] if k < len(what) else f"derivative {k}"
        if d.is_number:
            vals = np.full(ts.shape, complex(sp.N(d)))
        else:
            f = sp.lambdify(T, d, "numpy")
            with np.errstate(all="ignore"):
                try:
                    vals = np.broadcast_to(np.asarray(f(ts), dtype=complex), ts.shape)
                except (ValueError, TypeError, ZeroDivisionError, OverflowError, FloatingPointError):
                    vals = np.full(ts.shape, np.nan, dtype=complex)
        if not np.all(np.isfinite(vals)) or np.any(np.abs(vals.imag) > 0):
            i = int(np.flatnonzero(~np.isfinite(vals) | (np.abs(vals.imag) > 0))[0])
            raise ExpressionError(f"{label} is not real and finite for t in [0, {horizon:g}] s (at t = {ts[i]:.6g})")
        big = np.abs(vals.real)
        if big.max() > MAX_MAGNITUDE:
            i = int(np.argmax(big))
            raise ExpressionError(f"|{label}| reaches {big[i]:.3g} at t = {ts[i]:.6g} s; rule: at most "
                                  f"{MAX_MAGNITUDE:g} on [0, {horizon:g}] s")
    return ds
