r"""The independent checker of phi certificates, and the certificate format it defines.

A certificate (:class:`fxtsym.verification.certificate.PhiCertificate`, or its JSON form
``phi_certificate.json`` written by ``fxtsym verify``) claims either that phi_lambda(x) > 0 for
every real x, or that a stated x is a counterexample.  :func:`check_certificate` re-verifies the
claim from the few numbers it needs (lambda, eps, R, the box endpoints, or the counterexample),
with code written separately from the certifier's: psi from the printed (11) with cosh, psi' by
arb_series Taylor arithmetic, its own near-0 and tail premises.

This module depends on the standard library and python-flint only, so that
``verify/check_certificate.py`` can load it by file path and re-check a certificate without the
rest of fxtsym (no CasADi, no SymPy).
"""
from __future__ import annotations

import math

from flint import arb, arb_series, ctx

__all__ = ["check_certificate", "claim_text", "arb_precision", "LAMBDA_LO_STR", "DEFAULT_PREC"]

#: the exact lower end of the positivity set, as a formula (the "lambda" of the endpoint certificate)
LAMBDA_LO_STR = "1/tanh(1)-1/2"
#: default working precision of arb, in bits
DEFAULT_PREC = 64


class arb_precision:
    """Context manager: set flint.ctx.prec, restore on exit."""

    def __init__(self, bits):
        self.bits = int(bits)

    def __enter__(self):
        self.old = ctx.prec
        ctx.prec = self.bits
        return self

    def __exit__(self, *exc):
        ctx.prec = self.old
        return False




def _chk_psi(A: arb, c: arb) -> arb:
    """psi = phi T1 / p written directly from the printed (11): independent of :func:`_psi`.

    (11)/p times T1 = tanh(r)/(2r) + 1/(2 cosh^2 r) + c tanh(r)/r (2 y ln a + tanh(y) cosh^2 y)/cosh^2 y,
    with the brace divided out term by term, (2 y ln a)/cosh^2 y + tanh y (so that the huge
    cosh^2 y of large |x| does not appear in a numerator and a denominator).
    """
    r = A.sqrt()
    th = r.tanh()
    ch2 = r.cosh() ** 2
    y = A * A
    brace = 2 * y * A.log() / y.cosh() ** 2 + y.tanh()
    return th / (2 * r) + 1 / (2 * ch2) + c * th / r * brace


def _chk_phi(A: arb, c: arb) -> arb:
    """phi = a^(c tanh(a^2)) psi / tanh(1), for a ball A > 0."""
    return (c * (A * A).tanh() * A.log()).exp() * _chk_psi(A, c) / arb(1).tanh()


def claim_text(cert) -> str:
    """The proved statement of a certificate, as text: only numbers the certificate proves (and
    :func:`check_certificate` re-checks) appear in it, never a float formatted from elsewhere."""
    d = cert.to_dict() if hasattr(cert, "to_dict") else cert
    if d.get("positive"):
        return "phi_lambda > 0 on R (proved)"
    x = d.get("counterexample")
    if x is None:
        return "phi_lambda > 0 on R is not decided (inconclusive)"
    if d.get("phi_counterexample_upper_str"):
        return f"phi({x!r}) <= {d['phi_counterexample_upper_str']} < 0 (proved)"
    su = d.get("psi_counterexample_upper")
    return (f"phi({x!r}) < 0 (proved: phi = (p/tanh 1) psi with p > 0, and psi({x!r}) <= "
            f"{su!r} < 0; |phi({x!r})| is below the binary64 range)" if su is not None else
            f"phi({x!r}) < 0 (proved: phi = (p/tanh 1) psi with p > 0 and psi({x!r}) < 0)")


def _chk_dpsi(A: arb, c: arb) -> arb:
    """Enclosure of d psi/da on A by Taylor arithmetic (arb_series, order 1), same formula as _chk_psi."""
    t = arb_series([A, 1], prec=2)
    r = t.sqrt()
    e2r = (2 * r).exp()
    th = (e2r - 1) / (e2r + 1)
    er = r.exp()
    ch = (er + 1 / er) / 2
    y = t * t
    ey = y.exp()
    chy = (ey + 1 / ey) / 2
    e2y = (2 * y).exp()
    thy = (e2y - 1) / (e2y + 1)
    brace = 2 * y * t.log() / (chy * chy) + thy
    s = th / (2 * r) + 1 / (2 * ch * ch) + c * th / r * brace
    return s[1]


def _chk_psi_lower(lo: float, hi: float, c: arb):
    """A proved lower bound (an exact arb number) of psi on [lo, hi]: the best of the natural enclosure,
    monotonicity from the enclosure of psi' (min at an end) and the mean-value form; None if none is finite."""
    X = arb.union(arb(lo), arb(hi))
    cands = [_chk_psi(X, c)]
    try:
        d = _chk_dpsi(X, c)
    except ValueError:          # a series denominator ball contains 0 (box too wide): natural enclosure only
        d = None
    if d is not None:
        if d > 0:
            cands.append(_chk_psi(arb(lo), c))
        elif d < 0:
            cands.append(_chk_psi(arb(hi), c))
        m = 0.5 * (lo + hi)
        cands.append(_chk_psi(arb(m), c) + d * arb(0, 0.5 * (hi - lo)))
    lows = [arb(v.lower()) for v in cands if v.is_finite()]
    if not lows:
        return None
    best = lows[0]
    for v in lows[1:]:
        if v > best:
            best = v
    return best


def _chk_p(X: arb, c: arb) -> arb:
    """p = a^(c tanh(a^2)) > 0 on the ball X (a > 0), the factor with phi = p psi / tanh(1)."""
    return X ** (c * (X * X).tanh())


def _chk_box(lo: float, hi: float, c: arb, depth: int, phi_lb: float | None = None) -> bool:
    """psi > 0 on [lo, hi], and, if ``phi_lb`` is given, phi = p psi/tanh(1) >= phi_lb there (the box's stated
    lower bound); a box that fails is subdivided up to ``depth`` times (still a proof)."""
    L = _chk_psi_lower(lo, hi, c)
    if L is not None and L > 0:
        if phi_lb is None:
            return True
        X = arb.union(arb(lo), arb(hi))
        if arb(_chk_p(X, c).lower()) * L / arb(1).tanh() >= arb(phi_lb):
            return True
    m = 0.5 * (lo + hi)
    if depth <= 0 or not (lo < m < hi):
        return False
    return _chk_box(lo, m, c, depth - 1, phi_lb) and _chk_box(m, hi, c, depth - 1, phi_lb)


def _chk_near0(eps: float, c: arb, stated: dict | None = None) -> bool:
    """Re-derivation of the near-0 bound (N1)-(N4) of :func:`near0_bound`, written separately; the stated
    ``psi_lower_bound`` and ``phi_lower_bound`` of the certificate (if present) must not exceed it."""
    E = arb(eps)
    if not (eps > 0 and E * E < arb(-1).exp()):        # eps <= e^(-1/2)  <=>  eps^2 <= 1/e
        return False
    cmax = arb(abs(c).upper())
    s = E * E * (1 - 2 * E.log())                      # eps^2 + 2 eps^2 |ln eps|
    F = 1 - 2 * cmax * s                               # 2 F
    low_tc = 1 - E / 3
    lb = (F * low_tc if F > 0 else F) + (1 - E)        # 2 LB
    if not lb > 0:
        return False
    for key, bound in (("psi_lower_bound", lb / 2),
                       ("phi_lower_bound", (-cmax * E * E * (-E.log())).exp() * (lb / 2) / arb(1).tanh())):
        v = (stated or {}).get(key)
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not arb(v) <= bound:
            return False
    return True


def _chk_tail(R: float, c: arb) -> bool:
    """Premises of the tail lemma: c >= -1/2, R >= 2, k(R) > 0 (k written out again)."""
    if not (math.isfinite(R) and R >= 2.0):
        return False
    Ra = arb(R)
    k = 2 * Ra ** 2 - 2 * Ra.sqrt() - arb(2).log() - arb(1.5) * Ra.log() - Ra.log().log()
    return bool(2 * c + 1 >= 0) and bool(k > 0)


def check_certificate(cert, *, depth: int = 12) -> bool:
    """Independently re-verify a certificate dict (as produced by ``PhiCertificate.to_dict``).

    Only lambda (or "c" for the exact endpoint certificate), eps, R and the box endpoints are
    read; every bound is recomputed with code separate from the certifier's (psi from the printed
    (11) with cosh, psi' by arb_series Taylor arithmetic; a box that fails the first test may be
    subdivided up to ``depth`` times by the checker itself, which is still a proof).

    For a positive certificate it checks: boxes are finite floats with lo < hi, the first lo is
    eps, each hi equals the next lo exactly, the last hi is R; psi > 0 on every box; the near-0
    and tail premises; and every stated bound is a bound: phi >= the box's third number (its lower
    bound of phi) on the box, the middle region's ``min_lower_bound`` <= every box bound, and the
    near-0 ``psi_lower_bound``/``phi_lower_bound`` <= the bound the checker derives itself.  For a
    negative certificate (positive False) it checks that phi at the stored counterexample is < 0 by
    an arb upper bound, and that every bound the certificate states is one:
    ``psi_counterexample_upper`` (psi(x) <= it < 0), ``phi_counterexample_upper`` (phi(x) <= it < 0)
    and ``phi_counterexample_upper_str`` (the same number).  Returns True iff the certificate's
    claims are verified; False otherwise (never raises on bad data).
    """
    try:
        d = cert.to_dict() if hasattr(cert, "to_dict") else cert
        prec = int(d.get("prec", DEFAULT_PREC))
        prec = max(DEFAULT_PREC, min(prec, 1 << 12))
    except (KeyError, TypeError, ValueError, AttributeError):
        return False
    # the working precision only affects sharpness, never soundness: retry at higher precision
    for bits in (prec, 2 * prec, 4 * prec):
        if _check_at(d, bits, depth):
            return True
    return False


def _bound(v):
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) or not float(v) < 0:
        raise ValueError("a stated bound must be a finite negative number")
    return float(v)


def _stated_bounds_hold(d: dict, A: arb, c: arb) -> bool:
    su = _bound(d.get("psi_counterexample_upper"))
    pu = _bound(d.get("phi_counterexample_upper"))
    ps = d.get("phi_counterexample_upper_str")
    if su is not None and not _chk_psi(A, c) <= arb(su):
        return False
    if pu is not None and not _chk_phi(A, c) <= arb(pu):
        return False
    if ps is not None and (pu is None or not isinstance(ps, str) or float(ps) != pu):
        return False
    return True


def _check_at(d: dict, prec: int, depth: int) -> bool:
    try:
        with arb_precision(prec):
            lam = d["lambda"]
            if lam == LAMBDA_LO_STR:
                if float(d["c"]) != -0.5:
                    return False
                c = arb(-0.5)
            else:
                if isinstance(lam, bool) or not isinstance(lam, (int, float)):
                    return False
                lam = float(lam)
                if not (math.isfinite(lam) and lam > 0):
                    return False
                c = arb(lam) - 1 / arb(1).tanh()
            if not d.get("positive"):
                x = d.get("counterexample")
                if x is None or isinstance(x, bool) or not math.isfinite(float(x)) or float(x) == 0:
                    return False
                A = arb(abs(float(x)))
                if not _chk_psi(A, c) < 0:
                    return False
                return _stated_bounds_hold(d, A, c)
            reg = d["regions"]
            eps = float(reg["near0"]["eps"])
            mid = reg["middle"]
            R = float(reg["tail"]["R"])
            if float(mid.get("eps", eps)) != eps or float(mid.get("R", R)) != R:
                return False
            if not _chk_near0(eps, c, reg["near0"]):
                return False
            if not _chk_tail(R, c):
                return False
            boxes = mid["box_list"]
            if not boxes:
                return False
            prev = eps
            lbs = []
            for b in boxes:
                lo, hi = b[0], b[1]
                if isinstance(lo, bool) or isinstance(hi, bool):
                    return False
                lo, hi = float(lo), float(hi)
                if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and lo == prev and lo > 0):
                    return False
                prev = hi
                lb = b[2] if len(b) > 2 else None
                if lb is not None:
                    if isinstance(lb, bool) or not isinstance(lb, (int, float)) or not math.isfinite(lb):
                        return False
                    lbs.append(float(lb))
            if prev != R:
                return False
            stated_min = mid.get("min_lower_bound")
            if stated_min is not None:
                if (isinstance(stated_min, bool) or not isinstance(stated_min, (int, float))
                        or not (lbs and stated_min <= min(lbs))):
                    return False
            for b in boxes:
                lb = float(b[2]) if len(b) > 2 and b[2] is not None else None
                if not _chk_box(float(b[0]), float(b[1]), c, depth, lb if lb is not None and lb > 0 else None):
                    return False
            return True
    except (KeyError, TypeError, ValueError, IndexError, AttributeError):
        return False
