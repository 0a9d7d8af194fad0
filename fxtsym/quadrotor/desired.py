"""Thrust, thrust direction and the filtered desired attitude, (37)-(41).

* (39)  u = R_df R_b' u0            the desired input, from the auxiliary input u0
* (38)  f = m |u|                  the total thrust
* (40)  u_f' = -gamma (u_f - u)    the unit-gain first-order filter; its state u_f
* (37)  z_bd = u_f/|u_f|           applied to the filtered input: the filtered desired attitude
        R_df = [x_bd y_bd z_bd] is built from z_bd and the yaw reference psi_d by the
        construction of [23] (Lee, Leok, McClamroch): x_c = (cos psi_d, sin psi_d, 0),
        y_bd = z_bd x x_c / |z_bd x x_c|, x_bd = y_bd x z_bd.
* omega_d = vee(R_df' R_df'), the desired angular velocity in the desired frame, where R_df'
  is the *exact* time derivative of R_df along the filter: R_df depends on (u_f, psi_d) and
  u_f' is given exactly by (40), so R_df' = dR_df/du_f u_f' + dR_df/dpsi_d psi_d' (forward-mode
  AD, no numerical differentiation).
"""
from __future__ import annotations

import casadi as ca

from ..core.so3 import vee

__all__ = ["desired_input", "filter_rate", "filter_decay", "filter_step", "desired_attitude",
           "desired_angular_velocity"]


def desired_input(u0, R_df, R_b, mass):
    """(39) u = R_df R_b' u0 and the thrust f = m |u| of (38)."""
    u = R_df @ (R_b.T @ u0)
    return u, mass * ca.norm_2(u)


def filter_rate(u_f, u, gamma):
    """u_f' = -gamma (u_f - u), eq. (40)."""
    return -gamma * (u_f - u)


def filter_decay(gamma, dt):
    """exp(-gamma dt): the factor of the exact discretisation of (40) over one period (:func:`filter_step`)."""
    return ca.exp(-gamma * dt)


def filter_step(u_f, u, decay):
    """Exact zero-order-hold discretisation of (40) over one control period dt:
    u_f(t + dt) = u + exp(-gamma dt) (u_f(t) - u), with ``decay`` = exp(-gamma dt) (:func:`filter_decay`)."""
    return u + decay * (u_f - u)


def desired_attitude(u_f, psi_d, tiny=1e-9):
    """R_df = [x_bd y_bd z_bd] from z_bd = u_f/|u_f| (37) and the yaw reference psi_d.

    Guards (no NaN for any finite input): |u_f| = 0 gives z_bd = e3; when z_bd is parallel
    to x_c (a 90-degree pitch), x_c is replaced by its 90-degree yaw rotation.
    """
    n = ca.norm_2(u_f)
    z = ca.if_else(n > tiny, u_f / ca.fmax(n, tiny), ca.vertcat(0, 0, 1))
    xc = ca.vertcat(ca.cos(psi_d), ca.sin(psi_d), 0)
    xc_alt = ca.vertcat(-ca.sin(psi_d), ca.cos(psi_d), 0)
    y1 = ca.cross(z, xc)
    n1 = ca.norm_2(y1)
    y2 = ca.cross(z, xc_alt)
    y = ca.if_else(n1 > 1e-6, y1 / ca.fmax(n1, 1e-6), y2 / ca.fmax(ca.norm_2(y2), 1e-6))
    x = ca.cross(y, z)
    return ca.horzcat(x, y, z)


def desired_angular_velocity(u_f, u_f_dot, psi_d, psi_d_dot):
    """omega_d = vee(R_df' R_df'), with R_df' the exact derivative along (40) and psi_d'."""
    a = ca.SX.sym("a", 3)
    ps = ca.SX.sym("ps")
    R_sym = desired_attitude(a, ps)
    J = ca.jacobian(ca.vec(R_sym), ca.vertcat(a, ps))
    F = ca.Function("R_df", [a, ps], [R_sym, J])
    R, Jv = F(u_f, psi_d)
    Rdot = ca.reshape(Jv @ ca.vertcat(u_f_dot, psi_d_dot), 3, 3)
    return vee(R.T @ Rdot)
