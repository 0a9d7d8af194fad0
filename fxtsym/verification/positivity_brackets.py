r"""Rigorous brackets of both ends of the positivity set P = {lambda : phi_lambda > 0 on R} (Lemma 2.3 b)).

P is an interval (:mod:`.certificate`, fact 3), P = [1/tanh(1) - 1/2, 8.13442268...): each end is bracketed by a
lambda that :func:`~.certificate.certify_phi` proves positive and one where it proves a counterexample.
"""
from __future__ import annotations

from dataclasses import dataclass

import mpmath as mp

from ..core.errors import InputError
from .certificate import LAMBDA_LO_STR, certify_lower_endpoint, certify_phi
from . import psi as psi_terms

__all__ = ["Bracket", "positivity_range", "admissible_design_range", "lambda_hi_estimate"]


def _mp_H(a):
    """c_x = -(tc + s2)/(2 tc G): psi(a, c) = tc G (c - c_x), so for G < 0 psi > 0 iff c < c_x."""
    tc, s2, G = psi_terms.parts(a, mp.mpf(0), psi_terms.MPMATH)[:3]
    return -(tc + s2) / (2 * tc * G)


def lambda_hi_estimate(dps: int = 40):
    """(lambda_hi, x*) as mpf: lambda_hi = 1/T1 + min over 0 < a < s_m of c_a (not rigorous by itself)."""
    with mp.workdps(dps + 10):
        f = lambda a: mp.diff(_mp_H, a)
        a = mp.findroot(f, mp.mpf("0.364"))
        return +(_mp_H(a) + 1 / mp.tanh(1)), +a


@dataclass(frozen=True)
class Bracket:
    """A rigorous bracket [lo, hi] of one end lambda* of the positivity set.

    ``inside`` is the end ("lo" or "hi") that certify_phi proved positive; at the other end
    ``counterexample_x`` has phi < 0 proved by an arb upper bound ``phi_upper``.
    Iterating gives (lo, hi), so ``lo, hi = bracket`` works.
    """

    lo: float
    hi: float
    inside: str
    lam_star: str
    counterexample_x: float
    phi_upper: float
    rel_width: float
    certificate_seconds: float
    exact: str = ""

    def __iter__(self):
        return iter((self.lo, self.hi))

    def to_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _bracket_end(star_mp, digits, inside_side, label):
    """Bracket around star_mp: the point on ``inside_side`` must be certified, the other refuted."""
    rel = 10.0 ** (-digits)
    with mp.workdps(40):
        w = mp.mpf(rel) * abs(star_mp)
        for frac in (mp.mpf(1) / 4, mp.mpf(1) / 16, mp.mpf(1) / 64):
            below = float(star_mp - frac * w)
            above = float(star_mp + frac * w)
            lin, lout = (below, above) if inside_side == "lo" else (above, below)
            cin = certify_phi(lin, with_min=False)
            cout = certify_phi(lout, with_min=False)
            if cin.positive and cout.status == "counterexample":
                lo, hi = min(lin, lout), max(lin, lout)
                return Bracket(lo=lo, hi=hi, inside=inside_side, lam_star=mp.nstr(star_mp, 25),
                               counterexample_x=cout.counterexample,
                               phi_upper=cout.phi_counterexample_upper,
                               rel_width=(hi - lo) / float(abs(star_mp)),
                               certificate_seconds=cin.seconds + cout.seconds, exact=label)
    raise RuntimeError(f"could not bracket {label} at {digits} digits")


def positivity_range(digits: int = 6) -> tuple[Bracket, Bracket]:
    r"""Rigorous brackets of both ends of P = {lambda > 0 : phi_lambda > 0 on R}.

    P is an interval (psi is affine in c, module docstring, fact 3), so it is determined by its
    ends.  Returns ``(lo_bracket, hi_bracket)``, each of relative width <= 10^-digits:

    * lower end lambda_lo = 1/tanh(1) - 1/2 (closed form; included in P, see
      :func:`certify_lower_endpoint`): certify_phi(lo_bracket.hi) is positive and at
      lo_bracket.lo there is a proved counterexample, at large x (the infimum of phi there is
      approached only as x -> oo: phi -> 0^- at infinity, so the counterexample is where
      2 sqrt(x) e^(-2 sqrt x) ~ |1/2 + c|, x ~ 100 for |1/2 + c| ~ 1e-7).
    * upper end lambda_hi = 8.13442268463... (excluded from P; phi_{lambda_hi} has a double zero at
      x* = 0.364032...): certify_phi(hi_bracket.lo) is positive, and at hi_bracket.hi there is a
      proved counterexample near x*.

    Together with convexity: [lo_bracket.hi, hi_bracket.lo] is inside P (proved) and P lies
    inside (lo_bracket.lo, hi_bracket.hi) (proved).
    """
    if not isinstance(digits, int) or digits < 1 or digits > 14:
        raise InputError(f"digits={digits!r} breaks the rule: an integer in 1..14")
    with mp.workdps(40):
        lam_lo = 1 / mp.tanh(1) - mp.mpf(1) / 2
    lam_hi, _ = lambda_hi_estimate(40)
    endpoint = certify_lower_endpoint()
    lo_label = LAMBDA_LO_STR + (" (included: certify_lower_endpoint() proved c = -1/2)" if endpoint.positive
                                else " (endpoint itself not proved)")
    lo_b = _bracket_end(lam_lo, digits, "hi", lo_label)
    hi_b = _bracket_end(lam_hi, digits, "lo", "1/tanh(1) + min_{0<a<s_m} (tc+s2)/(2 tc |G|) (excluded)")
    return lo_b, hi_b


def admissible_design_range(digits: int = 6) -> dict:
    r"""lambda satisfying both (7) of Lemma 2.2 and phi_lambda > 0 (Lemma 2.3 b)).

    (7) lambda >= (theta/2 + 1)/tanh(1) for some theta > 1  <=>  lambda > 1.5/tanh(1) = 1.96955...
    Positivity: lambda in [1/tanh(1) - 1/2, lambda_hi).  Since 1.5/tanh(1) > 1/tanh(1) - 1/2, the
    admissible set is the open interval (1.5/tanh(1), lambda_hi), lambda_hi = 8.13442268...;
    "proved_inside" is (1.5/tanh(1), hi_bracket.lo] (convexity + the certificate at hi_bracket.lo).
    """
    lo_b, hi_b = positivity_range(digits)
    with mp.workdps(30):
        l7 = mp.mpf(3) / 2 / mp.tanh(1)
    return {
        "condition_7_lower_exclusive": float(l7),
        "condition_7_lower_str": mp.nstr(l7, 20),
        "upper_exclusive_bracket": [hi_b.lo, hi_b.hi],
        "upper_star": hi_b.lam_star,
        "proved_inside": [float(l7), hi_b.lo],
        "positivity_lower_bracket": [lo_b.lo, lo_b.hi],
    }
