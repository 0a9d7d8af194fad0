r"""The independent checker of settling certificates (:mod:`fxtsym.verification.settling_certificate`'s JSON form).

It does not import the certifier: from the inputs a certificate holds (k_s, delta_s, the gains, kappa_x1, a, the
boxes of the mu bound) it re-derives every number with its own code and arguments, and accepts the certificate
only if every stated bound is a bound:

* mu: the boxes cover [eps0, 1] exactly (first lo = eps0, each hi = the next lo, last hi = 1); on [lo, hi] it
  uses h(s) >= lo^(lambda_s tanh(hi^2)) (ln s >= ln lo, tanh(s^2) <= tanh(hi^2), ln lo <= 0), a different
  argument from the certifier's interval extension; eps0 <= e^(-1/2) and the near-0 lemma's bound recomputed;
  mu_lo > 0 and <= every box's bound and the near-0 bound;
* the premises of Lemma 2.1 and of the sliding phase, in arb;
* T_s,max >= 1/((k_s - delta_s)(theta_s - 1)) + 1/(k_s mu_lo - delta_s) with theta_s = lambda_s tanh(1);
  beta_s <= beta(T_s,max); T_slide >= (1/beta_s)(1/(b - 1) + 1/(kappa (1 - a))); T_max,i >= T_s,max + T_slide;
  the certificate's T_max >= every axis's;
* phi_lambda_x1 > 0: a phi certificate for the same lambda_x1 that :func:`fxtsym.verification.checker.check_certificate`
  accepts.

Standard library and python-flint only (and :mod:`.checker`), so that ``verify/check_settling_certificate.py``
can load it by file path without the rest of fxtsym.  :func:`check_settling_certificate` returns True or
False (never raises on bad data); :func:`settling_failures` says why.
"""
from __future__ import annotations

import math

from flint import arb, ctx

try:
    from . import checker as _phi_checker
except ImportError:                 # loaded by file path (verify/check_settling_certificate.py), checker.py beside it
    import fxt_standalone_checker as _phi_checker

__all__ = ["check_settling_certificate", "settling_failures"]

_FORMAT = "fxtsym-settling-1"
_BITS = 128


def _num(d, k):
    v = d[k]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{k}={v!r} is not a finite number")
    return float(v)


def _mu_ok(m: dict, lam: arb, out: list, ax: str) -> arb | None:
    eps0 = _num(m, "eps0")
    boxes = m["boxes"]
    if not boxes or not (0 < eps0 <= math.exp(-0.5) * (1 - 1e-12)):
        out.append(f"{ax}: mu: eps0 = {eps0!r} not in (0, e^(-1/2)) or no boxes")
        return None
    mu_lo = _num(m, "mu_lo")
    if not mu_lo > 0:
        out.append(f"{ax}: mu_lo = {mu_lo!r} is not > 0")
        return None
    prev = eps0
    for bx in boxes:
        lo, hi, lb = (float(x) for x in bx)
        if lo != prev or not hi > lo or not all(math.isfinite(x) for x in (lo, hi, lb)):
            out.append(f"{ax}: mu: the boxes do not cover [eps0, 1] contiguously at {lo!r}")
            return None
        bound = (lam * (arb(hi) ** 2).tanh() * arb(lo).log()).exp()
        if not (arb(lb) <= bound and arb(mu_lo) <= arb(lb)):
            out.append(f"{ax}: mu: the bound {lb!r} on [{lo!r}, {hi!r}] (or mu_lo below it) is not proved")
            return None
        prev = hi
    if prev != 1.0:
        out.append(f"{ax}: mu: the boxes end at {prev!r}, not 1")
        return None
    e = arb(eps0)
    near = (-lam * e * e * (-e.log())).exp()
    nl = _num(m, "near0_lower")
    if not (arb(nl) <= near and arb(mu_lo) <= arb(nl)):
        out.append(f"{ax}: mu: the near-0 bound {nl!r} (or mu_lo below it) is not proved")
        return None
    return arb(mu_lo)


def _axis(d: dict, out: list) -> float | None:
    ax = str(d.get("axis", "?"))
    k = {n: _num(d, n) for n in ("k_s", "delta_s", "lambda_s", "lambda_x1", "beta_m", "beta_M", "lambda_beta",
                                 "kappa_x1", "a_x1", "T_s_max", "beta_s", "T_slide", "T_max")}
    T1 = arb(1).tanh()
    lam_s, lam_x = arb(k["lambda_s"]), arb(k["lambda_x1"])
    mu = _mu_ok(d["mu"], lam_s, out, ax)
    if mu is None:
        return None
    ks, ds = arb(k["k_s"]), arb(k["delta_s"])
    th = lam_s * T1
    b = lam_x * T1 - arb(0.5)
    kap, a = arb(k["kappa_x1"]), arb(k["a_x1"])
    bm, bM, lb = arb(k["beta_m"]), arb(k["beta_M"]), arb(k["lambda_beta"])
    checks = [
        (th > 1, "theta_s = lambda_s tanh(1) > 1 (22)"),
        (ks > ds, "k_s > delta_s"),
        (ks * mu > ds, "k_s mu_s > delta_s (23)"),
        (b > 1, "b = lambda_x1 tanh(1) - 1/2 > 1 (17)"),
        (bM > bm, "beta_M > beta_m (16)"), (bm > 0, "beta_m > 0 (16)"), (lb > 0, "lambda_beta > 0 (15)"),
        (kap > 0, "kappa_x1 > 0"), (a >= arb(0.5), "a >= 1/2"), (a < 1, "a < 1"),
    ]
    bad = [t for ok, t in checks if not ok]
    if bad:
        out.append(f"{ax}: premise not proved: {bad[0]}")
        return None
    Ts = 1 / ((ks - ds) * (th - 1)) + 1 / (ks * mu - ds)
    if not arb(k["T_s_max"]) >= Ts:
        out.append(f"{ax}: T_s,max = {k['T_s_max']!r} is below (24)'s integral")
        return None
    beta_at = bm + (bM - bm) * (1 - (-(lb * arb(k["T_s_max"]))).exp())
    if not (arb(k["beta_s"]) <= beta_at and arb(k["beta_s"]) > 0):
        out.append(f"{ax}: beta_s = {k['beta_s']!r} is not a lower bound of beta(T_s,max) > 0")
        return None
    slide = (1 / (b - 1) + 1 / (kap * (1 - a))) / arb(k["beta_s"])
    if not arb(k["T_slide"]) >= slide:
        out.append(f"{ax}: T_slide = {k['T_slide']!r} is below the sliding-phase integrals")
        return None
    if not arb(k["T_max"]) >= arb(k["T_s_max"]) + arb(k["T_slide"]):
        out.append(f"{ax}: T_max = {k['T_max']!r} < T_s,max + T_slide")
        return None
    return k["T_max"]


def settling_failures(cert: dict, phi_cert: dict | None) -> list:
    """The reasons a settling certificate is not accepted (empty: accepted).

    Parameters
    ----------
    cert : dict
        The certificate's JSON form (``settling_certificate.json``).
    phi_cert : dict or None
        The phi certificate for its lambda_x1 (``phi_certificate.json``); None fails the premise phi > 0.

    Returns
    -------
    list of str
    """
    out: list = []
    old = ctx.prec
    ctx.prec = _BITS
    try:
        if cert.get("format") != _FORMAT:
            return [f"format {cert.get('format')!r} is not {_FORMAT!r}"]
        if cert.get("proved") is not True:
            return ["the certificate does not claim a proof"]
        T = _num(cert, "T_max")
        axes = cert["axes"]
        if [a.get("axis") for a in axes] != ["x", "y", "z"]:
            return ["the axes are not x, y, z"]
        lam = _num(cert, "phi_lambda_x1")
        if phi_cert is None:
            out.append("no phi certificate: phi_lambda_x1 > 0 (Lemma 2.3) is a premise")
        elif not (phi_cert.get("positive") is True and phi_cert.get("lambda") == lam
                  and _phi_checker.check_certificate(phi_cert)):
            out.append(f"the phi certificate does not prove phi_lambda > 0 for lambda_x1 = {lam!r}")
        for a in axes:
            if _num(a, "lambda_x1") != lam:
                out.append(f"{a.get('axis')}: lambda_x1 differs from the phi certificate's")
                continue
            t = _axis(a, out)
            if t is not None and not T >= t:
                out.append(f"T_max = {T!r} is below axis {a['axis']}'s {t!r}")
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        out.append(f"malformed certificate: {exc}")
    finally:
        ctx.prec = old
    return out


def check_settling_certificate(cert: dict, phi_cert: dict | None) -> bool:
    """True iff every claim of the settling certificate is re-proved (module docstring).

    Parameters
    ----------
    cert : dict
        The certificate's JSON form.
    phi_cert : dict or None
        The phi certificate for its lambda_x1.

    Returns
    -------
    bool
    """
    return not settling_failures(cert, phi_cert)
