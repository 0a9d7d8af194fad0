r"""The settling-time certificate of the fixed-time variant: Theorem F of :mod:`fxtsym.quadrotor.fixed_time`, proved
for a scenario's gains and disturbance bounds with arb ball arithmetic.

For each axis i the certificate states, and :func:`fxtsym.verification.settling_checker.check_settling_certificate`
re-proves from the numbers it holds:

1. mu_lo <= min_{0 < s <= 1} h(s), h(s) = s^(lambda_s tanh(s^2)) of (21): boxes covering [eps0, 1], on each an arb
   enclosure of h (natural interval extension: ln s <= 0 and tanh increasing), and on (0, eps0] the lemma
   h(s) >= exp(-lambda_s eps0^2 |ln eps0|) (tanh y <= y, s^2 |ln s| increasing on (0, e^(-1/2)), eps0 <= e^(-1/2)).
2. The premises of Lemma 2.1 (Theorem 2.1 a): theta_s = lambda_s tanh(1) > 1, k_s > delta_s, k_s mu_lo > delta_s,
   and phi_lambda_x1 > 0 (Lemma 2.3: the phi certificate for lambda_x1, checked by :mod:`.checker`).
3. The reaching integral int_1^inf ds/((k_s - delta_s) s^theta_s) = 1/((k_s - delta_s)(theta_s - 1)) (theta_s > 1)
   plus 1/(k_s mu_lo - delta_s) (|s| < 1 decreases at rate >= k_s mu_lo - delta_s): T_s <= T_s,max.
4. beta_s = beta(T_s,max) of (15), a lower bound (beta increases: beta(t) >= beta_s for t >= T_s,max).
5. The premises of the sliding phase: b = lambda_x1 tanh(1) - 1/2 > 1 (so |tau(x)| >= |x|^b for |x| >= 1),
   kappa_x1 > 0, 1/2 <= a < 1; the integrals int_1^inf dx/(beta_s x^b) = 1/(beta_s (b - 1)) and
   int_0^1 dx/(beta_s kappa x^a) = 1/(beta_s kappa (1 - a)).
6. T_max,i = T_s,max + (1/beta_s)(1/(b - 1) + 1/(kappa (1 - a))), an upper bound; T_max = max_i T_max,i.

Every stated number is a binary64 rounded outward from its arb ball (upper bounds up, lower bounds down), written
as ``repr``.  delta_s,i = sup|d1_i'| + sup|d2_i| of (27) are the proved upper ends of
:func:`fxtsym.verification.gains.disturbance_bounds` over the scenario's horizon (arb branch and bound); the checker takes
them as stated premises.  The analytic facts used (monotonicity of tanh, the comparison lemma) are those of the
proof in docs/fixed-time.md; the certificate proves the numbers.
"""
from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, field

from flint import arb

from .checker import arb_precision

__all__ = ["AxisSettling", "SettlingCertificate", "certify_settling", "mu_lower_bound", "FORMAT"]

#: the certificate format (the checker refuses others)
FORMAT = "fxtsym-settling-1"
_PREC = 96


def _down(x: arb) -> float:
    """A binary64 <= every point of the ball x."""
    v = float(x.lower())
    return v if arb(v) <= x.lower() else math.nextafter(v, -math.inf)


def _up(x: arb) -> float:
    """A binary64 >= every point of the ball x."""
    v = float(x.upper())
    return v if arb(v) >= x.upper() else math.nextafter(v, math.inf)


def _h_box(lo: float, hi: float, lam: arb) -> arb:
    """An enclosure of h(s) = exp(lam tanh(s^2) ln s) on [lo, hi], 0 < lo < hi <= 1 (ln s <= 0 there)."""
    th = arb.union((arb(lo) ** 2).tanh(), (arb(hi) ** 2).tanh())
    ln = arb.union(arb(lo).log(), arb(hi).log())
    return (lam * th * ln).exp()


def mu_lower_bound(lam_s: float, n_boxes: int = 256, eps0: float = 1e-3) -> dict:
    """A proved lower bound of min_{0 < s <= 1} s^(lambda_s tanh(s^2)), with its boxes (module docstring, item 1).

    Parameters
    ----------
    lam_s : float
        lambda_s of (21).
    n_boxes : int
        Boxes on [eps0, 1], geometrically spaced.
    eps0 : float
        The end of the near-0 lemma's interval (<= e^(-1/2)).

    Returns
    -------
    dict
        ``eps0``, ``boxes`` ([lo, hi, lower bound of h on it]), ``near0_lower``, ``mu_lo`` (their minimum).
    """
    return copy.deepcopy(_mu_lower_bound(float(lam_s), int(n_boxes), float(eps0)))


@functools.lru_cache(maxsize=16)
def _mu_lower_bound(lam_s: float, n_boxes: int, eps0: float) -> dict:
    """The cached computation of :func:`mu_lower_bound`."""
    with arb_precision(_PREC):
        lam = arb(lam_s)
        ends = [eps0 * (1.0 / eps0) ** (k / n_boxes) for k in range(n_boxes)] + [1.0]
        boxes, lows = [], []
        for lo, hi in zip(ends[:-1], ends[1:]):
            lb = _down(_h_box(lo, hi, lam))
            boxes.append([lo, hi, lb])
            lows.append(lb)
        e = arb(eps0)
        near0 = _down((-lam * e * e * abs(e.log())).exp())
        mu_lo = min(min(lows), near0)
    return {"eps0": eps0, "boxes": boxes, "near0_lower": near0, "mu_lo": mu_lo}


@dataclass(frozen=True)
class AxisSettling:
    """One axis of the certificate: its inputs, the proved numbers and the premises (all as binary64)."""

    axis: str
    k_s: float
    delta_s: float
    lambda_s: float
    lambda_x1: float
    beta_m: float
    beta_M: float
    lambda_beta: float
    kappa_x1: float
    a_x1: float
    mu: dict
    theta_s: float
    b: float
    T_s_max: float
    beta_s: float
    T_slide: float
    T_max: float
    premises: dict

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class SettlingCertificate:
    """The outcome of :func:`certify_settling`: ``proved`` iff every premise of every axis holds."""

    scenario: str
    proved: bool
    T_max: float | None
    axes: tuple
    phi_lambda_x1: float
    horizon_s: float
    notes: tuple = field(default_factory=tuple)

    def to_dict(self) -> dict:
        return {"format": FORMAT, "scenario": self.scenario, "proved": self.proved, "T_max": self.T_max,
                "axes": [a.as_dict() for a in self.axes], "phi_lambda_x1": self.phi_lambda_x1,
                "horizon_s": self.horizon_s, "notes": list(self.notes)}


def _axis(axis, k_s, delta_s, pg, kappa, a) -> AxisSettling:
    mu = mu_lower_bound(pg.lambda_s)
    with arb_precision(_PREC):
        T1 = arb(1).tanh()
        ks, ds, mu_lo = arb(k_s), arb(delta_s), arb(mu["mu_lo"])
        th = arb(pg.lambda_s) * T1
        b = arb(pg.lambda_x1) * T1 - arb(1) / 2
        kap, aa = arb(kappa), arb(a)
        prem = {
            "theta_s > 1": bool(th > 1),
            "k_s > delta_s": bool(ks > ds),
            "k_s mu_lo > delta_s (23)": bool(ks * mu_lo > ds),
            "b = lambda_x1 tanh(1) - 1/2 > 1 (17)": bool(b > 1),
            "beta_M > beta_m > 0 (16)": bool(arb(pg.beta_M) > arb(pg.beta_m) and arb(pg.beta_m) > 0),
            "lambda_beta > 0": bool(arb(pg.lambda_beta) > 0),
            "kappa_x1 > 0": bool(kap > 0),
            "1/2 <= a < 1": bool(aa >= arb(1) / 2 and aa < 1),
        }
        ok = all(prem.values())
        if ok:
            Ts = 1 / ((ks - ds) * (th - 1)) + 1 / (ks * mu_lo - ds)
            Ts_up = _up(Ts)
            bs = (arb(pg.beta_M) - arb(pg.beta_m)) * (1 - (-arb(pg.lambda_beta) * arb(Ts_up)).exp()) + arb(pg.beta_m)
            bs_lo = _down(bs)
            slide = (1 / (b - 1) + 1 / (kap * (1 - aa))) / arb(bs_lo)
            sl_up = _up(slide)
            tmax = _up(arb(Ts_up) + arb(sl_up))
        else:
            Ts_up = bs_lo = sl_up = tmax = math.inf
    return AxisSettling(axis, float(k_s), float(delta_s), pg.lambda_s, pg.lambda_x1, pg.beta_m, pg.beta_M,
                        pg.lambda_beta, float(kappa), float(a), mu, _down(th), _down(b), Ts_up, bs_lo, sl_up, tmax,
                        prem)


def certify_settling(scn, bounds: dict | None = None, phi_cert=None) -> SettlingCertificate:
    """The settling certificate of a scenario's fixed-time variant (its ``[fixed_time]`` values, or the defaults).

    Parameters
    ----------
    scn : fxtsym.scenarios.model.Scenario
        The scenario (its gains, its disturbances, its [fixed_time] values or the defaults).
    bounds : dict, optional
        :func:`fxtsym.verification.gains.disturbance_bounds` of the scenario (computed if None).
    phi_cert : PhiCertificate, optional
        The phi certificate for lambda_x1 (:func:`fxtsym.verification.certificate.certify_phi`, computed if None).

    Returns
    -------
    SettlingCertificate
    """
    from ..quadrotor.fixed_time import DEFAULTS
    if bounds is None:
        from .gains import disturbance_bounds
        bounds = disturbance_bounds(scn)
    if phi_cert is None:
        from .certificate import certify_phi
        phi_cert = certify_phi(scn.position.lambda_x1)
    ft = getattr(scn, "fixed_time", None)
    kappa = ft.kappa_x1 if ft is not None else DEFAULTS["kappa_x1"]
    a = ft.a_x1 if ft is not None else DEFAULTS["a_x1"]
    pg = scn.position
    axes = []
    for i, ax in enumerate("xyz"):
        ds = _up(arb(bounds["d1_dot"][i]) + arb(bounds["d2"][i]))
        axes.append(_axis(ax, pg.K_s[i], ds, pg, kappa, a))
    proved = bool(phi_cert.positive) and all(all(x.premises.values()) for x in axes)
    notes = ["delta_s,i = sup|d1_i'| + sup|d2_i| (27): proved upper ends over [0, horizon_s] (fxtsym.verification.gains)",
             "assumes e_p' known (Remark 2.1) and I-bar = I in (41), as Theorem 2.1; continuous time, x1_floor = 0"]
    if not bounds.get("rigorous", True):
        proved = False
        notes.append("disturbance bounds not rigorous: " + ", ".join(bounds.get("not_rigorous", [])))
    return SettlingCertificate(scn.name, proved, max(x.T_max for x in axes) if proved else None, tuple(axes),
                               float(pg.lambda_x1), float(bounds["horizon"]), tuple(notes))
