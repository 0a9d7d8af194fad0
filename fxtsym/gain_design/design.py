"""``design(vehicle, requirements)``: a complete practical-variant scenario whose every gain and limit has a rule.

The steps (each value's rule is in :mod:`.rules`, its statement written beside it in the scenario):

1. the bandwidths the airframe allows (:func:`.bandwidth.bandwidths`), each lowered by the model error it must
   tolerate (a controller inertia off by +e raises the rate and attitude loops' gains by up to 1 + e, a mass
   off by +e the position loop's: :func:`.rules.model_error_scale`);
2. the gains from the bandwidths (K0, k_eps, gamma, beta, the boundary layer) and from the disturbance
   bound (K_s), the limits from the thrust range (headroom, tilt) and the authority (P7, P9);
3. the vehicle's own disturbances for the scenario: d2 (m/s^2) of the required force plus the wind's drag,
   d3 (N m) of the required torque; d1 = 0 (a real airframe is pushed by forces and torques);
4. the checks: a refusal (:class:`DesignError`, one line naming the requirement and by how much) when the
   disturbances exceed the thrust margin, the tilt's lateral acceleration or the torque authority, or the
   loader's parameter rules fail (the scenario is built by the loader); the paper's gain conditions
   (Theorem 2.1's (16), (17), (22), (23) per position axis and Lemma 2.2's (7), (8) on (53) per attitude
   axis, :func:`fxtsym.verification.gains.scenario_conditions`) are evaluated on the result: those that do not hold
   are :attr:`Design.unmet` (a refusal with ``strict``).  (16)-(23) and (7) hold by construction; (8) on (53),
   K0 > 2 sup|d3|/mu, competes with the motor lag, which caps K0.

The trajectory of the designed scenario is the target flight of ``bench/bench_design.py``: a circle of radius
1 m at 0.2 Hz in the x-y plane at 1 m height, centred above the origin, starting at rest at (0, 0, 1): 1 m off
p_d(0) = (1, 0, 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..scenarios.loader import from_dict
from ..scenarios.model import Scenario
from . import rules as R
from .bandwidth import POSITION_SEPARATION, RATE_PHASE_MARGIN_DEG, Bandwidths, bandwidths, collective, hover_authority, rotor_geometry, thrust_headroom
from .requirements import COM_OFFSET_FRACTION, FORCE_FRACTION, DesignError, Requirements

__all__ = ["Design", "design", "VARIANTS", "CIRCLE_RADIUS", "CIRCLE_HZ", "CIRCLE_HEIGHT"]

VARIANTS = ("practical",)
#: the baselines designed from the same bandwidths (:mod:`.baseline_gains`; "geometric" is its form as flown)
BASELINE_VARIANTS = ("cascaded", "geometric")
#: the designed scenario's trajectory: the target flight of bench/bench_design.py
CIRCLE_RADIUS, CIRCLE_HZ, CIRCLE_HEIGHT = 1.0, 0.2, 1.0


@dataclass(frozen=True)
class Design:
    """A designed scenario with the rule of every value.

    Attributes
    ----------
    scenario : Scenario
        The complete scenario (loaded through the scenario loader: every parameter rule holds).
    rules : dict
        {(section, key): the rule that chose the value} (sections as in the TOML file).
    bandwidths : Bandwidths
        The airframe's limits (before the model-error scaling).
    conditions : list
        The paper's gain conditions evaluated on the result: (axis, fxtsym.verification.conditions.Condition).
    requirements : Requirements
    """

    scenario: Scenario
    rules: dict
    bandwidths: Bandwidths
    conditions: list = field(default_factory=list)
    requirements: Requirements = Requirements()
    prediction: object = None

    @property
    def prediction_lines(self) -> list:
        """The flight prediction of ``fxtsym verify`` (:mod:`fxtsym.verification.flight_margin`) in words ([] if not made)."""
        p = self.prediction
        if p is None:
            return []
        if isinstance(p, str):
            return [f"flight prediction: not made ({p})"]
        lag, rate = self.scenario.vehicle.rotors.time_constant, self.scenario.simulation.control_rate
        return [f"flight prediction (linearised sampled loop about hover): {'stable' if p.stable else 'UNSTABLE'}, "
                f"spectral radius {p.spectral_radius:.6f}; largest stable motor lag {1e3 * p.largest_stable_lag:.4g} ms "
                f"(the vehicle's {1e3 * lag:g} ms), lowest stable control rate {p.lowest_stable_rate:.4g} Hz (designed "
                f"{rate:g} Hz); reaching gain margin c* = {p.reaching_gain_margin:.3g}"] + [
                f"flight prediction warning: {w}" for w in p.warnings]

    @property
    def unmet(self) -> list:
        """One line for each of the paper's gain conditions that does not hold for the result."""
        return [_unmet_line(a, c) for a, c in self.conditions if not c.held]

    def to_toml(self, header: str = "") -> str:
        """The scenario as TOML with each rule beside its value (:meth:`Scenario.to_toml`)."""
        return self.scenario.to_toml(self.rules, header)


def _refuse(what: str, value: float, unit: str, limit: float, why: str):
    over = value - limit
    pct = f", {100 * over / limit:.3g}%" if limit > 0 else ""
    raise DesignError(f"requirement {what} = {value:.4g} {unit} cannot be met: {why} is {limit:.4g} {unit}; the "
                      f"requirement exceeds it by {over:.4g} {unit}{pct}")


def rotor_drag(vehicle) -> float:
    """N/(m/s): the rotors' drag at hover in a horizontal wind, n k_d omega_hover (RotorPy's rotor drag model,
    H_i = -k_d omega_i v_air; 0 without k_d or k_f)."""
    ro = vehicle.rotors
    if not (ro.k_d > 0 and ro.k_f):
        return 0.0
    n = len(ro.spin)
    return n * ro.k_d * math.sqrt(vehicle.mass * vehicle.gravity / (n * ro.k_f))


def _arm(vehicle) -> float:
    xs, ys, _ = rotor_geometry(vehicle.rotors)
    return float(max(math.hypot(x, y) for x, y in zip(xs, ys)))


def design(vehicle, requirements: Requirements | None = None, variant: str = "practical", *,
           name: str = "designed", strict: bool = False, predict: bool = True) -> Design:
    """Design the practical variant for ``vehicle`` (module docstring).

    Parameters
    ----------
    vehicle : fxtsym.scenarios.model.Vehicle
        With ``rotors``.
    requirements : Requirements, optional
        Defaults: :class:`Requirements`.
    variant : str
        ``"practical"`` (the flight-ready variant; the only one designed).
    name : str
        The scenario's name.
    predict : bool
        Linearise the designed loop about hover (``fxtsym verify``'s flight prediction,
        :func:`fxtsym.verification.flight_margin.predict`: zero-order hold, motor lag) and refuse a design it predicts
        unstable; its margins are in ``Design.prediction``.
    strict : bool
        Refuse (DesignError) when a paper's gain condition does not hold for the result; otherwise such a
        condition is in ``Design.unmet`` (the fixed-time guarantee it gives does not apply: typically (8) on
        (53) when the motor lag caps K0 below twice the torque disturbance's angular acceleration over mu).

    Returns
    -------
    Design

    Raises
    ------
    DesignError
        A requirement no gains meet: which, and by how much.
    """
    req = requirements or Requirements()
    if variant in BASELINE_VARIANTS:               # the baselines: the same design, their gains by their rules
        from .baseline_gains import with_baseline
        return with_baseline(design(vehicle, req, "practical", name=name, strict=strict), variant)
    if variant not in VARIANTS:
        raise DesignError(f"variant {variant!r}; rule: one of {', '.join(VARIANTS)}")
    bw = bandwidths(vehicle, req.control_rate)
    ro = vehicle.rotors
    m, g = vehicle.mass, vehicle.gravity
    rules = {}

    # -- 1. bandwidths with the model error ------------------------------------------------------------
    sJ, sm = R.model_error_scale(req.inertia_error), R.model_error_scale(req.mass_error)
    k_rate = bw.rate_pole * sJ
    w_att = bw.attitude * sJ
    w_pos = min(bw.position * sm, w_att / POSITION_SEPARATION)

    # -- 2. the disturbances to reject -------------------------------------------------------------------
    # rounded to 4 significant digits: they are written as exact decimals in the scenario's signals
    force = _round(FORCE_FRACTION * g if req.force is None else req.force)
    drag = req.drag if req.drag is not None else rotor_drag(vehicle)
    wind_acc = _round(drag * req.wind / m)
    torque = _round(m * g * COM_OFFSET_FRACTION * _arm(vehicle) if req.torque is None else req.torque)
    auth = hover_authority(vehicle)
    h, h_rule = thrust_headroom(vehicle)
    lo, hi = collective(vehicle, h)
    tilt, tilt_rule = R.max_tilt(vehicle, h)
    d2_bound = force + wind_acc
    # (23) rejects the disturbance; the mass error (the thrust m_hat u on the mass m is off by up to e g at hover)
    # is the integral action's (P10), and counted against the thrust margin here
    delta_s = d2_bound
    a_vert = min(hi - m * g, m * g - lo) / m
    if force + req.mass_error * g >= a_vert:          # the wind blows horizontally (d2 on x)
        _refuse("force + mass error x g", force + req.mass_error * g, "m/s^2", a_vert,
                "the vertical thrust margin of the collective range (P4, headroom kept for torque)")
    a_lat = g * math.tan(math.radians(tilt))
    if d2_bound >= a_lat:
        _refuse("force + wind drag", d2_bound, "m/s^2", a_lat, f"the lateral acceleration at the tilt limit {tilt:.3g} deg")
    t_auth = min(auth["x"], auth["y"])
    if torque >= t_auth:
        _refuse("torque", torque, "N m", t_auth, "the roll/pitch authority at hover")

    # -- 3. gains -----------------------------------------------------------------------------------------
    K0, K0_rule = R.rate_gain(k_rate)
    k_eps, keps_rule = R.attitude_gain(w_att)
    gamma, gamma_rule = R.filter_cutoff(w_att, ro.time_constant)
    bM, bm, lam_b, beta_rule = R.surface_gains(w_pos)
    K_s, Ks_rule = R.reaching_gain(delta_s)
    eps_s, eps_rule = R.boundary_layer(K_s, bM)
    k_i, i_lim, (ki_rule, ilim_rule) = R.integral(bM, gamma, req.mass_error, d2_bound, g)
    alpha = min(auth["alpha_x"], auth["alpha_y"]) * (1 - req.inertia_error)
    s_lin, s_mar, s_rule = R.attitude_s_saturation(max(K0), alpha)
    r_lin, r_mar, r_rule = R.attitude_rate_saturation(k_eps, 0.5)
    odd, odd_rule = R.omega_d_dot_cutoff(gamma)
    rules[("position", "K_s")] = Ks_rule + f"; delta_s = force {force:.3g} + wind drag {wind_acc:.3g} m/s^2"
    rules[("position", "beta_M")] = beta_rule + (f"; position bandwidth {bw.position:.4g} rad/s ({bw.position_limit}) / "
                                                 f"(1 + mass error {req.mass_error:g})")
    rules[("position", "beta_m")] = "(16): the paper's beta_m/beta_M = 1/3 (beta_M > beta_m > 0)"
    rules[("position", "lambda_beta")] = "(15): the paper's lambda_beta/beta_M = 2/3"
    rules[("position", "lambda_x1")] = "(7), (17): the paper's 3 (> 1.5/tanh(1) = 1.97; Lemma 2.3 b) up to 8.13)"
    rules[("position", "lambda_s")] = "(22): the paper's 3 (> 1/tanh(1) = 1.31)"
    rules[("position", "k_s1")] = "(23): the paper's 0.1 (> 0)"
    rules[("position", "law")] = "(20) applied to (42)-(43) (read by variant = 'paper' only)"
    rules[("attitude", "K0")] = K0_rule + (f" = {bw.rate_pole:.4g}/(1 + inertia error {req.inertia_error:g}), the gain whose "
                                          f"crossover {bw.rate:.4g} rad/s keeps a {RATE_PHASE_MARGIN_DEG:g} deg phase margin "
                                          f"({bw.rate_limit})")
    rules[("practical", "integral_gain")] = ki_rule
    rules[("practical", "integral_limit")] = ilim_rule
    rules[("attitude", "k_eps")] = keps_rule + f" = {bw.attitude:.4g} rad/s ({bw.attitude_limit}) / (1 + {req.inertia_error:g})"
    rules[("attitude", "gamma")] = gamma_rule
    rules[("attitude", "lambda_omega")] = "(7) on (53): the paper's 3 (> 1.97)"
    rules[("attitude", "omega_d_dot_cutoff")] = odd_rule
    rules[("practical", "position_boundary")] = eps_rule
    rules[("practical", "thrust_headroom")] = h_rule
    rules[("practical", "max_tilt_deg")] = tilt_rule
    rules[("practical", "attitude_s_linear")] = s_rule
    rules[("practical", "attitude_s_margin")] = "P9: half of the saturation level"
    rules[("practical", "attitude_rate_linear")] = r_rule
    rules[("practical", "attitude_rate_margin")] = "P7: half of the linear region"
    rules[("practical", "error_linear")] = "P2: the paper vehicle's practical choice (1 m)"
    rules[("practical", "error_margin")] = "P2: the paper vehicle's practical choice (0.5 m)"
    rules[("practical", "s_cap")] = "P3: the larger of 1.5 m/s (paper_vehicle_practical) and the boundary layer eps_s"
    rules[("practical", "desired_input")] = "P5: u = u0"
    rules[("practical", "thrust")] = "P6: m (u0 . z_b)"
    rules[("differentiator", "L")] = "Levant's L: 0.3, as paper_vehicle_practical (d1 = 0 here, so any L > 0 holds)"
    rules[("disturbances", "d2")] = (f"the vehicle's force disturbance: {force:.3g} m/s^2 per axis (requirement) "
                                     f"+ the wind's drag {wind_acc:.3g} m/s^2 on x ({req.wind:g} m/s x {drag:.3g} N/(m/s) "
                                     f"/ {m:g} kg)")
    rules[("disturbances", "d3")] = f"the vehicle's torque disturbance: {torque:.3g} N m about roll and pitch (requirement)"
    rules[("disturbances", "d1")] = "no velocity disturbance (a real airframe is pushed by forces and torques)"
    rules[("simulation", "control_rate")] = "requirement"
    rules[("trajectory", "p_d")] = (f"the target flight: a {CIRCLE_RADIUS:g} m circle at {CIRCLE_HZ:g} Hz, "
                                    f"{CIRCLE_HEIGHT:g} m up")
    rules[("initial", "p")] = "1 m off the reference at t = 0, at rest"

    rate = req.control_rate
    dt = 1.0 / rate
    nsub = max(1, math.ceil(dt / 1e-4))
    F = _num(force)
    W = _num(wind_acc)
    T = _num(torque)
    w = f"2*pi*{_num(CIRCLE_HZ)}"
    data = {
        "name": name,
        "controller": {"variant": "practical"},
        "practical": {
            "position_boundary": eps_s, "error_linear": 1.0, "error_margin": 0.5, "s_cap": max(1.5, eps_s),
            "thrust_headroom": h, "max_tilt_deg": tilt, "attitude_rate_linear": r_lin,
            "attitude_rate_margin": r_mar, "desired_input": "direct", "thrust": "projected",
            "attitude_s_linear": s_lin, "attitude_s_margin": s_mar,
            "integral_gain": k_i, "integral_limit": i_lim},
        "vehicle": _vehicle_table(vehicle),
        "position": {"lambda_x1": R.LAMBDA_X1, "lambda_s": R.LAMBDA_S, "k_s1": R.K_S1, "K_s": [K_s] * 3,
                     "beta_m": bm, "beta_M": bM, "lambda_beta": lam_b, "law": "derived"},
        "attitude": {"lambda_omega": R.LAMBDA_OMEGA, "k_eps": k_eps, "gamma": gamma, "K0": list(K0),
                     "omega_d_dot_cutoff": odd},
        "differentiator": {"kind": "levant_velocity_aided", "L": 0.3, "lambda0": 1.1, "lambda1": 1.5},
        "trajectory": {"p_d": [f"{_num(CIRCLE_RADIUS)}*cos({w}*t)", f"{_num(CIRCLE_RADIUS)}*sin({w}*t)",
                               _num(CIRCLE_HEIGHT)], "psi_d": "0"},
        "disturbances": {"d1": ["0", "0", "0"],
                         "d2": [f"{F}*cos(t/2) + {W}", f"{F}*sin(t/2)", f"{F}*sin(3*t/10)"], "d2_units": "m/s^2",
                         "d3": [f"{T}*cos(t/6)", f"{T}*sin(t/6)", "0"], "d3_units": "N*m"},
        "initial": {"p": [0.0, 0.0, CIRCLE_HEIGHT], "v": [0.0, 0.0, 0.0], "q": [1.0, 0.0, 0.0, 0.0],
                    "omega": [0.0, 0.0, 0.0]},
        "simulation": {"duration": 10.0, "control_rate": float(rate), "integration_step": dt / nsub},
    }
    scn = from_dict(data, f"<design of {name}>")
    from ..verification.gains import scenario_conditions
    conds = scenario_conditions(scn).conditions
    if strict:
        bad = [(a, c) for a, c in conds if not c.held]
        if bad:
            a, c = bad[0]
            raise DesignError(_unmet_line(a, c))
    prediction = None
    if predict:
        from ..verification.flight_margin import NotLinearisable, predict as predict_flight
        try:
            prediction = predict_flight(scn)
        except NotLinearisable as exc:
            prediction = str(exc).splitlines()[0] if str(exc) else "not linearisable"
        else:
            if not prediction.stable:
                raise DesignError(f"the designed loop is predicted unstable about hover (spectral radius "
                                  f"{prediction.spectral_radius:.6f} >= 1): the requirement control rate "
                                  f"{req.control_rate:g} Hz against the lowest stable {prediction.lowest_stable_rate:.4g} Hz, "
                                  f"the motor lag {1e3 * ro.time_constant:g} ms against the largest stable "
                                  f"{1e3 * prediction.largest_stable_lag:.4g} ms")
    return Design(scn, rules, bw, conds, req, prediction)


def _unmet_line(axis, c) -> str:
    return (f"the paper's condition {c.id} {c.statement} does not hold on the {axis} axis: {c.lhs:.4g} {c.op} "
            f"{c.rhs:.4g} is false (short by {abs(c.rhs - c.lhs):.4g}"
            + (f", {100 * abs(c.rhs - c.lhs) / abs(c.rhs):.3g}%" if c.rhs else "") + ")")


def _round(x: float) -> float:
    return float(f"{float(x):.4g}")


def _num(x: float) -> str:
    """A float as a decimal literal of the expression language (exact: repr round-trips)."""
    return repr(float(x))


def _vehicle_table(vehicle) -> dict:
    """The ``[vehicle]`` table of a Vehicle (the writer's, so a design and its file agree)."""
    from ..scenarios.writer import vehicle_table
    return vehicle_table(vehicle)
