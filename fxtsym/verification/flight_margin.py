"""Will it fly?  The hover loop's eigenvalues, and its margins in the motor lag and the control rate.

:func:`predict` linearises the sampled-data closed loop about hover (:mod:`.linearise`: plant with
rotor lag under zero-order hold at the control rate, the generated step and mixer) and returns a
:class:`FlightPrediction`: the discrete-time eigenvalues, the spectral radius rho (the loop is
predicted stable when rho < 1), the dominant mode's frequency, and two margins found by bisection:

* ``largest_stable_lag``: the motor time constant at which rho first reaches 1, going up from no lag at
  the scenario's control rate (``inf`` when it stays below 1 up to :data:`LAG_CEILING`);
* ``lowest_stable_rate``: the control rate at which rho first reaches 1, going down from
  :data:`RATE_CEILING` at the scenario's lag (0 when stable down to :data:`RATE_FLOOR`).

The bisection brackets the first crossing on a logarithmic grid (:data:`GRID_POINTS` points), then
halves the bracket to :data:`REL_TOL` (relative).  Stability need not be monotone in the lag or the
rate: the margin is the edge of the stable region that contains the limit (no lag, a fast rate); a
stable island beyond it is not reported.  Warnings name the scenario's lag or rate when it is outside
its margin (or within :data:`WARN_FRACTION` of it).

Beyond the linear region: the linearisation is about small perturbations.  After a larger one the
practical variant's saturations are active, and the one that matters near the lag margin is P9, the
C^1 saturation of s_omega before the reaching term K0 tau(.) of (52) (found by scaling each gain of the
linearised loop: a smaller K0 destabilises it, a wider boundary layer P1 or a smaller K_s or k_eps does
not).  Its describing function N(a) (the first harmonic of the saturation at amplitude a, 1 inside the
linear region, :func:`describing_gain`) acts on K0 as a factor.  ``reaching_gain_margin`` c* is the
smallest factor of K0 for which the linearised loop stays stable (stable for every factor in [c*, 1]),
and ``limit_cycle_s_omega`` the amplitude a* with N(a*) = c*: the describing-function estimate of the
amplitude of |s_omega| above which the saturated loop oscillates instead of returning to hover (the
unstable limit cycle that bounds the region of attraction).  A warning when c* > WARN_FRACTION (less
than 20% gain margin).  ``bench/bench_flight_prediction.py`` checks both against flights.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from ..core.errors import FxtWarning
from .linearise import ASSUMPTIONS, HoverModel, NotLinearisable, hover_model

__all__ = ["FlightPrediction", "FlightWarning", "predict", "predict_model", "NotLinearisable", "report_section",
           "markdown", "describing_gain", "reaching_gain_margin", "limit_cycle_amplitude", "LAG_CEILING",
           "RATE_CEILING", "RATE_FLOOR", "REL_TOL"]

#: the largest motor lag searched (s)
LAG_CEILING = 1.0
#: the smallest lag of the lag grid (s)
LAG_FLOOR = 1e-4
#: the fastest control rate searched (Hz), the start of the rate search
RATE_CEILING = 20000.0
#: the slowest control rate searched (Hz)
RATE_FLOOR = 5.0
#: points of the logarithmic grid that brackets a crossing
GRID_POINTS = 25
#: relative width of the bisection's final bracket
REL_TOL = 1e-3
#: a warning also when the scenario's value is within this fraction of its margin
WARN_FRACTION = 0.8
#: what the prediction assumes: the linearisation's (:data:`.linearise.ASSUMPTIONS`) and the limit-cycle estimate's
PREDICTION_ASSUMPTIONS = ASSUMPTIONS + (
    "limit-cycle threshold: the describing function of P9's saturation alone, acting on K0 (the other saturations "
    "are held linear); an estimate, not a bound on the region of attraction",
)
#: the smallest factor of K0 searched by :func:`reaching_gain_margin`
GAIN_FLOOR = 1e-3


class FlightWarning(FxtWarning):
    """The hover loop is predicted unstable, or the scenario's lag or rate is outside (or near) its margin."""


@dataclass(frozen=True)
class FlightPrediction:
    """The prediction for one scenario (all at hover, see :data:`assumptions`).

    Attributes
    ----------
    control_rate, time_constant : float
        the scenario's control rate (Hz) and motor lag (s) the eigenvalues are for.
    eigenvalues : tuple of complex
        the discrete-time eigenvalues of the linearised loop, by decreasing modulus.
    spectral_radius : float
        max |eigenvalue|; the loop is predicted to fly (converge to hover) when it is below 1.
    stable : bool
        ``spectral_radius < 1``.
    dominant_frequency_hz : float
        |angle| / (2 pi dt) of the eigenvalue of largest modulus (the frequency a growing or slowest mode has).
    largest_stable_lag : float
        s; ``inf`` when stable up to :data:`LAG_CEILING`; 0 when unstable already without lag.
    lowest_stable_rate : float
        Hz; 0 when stable down to :data:`RATE_FLOOR`; ``inf`` when unstable even at :data:`RATE_CEILING`.
    warnings : tuple of str
        one line each: unstable, the lag or the rate outside (or close to) its margin.
    assumptions : tuple of str
        what the linearisation holds fixed or leaves out.
    equilibrium_residual : float
        the largest change of the controller state or rotor thrusts in one step at hover (0 at an equilibrium).
    reaching_gain_margin : float
        c*: the loop stays stable with K0 scaled by any factor in [c*, 1] (0: by any factor down to
        :data:`GAIN_FLOOR`; nan when unstable at c = 1).
    limit_cycle_s_omega : float
        rad/s: the describing-function amplitude of |s_omega| at which P9's saturation brings the loop to its
        margin (``inf``: none; nan when unstable, or without P9).
    """
    control_rate: float
    time_constant: float
    eigenvalues: tuple
    spectral_radius: float
    stable: bool
    dominant_frequency_hz: float
    largest_stable_lag: float
    lowest_stable_rate: float
    warnings: tuple
    assumptions: tuple = PREDICTION_ASSUMPTIONS
    equilibrium_residual: float = 0.0
    reaching_gain_margin: float = math.nan
    limit_cycle_s_omega: float = math.nan

    def to_dict(self) -> dict:
        """JSON-ready: eigenvalues as [re, im] pairs, infinities as None with a note."""
        def num(x):
            return None if not math.isfinite(x) else float(x)
        return {"control_rate_hz": self.control_rate, "time_constant_s": self.time_constant,
                "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
                "spectral_radius": self.spectral_radius, "stable": self.stable,
                "dominant_frequency_hz": self.dominant_frequency_hz,
                "largest_stable_lag_s": num(self.largest_stable_lag),
                "largest_stable_lag_note": ("" if math.isfinite(self.largest_stable_lag) else
                                            f"stable for every lag up to {LAG_CEILING:g} s"),
                "lowest_stable_rate_hz": self.lowest_stable_rate if math.isfinite(self.lowest_stable_rate) else None,
                "lowest_stable_rate_note": ("" if math.isfinite(self.lowest_stable_rate) else
                                            f"unstable even at {RATE_CEILING:g} Hz"),
                "reaching_gain_margin": None if math.isnan(self.reaching_gain_margin) else self.reaching_gain_margin,
                "limit_cycle_s_omega": (None if not math.isfinite(self.limit_cycle_s_omega) else
                                        self.limit_cycle_s_omega),
                "limit_cycle_s_omega_note": ("none: stable for every reduction of K0" if self.limit_cycle_s_omega == math.inf
                                             else "" if math.isfinite(self.limit_cycle_s_omega) else
                                             "not computed (unstable, or no P9 saturation)"),
                "warnings": list(self.warnings), "assumptions": list(self.assumptions),
                "equilibrium_residual": self.equilibrium_residual}


def _rho(model: HoverModel, rate: float, lag: float) -> float:
    return model.loop(rate, lag).spectral_radius()


def _first_crossing(stable_at, grid):
    """The first pair (a, b) of consecutive grid values with stable_at(a) and not stable_at(b), or None;
    (None, grid[0]) when the first grid point is already unstable."""
    prev = None
    for g in grid:
        if not stable_at(g):
            return (prev, g)
        prev = g
    return None


def _bisect(stable_at, a, b):
    """Bisect (geometric mean) between a stable a and an unstable b to REL_TOL; returns the stable end."""
    while abs(b - a) > REL_TOL * min(abs(a), abs(b)):
        m = math.sqrt(a * b)
        if stable_at(m):
            a = m
        else:
            b = m
    return a


def largest_stable_lag(model: HoverModel, rate: float) -> float:
    """The lag (s) at which the loop at ``rate`` (Hz) first becomes unstable going up from no lag."""
    def ok(lag):
        return _rho(model, rate, lag) < 1.0
    if not ok(0.0):
        return 0.0
    grid = np.geomspace(LAG_FLOOR, LAG_CEILING, GRID_POINTS)
    hit = _first_crossing(ok, grid)
    if hit is None:
        return math.inf
    a, b = hit
    if a is None:                              # unstable at the smallest grid lag, stable at 0
        a = LAG_FLOOR * 1e-3
        if not ok(a):
            return 0.0
    return _bisect(ok, a, b)


def lowest_stable_rate(model: HoverModel, lag: float) -> float:
    """The control rate (Hz) at which the loop with motor lag ``lag`` (s) first becomes unstable going
    down from :data:`RATE_CEILING`."""
    def ok(rate):
        return _rho(model, rate, lag) < 1.0
    grid = np.geomspace(RATE_CEILING, RATE_FLOOR, GRID_POINTS)
    if not ok(grid[0]):
        return math.inf
    hit = _first_crossing(ok, grid)
    if hit is None:
        return 0.0
    a, b = hit
    return _bisect(ok, a, b)


def describing_gain(a: float, r: float, w: float) -> float:
    """N(a): the describing function of P9's C^1 saturation (linear region r, margin w; see
    :func:`fxtsym.core.limits.soft_saturation`) at amplitude a: (2/(pi a)) int_0^pi sat(a sin t) sin t dt.
    1 for a <= r; it falls towards 4 (r + w)/(pi a) for large a."""
    if a <= r:
        return 1.0

    def sat(x):
        return min(x, r) + w * math.tanh(max(x - r, 0.0) / w)
    # the integrand is symmetric about pi/2; split where a sin t = r
    t_r = math.asin(r / a)
    val = quad(lambda t: sat(a * math.sin(t)) * math.sin(t), 0.0, t_r)[0]
    val += quad(lambda t: sat(a * math.sin(t)) * math.sin(t), t_r, math.pi / 2)[0]
    return 4.0 * val / (math.pi * a)


def _scaled_k0(model: HoverModel, c: float):
    P = model.params.copy()
    i = model.param_index("K0")
    P[i:i + 3] *= c
    return P


def reaching_gain_margin(model: HoverModel, rate: float, lag: float) -> float:
    """c*: the smallest factor of K0 (the reaching gain of (52)) down to which the loop stays stable, found
    from c = 1 downwards (first crossing on a grid, then bisection); nan when unstable at c = 1."""
    def ok(c):
        return model.loop(rate, lag, _scaled_k0(model, c)).spectral_radius() < 1.0
    if not ok(1.0):
        return math.nan
    hit = _first_crossing(ok, np.geomspace(1.0, GAIN_FLOOR, GRID_POINTS))
    if hit is None:
        return 0.0
    a, b = hit
    return _bisect(ok, a, b)


def limit_cycle_amplitude(c: float, r: float, w: float) -> float:
    """a* with describing_gain(a*) = c (rad/s of s_omega); inf for c = 0, r for c >= 1, nan for nan."""
    if math.isnan(c) or not math.isfinite(r):
        return math.nan
    if c <= 0.0:
        return math.inf
    if c >= 1.0:
        return r
    hi = 2 * r + w
    while describing_gain(hi, r, w) > c:
        hi *= 2
    return brentq(lambda a: describing_gain(a, r, w) - c, r, hi, xtol=1e-9 * hi)


def predict_model(model: HoverModel, control_rate: float | None = None,
                  time_constant: float | None = None) -> FlightPrediction:
    """The :class:`FlightPrediction` of a built :class:`~.linearise.HoverModel` at a rate and lag (the
    scenario's when omitted); for many predictions of one airframe (the model is built once)."""
    scn = model.scenario
    rate = float(scn.simulation.control_rate if control_rate is None else control_rate)
    lag = float(model.rotors.time_constant if time_constant is None else time_constant)
    loop = model.loop(rate, lag)
    ev = loop.eigenvalues()
    rho = float(np.abs(ev).max())
    dom = ev[0]
    f_dom = abs(float(np.angle(dom))) / (2 * math.pi * loop.dt)
    stable = rho < 1.0
    lag_max = largest_stable_lag(model, rate)
    rate_min = lowest_stable_rate(model, lag)
    *_, resid = model.controller(loop.dt)
    c_star = reaching_gain_margin(model, rate, lag)
    pr = scn.practical
    a_star = limit_cycle_amplitude(c_star, pr.attitude_s_linear, pr.attitude_s_margin)
    warn = []
    if not stable:
        warn.append(f"predicted unstable at hover: spectral radius {rho:.4f} >= 1 (mode at {f_dom:.3g} Hz) with motor "
                    f"lag {lag * 1e3:.4g} ms at {rate:.6g} Hz")
    if lag > lag_max:
        warn.append(f"motor lag {lag * 1e3:.4g} ms is above the largest stable lag {lag_max * 1e3:.4g} ms at "
                    f"{rate:.6g} Hz")
    elif math.isfinite(lag_max) and lag > WARN_FRACTION * lag_max:
        warn.append(f"motor lag {lag * 1e3:.4g} ms is within {100 * (1 - WARN_FRACTION):.0f}% of the largest stable "
                    f"lag {lag_max * 1e3:.4g} ms")
    if rate < rate_min:
        warn.append(f"control rate {rate:.6g} Hz is below the lowest stable rate {rate_min:.4g} Hz at motor lag "
                    f"{lag * 1e3:.4g} ms" if math.isfinite(rate_min) else
                    f"unstable at every control rate up to {RATE_CEILING:g} Hz with motor lag {lag * 1e3:.4g} ms")
    elif rate_min > 0 and rate < rate_min / WARN_FRACTION:
        warn.append(f"control rate {rate:.6g} Hz is within {100 * (1 - WARN_FRACTION):.0f}% of the lowest stable rate "
                    f"{rate_min:.4g} Hz")
    if stable and c_star > WARN_FRACTION:
        warn.append(f"stable at hover, but a {100 * (1 - c_star):.3g}% lower attitude reaching gain K0 makes it unstable: "
                    f"after a perturbation with |s_omega| above about {a_star:.3g} rad/s the saturation P9 may hold it "
                    f"in a limit cycle (describing-function estimate)")
    return FlightPrediction(control_rate=rate, time_constant=lag, eigenvalues=tuple(complex(z) for z in ev),
                            spectral_radius=rho, stable=stable, dominant_frequency_hz=f_dom,
                            largest_stable_lag=lag_max, lowest_stable_rate=rate_min, warnings=tuple(warn),
                            equilibrium_residual=resid, reaching_gain_margin=c_star, limit_cycle_s_omega=a_star)


def predict(scenario, control_rate: float | None = None, time_constant: float | None = None) -> FlightPrediction:
    """Whether the scenario's controller will hold hover, from the linearised sampled-data loop.

    Parameters
    ----------
    scenario : fxtsym.scenarios.Scenario
        a practical-variant scenario with rotors and the velocity-aided differentiator.
    control_rate, time_constant : float, optional
        Hz and s; the scenario's ``simulation.control_rate`` and ``vehicle.rotors.time_constant`` by default.

    Returns
    -------
    FlightPrediction

    Raises
    ------
    NotLinearisable
        for a scenario without a linearisation at hover (the paper's variant, the plain differentiator),
        with the reason.
    """
    return predict_model(hover_model(scenario), control_rate, time_constant)


def report_section(scenario) -> dict:
    """The ``flight_prediction`` part of ``fxtsym verify``'s report.json: :meth:`FlightPrediction.to_dict`
    with ``"applicable": true``, or ``{"applicable": false, "reason": ...}`` when the loop is not linearised
    (:class:`NotLinearisable`)."""
    try:
        p = predict(scenario)
    except NotLinearisable as exc:
        return {"applicable": False, "reason": str(exc), "warnings": [], "assumptions": list(PREDICTION_ASSUMPTIONS)}
    return {"applicable": True, **p.to_dict()}


def _ms(x):
    return "none up to %g ms" % (LAG_CEILING * 1e3) if x is None else f"{x * 1e3:.4g} ms"


def markdown(section: dict) -> list:
    """The lines of report.md's section on the flight prediction (from :func:`report_section`)."""
    L = ["## Will it fly? The hover loop, linearised", ""]
    if not section["applicable"]:
        return L + [f"Not predicted: {section['reason']}.", ""]
    ev = section["eigenvalues"]
    rate_min = section["lowest_stable_rate_hz"]
    L += ["| quantity | value |", "|---|---|",
          f"| control rate, motor lag | {section['control_rate_hz']:g} Hz, {section['time_constant_s'] * 1e3:g} ms |",
          f"| spectral radius (stable if < 1) | {section['spectral_radius']:.6f}: "
          + ("**predicted stable**" if section["stable"] else "**predicted UNSTABLE**") + " |",
          f"| dominant mode | {section['dominant_frequency_hz']:.4g} Hz |",
          f"| largest stable motor lag at this rate | "
          + (_ms(section["largest_stable_lag_s"]) if section["largest_stable_lag_s"] is not None
             else section["largest_stable_lag_note"]) + " |",
          f"| lowest stable control rate at this lag | "
          + (f"{rate_min:.4g} Hz" if rate_min is not None else section["lowest_stable_rate_note"]) + " |",
          f"| reaching gain margin (K0 may fall to this factor) | "
          + (f"{section['reaching_gain_margin']:.4g}" if section["reaching_gain_margin"] is not None else "unstable")
          + " |",
          f"| limit-cycle threshold of \\|s_omega\\| (describing function of P9) | "
          + (f"{section['limit_cycle_s_omega']:.4g} rad/s" if section["limit_cycle_s_omega"] is not None
             else section["limit_cycle_s_omega_note"]) + " |",
          f"| equilibrium residual of the step at hover | {section['equilibrium_residual']:.3g} |",
          f"| warnings | {'; '.join(section['warnings']) or 'none'} |", "",
          f"Eigenvalues ({len(ev)}, largest modulus first): "
          + ", ".join(f"{re:.5f}{im:+.5f}j" for re, im in ev[:8]) + (", ..." if len(ev) > 8 else "")
          + " (all in report.json).", "",
          "Assumptions:", ""] + [f"* {a}" for a in section["assumptions"]] + [""]
    return L
