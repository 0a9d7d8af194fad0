"""The scenario as typed, frozen dataclasses: one per TOML section, and :class:`Scenario` holding them.

A scenario is built by :func:`fxtsym.scenarios.loader.load` (which validates every value); the
derived signals (v_d, a_d, d2 and d3 in the units of (31)-(34)) are exact SymPy expressions in
:data:`T`.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, fields

import numpy as np
import sympy as sp

__all__ = ["T", "Rotors", "Vehicle", "Controller", "Practical", "Geometric", "Noise", "Wind", "PositionGains", "AttitudeGains", "Differentiator", "Trajectory", "Disturbances",
           "Initial", "Simulation", "Scenario", "replace", "field_names"]

from .expressions import T      # the time symbol of scenario expressions (defined with the expression language)


@dataclass(frozen=True)
class Rotors:
    """``[vehicle.rotors]``: n >= 4 rotors, a '+' or 'x' layout or any positions (see :mod:`fxtsym.quadrotor.rotors`).

    The geometry is ``layout`` and ``arm`` (four rotors) or ``positions`` (then ``layout`` and ``arm``
    are None); the number of rotors is ``len(spin)`` (:attr:`n`).  The limits and coefficients are per rotor.
    """
    layout: str | None          # "+" | "x" | None (positions given)
    arm: float | None           # m, distance of each rotor from the centre of mass (None: positions given)
    thrust_min: float           # N, per rotor
    thrust_max: float           # N, per rotor
    c_tau_f: float              # m, drag torque per N of thrust
    spin: tuple                 # n x (+1 | -1): sign of each rotor's reaction torque about +z_b
    time_constant: float        # s, first-order motor lag of the rotor thrust (0: none)
    k_f: float | None = None    # N/(rad/s)^2, thrust coefficient f = k_f omega^2 (optional)
    omega_max: float | None = None   # rad/s (optional, with k_f)
    positions: tuple | None = None   # n x (x_i, y_i), m, body frame (x forward, y left); None: layout and arm
    k_d: float = 0.0            # N/(rad/s)/(m/s): rotor drag H_i = -k_d omega_i v_air,xy (RotorPy's k_d; 0: none)
    k_z: float = 0.0            # N/(rad/s)/(m/s): induced inflow, thrust change -k_z omega_i v_air,z (RotorPy's k_z)

    @property
    def n(self) -> int:
        """The number of rotors."""
        return len(self.spin)


@dataclass(frozen=True)
class Vehicle:
    mass: float                 # kg
    inertia: tuple              # 3x3 rows, kg m^2
    gravity: float              # m/s^2
    rotors: Rotors | None = None     # None: the wrench is applied exactly (the paper's assumption)


@dataclass(frozen=True)
class Controller:
    """``[controller]``: which controller the scenario uses."""
    variant: str = "paper"      # "paper" | "practical" | "fixed_time" | "geometric"


@dataclass(frozen=True)
class Practical:
    """``[practical]``: the flight-ready variant's limits (P1-P10 of :mod:`fxtsym.quadrotor.practical`)."""
    position_boundary: float    # m/s
    error_linear: float         # m
    error_margin: float         # m
    s_cap: float                # m/s
    thrust_headroom: float      # fraction in [0, 0.5)
    max_tilt_deg: float         # degrees
    attitude_rate_linear: float  # rad/s
    attitude_rate_margin: float  # rad/s
    desired_input: str          # "direct" | "paper39"
    thrust: str                 # "projected" | "norm"
    attitude_s_linear: float = math.inf   # rad/s (P9; inf: off)
    attitude_s_margin: float = 1.0        # rad/s
    integral_gain: float = 0.0            # 1/s (P10; 0: off)
    integral_limit: float = 0.0           # m/s^2 (P10): bound of the integral's acceleration contribution


@dataclass(frozen=True)
class FixedTime:
    """``[fixed_time]``: the fixed-time variant's surface term (F1 of :mod:`fxtsym.quadrotor.fixed_time`; the loader
    fills a missing key from its ``DEFAULTS``)."""
    kappa_x1: float             # m^(1-a)
    a_x1: float                 # exponent, 1/2 <= a < 1
    x1_floor: float             # m, |x1|^(a-1) held below it (F1.f)
    limits: str = "none"        # "none" | "practical" (P1-P9 on top)


@dataclass(frozen=True)
class Geometric:
    """``[geometric]``: gains of the geometric baseline (Lee, Leok, McClamroch, :mod:`fxtsym.baselines.geometric`)."""
    k_x_per_mass: float         # 1/s^2: the position gain is k_x = k_x_per_mass * mass (N/m)
    k_v_per_mass: float         # 1/s: the velocity gain is k_v = k_v_per_mass * mass (N s/m)
    k_R: float                  # N m/rad, attitude gain (absolute, J in kg m^2)
    k_Omega: float              # N m s/rad, angular-velocity gain
    reference_derivative_cutoff: float   # rad/s, low-pass of the reference's jerk, snap, psi_d'' (0: taken as 0)
    desired_rates: str          # "model": Omega_c, Omega_c' from the nominal model; "zero": both 0


@dataclass(frozen=True)
class Noise:
    """``[simulation.noise]``: standard deviations of the simulated measurement noise (seeded)."""
    p: float = 0.0              # m
    v: float = 0.0              # m/s
    q: float = 0.0              # rad, rotation about a random axis
    omega: float = 0.0          # rad/s
    seed: int = 0


@dataclass(frozen=True)
class Wind:
    """``[simulation.wind]``: a wind velocity (expressions in t) and quadratic drag F = -drag |v - w| (v - w)."""
    velocity: tuple = (sp.Integer(0), sp.Integer(0), sp.Integer(0))   # m/s, SymPy expressions in t
    drag: float = 0.0           # N/(m/s)^2


@dataclass(frozen=True)
class PositionGains:
    lambda_x1: float
    lambda_s: float
    k_s1: float
    K_s: tuple                  # diagonal of K_s
    beta_m: float
    beta_M: float
    lambda_beta: float          # 1/s
    law: str                    # "derived" | "paper44"


@dataclass(frozen=True)
class AttitudeGains:
    lambda_omega: float
    k_eps: float
    gamma: float                # rad/s
    K0: tuple                   # diagonal of K_0
    omega_d_dot_cutoff: float   # rad/s, 0 = omega_d' taken as 0


@dataclass(frozen=True)
class Differentiator:
    kind: str                   # "levant_velocity_aided" | "levant"
    L: float
    lambda0: float
    lambda1: float


@dataclass(frozen=True)
class Trajectory:
    p_d: tuple                  # 3 SymPy expressions in t (m)
    psi_d: object               # SymPy expression in t (rad)


@dataclass(frozen=True)
class Disturbances:
    d1: tuple                   # m/s, as in (31)
    d2: tuple                   # as written in the file, in d2_units
    d2_units: str               # "N" | "m/s^2"
    d3: tuple                   # as written, in d3_units
    d3_units: str               # "N*m" | "rad/s^2"


@dataclass(frozen=True)
class Initial:
    p: tuple
    v: tuple
    q: tuple                    # normalised, scalar first
    omega: tuple


@dataclass(frozen=True)
class Simulation:
    duration: float             # s
    control_rate: float         # Hz
    integration_step: float     # s
    noise: Noise = Noise()
    wind: Wind = Wind()


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    vehicle: Vehicle
    position: PositionGains
    attitude: AttitudeGains
    differentiator: Differentiator
    trajectory: Trajectory
    disturbances: Disturbances
    initial: Initial
    simulation: Simulation
    controller: Controller = Controller()
    practical: Practical | None = None
    geometric: Geometric | None = None
    fixed_time: FixedTime | None = None

    def to_toml(self, comments=None, header: str = "") -> str:
        """The scenario as TOML text (:func:`fxtsym.scenarios.writer.to_toml`); load(to_toml(s)) == s but for ``source``.

        Parameters
        ----------
        comments : dict, optional
            {(section, key): text} written beside each value (section as in the file, e.g. ``"vehicle.rotors"``;
            key ``""``: under the table's header).
        header : str
            Lines written as comments at the top of the file.

        Returns
        -------
        str
        """
        from .writer import to_toml
        return to_toml(self, comments, header)

    # -- derived signals (exact, SymPy) ------------------------------------------------
    def d2_accel(self):
        """d2 as the acceleration that enters (32) (m/s^2)."""
        d = self.disturbances
        scale = 1 / _exact(self.vehicle.mass) if d.d2_units == "N" else 1
        return tuple(x * scale for x in d.d2)

    def d3_accel(self):
        """d3 as the angular acceleration that enters (34) (rad/s^2)."""
        d = self.disturbances
        if d.d3_units == "rad/s^2":
            return tuple(d.d3)
        return tuple(_exact_inverse(self.vehicle.inertia) @ sp.Matrix(d.d3))

    def reference(self):
        """(p_d, v_d, a_d) as tuples of SymPy expressions in t."""
        p = self.trajectory.p_d
        v = tuple(sp.diff(x, T) for x in p)
        a = tuple(sp.diff(x, T) for x in v)
        return p, v, a

    def signals(self):
        """A NumPy-vectorised function t -> dict of arrays: p_d, v_d, a_d, psi_d, psi_d_dot, d1, d1_dot, d2, d3."""
        p, v, a = self.reference()
        psi = self.trajectory.psi_d
        exprs = {
            "p_d": p, "v_d": v, "a_d": a, "psi_d": (psi,), "psi_d_dot": (sp.diff(psi, T),),
            "d1": self.disturbances.d1, "d1_dot": tuple(sp.diff(x, T) for x in self.disturbances.d1),
            "d2": self.d2_accel(), "d3": self.d3_accel(),
        }
        fns = {k: [sp.lambdify(T, e, "numpy") for e in v_] for k, v_ in exprs.items()}

        def evaluate(t):
            t = np.asarray(t, dtype=float)
            return {k: np.stack([np.broadcast_to(np.asarray(f(t), dtype=float), t.shape) for f in fl])
                    for k, fl in fns.items()}
        return evaluate


@functools.lru_cache(maxsize=256)
def _exact(x: float):
    """The rational SymPy reads a float as (``nsimplify``: 4.34 -> 217/50), once per value (it is slow)."""
    return sp.nsimplify(x)


@functools.lru_cache(maxsize=64)
def _exact_inverse(inertia: tuple):
    """M^-1 of the inertia rows, exact over the rationals of :func:`_exact`, once per inertia."""
    return sp.ImmutableMatrix(inertia).applyfunc(_exact).inv()


def replace(scn: Scenario, **sections) -> Scenario:
    """A copy of ``scn`` with some fields of its sections replaced: replace(s, position={"beta_m": 2})."""
    new = {}
    for sec, changes in sections.items():
        new[sec] = dataclasses.replace(getattr(scn, sec), **changes)
    return dataclasses.replace(scn, **new)


def field_names(cls):
    return [f.name for f in fields(cls)]
