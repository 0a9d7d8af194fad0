r"""Rigorous certificates (arb ball arithmetic) that phi_lambda(x) > 0 on all of R, Lemma 2.3 b).

Notation (as in :mod:`fxtsym.core.scalar`): ``a = |x|``, ``r = sqrt(a)``, ``y = a^2``, ``T1 = tanh(1)``,
``c = lambda - 1/T1``.  For x != 0, eq. (11) reads

    phi = tox/2 + p sech^2(r)/(2 T1) + c tox (2 y ln a sech^2(y) + tanh(y)),
    p   = a^(c tanh(y)) = exp(c tanh(y) ln a) > 0,     tox = tau/x = tc p / T1,   tc = tanh(r)/r,

and phi(0) = 1/T1 (the limit).  Factoring out the positive number p/T1:

    phi = (p/T1) psi,     psi(a, c) = tc (1/2 + c G) + s2/2,
    G(a) = tanh(a^2) + 2 a^2 ln(a) sech^2(a^2),     s2 = sech^2(sqrt a).                    (P)

Three facts organise everything in this module:

1. **Evenness.**  phi depends on x only through a = |x| (every term above is a function of |x|;
   the sign(x) of tau cancels against the 1/x), so phi(-x) = phi(x) and x >= 0 suffices.
2. **sign(phi) = sign(psi)**, because p/T1 > 0.  All proofs below are proofs of psi > 0.
3. **psi is affine in c for fixed a** (P).  Hence for every x the set {c : psi(x, c) > 0} is an
   open half-line, all of R, or empty, and the positivity set
   P = {lambda : phi_lambda > 0 on R} = intersection over x of those sets is an *interval*
   (convex): if certify_phi proves lambda_1 and lambda_2, every lambda in between is proved.

Exact description of P (proved by :func:`fxtsym.verification.positivity_brackets.positivity_range`):

* lower end: lambda_lo = 1/tanh(1) - 1/2 = 0.8130352854993313036...  (c = -1/2), *included*.
  For c < -1/2, psi/tc -> 1/2 + c < 0 as a -> oo (G -> 1, s2/tc -> 0), so phi < 0 at some
  large finite x (and phi -> 0^- as x -> oo); c = -1/2 is certified by
  :func:`certify_lower_endpoint`.
* upper end: lambda_hi = 1/tanh(1) + min_{a : G(a) < 0} (tc + s2)/(2 tc |G|) = 8.13442268463123...
  (for G < 0, psi(a, c) = tc G (c - c_a) with c_a = -(tc + s2)/(2 tc G), so psi > 0 iff c < c_a;
  numerically G < 0 exactly on 0 < a < s_m = 0.583080..., the root of Lemma 2.1, and c_a -> +oo at
  both ends of that interval, so the minimum is attained), at x* = 0.36403211304746788...; hence
  phi_{lambda_hi}(x*) = 0 and lambda_hi is *excluded*.  The location of lambda_hi is found by
  mpmath; what is *proved* is the bracket of :func:`positivity_range`.
* so P = [1/tanh(1) - 1/2, 8.1344226846...).  For c < 1/2 (lambda < 1/T1 + 1/2 = 1.813...)
  phi -> 0 as |x| -> oo (inf phi = 0, not attained: positive but not bounded away from 0);
  for c > 1/2, phi -> +oo and the minimum is attained at a finite x.

The certificate of :func:`certify_phi` covers [0, oo) by three regions:

* near 0, [0, eps]: the closed-form bound of :func:`near0_bound`;
* middle, [eps, R]: branch and bound on psi with arb balls (natural enclosure, monotonicity
  from an enclosure of psi', mean-value form), every box endpoint a binary64 number;
* tail, [R, oo): the lemma of :func:`tail_premises` (needs c >= -1/2, R >= 2, k(R) > 0).
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from typing import Any

import mpmath as mp
from flint import arb, ctx

from ..core.errors import InputError
from ..core.numeric import check_lambda
from . import psi as psi_terms
from .checker import DEFAULT_PREC as _DEFAULT_PREC, LAMBDA_LO_STR, arb_precision, check_certificate, claim_text
from .phi_minimum import PHI_MIN_C_MAX, phi_min, phi_min_of_c, phi_mp

__all__ = [
    "PhiCertificate",
    "certify_phi",
    "certify_lower_endpoint",
    "check_certificate",
    "claim_text",
    "arb_precision",
    "near0_bound",
    "tail_premises",
    "LAMBDA_LO_STR",
]

_R_DEFAULT = 2.0


def _T1():
    return arb(1).tanh()


def _c_of_lam(lam):
    """c = lambda - 1/tanh(1) as an arb ball (lambda is an exact binary64 number)."""
    return arb(lam) - 1 / _T1()


def _f(x: arb, down=True) -> float:
    """A float bound of a ball: a lower bound (down) or an upper bound, rounded outward."""
    if down:
        v = float(x.lower())
        return math.nextafter(v, -math.inf) if math.isfinite(v) else v
    v = float(x.upper())
    return math.nextafter(v, math.inf) if math.isfinite(v) else v


# ---------------------------------------------------------------------------------------------
# arb enclosures of psi and psi' (certifier side)
# ---------------------------------------------------------------------------------------------

def _parts(A: arb, c: arb):
    """Enclosures over the ball A (A > 0) of tc, s2, G, T, sy, L, y and psi (:func:`fxtsym.verification.psi.parts`)."""
    return psi_terms.parts(A, c, psi_terms.ARB)


def _psi(A: arb, c: arb) -> arb:
    return _parts(A, c)[-1]


def _dpsi(A: arb, c: arb) -> arb:
    """Enclosure of d psi/da over A, from the closed form of :mod:`fxtsym.verification.psi` (checked against mpmath in the
    tests)."""
    return psi_terms.dpsi(_parts(A, c), A, c)


def _p(A: arb, c: arb) -> arb:
    """p = a^(c tanh(a^2)) = exp(c tanh(a^2) ln a) over A (A > 0)."""
    return (c * (A * A).tanh() * A.log()).exp()


def _phi_point(x: float, c: arb) -> arb:
    """Ball enclosure of phi_lambda(x) at a binary64 point x (x != 0)."""
    A = arb(abs(x))
    return _p(A, c) * _psi(A, c) / _T1()


def _box_lower(lo: float, hi: float, c: arb):
    """A rigorous lower bound (arb, exact) of psi on [lo, hi] and the method that gave it."""
    X = arb.union(arb(lo), arb(hi))          # a ball containing [lo, hi]
    nat = _psi(X, c)
    if nat > 0:
        return nat.lower(), "natural"
    d = _dpsi(X, c)
    if d > 0:                                  # psi increasing on [lo, hi]: min at lo
        v, how = _psi(arb(lo), c), "increasing"
    elif d < 0:                                # decreasing: min at hi
        v, how = _psi(arb(hi), c), "decreasing"
    else:                                      # mean value form psi(m) + psi'(X) (X - m)
        m = 0.5 * (lo + hi)
        v, how = _psi(arb(m), c) + d * arb(0, 0.5 * (hi - lo)), "mean-value"
    lb_nat, lb_v = nat.lower(), v.lower()
    return (lb_v, how) if lb_v > lb_nat else (lb_nat, "natural")


# ---------------------------------------------------------------------------------------------
# near 0 and tail lemmas
# ---------------------------------------------------------------------------------------------

def near0_bound(eps: float, c: arb) -> dict:
    r"""Lower bound of psi and phi on [0, eps] valid on the whole interval, for 0 < eps <= e^(-1/2).

    Inequalities (all for 0 < a <= eps, r = sqrt(a), y = a^2):

    (N1) r - r^3/3 <= tanh r <= r, hence 1 - eps/3 <= 1 - a/3 <= tc <= 1
         (d/dr [tanh r - r + r^3/3] = r^2 - tanh^2 r >= 0).
    (N2) sech^2 r = 1 - tanh^2 r >= 1 - r^2 = 1 - a >= 1 - eps.
    (N3) a^2 |ln a| is increasing on (0, e^(-1/2)) (derivative a(-2 ln a - 1) > 0), so
         a^2 |ln a| <= eta := eps^2 |ln eps|; also tanh y <= y = a^2 <= eps^2 and sech^2 y <= 1, so
         |G| <= a^2 + 2 a^2 |ln a| <= eps^2 + 2 eta.
    (N4) F := 1/2 - |c| (eps^2 + 2 eta) <= 1/2 + c G, and tc F >= min((1 - eps/3) F, F)
         (tc F is linear in tc in [1 - eps/3, 1]).
    Hence psi >= LB := min((1 - eps/3) F, F) + (1 - eps)/2 on (0, eps], and by
    (N5) |c tanh(y) ln a| <= |c| eta, i.e. p >= exp(-|c| eta), phi = p psi / T1 >= exp(-|c| eta) LB / T1
         when LB > 0.  At x = 0, phi = 1/T1 >= that bound (exp(...) <= 1, LB <= 1).
    All quantities are evaluated in arb (outward rounding); |c| is replaced by its upper bound.
    """
    E = arb(eps)
    cabs = arb(c.abs_upper())
    eta = E * E * (-E.log())
    F = 0.5 - cabs * (E * E + 2 * eta)
    lbpsi = (F if not F > 0 else (1 - E / 3) * F) + (1 - E) / 2
    lbphi = (-cabs * eta).exp() * lbpsi / _T1()
    ok_eps = bool(E < arb(-0.5).exp()) and eps > 0
    return {
        "eps": eps,
        "eps_le_exp_minus_half": ok_eps,
        "eta": _f(eta, down=False),
        "F": _f(F),
        "psi_lower_bound": _f(lbpsi),
        "phi_lower_bound": _f(lbphi),
        "proved": bool(ok_eps and lbpsi > 0),
        "_lbpsi": lbpsi,
    }


def _k(R: arb) -> arb:
    """k(a) = 2a^2 - 2 sqrt(a) - ln 2 - (3/2) ln a - ln ln a, the exponent gap of the tail lemma."""
    return 2 * R * R - 2 * R.sqrt() - arb(2).log() - 1.5 * R.log() - R.log().log()


def tail_premises(R: float, c: arb) -> dict:
    r"""Premises of the tail lemma, evaluated in arb.

    **Tail lemma.**  If c >= -1/2, R >= 2 and k(R) > 0, then psi(a, c) > 0 for every a >= R.

    Proof.  For a >= R >= 2 > 1: ln a > 0, so y L sy := a^2 ln(a) sech^2(a^2) > 0.

    * c >= 0: psi = tc (1/2 + c tanh y + 2 c y L sy) + s2/2 >= tc/2 > 0.
    * -1/2 <= c < 0: c tanh y >= c (tanh y < 1) and 2 c y L sy >= -y L sy (since -2c <= 1), so
      psi >= tc (1/2 + c) + tc [ s2/(2 tc) - y L sy ].  Now s2/(2 tc) = r/sinh(2r) > 2 r e^(-2r)
      (sinh(2r) < e^(2r)/2) and sech^2(y) < 4 e^(-2y), so the bracket is
      > 2 sqrt(a) e^(-2 sqrt a) - 4 a^2 ln(a) e^(-2 a^2) >= 0  iff  k(a) >= 0, with
      k(a) = 2a^2 - 2 sqrt(a) - ln 2 - (3/2) ln a - ln ln a.
      k'(a) = 4a - a^(-1/2) - 3/(2a) - 1/(a ln a) >= 8 - 0.71 - 0.75 - 0.73 > 0 for a >= 2,
      so k(a) >= k(R) > 0 on [R, oo), and psi > tc (1/2 + c) >= 0.              QED

    The condition c >= -1/2 is also necessary for positivity at large x: for c < -1/2,
    psi/tc -> 1/2 + c < 0 as a -> oo, so phi < 0 for all large |x|.
    (k(2) = 3.81...; the premise holds for every R >= 2.)
    """
    Rb = arb(R)
    kR = _k(Rb) if R > 1 else arb(-1)
    cge = c + 0.5
    c_ok = bool(cge >= 0)
    return {
        "R": R,
        "R_ge_2": bool(R >= 2.0),
        "k_R_lower": _f(kR),
        "k_R_positive": bool(kR > 0),
        "c_plus_half_lower": _f(cge),
        "c_ge_minus_half": c_ok,
        "c_lt_minus_half": bool(cge < 0),
        "case": "c>=0" if bool(c >= 0) else ("-1/2<=c<0" if c_ok else ("c<-1/2" if bool(cge < 0) else "undecided")),
        "proved": bool(c_ok and R >= 2.0 and kR > 0),
    }


# ---------------------------------------------------------------------------------------------
# certificate objects
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PhiCertificate:
    """The outcome of :func:`certify_phi`.  ``positive`` is True only if every region is proved.

    ``status`` is "proved", "counterexample" or "inconclusive" (neither; never observed in
    practice for binary64 lambda up to 1e12).  For a counterexample x, psi(x) < 0 is proved by an
    arb upper bound, hence phi(x) = (p/T1) psi(x) < 0; ``psi_counterexample_upper`` is that bound
    rounded up to binary64 (< 0); ``phi_counterexample_upper`` (and its ``repr`` in
    ``phi_counterexample_upper_str``) is an arb upper bound of phi(x) itself rounded up to binary64
    and < 0, or None if phi(x) underflows binary64 or its ball is not resolved, e.g. lambda = 1e100
    where phi(x) ~ -10^(-10^99); see ``notes``.  Only these numbers are proved claims:
    ``phi_counterexample_mp`` is phi(x) by mpmath at 40 digits, reported, not proved.
    ``min``/``argmin`` are the global infimum of phi over R and a minimiser x >= 0 from
    :func:`phi_min` (mpmath, 30 digits); ``argmin`` is None when the infimum is approached only as
    |x| -> oo.  They are reported numbers, not part of the proof.
    """

    lam: Any
    c: str
    positive: bool
    status: str
    regions: dict
    min: float
    argmin: float | None
    counterexample: float | None
    phi_counterexample_upper: float | None
    phi_counterexample_upper_str: str | None
    phi_counterexample_mp: str | None
    seconds: float
    prec: int
    notes: tuple = field(default_factory=tuple)
    psi_counterexample_upper: float | None = None

    def to_dict(self) -> dict:
        return {
            "lambda": self.lam,
            "c": self.c,
            "positive": self.positive,
            "status": self.status,
            "regions": copy.deepcopy(self.regions),
            "min": self.min,
            "argmin": self.argmin,
            "counterexample": self.counterexample,
            "phi_counterexample_upper": self.phi_counterexample_upper,
            "phi_counterexample_upper_str": self.phi_counterexample_upper_str,
            "phi_counterexample_mp": self.phi_counterexample_mp,
            "seconds": self.seconds,
            "prec": self.prec,
            "notes": list(self.notes),
            "psi_counterexample_upper": self.psi_counterexample_upper,
        }

    def claim(self) -> str:
        """The proved statement about phi, as text (see :func:`fxtsym.verification.checker.claim_text`)."""
        return claim_text(self.to_dict())


def _choose_eps(c: arb):
    """Largest eps = 2^-k (k >= 1) whose near-0 bound gives psi >= 1/4 (else the first with > 0)."""
    first_pos = None
    for k in range(1, 400):
        eps = 2.0 ** -k
        nb = near0_bound(eps, c)
        if nb["proved"]:
            if nb["_lbpsi"] >= 0.25:
                return eps, nb
            if first_pos is None:
                first_pos = (eps, nb)
    if first_pos is not None:
        return first_pos
    return 2.0 ** -60, near0_bound(2.0 ** -60, c)


def _find_tail_counterexample(c: arb, R: float):
    """For c < -1/2: a point a >= R with psi(a) < 0 proved in arb (geometric search)."""
    with arb_precision(max(ctx.prec, 128)):
        for j in range(0, 2000):
            a = R * 2.0 ** (j / 8)
            if not math.isfinite(a) or a > 1e300:
                break
            if _psi(arb(a), c) < 0:
                return a
    return None


def _mp_phi_str(x, c_mp, dps=40):
    with mp.workdps(dps):
        return mp.nstr(phi_mp(mp.mpf(x), c_mp), 30)


def _certify(c: arb, lam_repr, c_repr: str, c_mp, R, min_width, max_boxes, prec, with_min=True) -> PhiCertificate:
    t0 = time.perf_counter()
    notes = []
    R = _R_DEFAULT if R is None else float(R)
    if not (math.isfinite(R) and R >= 2.0):
        raise InputError(f"R={R!r} breaks the rule: the tail lemma needs a finite R >= 2")
    regions: dict = {}
    # ---- tail first (it decides c < -1/2 cheaply) -------------------------------------------
    tail = tail_premises(R, c)
    regions["tail"] = tail
    cex = None
    if tail["c_lt_minus_half"]:
        a = _find_tail_counterexample(c, R)
        if a is not None:
            cex = a
            notes.append("c < -1/2: psi/tc -> 1/2 + c < 0 as x -> oo; counterexample found in the tail")
    # ---- near 0 -------------------------------------------------------------------------------
    eps, nb = _choose_eps(c)
    nb = {k: v for k, v in nb.items() if not k.startswith("_")}
    regions["near0"] = nb
    # ---- middle: branch and bound ------------------------------------------------------------
    boxes = []
    stack = [(eps, R)]
    status = "proved"
    n_eval = 0
    min_lb = math.inf
    counts = {"natural": 0, "increasing": 0, "decreasing": 0, "mean-value": 0}
    while stack and cex is None:
        lo, hi = stack.pop()
        lb, how = _box_lower(lo, hi, c)
        n_eval += 1
        if lb > 0:
            X = arb.union(arb(lo), arb(hi))
            phil = _f(_p(X, c) * lb / _T1())
            boxes.append([lo, hi, phil])
            counts[how] += 1
            min_lb = min(min_lb, phil)
            continue
        m = 0.5 * (lo + hi)
        vm = _psi(arb(m), c)
        if vm < 0:
            cex = m
            break
        if hi - lo <= min_width * max(1.0, m) or not (lo < m < hi) or n_eval > max_boxes:
            status = "inconclusive"
            notes.append(f"box [{lo!r}, {hi!r}] neither proved nor refuted at width {hi - lo:.3g}")
            break
        stack.append((m, hi))
        stack.append((lo, m))
    regions["middle"] = {
        "eps": eps,
        "R": R,
        "boxes": len(boxes),
        "evaluations": n_eval,
        "methods": counts,
        "complete": bool(cex is None and status == "proved" and not stack),
        "min_lower_bound": (min_lb if boxes else None),
        "box_list": boxes,
    }
    # ---- outcome ------------------------------------------------------------------------------
    phi_up = phi_at_cex = phi_up_str = psi_up = None
    if cex is not None:
        status = "counterexample"
        with arb_precision(max(ctx.prec, 128)):
            psib = _psi(arb(cex), c)
            phib = _phi_point(cex, c)
        if not psib < 0:   # cannot happen (cex was chosen with psi < 0); never claim without proof
            status = "inconclusive"
            notes.append("counterexample lost on re-evaluation")
        else:
            psi_up = _f(psib, down=False)          # psi(x) <= psi_up < 0, rounded up
            if not psi_up < 0:
                psi_up = None
            # a stated bound of phi itself only if arb proves phi(x) <= it < 0 (rounded up to binary64)
            up = _f(phib, down=False) if phib < 0 else None
            if up is not None and math.isfinite(up) and up < 0:
                phi_up, phi_up_str = up, repr(up)
            else:
                notes.append("phi = (p/T1) psi with p = exp(c tanh(x^2) ln|x|) > 0 and psi(x) < 0 proved by arb; "
                             "no binary64 upper bound of phi(x) itself is stated (|phi(x)| underflows binary64 or "
                             "its ball is not resolved); the proved claim is psi(x) <= psi_counterexample_upper < 0")
        phi_at_cex = _mp_phi_str(cex, c_mp)
    elif status == "proved":
        if not (nb["proved"] and tail["proved"] and regions["middle"]["complete"]):
            status = "inconclusive"
            notes.append("a region premise failed: " + ", ".join(
                k for k, ok in (("near0", nb["proved"]), ("tail", tail["proved"]),
                                ("middle", regions["middle"]["complete"])) if not ok))
    positive = status == "proved"
    mn, amin = (math.nan, None)
    if with_min:
        mn, amin = phi_min_of_c(c_mp, 30)
        mn = float(mn)
        amin = None if (amin is None or mp.isinf(amin)) else float(amin)
        if math.isnan(mn):
            notes.append(f"min/argmin not computed: c > {PHI_MIN_C_MAX:g}, phi's dip lies below the grid of phi_min")
    return PhiCertificate(
        lam=lam_repr, c=c_repr, positive=positive, status=status, regions=regions,
        min=mn, argmin=amin, counterexample=cex, phi_counterexample_upper=phi_up,
        phi_counterexample_upper_str=phi_up_str, phi_counterexample_mp=phi_at_cex, seconds=time.perf_counter() - t0,
        prec=prec, notes=tuple(notes), psi_counterexample_upper=psi_up)


def certify_phi(lam: float | str = 3.0, R: float | None = None, *, prec: int = _DEFAULT_PREC,
                min_width: float = 2.0 ** -44, max_boxes: int = 400_000,
                with_min: bool = True) -> PhiCertificate:
    r"""Prove phi_lambda(x) > 0 for every real x, or find a proved counterexample.

    ``lam`` is converted with :func:`fxtsym.core.numeric.check_lambda` (a positive finite number, a
    string such as "3" is accepted); the certificate is about that binary64 value exactly.
    ``R`` (default 2, must be >= 2) splits the middle region [eps, R] from the tail [R, oo).

    Evenness: phi(-x) = phi(x) because every term of (11) depends on |x| only (tau(x)/x and
    |x|^(...) are even), so the proof is for x >= 0.  Proof structure (module docstring):
    phi = (p/T1) psi with p > 0; psi > 0 on [0, eps] by :func:`near0_bound`, on [eps, R] by
    branch and bound (each box has an arb lower bound > 0), on [R, oo) by :func:`tail_premises`.

    ``prec`` is the working precision in bits; it is raised automatically when the sign of
    c + 1/2 is not decided at that precision (lambda within 2^-prec of 1/tanh(1) - 1/2).
    ``with_min=False`` skips the (mpmath, non-rigorous) reporting of min/argmin.
    """
    lamf = check_lambda(lam)
    bits = int(prec)
    while True:
        with arb_precision(bits):
            c = _c_of_lam(lamf)
            if (c + 0.5 > 0) or (c + 0.5 < 0) or bits >= 4096:
                break
        bits *= 2
    with mp.workdps(60):
        c_mp = mp.mpf(lamf) - 1 / mp.tanh(1)
    with arb_precision(bits):
        c = _c_of_lam(lamf)
        return _certify(c, lamf, mp.nstr(c_mp, 30), c_mp, R, min_width, max_boxes, bits, with_min)


def certify_lower_endpoint(R: float | None = None, *, prec: int = _DEFAULT_PREC) -> PhiCertificate:
    """Certificate for lambda = 1/tanh(1) - 1/2 exactly, i.e. c = -1/2 (an exact dyadic number).

    lambda itself is irrational, but phi depends on lambda only through c, and c = -1/2 is exact in
    arb, so the same three-region proof applies; this shows the lower end of the positivity set
    is included.  The certificate's "lambda" is the string :data:`LAMBDA_LO_STR` and "c" is "-0.5".
    """
    with arb_precision(prec):
        c = arb(-0.5)
        return _certify(c, LAMBDA_LO_STR, "-0.5", mp.mpf(-0.5), R, 2.0 ** -44, 400_000, prec, True)
