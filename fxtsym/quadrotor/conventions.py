"""The conventions of the controller's inputs and outputs, stated once.

The code generator renders :func:`markdown` into ``generated/README.md`` (section "Conventions");
the integrations (:mod:`fxtsym.integrations`) convert other simulators' conventions to these, using
the constants below.  Everything follows from the plant (31)-(34) (:mod:`.plant`), the errors (35),
the sliding variables (14), (50), the desired attitude (37) (:mod:`.desired`) and the attitude error
(45)-(49) (:mod:`.attitude`).
"""
from __future__ import annotations

__all__ = ["QUATERNION_ORDER", "WORLD_Z", "BODY_Z", "SECTIONS", "markdown"]

#: the order of the quaternion members of the measurement and of q_e: scalar first
QUATERNION_ORDER = ("w", "x", "y", "z")
#: the world frame's z axis points up (gravity is -g e3)
WORLD_Z = "up"
#: the body frame's z axis points along the thrust
BODY_Z = "thrust"

#: (title, text) of each convention, in the order of the README
SECTIONS = (
    ("Frames and axes",
     "* **World** (inertial) frame: right-handed, fixed, **z up**: gravity is `-g e3` in (32) "
     "(`gravity` > 0 is its magnitude).  The origin and the directions of x and y are yours (ENU works "
     "as it is; from NED use `(x, y, z)_ENU = (y, x, -z)_NED` and the same for velocities).  "
     "`p`, `v`, `p_d`, `v_d`, `a_d` are in the world frame (m, m/s, m/s^2).\n"
     "* **Body** frame: origin at the centre of mass, right-handed, **z_b along the thrust** (the thrust "
     "acts as `+f z_b`), x_b forward, y_b left.  `inertia` (row-major 3x3) and `torque` are in the body "
     "frame; the rotor positions of a rotor section are body x, y.\n"
     "* **Desired** frame: `R_d = [x_bd y_bd z_bd]` of (37), built from the filtered specific force "
     "`u_f` of (40) (`z_bd = u_f/|u_f|`) and the yaw reference: `y_bd = z_bd x x_c / |z_bd x x_c|`, "
     "`x_bd = y_bd x z_bd`, `x_c = (cos psi_d, sin psi_d, 0)`."),
    ("Errors and sliding variables",
     "* `e_p = p - p_d`, `e_v = v - v_d` (35): measured minus desired (a vehicle below its setpoint has "
     "`e_p[2] < 0`).\n"
     "* `s = e_p' + beta(t) tau(e_p, lambda_x1)` per axis (14), with `e_p'` the differentiator's estimate "
     "`e_p_dot_hat` (the paper's plant has `p' = v + d1`, so `e_p' = e_v + d1`).\n"
     "* `q_e = (eta, eps)` is the unit quaternion of `R_e = R_d' R_b` (45) with `eta >= 0`; "
     "`e_omega = omega - R_e' omega_d` (46); `s_omega = e_omega + k_eps eps` (50)."),
    ("Yaw",
     "`psi_d` (rad) sets the heading of the desired frame: `x_bd` is `x_c = (cos psi_d, sin psi_d, 0)` made "
     "perpendicular to `z_bd` ((37), Lee, Leok and McClamroch's construction), so for a level desired attitude "
     "the body x axis points at the angle `psi_d` from world x, counter-clockwise seen from above (about world "
     "+z); `psi_d = 0` points it along world x.  `psi_d_dot` (rad/s) is its time derivative (it enters "
     "`omega_d`); give both consistently (a yaw reference that jumps by 2 pi turns the vehicle once around)."),
    ("Quaternion",
     "`meas.q = (w, x, y, z)`: **scalar first**, Hamilton product, the rotation **from body to world**: "
     "`v_world = R(q) v_body` with `R = (w^2 - e'e) I + 2 e e' + 2 w S(e)`, `e = (x, y, z)`.  `q` and "
     "`-q` are the same attitude; `q` need not be normalised (it is, inside; a zero quaternion is taken "
     "as level).  Scalar-last conventions (RotorPy, SciPy's `Rotation.as_quat()`, ROS "
     "`geometry_msgs/Quaternion` as `(x, y, z, w)`) are reordered as `(q[3], q[0], q[1], q[2])`."),
    ("Angular rates",
     "* `meas.omega`: the body's angular velocity relative to the world, **in body coordinates** (what a "
     "gyroscope measures), rad/s: `R' = R S(omega)`.\n"
     "* `omega_d` (command): the desired frame's angular velocity **in desired-frame coordinates**, "
     "`S(omega_d) = R_d' R_d'` (47); `omega_d` in body coordinates is `R_e' omega_d`.\n"
     "* `e_omega` (command): **body** coordinates, (46).\n"
     "* `psi_d_dot` (setpoint): rad/s about world z.  `torque`: N m about the body axes."),
    ("Time, beta(t) and reset",
     "`beta(t)` of (15) runs on the controller's own clock `state.t`: the time since the last reset, "
     "advanced by the `dt` given to each step (not the wall clock, not the trajectory's time).  So "
     "`beta` rises from `beta_m` to `beta_M` at the rate `lambda_beta` from the reset on: reset when the "
     "tracking starts (the paper's t0, e.g. at take-off), not at power-up.  A reset (`fxt_quav_reset`) "
     "also sets the filter (40) to hover (`u_f = g e3`: a level desired attitude), clears the "
     "omega_d' estimate and restarts the differentiator from the current error on the next step.  "
     "Call the step at a fixed rate with that period as `dt`; the command is meant to be held "
     "(zero-order hold) until the next call."),
    ("Units",
     "SI throughout: m, s, kg, N, N m, rad.  Angles in the parameters are radians (`max_tilt`)."),
)


#: the sections that differ for the geometric baseline (no sliding variables, no beta(t))
GEOMETRIC = {
    "Errors and sliding variables":
        "* `e_p = p - p_d`, `e_v = v - v_d`: measured minus desired (a vehicle below its setpoint has "
        "`e_p[2] < 0`).\n"
        "* `q_e` is the unit quaternion of `R_e = R_c' R_b` with `eta >= 0`, `e_R = 1/2 vee(R_e - R_e')`, "
        "`e_omega = omega - R_e' omega_d` (Lee, Leok, McClamroch).",
    "Time, beta(t) and reset":
        "The geometric controller has no clock and no beta(t).  A reset (`fxt_quav_reset`) clears the "
        "estimates of the reference's jerk, snap and psi_d'' (filtered backward differences of the setpoint), "
        "which start again on the next step.  Call the step at a fixed rate with that period as `dt`; the "
        "command is meant to be held (zero-order hold) until the next call.",
}


#: the sections that differ for the cascaded baseline (no sliding variables, no beta(t))
CASCADED = {
    "Errors and sliding variables":
        "* `e_p = p - p_d`, `e_v = v - v_d`: measured minus desired.\n"
        "* `q_e` is the unit quaternion of `R_d' R_b` (the full desired attitude, before the yaw weighting) "
        "with `eta >= 0`; `omega_d` is the body-rate setpoint and `e_omega = omega - omega_d`.",
    "Time, beta(t) and reset":
        "The cascaded controller has no clock and no beta(t).  A reset (`fxt_quav_reset`) clears the velocity "
        "and rate integrals and the D terms' filters.  Call the step at a fixed rate with that period as `dt`; "
        "the command is meant to be held (zero-order hold) until the next call.",
}


def markdown(variant: str = "paper") -> str:
    """The conventions of a controller variant as Markdown subsections (### title)."""
    alt = {"geometric": GEOMETRIC, "cascaded": CASCADED}.get(variant, {})
    return "\n\n".join(f"### {title}\n\n{alt.get(title, text)}" for title, text in SECTIONS)
