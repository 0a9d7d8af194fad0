"""What a design must achieve: the control rate, the disturbance and wind to reject, the model error to tolerate.

Defaults (each a choice, stated; every one configurable):

* the force disturbance: :data:`FORCE_FRACTION` of g per axis (a gust or an unmodelled force of 5% of the
  weight; the paper's d2 is at most 1.2 N on 4.34 kg, 0.28 m/s^2 = 2.9% of g);
* the torque disturbance: the weight at a centre-of-mass offset of :data:`COM_OFFSET_FRACTION` of the rotor
  arm, m g x (the paper's sup|d3_x| = 0.4 N m is its weight at 9.4 mm, 3.0% of its 0.315 m arm);
* no wind; the drag in wind, a linear ``drag`` (N/(m/s)): the rotors' drag at hover ``n k_d omega_hover``
  from the vehicle's k_d (RotorPy's rotor drag model) unless given;
* the model error: +-30% of the mass and of the inertia (an airframe flown with and without payload).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..core.errors import InputError

__all__ = ["Requirements", "DesignError", "FORCE_FRACTION", "COM_OFFSET_FRACTION"]

#: the default force disturbance, as a fraction of g per axis
FORCE_FRACTION = 0.05
#: the default torque disturbance: the weight at this fraction of the arm from the centre of mass
COM_OFFSET_FRACTION = 0.03


class DesignError(InputError):
    """A requirement no gains can meet: the message names it and by how much (one line)."""


@dataclass(frozen=True)
class Requirements:
    """The requirements of a design (module docstring for the defaults).

    Attributes
    ----------
    control_rate : float
        Hz, the controller's rate.
    force : float or None
        m/s^2, the bound of the force disturbance per axis (None: FORCE_FRACTION g).
    torque : float or None
        N m, the bound of the torque disturbance about roll and pitch (None: m g COM_OFFSET_FRACTION arm).
    wind : float
        m/s, a constant wind the vehicle must hold position in.
    drag : float or None
        N/(m/s), the vehicle's linear drag in wind; the wind's force is drag * wind (None: the rotors' drag at
        hover n k_d omega_hover, from ``vehicle.rotors.k_d``).
    mass_error, inertia_error : float
        The fraction by which the controller's mass and inertia may be off (both signs), in [0, 0.9].
    """

    control_rate: float = 500.0
    force: float | None = None
    torque: float | None = None
    wind: float = 0.0
    drag: float | None = None
    mass_error: float = 0.3
    inertia_error: float = 0.3

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.name in ("force", "torque", "drag"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"requirement {f.name} = {v!r}; rule: a finite number")
            if v < 0 or (f.name == "control_rate" and v == 0):
                raise InputError(f"requirement {f.name} = {v!r}; rule: must be {'> 0' if f.name == 'control_rate' else '>= 0'}")
            if f.name in ("mass_error", "inertia_error") and v > 0.9:
                raise InputError(f"requirement {f.name} = {v!r}; rule: a fraction in [0, 0.9]")
