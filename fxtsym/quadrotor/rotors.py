"""The airframe's rotors: geometry, the allocation matrix and its pseudo-inverse (not in the paper).

The paper assumes that the total thrust f and the torque tau "can be freely chosen" (Section III.A).
A real multirotor makes them with n >= 4 rotors; this module maps between the two.

Conventions (body frame: x forward, y left, z up, as the world frame of (31)-(34)):

* rotor i sits at (x_i, y_i, 0) and pushes along +z_b with thrust f_i >= 0 (N);
* its drag torque about +z_b is k_i f_i with k_i = spin_i * c_tau_f (m): spin_i = +1 for a rotor
  whose reaction torque on the body is +z (RotorPy's ``rotor_directions`` convention);
* the geometry is a layout or a list of positions (``[vehicle.rotors]``): layout "+": four rotors
  at angles 0, 90, 180, 270 degrees (front, left, back, right) at distance ``arm``; layout "x": at
  45, 135, 225, 315 degrees (rotor order counter-clockwise seen from above); ``positions``: any
  n >= 4 points (x_i, y_i), in the order of ``spin``.

The wrench (thrust, torque) of the rotor thrusts f is  A f  with the 4 x n allocation matrix

    A = [ 1    1   ...  1  ]      thrust  = sum f_i
        [ y_1  y_2 ... y_n ]      tau_x   = sum  y_i f_i
        [-x_1 -x_2 ... -x_n]      tau_y   = sum -x_i f_i
        [ k_1  k_2 ... k_n ]      tau_z   = sum  k_i f_i

The rotors can make every wrench direction iff A has rank 4; the mixer (:mod:`.mixer`) then uses
the pseudo-inverse B = A' (A A')^-1 (n x 4, A B = I: the rotor thrusts of least norm that make a
wrench), precomputed here in double and given to the controller as the parameter ``rotor_pinv``
(:func:`pseudo_inverse`).  For the symmetric '+' and 'x' layouts with alternating spins the rows of A
are orthogonal and B = A' diag(1/|row_j|^2): the closed form, used for those layouts (and equal to
the general formula to rounding).  Rank and conditioning are parameter rules (:mod:`.rules`).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

__all__ = ["N_ROTORS", "MAX_ROTORS", "LAYOUT_ANGLES_DEG", "rotor_positions", "rotor_xy", "n_rotors", "allocation",
           "allocation_numeric", "pseudo_inverse", "condition", "rows_orthogonality", "hover_authority",
           "hover_thrusts"]

#: rotors of the '+' and 'x' layouts
N_ROTORS = 4
#: the largest number of rotors a scenario may give (the C structs hold n entries per rotor field)
MAX_ROTORS = 16
#: rotor angles (degrees, counter-clockwise from the body x axis) of each layout
LAYOUT_ANGLES_DEG = {"+": (0.0, 90.0, 180.0, 270.0), "x": (45.0, 135.0, 225.0, 315.0)}


def rotor_positions(layout: str, arm: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(x_i, y_i) of the rotors of a layout, in m (exact zeros where the angle is a multiple of 90)."""
    xs, ys = [], []
    for a in LAYOUT_ANGLES_DEG[layout]:
        q = int(round(a)) % 360
        c = {0: 1.0, 90: 0.0, 180: -1.0, 270: 0.0}.get(q, math.cos(math.radians(a)))
        s = {0: 0.0, 90: 1.0, 180: 0.0, 270: -1.0}.get(q, math.sin(math.radians(a)))
        xs.append(arm * c)
        ys.append(arm * s)
    return tuple(xs), tuple(ys)


def rotor_xy(rotors) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(x_i, y_i) of a :class:`~fxtsym.scenarios.model.Rotors`: its ``positions``, or its layout and arm."""
    if getattr(rotors, "positions", None) is not None:
        return tuple(float(p[0]) for p in rotors.positions), tuple(float(p[1]) for p in rotors.positions)
    return rotor_positions(rotors.layout, rotors.arm)


def n_rotors(rotors) -> int:
    """The number of rotors of a :class:`~fxtsym.scenarios.model.Rotors` (the length of ``spin``)."""
    return len(rotors.spin)


def allocation(rx, ry, ryaw):
    """The 4 x n allocation matrix A (CasADi SX or DM) from rotor x, y and yaw coefficients k_i."""
    n = len(ryaw) if not hasattr(ryaw, "numel") else ryaw.numel()
    rows = [[1] * n, [ry[i] for i in range(n)], [-rx[i] for i in range(n)], [ryaw[i] for i in range(n)]]
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def allocation_numeric(rx, ry, ryaw) -> np.ndarray:
    """A as a NumPy array (for checks and the simulator's truth model)."""
    n = len(rx)
    return np.array([[1.0] * n, list(ry), [-x for x in rx], list(ryaw)], dtype=float)


def pseudo_inverse(rx, ry, ryaw, closed_form: bool = False) -> np.ndarray:
    """B = A' (A A')^-1 (n x 4), in double.  ``closed_form``: B = A' diag(1/|row_j|^2), exact when the rows of
    A are orthogonal (the '+' and 'x' layouts with alternating spins).  A rank-deficient A gives the
    least-squares pseudo-inverse (``numpy.linalg.pinv``), for which A B != I: the parameter rules refuse it."""
    A = allocation_numeric(rx, ry, ryaw)
    if closed_form:
        return A.T / np.sum(A * A, axis=1)
    return np.linalg.pinv(A, rcond=1e-12)


def condition(rx, ry, ryaw) -> float:
    """sqrt(sum_j |a_j|^2 |b_j|^2 / 4): the Frobenius condition number of A with normalised rows, over 4
    (a_j the rows of A, b_j the columns of B); 1 iff the rows are orthogonal, inf when A has rank < 4.
    The rule ``rotor_condition`` of :mod:`.rules` bounds it."""
    A = allocation_numeric(rx, ry, ryaw)
    if np.linalg.matrix_rank(A) < 4:
        return math.inf
    B = pseudo_inverse(rx, ry, ryaw)
    return float(math.sqrt(np.sum(np.sum(A * A, axis=1) * np.sum(B * B, axis=0)) / 4))


def rows_orthogonality(rx, ry, ryaw) -> float:
    """max |row_j . row_k| / (|row_j| |row_k|) over j != k: 0 when the closed-form inverse is exact."""
    A = allocation_numeric(rx, ry, ryaw)
    G = A @ A.T
    d = np.sqrt(np.diag(G))
    off = np.abs(G / np.outer(d, d) - np.eye(4))
    return float(off.max())


def hover_thrusts(rx, ry, ryaw, weight: float) -> np.ndarray:
    """The rotor thrusts B (weight, 0, 0, 0) that hover (N): weight/n each for the symmetric layouts."""
    return pseudo_inverse(rx, ry, ryaw)[:, 0] * weight


def hover_authority(rx, ry, ryaw, f_min, f_max, hover_thrust) -> dict:
    """Largest torque about each body axis alone at a total thrust ``hover_thrust``, keeping the thrust.

    Each rotor i has headroom h_i = min(f_max - f_h,i, f_h,i - f_min) around its hover thrust
    f_h = B (T, 0, 0, 0); a torque tau_j e_j needs the rotor thrust changes tau_j B e_j, so
    |tau_j| <= min_i h_i / |B_ij|.  Returns {"x", "y", "z", "headroom"} (N m, N m, N m, N: min_i h_i);
    negative headroom means the thrust itself is infeasible.
    """
    B = pseudo_inverse(rx, ry, ryaw)
    fh = B[:, 0] * hover_thrust
    hi = np.minimum(f_max - fh, fh - f_min)
    out = {"headroom": float(hi.min())}
    for j, ax in ((1, "x"), (2, "y"), (3, "z")):
        col = np.abs(B[:, j])
        with np.errstate(divide="ignore"):
            lim = np.where(col > 0, np.maximum(hi, 0.0) / np.where(col > 0, col, 1.0), math.inf)
        out[ax] = float(lim.min())
    return out
