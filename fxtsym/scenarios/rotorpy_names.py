"""RotorPy's standard trajectories and wind models by name, as exact scenario signals (issue 18).

``[trajectory] rotorpy = NAME`` with NAME's keys (below) in place of ``p_d``/``psi_d``, and
``[simulation.wind] rotorpy = NAME`` with its keys in place of ``velocity``, give the reference and
the wind of RotorPy's class of that name, written here as exact SymPy expressions in t (so fxtsym's own
simulator, ``fxtsym verify`` and the RotorPy engine fly the same signals; ``tests/scenarios/
test_scenario_rotorpy.py`` checks them against RotorPy's ``update``).  The RotorPy engine
(``fxtsym simulate --engine rotorpy``) instantiates RotorPy's class itself from the same keys.  No RotorPy
import happens here.

Trajectories (RotorPy 3.0.0, ``rotorpy.trajectories``):

* ``hover``: HoverTraj(x0): ``x0`` (3, m; default the origin);
* ``circle``: ThreeDCircularTraj in the horizontal plane: ``center`` (3, m), ``radius`` (m), ``freq`` (Hz),
  ``yaw_bool``: p_d = center + (r cos(2 pi f t), r sin(2 pi f t), 0);
* ``circle3d``: ThreeDCircularTraj(center, radius (3), freq (3), yaw_bool): x = cx + r0 cos(w0 t),
  y = cy + r1 sin(w1 t), z = cz + r2 sin(w2 t), w = 2 pi freq;
* ``lissajous``: TwoDLissajous(A, B, a, b, delta, x_offset, y_offset, height, yaw_bool): x = x_offset +
  A sin(a t + delta), y = y_offset + B sin(b t), z = height.

``yaw_bool`` = true is RotorPy's sinusoidal yaw (circles: 0.8 pi/2 sin(2.5 t); Lissajous: pi/4 sin(pi t)),
else 0.  RotorPy's minimum-snap trajectory (``MinSnap``: piecewise polynomials from a QP over waypoints)
is not available by name: it has no closed form in the scenario's expression language.

Wind models (``rotorpy.wind.default_winds``): ``NoWind``; ``ConstantWind``: ``wx``, ``wy``, ``wz`` (m/s);
``SinusoidWind``: ``amplitudes`` (3, m/s), ``frequencies`` (3, Hz), ``phase`` (3, s): w_i = A_i sin(2 pi f_i
(t + p_i)).  The drag that turns the wind into a force stays ``[simulation.wind] drag``.
"""
from __future__ import annotations

import math

import sympy as sp

__all__ = ["TRAJECTORIES", "WINDS", "trajectory", "wind"]

from .model import T

#: name -> (RotorPy class, {key: (kind, default)}); kind "vec3", "number" or "bool"
TRAJECTORIES = {
    "hover": ("HoverTraj", {"x0": ("vec3", (0.0, 0.0, 0.0))}),
    "circle": ("ThreeDCircularTraj", {"center": ("vec3", (0.0, 0.0, 0.0)), "radius": ("number", 1.0),
                                      "freq": ("number", 0.2), "yaw_bool": ("bool", False)}),
    "circle3d": ("ThreeDCircularTraj", {"center": ("vec3", (0.0, 0.0, 0.0)), "radius": ("vec3", (1.0, 1.0, 1.0)),
                                        "freq": ("vec3", (0.2, 0.2, 0.2)), "yaw_bool": ("bool", False)}),
    "lissajous": ("TwoDLissajous", {"A": ("number", 1.0), "B": ("number", 1.0), "a": ("number", 1.0),
                                    "b": ("number", 1.0), "delta": ("number", 0.0), "x_offset": ("number", 0.0),
                                    "y_offset": ("number", 0.0), "height": ("number", 0.0),
                                    "yaw_bool": ("bool", False)}),
}
WINDS = {
    "NoWind": {},
    "ConstantWind": {"wx": ("number", 0.0), "wy": ("number", 0.0), "wz": ("number", 0.0)},
    "SinusoidWind": {"amplitudes": ("vec3", (1.0, 1.0, 1.0)), "frequencies": ("vec3", (1.0, 1.0, 1.0)),
                     "phase": ("vec3", (0.0, 0.0, 0.0))},
}


def _n(x):
    """An exact SymPy number for a float (rational of its shortest repr), so derivatives stay exact."""
    return sp.Rational(repr(float(x))) if math.isfinite(float(x)) else sp.nan


def trajectory(name: str, p: dict) -> tuple:
    """(p_d (3 expressions), psi_d) of RotorPy trajectory ``name`` with the complete keys ``p``."""
    two_pi = 2 * sp.pi
    if name == "hover":
        return tuple(_n(x) for x in p["x0"]), sp.Integer(0)
    if name in ("circle", "circle3d"):
        c = [_n(x) for x in p["center"]]
        if name == "circle":
            r = [_n(p["radius"])] * 2 + [sp.Integer(0)]
            f = [_n(p["freq"])] * 3
        else:
            r, f = [_n(x) for x in p["radius"]], [_n(x) for x in p["freq"]]
        w = [two_pi * x for x in f]
        pd = (c[0] + r[0] * sp.cos(w[0] * T), c[1] + r[1] * sp.sin(w[1] * T), c[2] + r[2] * sp.sin(w[2] * T))
        yaw = sp.Rational(8, 10) * sp.pi / 2 * sp.sin(sp.Rational(5, 2) * T) if p["yaw_bool"] else sp.Integer(0)
        return pd, yaw
    if name == "lissajous":
        A, B, a, b, d = (_n(p[k]) for k in ("A", "B", "a", "b", "delta"))
        pd = (_n(p["x_offset"]) + A * sp.sin(a * T + d), _n(p["y_offset"]) + B * sp.sin(b * T), _n(p["height"]))
        yaw = sp.pi / 4 * sp.sin(sp.pi * T) if p["yaw_bool"] else sp.Integer(0)
        return pd, yaw
    raise KeyError(name)


def wind(name: str, p: dict) -> tuple:
    """The wind velocity (3 expressions, m/s) of RotorPy wind model ``name`` with the complete keys ``p``."""
    if name == "NoWind":
        return (sp.Integer(0),) * 3
    if name == "ConstantWind":
        return tuple(_n(p[k]) for k in ("wx", "wy", "wz"))
    if name == "SinusoidWind":
        return tuple(_n(A) * sp.sin(2 * sp.pi * _n(f) * (T + _n(ph)))
                     for A, f, ph in zip(p["amplitudes"], p["frequencies"], p["phase"]))
    raise KeyError(name)
