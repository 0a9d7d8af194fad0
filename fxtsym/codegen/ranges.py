"""Which outputs of a generated kernel are finite for every finite input: interval analysis.

The C API checks that every output of a controller kernel is finite before it writes the state
(``FXT_ERR_NONFINITE_OUTPUT``, a safety net).  Many outputs cannot overflow at all: a time
clamped to [0, 1e9], an error clamped to the envelope, a copy of an input the API has checked.
:func:`output_ranges` proves this for each output element by interval arithmetic over the
kernel's SX algorithm (the instructions CasADi prints as C), and the C API then checks only
the outputs it could not bound (:func:`unbounded_outputs`).

The analysis follows the C the code generator emits (:mod:`.emit`), operation by operation:

* every value is a :class:`Range`: real bounds ``lo <= x <= hi`` (``-inf``/``inf`` when the
  value may be infinite) and ``nan``, True when the value may be NaN;
* the inputs are what the wrapper guarantees before it calls the kernel: finite (in
  ``[-MAX, MAX]`` of the precision), or a given range (``dt > 0``, a cached constant);
* ``+ - * /``, ``sqrt``: the exact real result of the operands' bounds, then widened outward
  by a relative 2^-16 and the smallest subnormal, which covers the rounding of the C (correctly
  rounded, < 2^-23 in float) and of the bound's own computation in Python doubles; a bound beyond
  ``MAX`` becomes infinite (the C would overflow);
* ``exp``, ``expm1``, ``log``, ``log1p``, ``tanh``, ``sin``, ``cos``: monotone (or bounded by 1)
  functions, the libm's results assumed within a few ulp (the same 2^-16 widening covers them);
* ``casadi_fmin(x, y)`` is emitted as ``x < y ? x : y`` and ``casadi_fmax(x, y)`` as
  ``x > y ? x : y`` (:mod:`.emit`): NaN in ``x`` gives ``y``, NaN in ``y`` gives NaN;
  ``c ? x : 0`` (if_else_zero) is ``x`` or 0; comparisons and ``!`` give 0 or 1;
* any other operation gives "anything, NaN included" (sound, never tighter than the truth).

Branches are not followed (``c ? x : 0`` joins both sides), so a value that is finite only
because of a guard stays unproven and the C keeps checking it.  An output is *bounded* when its
range is finite and cannot be NaN: then the C needs no check of it, because no finite input can
make it NaN or infinite.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["Range", "TOP", "transfer", "analyse", "output_ranges", "unbounded_outputs", "real_max",
           "is_bounded", "smallest_subnormal", "EPS"]

INF = math.inf
#: relative widening of every computed bound (rounding of the C and of the bound computation, libm error)
EPS = 2.0 ** -16


@dataclass(frozen=True)
class Range:
    """A set of possible values: ``lo <= x <= hi`` (extended reals), or NaN when ``nan``."""

    lo: float
    hi: float
    nan: bool = False

    def __str__(self):
        return f"[{self.lo:.6g}, {self.hi:.6g}]" + (" or NaN" if self.nan else "")


#: anything, NaN and infinities included
TOP = Range(-INF, INF, True)


def real_max(precision: str) -> float:
    """The largest finite value of ``fxt_real``."""
    return float(np.finfo(np.float32 if precision == "float" else np.float64).max)


def smallest_subnormal(precision: str) -> float:
    """The smallest positive value of ``fxt_real``."""
    return float(np.finfo(np.float32 if precision == "float" else np.float64).smallest_subnormal)


def is_bounded(r: Range, precision: str) -> bool:
    """True when every value of ``r`` is finite in ``precision`` (no NaN, no infinity)."""
    m = real_max(precision)
    return not r.nan and -m <= r.lo and r.hi <= m


def _join(a: Range, b: Range) -> Range:
    return Range(min(a.lo, b.lo), max(a.hi, b.hi), a.nan or b.nan)


def _round_const(c: float, precision: str) -> float:
    """A constant as the C holds it (float literals are rounded to the nearest float, :mod:`.emit`)."""
    return float(np.float32(c)) if precision == "float" else float(c)


class _Widen:
    def __init__(self, precision):
        self.max, self.tiny = real_max(precision), smallest_subnormal(precision)

    def up(self, x: float) -> float:
        """An upper bound of the C's result when the exact result is <= x (rounding is monotone and
        keeps the sign; overflow gives +inf)."""
        if math.isnan(x) or x == INF:
            return INF
        if x > 0:
            y = max(x * (1 + EPS), x + self.tiny)
        elif x < 0:
            y = min(0.0, x * (1 - EPS) + self.tiny)
        else:
            y = 0.0
        return INF if y > self.max else y

    def down(self, x: float) -> float:
        return -self.up(-x)

    def __call__(self, lo: float, hi: float, nan: bool) -> Range:
        return Range(self.down(lo), self.up(hi), nan)


def _contains_zero(a: Range) -> bool:
    return a.lo <= 0.0 <= a.hi


def _may_be_infinite(a: Range) -> bool:
    return a.lo == -INF or a.hi == INF


def _mul_bound(x: float, y: float) -> float:
    """A corner of the product of two intervals; 0 * inf is 0 here (a finite value times a huge one:
    the NaN of 0 * inf is accounted for separately)."""
    if x == 0.0 or y == 0.0:
        return 0.0
    return x * y


def _monotone(fn, a: Range, widen: _Widen, nan: bool) -> Range:
    def at(x):
        if math.isnan(x):
            return INF
        try:
            return fn(x)
        except (OverflowError, ValueError):
            return INF if x > 0 else -INF
    return widen(at(a.lo), at(a.hi), nan)


def _exp(x):
    if x == -INF:
        return 0.0
    return INF if x > 709.0 else math.exp(x)


def _expm1(x):
    if x == -INF:
        return -1.0
    return INF if x > 709.0 else math.expm1(x)


def _log(x):
    return -INF if x <= 0 else (INF if x == INF else math.log(x))


def _log1p(x):
    return -INF if x <= -1 else (INF if x == INF else math.log1p(x))


def _sqrt(x):
    return INF if x == INF else math.sqrt(max(x, 0.0))


def _ops():
    return {getattr(ca, n): n[3:] for n in dir(ca) if n.startswith("OP_")}


def transfer(op: str, args, precision: str) -> Range:
    """The range of the C's result of operation ``op`` (a CasADi OP_ name without the prefix: "ADD",
    "FMIN", ...) on operands in the ranges ``args``."""
    w = _Widen(precision)
    a = args[0] if args else None
    b = args[1] if len(args) > 1 else None
    if op in ("ADD", "SUB"):
        if op == "SUB":
            b = Range(-b.hi, -b.lo, b.nan)
        nan = a.nan or b.nan or (a.hi == INF and b.lo == -INF) or (a.lo == -INF and b.hi == INF)
        lo = -INF if -INF in (a.lo, b.lo) else a.lo + b.lo
        hi = INF if INF in (a.hi, b.hi) else a.hi + b.hi
        return w(lo, hi, nan)
    if op in ("MUL", "SQ", "TWICE"):
        if op == "SQ":
            b = a
        elif op == "TWICE":
            b = Range(2.0, 2.0)
        nan = a.nan or b.nan or (_contains_zero(a) and _may_be_infinite(b)) or \
            (_contains_zero(b) and _may_be_infinite(a))
        c = [_mul_bound(x, y) for x in (a.lo, a.hi) for y in (b.lo, b.hi)]
        lo, hi = min(c), max(c)
        if op == "SQ":
            lo = 0.0 if _contains_zero(a) else min(_mul_bound(a.lo, a.lo), _mul_bound(a.hi, a.hi))
        return w(lo, hi, nan)
    if op in ("DIV", "INV"):
        if op == "INV":
            a, b = Range(1.0, 1.0), a
        nan = a.nan or b.nan or (_contains_zero(a) and _contains_zero(b)) or \
            (_may_be_infinite(a) and _may_be_infinite(b))
        if _contains_zero(b):
            return Range(-INF, INF, nan)
        c = []
        for x in (a.lo, a.hi):
            for y in (b.lo, b.hi):
                if abs(y) == INF:
                    c.append(0.0 if abs(x) != INF else (INF if (x > 0) == (y > 0) else -INF))
                else:
                    c.append(x / y)
        return w(min(c), max(c), nan)
    if op == "NEG":
        return Range(-a.hi, -a.lo, a.nan)
    if op == "FABS":
        lo = 0.0 if _contains_zero(a) else min(abs(a.lo), abs(a.hi))
        return Range(lo, max(abs(a.lo), abs(a.hi)), a.nan)
    if op == "SQRT":
        return w(_sqrt(a.lo), _sqrt(a.hi), a.nan or a.lo < 0)
    if op == "EXP":
        return _monotone(_exp, a, w, a.nan)
    if op == "EXPM1":
        return _monotone(_expm1, a, w, a.nan)
    if op == "LOG":
        return _monotone(_log, a, w, a.nan or a.lo < 0)
    if op == "LOG1P":
        return _monotone(_log1p, a, w, a.nan or a.lo < -1)
    if op == "TANH":
        r = _monotone(math.tanh, a, w, a.nan)
        return Range(max(r.lo, -1.0 - EPS), min(r.hi, 1.0 + EPS), a.nan)
    if op in ("SIN", "COS"):
        return Range(-1.0 - EPS, 1.0 + EPS, a.nan or _may_be_infinite(a))
    if op == "SIGN":            # x < 0 ? -1 : x > 0 ? 1 : x
        return Range(-1.0, 1.0, a.nan)
    if op in ("FMIN", "FMAX"):  # x < y ? x : y, x > y ? x : y (emit.py)
        g = min if op == "FMIN" else max
        r = Range(g(a.lo, b.lo), g(a.hi, b.hi), b.nan)
        return _join(r, b) if a.nan else r
    if op in ("LT", "LE", "EQ", "NE", "NOT", "AND", "OR"):
        return Range(0.0, 1.0)
    if op == "IF_ELSE_ZERO":    # c ? x : 0
        return _join(b, Range(0.0, 0.0))
    return TOP


def analyse(f: ca.Function, input_range, precision: str) -> dict:
    """{(output index, element): Range} of the SX Function ``f`` whose input ``i``, element ``j``
    lies in ``input_range(i, j)``."""
    if not f.is_a("SXFunction"):
        return {(i, j): TOP for i in range(f.n_out()) for j in range(f.nnz_out(i))}
    ops = _ops()
    work, out = {}, {}
    for k in range(f.n_instructions()):
        op = ops.get(f.instruction_id(k), "?")
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == "INPUT":
            work[outs[0]] = input_range(ins[0], ins[1])
        elif op == "OUTPUT":
            out[(outs[0], outs[1])] = work[ins[0]]
        elif op == "CONST":
            c = _round_const(f.instruction_constant(k), precision)
            work[outs[0]] = Range(c, c, math.isnan(c))
        else:
            r = transfer(op, [work[i] for i in ins], precision)
            for o in outs:
                work[o] = r
    for i in range(f.n_out()):
        for j in range(f.nnz_out(i)):
            out.setdefault((i, j), TOP)
    return out


def output_ranges(kernel, precision: str, inputs: dict | None = None) -> list:
    """[((kind, field), element, Range)] of a field-wise kernel (:class:`.fields.FieldKernel`): every
    struct member it reads is finite (the C API checks them before the call), and ``inputs`` ({argument
    name: [Range per element]}) gives the other arguments (e.g. ``{"dt": [Range(tiny, MAX)]}``); an
    argument not given may be anything (:data:`TOP`)."""
    m = real_max(precision)
    inputs = inputs or {}
    finite = Range(-m, m)

    def rng(i, j):
        kind, field = kernel.inputs[i]
        if field is None:
            return inputs[kind][j] if kind in inputs else TOP
        return finite
    res = analyse(kernel.function, rng, precision)
    return [(kernel.outputs[i], j, r) for (i, j), r in sorted(res.items())]


def unbounded_outputs(kernel, precision: str, inputs: dict | None = None) -> list:
    """[(kind, field, element)] of the outputs :func:`output_ranges` cannot bound: the C checks these."""
    return [(kind, field, j) for (kind, field), j, r in output_ranges(kernel, precision, inputs)
            if not is_bounded(r, precision)]
