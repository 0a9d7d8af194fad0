"""Evaluate an SX CasADi Function in IEEE single precision, in the order of the generated C code.

CasADi evaluates every Function in double precision, even one built with the float guards
(``precision="float"``); the generated float C computes in float.  The two differ by more
than rounding wherever a float intermediate overflows or underflows that a double one does
not.  :func:`eval_f32` is the reference the float C must match: it runs the Function's own
instruction list (the same operations, operands and order that CasADi's code generator
prints, one C statement per instruction) with NumPy float32 arithmetic, the kernels' own
``exp``, ``expm1`` and ``log`` (:mod:`.fmath`, bit for bit) and the C library's other
single-precision functions (``tanhf``, ``sinf``, ... through ctypes, the same ones the host
build links), constants rounded to float as :func:`fxtsym.codegen.emit.float_literal`
does.  Host float C and this emulation then agree bit for bit (tests check it), which proves
that the post-processing of :mod:`fxtsym.codegen.emit` preserved the semantics.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools

import casadi as ca
import numpy as np

from . import fmath

__all__ = ["eval_f32"]

F32 = np.float32


@functools.lru_cache(maxsize=None)
def _libm():
    return ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")


@functools.lru_cache(maxsize=None)
def _cfunc(name, nargs=1):
    fn = getattr(_libm(), name)
    fn.restype = ctypes.c_float
    fn.argtypes = [ctypes.c_float] * nargs
    if nargs == 1:
        return np.frompyfunc(lambda a: F32(fn(float(a))), 1, 1)
    return np.frompyfunc(lambda a, b: F32(fn(float(a), float(b))), 2, 1)


def _c1(name):
    def f(a):
        return np.asarray(_cfunc(name)(a), dtype=F32)
    return f


def _c2(name):
    def f(a, b):
        return np.asarray(_cfunc(name, 2)(a, b), dtype=F32)
    return f


def _b(x):
    return np.asarray(x, dtype=F32)


_ONE, _ZERO = F32(1), F32(0)

_UNARY = {
    ca.OP_NEG: lambda a: -a,
    ca.OP_SQ: lambda a: a * a,
    ca.OP_TWICE: lambda a: F32(2) * a,
    ca.OP_INV: lambda a: _ONE / a,
    ca.OP_FABS: np.abs,
    ca.OP_SIGN: lambda a: _b(np.where(a < 0, -_ONE, np.where(a > 0, _ONE, a))),
    ca.OP_NOT: lambda a: _b(a == 0),
    ca.OP_SQRT: np.sqrt,          # correctly rounded, as sqrtf / vsqrt.f32
    # exp, log, expm1: the float kernels' own functions (fmath), bit for bit; the others: the C library's
    ca.OP_EXP: fmath.expf, ca.OP_LOG: fmath.logf, ca.OP_TANH: _c1("tanhf"), ca.OP_EXPM1: fmath.expm1f,
    ca.OP_SIN: _c1("sinf"), ca.OP_COS: _c1("cosf"), ca.OP_TAN: _c1("tanf"), ca.OP_ASIN: _c1("asinf"),
    ca.OP_ACOS: _c1("acosf"), ca.OP_ATAN: _c1("atanf"), ca.OP_SINH: _c1("sinhf"), ca.OP_COSH: _c1("coshf"),
    ca.OP_LOG1P: _c1("log1pf"), ca.OP_FLOOR: np.floor, ca.OP_CEIL: np.ceil, ca.OP_ERF: _c1("erff"),
    ca.OP_ASINH: _c1("asinhf"), ca.OP_ACOSH: _c1("acoshf"), ca.OP_ATANH: _c1("atanhf"),
}
_BINARY = {
    ca.OP_ADD: lambda a, b: a + b,
    ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b,
    ca.OP_LT: lambda a, b: _b(a < b), ca.OP_LE: lambda a, b: _b(a <= b),
    ca.OP_EQ: lambda a, b: _b(a == b), ca.OP_NE: lambda a, b: _b(a != b),
    ca.OP_AND: lambda a, b: _b((a != 0) & (b != 0)), ca.OP_OR: lambda a, b: _b((a != 0) | (b != 0)),
    # the float post-processing: fmin -> x<y ? x : y, fmax -> x>y ? x : y
    ca.OP_FMIN: lambda a, b: _b(np.where(a < b, a, b)),
    ca.OP_FMAX: lambda a, b: _b(np.where(a > b, a, b)),
    ca.OP_IF_ELSE_ZERO: lambda c, x: _b(np.where(c != 0, x, _ZERO)),
    ca.OP_POW: _c2("powf"), ca.OP_CONSTPOW: _c2("powf"), ca.OP_ATAN2: _c2("atan2f"),
    ca.OP_FMOD: _c2("fmodf"), ca.OP_COPYSIGN: _c2("copysignf"),
}


def eval_f32(f: ca.Function, *inputs):
    """Outputs of SX Function ``f`` evaluated in float32: a list of arrays of shape (numel, N).

    Each input is array-like of shape (numel_i,) or (numel_i, N) (N samples at once); for a
    scalar input also a number or shape (N,).
    """
    if not f.is_a("SXFunction"):
        raise TypeError(f"{f.name()} is not an SX Function")
    ins = []
    n = 1
    for i, x in enumerate(inputs):
        a = np.asarray(x, dtype=np.float64)
        if a.ndim == 0:
            a = a.reshape(1, 1)
        elif a.ndim == 1:  # one sample, or N samples of a scalar input
            a = a[None, :] if f.nnz_in(i) == 1 else a[:, None]
        if a.shape[0] != f.nnz_in(i):
            raise ValueError(f"input {i} of {f.name()} has {a.shape[0]} rows, expected {f.nnz_in(i)}")
        n = max(n, a.shape[1])
        ins.append(a.astype(F32))
    w = [None] * f.sz_w()
    outs = [np.zeros((f.nnz_out(i), n), dtype=F32) for i in range(f.n_out())]
    with np.errstate(all="ignore"):
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            o = f.instruction_output(k)
            a = f.instruction_input(k)
            if op == ca.OP_INPUT:
                w[o[0]] = np.broadcast_to(ins[a[0]][a[1]], (n,)).astype(F32)
            elif op == ca.OP_OUTPUT:
                outs[o[0]][o[1]] = w[a[0]]
            elif op == ca.OP_CONST:
                w[o[0]] = np.full(n, F32(f.instruction_constant(k)), dtype=F32)
            elif op in _UNARY:
                w[o[0]] = _b(_UNARY[op](w[a[0]]))
            elif op in _BINARY:
                w[o[0]] = _b(_BINARY[op](w[a[0]], w[a[1]]))
            else:
                raise NotImplementedError(f"operation {op} of {f.name()} has no float32 emulation")
    return outs
