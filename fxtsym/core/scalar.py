"""Scalar building blocks of the paper, each defined once over a backend.

Symbols (explained once, used everywhere in fxtsym):

* ``x``      the scalar argument (a position error component, a sliding variable, ...)
* ``lam``    the exponent gain lambda of (1), (5), (21) (paper: lambda, lambda_x1, lambda_s, lambda_omega)
* ``T1``     the constant tanh(1) that normalises (5) so that tau(+-1, lambda) = +-1
* ``c``      lambda - 1/tanh(1) = (lambda*tanh(1) - 1)/tanh(1), the factor that appears in (11)

Every function here is written once, against a small *backend* that supplies the
elementary operations.  Two backends exist:

* :data:`SYMPY` gives the exact mathematical expression (used for derivatives,
  limits and identities, see :mod:`fxtsym.exact`);
* :class:`CasadiBackend` gives a CasADi SX expression that is *numerically safe*:
  the removable singularities (0/0 at x = 0, log(0), 0**0) are evaluated as their
  limits, and overflow of cosh or of the power is avoided.  Results whose true
  value exceeds the floating-point range are saturated to +-``big``
  (DBL_MAX or FLT_MAX); this is documented behaviour, not an error.

The backend primitives are deliberately few and each has an exact meaning (a >= 0):

``tanh_sq(a)``     (tanh(a^2), a^2/cosh^2(a^2)), from one exponential exp(-2 a^2)
``tanh_root(a)``   (r, tanh(r), tanh(r)/r, 1/cosh^2(r)) with r = a^(1/2), from one expm1(-2r);
                   tanh(r)/r has the limit 1 at r = 0
``power(a, k, r)`` a handle on the power a^k (0^k = 1 where k = 0 there); ``.times(f, m)`` is
                   f * a^k * r^m for m in {0, 1} (r: a^(1/2), if already computed).  Every
                   product of one handle uses the same single exponential, and no intermediate
                   leaves the floating-point range unless the product does (see
                   :class:`_CasadiPower`); ``.value()`` is a^k alone
``log0(a)``        log(a) for a > 0; at a = 0 any finite value (it is only ever
                   multiplied by a factor that vanishes there)
``sat(v)``         v clamped to [-big, big] (identity in SymPy)
``vec(items)``     a column vector

So that the step evaluates as few transcendental functions as possible, the functions of one
argument are built from the same primitives on the same SX nodes, and CasADi's common
subexpression elimination (``{"cse": True}``) evaluates them once: per argument x, tau, tau/x and
phi together cost one log, one exp(-2x^2), one expm1(-2|x|^(1/2)) and one exp for the power;
h costs one log and two exp.

Reconstruction of (5).  The extracted text prints
``sign(x) tanh(|x|^(1/2))/tanh(1) |x|^(1/2) (1 - 2^(tanh(x^2)/tanh(1))) |x|^(lambda tanh(x^2))``,
which is garbled: the factor ``(1 - 2^(...))`` is the exponent ``1/2 (1 - 2 tanh(x^2)/tanh(1))``
of ``|x|`` that lost its superscript.  The reconstruction

    tau(x, lambda) = sign(x) tanh(|x|^(1/2))/tanh(1) * |x|^( 1/2 (1 - 2 tanh(x^2)/tanh(1)) + lambda tanh(x^2) )

is the unique reading whose exact derivative is (11), term by term: the derivative of
|x|^(1/2) gives tau/(2x), the derivative of tanh(|x|^(1/2)) gives the cosh^2(|x|^(1/2)) term,
and the derivative of |x|^(c tanh(x^2)) with c = (lambda tanh(1) - 1)/tanh(1) gives the
term with 2 x^2 ln|x| + tanh(x^2) cosh^2(x^2).  This is proved symbolically in
``tests/core/test_scalar_exact.py`` and in the verification report.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import sympy as sp

__all__ = [
    "T1",
    "SympyBackend",
    "CasadiBackend",
    "SYMPY",
    "CASADI_DOUBLE",
    "CASADI_FLOAT",
    "tau",
    "tau_over_x",
    "phi",
    "h",
    "sig",
    "beta",
    "beta_dot",
]

#: tanh(1), the normalising constant of (5), as a double.
T1 = math.tanh(1.0)


class _SympyPower:
    """a^k over SymPy: ``times(f, m)`` = f a^k a^(m/2), exactly."""

    def __init__(self, a, k):
        self.a, self.k = a, k

    def value(self):
        return self.a ** self.k

    def times(self, f, m):
        return f * self.a ** self.k * sp.sqrt(self.a) ** m


class SympyBackend:
    """Exact backend: SymPy expressions, no guards (SymPy handles limits)."""

    name = "sympy"
    T1 = sp.tanh(1)

    def sym(self, name: str, **assumptions):
        return sp.Symbol(name, real=True, **assumptions)

    abs = staticmethod(sp.Abs)
    sign = staticmethod(sp.sign)
    sqrt = staticmethod(sp.sqrt)
    tanh = staticmethod(sp.tanh)
    exp = staticmethod(sp.exp)

    def tanh_sq(self, a):
        return sp.tanh(a**2), a**2 / sp.cosh(a**2) ** 2

    def tanh_root(self, a):
        r = sp.sqrt(a)
        return r, sp.tanh(r), sp.tanh(r) / r, 1 / sp.cosh(r) ** 2

    def power(self, a, k, r=None):
        return _SympyPower(a, k)

    def log0(self, a):
        return sp.log(a)

    def sat(self, v):
        return v

    def vec(self, items):
        return sp.Matrix(items)


class _CasadiPower:
    """a^k over CasADi, for products f a^k r^m (r = a^(1/2)) whose factor a^k alone may leave the
    floating-point range while the product does not (e.g. float, lambda = 0.1, a near FLT_MAX:
    a^k ~ 1e-46 underflows, tau ~ a^k r ~ 1e-27 does not).

    One exponential Z = exp(k ln a / 2), multiplied in twice: ``times(f, m)`` = ((f r^m) Z) Z.
    In logarithms the intermediate (f r^m) Z is the mean of ln(f r^m) and ln(result), so it is in
    range whenever the factor f r^m and the result are; Z itself is then in range too.  Where the
    result overflows, so does the evaluation (to inf, saturated by the caller), and never as
    inf * 0 (f r^m > 0 wherever Z overflows, for every f the module uses).  The price is one more
    rounding than exp(k ln a) f r^m.
    """

    def __init__(self, B, a, k, r):
        self.a, self.r = a, r
        self.e = k * B.log0(a)

    def value(self):
        """a^k itself, exp(k ln a): for a power used alone (its own exponential, not the one of times)."""
        return ca.exp(self.e)

    def times(self, f, m):
        if m not in (0, 1):
            raise ValueError(f"m={m!r}: must be 0 or 1")
        Z = ca.exp(0.5 * self.e)
        if m == 1:
            f = f * (self.r if self.r is not None else ca.sqrt(self.a))
        return (f * Z) * Z


@dataclass(frozen=True)
class CasadiBackend:
    """Numerically safe CasADi SX backend.

    ``big`` is the saturation value (DBL_MAX or FLT_MAX), ``tiny`` the smallest
    positive normal number of the target precision (guards log(0) and the 0/0 of tanh(r)/r),
    ``y_cut`` the argument beyond which y/cosh(y)^2 is exactly 0 in the target precision.

    Accuracy of the shared forms (all relative unless said): tanh(r) = -E/(2 + E) and
    tanh(r)/r with E = expm1(-2r) are accurate for every r; 1/cosh^2(r) = 4(1 + E)/(2 + E)^2
    has an absolute error of about eps min(1, 4 r e^(-2r)/eps) (it only enters phi, added to
    tanh(r)/r (1 + 2cG); against tanh(r)/r, the scale of phi's terms, that is at most ~1e-6 in
    float and ~1e-14 in double); tanh(y) = (1 - G)/(1 + G), G = exp(-2y), has an absolute error
    of about eps (it enters the exponent k tanh(y) ln a, where that error times |ln a| -- below
    20 wherever 1 - G is not 0 or exact -- is an eps-size relative error of the power, and G of
    phi as a term); y/cosh^2(y) = 4yG/(1 + G)^2 is accurate.  Measured: 2e-13 of the 50-digit
    mpmath value in double for |x| up to DBL_MAX; in float, 7e-6 of the double value on
    |x| <= 1e6 and 1.3e-5 wherever the result is a float (``tests/core``, ``tests/codegen``).
    """

    name: str
    big: float
    tiny: float
    y_cut: float
    T1 = T1

    def sym(self, name: str, **_):
        return ca.SX.sym(name)

    abs = staticmethod(ca.fabs)
    sign = staticmethod(ca.sign)
    sqrt = staticmethod(ca.sqrt)
    tanh = staticmethod(ca.tanh)
    exp = staticmethod(ca.exp)

    def tanh_sq(self, a):
        y = a * a                                  # may overflow to inf: G = 0, tanh = 1
        G = ca.exp(-2.0 * y)                       # exactly 0 in the target precision for y >= y_cut,
        yc = ca.fmin(y, self.y_cut)                # so is 4 yc G/(1 + G)^2 there (yc: never inf * 0)
        return (1.0 - G) / (1.0 + G), 4.0 * yc * G / ((1.0 + G) * (1.0 + G))

    def tanh_root(self, a):
        # r >= tiny^(1/2) > tiny for every a > 0; at a = 0, rs = tiny gives tanh(rs)/rs = 1 exactly
        # (expm1(-2 tiny) = -2 tiny), the limit, and tanh(rs) = tiny, which only ever multiplies r = 0
        r = ca.sqrt(a)
        rs = ca.fmax(r, self.tiny)
        E = ca.expm1(-2.0 * rs)                    # in (-1, 0]
        t = -E / (2.0 + E)
        return r, t, t / rs, 4.0 * (1.0 + E) / ((2.0 + E) * (2.0 + E))

    def power(self, a, k, r=None):
        return _CasadiPower(self, a, k, r)

    def log0(self, a):
        return ca.log(ca.fmax(a, self.tiny))

    def sat(self, v):
        return ca.fmax(ca.fmin(v, self.big), -self.big)

    def vec(self, items):
        return ca.vertcat(*items)


SYMPY = SympyBackend()
#: double precision: y/cosh(y)^2 < 2^-1074 for y > 373
CASADI_DOUBLE = CasadiBackend("double", big=1.7976931348623157e308,
                              tiny=2.2250738585072014e-308, y_cut=400.0)
#: single precision: y/cosh(y)^2 < 2^-149 for y > 56
CASADI_FLOAT = CasadiBackend("float", big=3.4028234663852886e38,
                             tiny=1.1754943508222875e-38, y_cut=60.0)


def _c(lam, B):
    """c = lambda - 1/tanh(1) = (lambda tanh(1) - 1)/tanh(1), the factor of (11)."""
    return lam - 1 / B.T1


def _parts(x, lam, B):
    """The shared pieces of (5) and (11) at x: (a, c, tanh(x^2), x^2/cosh^2(x^2), tanh(r), tanh(r)/r,
    1/cosh^2(r), the power |x|^(c tanh(x^2))), r = |x|^(1/2)."""
    a = B.abs(x)
    c = _c(lam, B)
    th, ysech2 = B.tanh_sq(a)
    r, t, tc, sech2 = B.tanh_root(a)
    return a, c, th, ysech2, t, tc, sech2, B.power(a, c * th, r)


def tau_over_x(x, lam, B=SYMPY):
    """tau(x, lambda)/x, the even function tanh(r)/r * |x|^(c tanh(x^2)) / tanh(1), r = |x|^(1/2).

    Its limit at x = 0 is 1/tanh(1).  Used by (11) and by the safe evaluation of (5).
    """
    _a, _cc, _th, _ys, _t, tc, _s2, pw = _parts(x, lam, B)
    return B.sat(pw.times(tc / B.T1, 0))


def tau(x, lam, B=SYMPY):
    """tau(x, lambda) of eq. (5), as reconstructed (see the module docstring).

    tau(x, lambda) = sign(x) tanh(|x|^(1/2))/tanh(1) |x|^(1/2 (1 - 2 tanh(x^2)/tanh(1)) + lambda tanh(x^2)).

    Odd, tau(0) = 0, tau(+-1) = +-1, and tau(x)/x -> 1/tanh(1) as x -> 0.  Evaluated as
    sign(x) tanh(r) |x|^(c tanh(x^2)) r / tanh(1), r = |x|^(1/2), the power shared with (11).
    """
    _a, _cc, _th, _ys, t, _tc, _s2, pw = _parts(x, lam, B)
    return B.sign(x) * B.sat(pw.times(t / B.T1, 1))


def phi(x, lam, B=SYMPY):
    """phi_lambda(x) of eq. (11), the exact derivative d tau(x, lambda)/dx.

    phi = tau/(2x) + |x|^(c tanh(x^2)) / (2 tanh(1) cosh^2(|x|^(1/2)))
          + c (tau/x) (2 x^2 ln|x| / cosh^2(x^2) + tanh(x^2)),     c = (lambda tanh(1) - 1)/tanh(1),

    grouped as |x|^(c tanh(x^2)) [tanh(r)/r (1 + 2 c G) + 1/cosh^2(r)] / (2 tanh(1)),
    G = 2 x^2 ln|x| / cosh^2(x^2) + tanh(x^2), r = |x|^(1/2), so that no inf - inf can arise and
    the power is the one of (5).  Even; phi(0) = 1/tanh(1) (the limit, exact).
    """
    a, c, th, ysech2, _t, tc, sech2, pw = _parts(x, lam, B)
    # 2 x^2 ln|x| / cosh^2(x^2) = 2 ln|x| * [y / cosh^2(y)], y = x^2
    G = 2 * B.log0(a) * ysech2 + th
    return B.sat(pw.times((tc * B.sat(1 + 2 * c * G) + sech2) / (2 * B.T1), 0))


def h(s, lam, B=SYMPY):
    """h(s) = |s|^(lambda_s tanh(s^2)) of eq. (21).  h(0) = 1 (the limit of 0**0 here)."""
    a = B.abs(s)
    th, _ys = B.tanh_sq(a)
    return B.sat(B.power(a, lam * th).value())


def sig(x, lam, B=SYMPY):
    """sign(x)|x|^(lambda tanh(x^2)), the right-hand side of Lemma 2.1, eq. (1).

    It jumps at x = 0: the one-sided limits are +-1 and the value at 0 is sign(0)*h(0) = 0.
    """
    return B.sign(x) * h(x, lam, B)


def beta(t, beta_m, beta_M, lam_beta, B=SYMPY):
    """beta(t) of eq. (15), t measured from t_0: (beta_M - beta_m)(1 - exp(-lam_beta t)) + beta_m.

    The exponential is the one of :func:`beta_dot` (1 - exp(-lam_beta t) is exact in floating point
    where exp(-lam_beta t) >= 1/2, so beta is accurate to the rounding of that exponential).
    """
    return (beta_M - beta_m) * (1 - B.exp(-lam_beta * t)) + beta_m


def beta_dot(t, beta_m, beta_M, lam_beta, B=SYMPY):
    """d beta/dt of eq. (15): (beta_M - beta_m) lam_beta exp(-lam_beta t)."""
    return (beta_M - beta_m) * lam_beta * B.exp(-lam_beta * t)
