"""Can the airframe's rotors do what the scenario asks?  (Not in the paper, which assumes any wrench.)

For a scenario with ``[vehicle.rotors]`` (:mod:`fxtsym.quadrotor.rotors`), over the horizon
[0, simulation.duration], with the proved upper bounds of the disturbances and of the
reference's acceleration (:mod:`.bounds`):

* **thrust**: the total thrust that follows the trajectory against the disturbances,
  m |a_d + g e3 - d2| <= m sqrt(sum_i (sup|a_d,i| + sup|d2_i| + g delta_i3)^2), must be below the
  rotors' total n f_max, and m (g - sup|a_d,z| - sup|d2_z|) above n f_min;
* **torque**, per body axis: the paper's d3 read as a torque (d3_units = "N*m" as written; for
  "rad/s^2" the torque M d3, bounded by sum_j |M_ij| sup|d3_j|) against the rotors' authority at hover
  (the largest torque about that axis alone that keeps the hover thrust, :func:`hover_authority`).

Each is a check the scenario relies on (``fxtsym verify`` exits 1 and names it when it fails): an
airframe that cannot reject the disturbance it is asked to fly in is a named infeasibility, not a
detail.
"""
from __future__ import annotations

import math

import sympy as sp

from ..quadrotor.rotors import hover_authority, rotor_xy
from ..scenarios import T, Scenario
from .bounds import sup_abs

__all__ = ["airframe_checks"]


def _sup(expr, horizon):
    e = sp.sympify(expr)
    if not e.free_symbols:
        return abs(float(e))
    return sup_abs(e, T, horizon).upper


def airframe_checks(scn: Scenario, bounds: dict) -> list[dict]:
    """The checks of the module docstring, as entries of the gains report ([] without rotors)."""
    ro = scn.vehicle.rotors
    if ro is None:
        return []
    m, g = scn.vehicle.mass, scn.vehicle.gravity
    horizon = bounds["horizon"]
    _, _, a_d = scn.reference()
    ad = [_sup(e, horizon) for e in a_d]
    d2 = bounds["d2"]                      # m/s^2, proved upper ends
    need = m * math.sqrt(sum((ad[i] + d2[i] + (g if i == 2 else 0.0)) ** 2 for i in range(3)))
    low = m * (g - ad[2] - d2[2])
    n = len(ro.spin)
    out = [
        dict(axis="airframe", id="thrust (max)", statement=f"{n} f_max > m |a_d + g e3 - d2| over the horizon",
             lhs=n * ro.thrust_max, op=">", rhs=need, held=bool(n * ro.thrust_max > need), relied_on=True,
             detail=f"sup|a_d| <= {[round(x, 6) for x in ad]} m/s^2, sup|d2| <= {[round(x, 6) for x in d2]} m/s^2",
             reason=f"airframe: the rotors' total thrust {n} x {ro.thrust_max:g} N = {n * ro.thrust_max:g} N is below the "
                    f"{need:.4g} N the trajectory and disturbances may need"),
        dict(axis="airframe", id="thrust (min)", statement=f"{n} f_min < m (g - sup|a_d,z| - sup|d2_z|)",
             lhs=n * ro.thrust_min, op="<", rhs=low, held=bool(n * ro.thrust_min < low), relied_on=True,
             detail="the collective thrust must be able to go below what the vertical motion needs",
             reason=f"airframe: the rotors' minimum total thrust {n * ro.thrust_min:g} N exceeds the {low:.4g} N "
                    f"the vertical motion may need"),
    ]
    rx, ry = rotor_xy(ro)
    auth = hover_authority(rx, ry, [s * ro.c_tau_f for s in ro.spin], ro.thrust_min, ro.thrust_max, m * g)
    if scn.disturbances.d3_units == "N*m":
        torque = [_sup(e, horizon) for e in scn.disturbances.d3]
        how = "d3 as written (N m)"
    else:
        M = scn.vehicle.inertia
        d3 = bounds["d3"]
        torque = [sum(abs(M[i][j]) * d3[j] for j in range(3)) for i in range(3)]
        how = "|M d3| <= sum_j |M_ij| sup|d3_j|"
    names = {"x": "roll", "y": "pitch", "z": "yaw"}
    for i, ax in enumerate("xyz"):
        a = auth[ax]
        out.append(dict(
            axis="airframe", id=f"torque {ax} ({names[ax]})",
            statement=f"{names[ax]} authority at hover > sup|d3_{ax}| read as a torque ({how})",
            lhs=a, op=">", rhs=torque[i], held=bool(a > torque[i]), relied_on=True,
            detail=((f"layout {ro.layout!r}, arm {ro.arm:g} m" if ro.positions is None else
                     f"{len(ro.spin)} rotors at positions {[list(p) for p in ro.positions]} m") + f", c_tau_f {ro.c_tau_f:g} m, rotor thrust "
                    f"[{ro.thrust_min:g}, {ro.thrust_max:g}] N, headroom at hover {auth['headroom']:.4g} N per rotor"),
            reason=(f"airframe: infeasible: the {names[ax]} authority at hover is {a:.3g} N m, below the largest "
                    f"disturbance torque sup|d3_{ax}| = {torque[i]:.3g} N m"
                    + (f" (c_tau_f = {ro.c_tau_f:g} m)" if ax == "z" else ""))))
    return out
