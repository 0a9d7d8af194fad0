"""Attitude subsystem, (45)-(53).

* (45) R_e = R_d' R_b                           attitude error (R_d here is the filtered R_df)
* (46) e_omega = omega_b - R_e' omega_d         angular-velocity error (body frame)
* (48)-(49) the unit quaternion (eta, eps) of R_e, with eta >= 0 (shorter rotation)
* (50) s_omega = e_omega + k_eps eps
* (52) tau0_i = tau(s_omega_i, lambda_omega)
* (51) torque = M (R_e' omega_d' - S(omega_b) R_e' omega_d - K0 tau0 - 1/2 k_eps (eta I + S(eps)) e_omega)
               - S(M omega_b) omega_b
With (34) this gives s_omega' = -K0 tau0 + d3, eq. (53) (checked symbolically in the tests).
"""
from __future__ import annotations

import casadi as ca

from ..core import scalar as S
from ..core.so3 import rot_to_quat, skew

__all__ = ["attitude_error", "attitude_law"]


def attitude_error(R_d, R_b, omega_b, omega_d):
    """(R_e, q_e, e_omega) of (45), (46) and the quaternion of (48)-(49)."""
    R_e = R_d.T @ R_b
    e_omega = omega_b - R_e.T @ omega_d
    return R_e, rot_to_quat(R_e), e_omega


def attitude_law(M, omega_b, R_e, q_e, e_omega, omega_d, omega_d_dot, k_eps, K0, lambda_omega, B=S.CASADI_DOUBLE,
                 surface=None, reach=None):
    """(torque, s_omega) from (50)-(52); K0 is the diagonal of K_0.

    ``surface`` (the practical variant, P7 of :mod:`.practical`) replaces k_eps eps in (50) by sigma(eps)
    and the term 1/2 k_eps (eta I + S(eps)) e_omega = k_eps eps' of (51) by its exact derivative
    (d sigma/d eps) eps', so that (53) still holds; ``reach`` (P9) is applied to each s_omega,i before
    tau of (52) (the reaching term of (53) becomes -K0 tau(reach(s_omega))).  None is the paper's law exactly.
    """
    eta, eps = q_e[0], q_e[1:4]
    s_omega = e_omega + (k_eps * eps if surface is None else surface(eps))
    arg = s_omega if reach is None else ca.vertcat(*[reach(s_omega[i]) for i in range(3)])
    tau0 = ca.vertcat(*[S.tau(arg[i], lambda_omega, B) for i in range(3)])
    K0tau0 = ca.vertcat(*[K0[i] * tau0[i] for i in range(3)])
    if surface is None:
        inner = (R_e.T @ omega_d_dot - skew(omega_b) @ (R_e.T @ omega_d) - K0tau0
                 - 0.5 * k_eps * (eta * ca.SX.eye(3) + skew(eps)) @ e_omega)
    else:
        eps_dot = 0.5 * (eta * ca.SX.eye(3) + skew(eps)) @ e_omega          # (49)
        inner = R_e.T @ omega_d_dot - skew(omega_b) @ (R_e.T @ omega_d) - K0tau0 - _jvp(surface, eps, eps_dot)
    torque = M @ inner - skew(M @ omega_b) @ omega_b
    return torque, s_omega


def _jvp(fn, x, v):
    """(d fn/d x) v by forward-mode AD, for an SX expression x (not necessarily a symbol)."""
    xs, vs = ca.SX.sym("x", 3), ca.SX.sym("v", 3)
    jv = ca.jtimes(fn(xs), xs, vs)
    return ca.substitute([jv], [xs, vs], [x, v])[0]
