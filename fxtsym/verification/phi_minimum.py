r"""The global minimum of phi_lambda over R (mpmath, not rigorous by itself): :func:`phi_min`.

The certificate (:mod:`.certificate`) reports it beside the proof; the proof never relies on it.
phi = (p/T1) psi as in :mod:`.psi`.
"""
from __future__ import annotations

import math

import mpmath as mp

from ..core.errors import InputError
from ..core.numeric import check_lambda
from . import psi as psi_terms

__all__ = ["phi_min", "phi_min_of_c", "phi_mp", "dphi_mp", "PHI_MIN_C_MAX"]


def phi_mp(a, c):
    """phi_lambda(a) of (11) with mpmath (a = |x|, c = lambda - 1/tanh(1)); phi(0) = 1/tanh(1).

    Parameters
    ----------
    a, c : mpmath.mpf
        |x| and lambda - 1/tanh(1).

    Returns
    -------
    mpmath.mpf
    """
    a = abs(a)
    if a == 0:
        return 1 / mp.tanh(1)
    psi = psi_terms.parts(a, c, psi_terms.MPMATH)[-1]
    return mp.exp(c * mp.tanh(a * a) * mp.log(a)) * psi / mp.tanh(1)


def dphi_mp(a, c):
    """phi'(a) = (p/T1) (psi' + c G psi / a)   (p' = p c G / a), with mpmath.

    Parameters
    ----------
    a, c : mpmath.mpf
        |x| (> 0) and lambda - 1/tanh(1).

    Returns
    -------
    mpmath.mpf
    """
    parts = psi_terms.parts(a, c, psi_terms.MPMATH)
    G, T, L, psi = parts[2], parts[3], parts[5], parts[7]
    dpsi = psi_terms.dpsi(parts, a, c)
    p = mp.exp(c * T * L)
    return p / mp.tanh(1) * (dpsi + c * G * psi / a)


def _grid():
    # geometric below 0.005: for large lambda the dip of phi sits near a ~ c^(-1/2), e.g. 1e-3 for c = 1e6
    small = [mp.power(10, -mp.mpf(j) / 25) for j in range(300, 58, -1)]   # [1e-12, 0.0048]
    lin = [mp.mpf(i) / 200 for i in range(1, 801)]                    # (0, 4]
    geo = [4 * mp.power(10, mp.mpf(j) / 50) for j in range(1, 301)]   # (4, 4e6]
    return small + lin + geo


#: largest c for which the grid of :func:`phi_min_of_c` (from 1e-12) holds phi's dip, near 0.3 c^(-1/2)
PHI_MIN_C_MAX = 1e22


def phi_min_of_c(c, dps):
    """Global infimum of phi over R (as mpf) and a minimiser (mpf, or +inf if not attained); (nan, None) when
    c > PHI_MIN_C_MAX, where the dip of phi lies below the grid (phi_min(1e23) would otherwise be phi(0) > 0)."""
    if c > PHI_MIN_C_MAX:
        return mp.nan, None
    with mp.workdps(dps):
        c = mp.mpf(c)
        xs = _grid()
        vals = [phi_mp(x, c) for x in xs]
        cands = []
        for i in range(1, len(xs) - 1):
            if vals[i] <= vals[i - 1] and vals[i] <= vals[i + 1]:
                lo, hi = xs[i - 1], xs[i + 1]
                f = lambda t: dphi_mp(t, c)
                try:
                    if f(lo) < 0 < f(hi):
                        x = mp.findroot(f, (lo, hi), solver="anderson")
                        if not lo <= x <= hi:
                            x = mp.findroot(f, (lo, hi), solver="bisect")
                    else:
                        x = xs[i]
                except (ValueError, ZeroDivisionError):
                    x = mp.findroot(f, (lo, hi), solver="bisect")
                cands.append((phi_mp(x, c), x))
        half = mp.mpf(1) / 2
        if c > half:
            lim = mp.inf
        elif c == half:
            lim = 1 / mp.tanh(1)
        else:
            lim = mp.mpf(0)
        cands.append((1 / mp.tanh(1), mp.mpf(0)))     # x = 0 (a local maximum, never the minimum)
        best = min(cands, key=lambda t: t[0])
        if lim < best[0]:
            return lim, mp.inf
        return best


def phi_min(lam) -> tuple[float, float]:
    r"""Global minimum of phi_lambda over R and a minimiser x >= 0 (mpmath, 30 and 45 digits).

    Method: phi is evaluated on a grid of 1342 points of [1e-12, 4e6] (geometric below 0.005, step
    0.005 up to 4, then geometric), every grid-local minimum is refined by a bracketing root search on the closed form
    phi' = (p/T1)(psi' + c G psi / a); x = 0 (phi(0) = 1/T1, a local maximum) and the limit at
    infinity (+oo if c > 1/2, 1/T1 if c = 1/2, 0 if c < 1/2) are compared too.  The computation is
    repeated at 45 digits and the two results must agree to 1e-25 (else RuntimeError).

    Returns ``(min, argmin)`` as floats.  If the infimum is only approached as |x| -> oo
    (-1/2 <= c < 1/2, where inf phi = 0 is not attained), ``argmin`` is ``math.inf``.
    """
    lamf = check_lambda(lam)
    with mp.workdps(60):
        c = mp.mpf(lamf) - 1 / mp.tanh(1)
    if c > PHI_MIN_C_MAX:
        raise InputError(f"lam={lamf!r}: phi_min is computed for lambda - 1/tanh(1) <= {PHI_MIN_C_MAX:g} only "
                         f"(its grid starts at 1e-12; phi's dip lies near 0.3 (lambda - 1/tanh(1))^(-1/2))")
    m1, x1 = phi_min_of_c(c, 30)
    m2, x2 = phi_min_of_c(c, 45)
    with mp.workdps(45):
        if mp.isinf(x1) != mp.isinf(x2):
            raise RuntimeError(f"phi_min({lamf}): precisions disagree on where the infimum is")
        if not mp.isinf(x1) and (abs(m1 - m2) > mp.mpf(10) ** -25 * max(1, abs(m2))
                                 or abs(x1 - x2) > mp.mpf(10) ** -20 * max(1, abs(x2))):
            raise RuntimeError(f"phi_min({lamf}): 30 and 45 digit results disagree: {m1} vs {m2}")
    return float(m2), (math.inf if mp.isinf(x2) else float(x2))
