"""The float kernels' own exp, expm1 and log: constants, error bounds, C text and a bit-exact NumPy model.

The float kernels call ``fxt__expf``, ``fxt__expm1f`` and ``fxt__logf`` (C in
``templates/fxt_fmath.c.in``, rendered by :func:`c_source` with the constants below) instead of the C
library's ``expf``, ``expm1f`` and ``logf``: straight-line code that the compiler inlines (about 25
Cortex-M4F instructions each, against 54, 65 and 75 for newlib's with their call).  The double kernels
keep the C library.

Algorithms (Cody and Waite reduction, minimax polynomials fitted for this module):

* exp: k = round(x / ln 2) by adding and subtracting 1.5 2^23, r = (x - k ln2_hi) - k ln2_lo (exact:
  ln2_hi has 16 significant bits), exp(r) = 1 + (r + r^2 P(r)) with P of degree 4 on |r| <= ln(2)/2,
  times 2^k: one factor for |x| < 87, else (x first clamped to [-104, 89], comparisons a NaN fails) two
  factors 2^(k/2) 2^(k - k/2), so that no factor overflows or is subnormal and a subnormal result is
  rounded once (the same product where one factor is exact; the NumPy model always uses two);
* expm1: the same reduction and polynomial, 2^k (r + r^2 P(r)) + (2^k - 1), which is r + r^2 P(r)
  itself for |x| <= ln(2)/2 (relative accuracy at 0); x clamped to [-20, 88] (the kernels use x <= 0);
* log: x = 2^e m with m in [sqrt(1/2), sqrt(2)), f = m - 1 (exact), s = f / (2 + f),
  log(1 + f) = 2 atanh(s) = 2s + s z R(z), z = s^2, R of degree 2; plus e ln2_hi + e ln2_lo.

Error bounds (:data:`ULP_BOUNDS`, in units in the last place of the exact result, for results that
are normal floats; subnormal results of exp within one subnormal step) were measured over *every*
float of each function's domain against the double C library (whose error, < 1 ulp of a double, is
2^-29 of a float ulp): ``codegen/check_fmath.py`` (with ``codegen/drivers/fxt_fmath_check.c``); the test suite
repeats it on a sample of the floats and checks that the NumPy model (:func:`expf`, :func:`expm1f`,
:func:`logf`, used by :mod:`.emulate`) equals the C bit for bit.
"""
from __future__ import annotations

import re
import string
from importlib import resources

import numpy as np

__all__ = ["COEFFICIENTS", "ULP_BOUNDS", "FUNCTIONS", "c_source", "expf", "expm1f", "logf"]

F32 = np.float32

#: the polynomial coefficients and constants, rounded to float (minimax fits, see the module docstring)
COEFFICIENTS = {
    "c2": 0.49999994, "c3": 0.16666521, "c4": 0.041668389, "c5": 0.0083687175, "c6": 0.0013814599,
    "l0": 0.66666776, "l1": 0.39977565, "l2": 0.29871207,
    "log2e": 1.44269502, "ln2_hi": 0.693145751953125, "ln2_lo": 1.42860677e-06,
}
#: the largest error over every float of the domain (ulp of the exact result), see the module docstring
ULP_BOUNDS = {"exp": 2.0, "expm1": 2.0, "log": 2.0}
#: the C library's float functions replaced in the float kernels, and their replacements
FUNCTIONS = {"expf": "fxt__expf", "expm1f": "fxt__expm1f", "logf": "fxt__logf"}


def c_source(literal, used=tuple(FUNCTIONS)) -> str:
    """The C text of the functions replacing the C library's ``used`` (names of :data:`FUNCTIONS`) and of
    what they need (no unused static function: ``-Wunused-function``), the constants written by ``literal``
    (:func:`fxtsym.codegen.emit.float_literal`; passed in, so that this module imports nothing of the
    code generator, which imports it)."""
    vals = {k: literal(v) for k, v in COEFFICIENTS.items()}
    vals.update({f"{k}_ulp": f"{v:g}" for k, v in ULP_BOUNDS.items()})
    need = {FUNCTIONS[u] for u in used}
    if need & {"fxt__expf", "fxt__expm1f"}:
        need |= {"FXT__EXP_POLY", "FXT__EXP_REDUCE"}
    text = (resources.files("fxtsym.codegen") / "templates" / "fxt_fmath.c.in").read_text(encoding="utf-8")
    blocks = string.Template(text).substitute(vals).split("\n\n")
    keep = [b for b in blocks
            if not (m := re.search(r"^(?:static float |#define )(\w+)\(", b, re.M)) or m.group(1) in need]
    return "\n\n".join(keep).rstrip("\n") + "\n\n"


def _c(name):
    return F32(COEFFICIENTS[name])


def _poly(r):
    return r * r * (_c("c2") + r * (_c("c3") + r * (_c("c4") + r * (_c("c5") + r * _c("c6")))))


def _reduce(x):
    magic = F32(12582912.0)
    kf = (x * _c("log2e") + magic) - magic
    r = (x - kf * _c("ln2_hi")) - kf * _c("ln2_lo")
    return kf, kf.astype(np.int32), r


def _pow2(k):
    return ((k + 127).astype(np.uint32) << np.uint32(23)).view(F32)


def expf(x):
    """fxt__expf of ``x`` (array-like), bit for bit (float32 arithmetic in the C's order)."""
    with np.errstate(all="ignore"):
        x = np.asarray(x, dtype=F32)
        x = np.where(x > F32(89), F32(89), x)
        x = np.where(x < F32(-104), F32(-104), x).astype(F32)
        _kf, k, r = _reduce(x)
        k1 = (np.trunc(k / 2)).astype(np.int32)
        return (((F32(1) + (r + _poly(r))) * _pow2(k1)) * _pow2(k - k1)).astype(F32)


def expm1f(x):
    """fxt__expm1f of ``x`` (array-like), bit for bit."""
    with np.errstate(all="ignore"):
        x = np.asarray(x, dtype=F32)
        x = np.where(x > F32(88), F32(88), x)
        x = np.where(x < F32(-20), F32(-20), x).astype(F32)
        _kf, k, r = _reduce(x)
        s = _pow2(k)
        return (s * (r + _poly(r)) + (s - F32(1))).astype(F32)


def logf(x):
    """fxt__logf of ``x`` (array-like, positive normal floats), bit for bit."""
    with np.errstate(all="ignore"):
        x = np.asarray(x, dtype=F32)
        u = x.view(np.uint32)
        e = ((u + np.uint32(0x004AFB0D)) >> np.uint32(23)).astype(np.int32) - 127
        m = (u - (e.astype(np.uint32) << np.uint32(23))).view(F32)
        f = m - F32(1)
        s = f / (F32(2) + f)
        z = s * s
        ef = e.astype(F32)
        tail = s * z * (_c("l0") + z * (_c("l1") + z * _c("l2"))) + ef * _c("ln2_lo")
        return (ef * _c("ln2_hi") + (s + s + tail)).astype(F32)
