"""Levant's robust exact differentiator (first order), as a discrete-time update with its own state.

Continuous form (A. Levant, "Robust exact differentiation via sliding mode technique",
Automatica 34(3), 1998 -- the kind of differentiator the paper cites as [22]), for a signal
f(t) = known(t) integrated plus an unknown part whose second derivative is bounded by L:

    sigma = z0 - f
    z0'   = known - lambda1 L^(1/2) |sigma|^(1/2) sign(sigma) + z1
    z1'   = -lambda0 L sign(sigma)

``z1`` converges in finite time to f' - known.  Two uses:

* ``levant`` (known = 0): plain differentiation of e_p; z1 -> e_p', L bounds |e_p''|.
* ``levant_velocity_aided`` (known = e_v, measured): z1 -> d1 (the mismatched disturbance),
  L bounds |d1''|, and the estimate is e_p' = e_v + z1.  Same differentiator, applied to the
  part of e_p' that is not measured; its L is far smaller, so its discretisation error is too.

Discretisation: explicit Euler at the controller period dt (the estimate is taken before the
update, so it is causal).  Default gains lambda1 = 1.5, lambda0 = 1.1 (Levant 1998/2003).
"""
from __future__ import annotations

import casadi as ca

__all__ = ["differentiator_output", "differentiator_step"]


def differentiator_output(z1, known):
    """The estimate of f': known + z1."""
    return known + z1


def differentiator_step(z0, z1, f, known, dt, L, lambda0, lambda1):
    """One explicit-Euler step of the differentiator; returns (z0_next, z1_next)."""
    sigma = z0 - f
    sq = ca.sqrt(ca.fabs(sigma))
    sg = ca.sign(sigma)
    z0n = z0 + dt * (known - lambda1 * ca.sqrt(L) * sq * sg + z1)
    z1n = z1 + dt * (-lambda0 * L * sg)
    return z0n, z1n
