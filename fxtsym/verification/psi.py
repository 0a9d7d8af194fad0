r"""psi of Lemma 2.3 b) and its derivative: one definition, evaluated with arb balls or with mpmath.

For x != 0, with ``a = |x|``, ``r = sqrt(a)``, ``y = a^2``, ``T1 = tanh(1)``, ``c = lambda - 1/T1``, eq. (11) is
phi = (p/T1) psi with p = a^(c tanh(y)) > 0 and

    psi(a, c) = tc (1/2 + c G) + s2/2,   tc = tanh(r)/r,   s2 = sech^2(r),
    G(a) = tanh(y) + 2 y ln(a) sech^2(y),                                                   (P)

    psi'(a) = (s2 - tc)/(2a) (1/2 + c G) + c tc G' - s2 tc/2,
    G'(a)   = 4 a sech^2(y) (1 + ln a - 2 y ln(a) tanh y)

(see :mod:`fxtsym.verification.certificate` for why psi decides the sign of phi).  :func:`parts` and :func:`dpsi`
take the number library as an argument: :data:`ARB` (python-flint balls: rigorous enclosures, the
certifier) or :data:`MPMATH` (mpmath numbers: the minimum search and the brackets' estimates).
"""
from __future__ import annotations

from types import SimpleNamespace

import mpmath as mp

__all__ = ["ARB", "MPMATH", "Parts", "parts", "psi", "dpsi"]

#: arb balls: the functions are methods of the ball
ARB = SimpleNamespace(sqrt=lambda x: x.sqrt(), tanh=lambda x: x.tanh(), sech=lambda x: x.sech(), log=lambda x: x.log())
#: mpmath numbers
MPMATH = SimpleNamespace(sqrt=mp.sqrt, tanh=mp.tanh, sech=mp.sech, log=mp.log)


class Parts(tuple):
    """(tc, s2, G, T, sy, L, y, psi) of (P) at one a: T = tanh(y), sy = sech^2(y), L = ln a."""

    __slots__ = ()


def parts(a, c, lib):
    """The terms of (P) at ``a`` > 0 (a ball or a number of ``lib``) and ``c``.

    Parameters
    ----------
    a : flint.arb or mpmath.mpf
        |x| (> 0).
    c : flint.arb or mpmath.mpf
        lambda - 1/tanh(1).
    lib : types.SimpleNamespace
        :data:`ARB` or :data:`MPMATH`.

    Returns
    -------
    Parts
        (tc, s2, G, T, sy, L, y, psi).
    """
    r = lib.sqrt(a)
    tc = lib.tanh(r) / r
    s2 = lib.sech(r) ** 2
    y = a * a
    T = lib.tanh(y)
    sy = lib.sech(y) ** 2
    L = lib.log(a)
    G = T + 2 * y * L * sy
    value = tc * (0.5 + c * G) + s2 / 2
    return Parts((tc, s2, G, T, sy, L, y, value))


def psi(a, c, lib):
    """psi(a, c) of (P); see :func:`parts` for the arguments.

    Parameters
    ----------
    a, c : flint.arb or mpmath.mpf
        |x| (> 0) and lambda - 1/tanh(1).
    lib : types.SimpleNamespace
        :data:`ARB` or :data:`MPMATH`.

    Returns
    -------
    flint.arb or mpmath.mpf
    """
    return parts(a, c, lib)[-1]


def dpsi(p: Parts, a, c):
    """d psi/da at ``a`` from its :func:`parts` ``p`` (the closed form of the module docstring).

    Parameters
    ----------
    p : Parts
        :func:`parts` at ``a``.
    a, c : flint.arb or mpmath.mpf
        |x| (> 0) and lambda - 1/tanh(1).

    Returns
    -------
    flint.arb or mpmath.mpf
    """
    tc, s2, G, T, sy, L, y, _ = p
    dG = 4 * a * sy * (1 + L - 2 * y * L * T)
    return (s2 - tc) / (2 * a) * (0.5 + c * G) + c * tc * dG - s2 * tc / 2
