"""python-control interop: the plant and the generated controller as ``control.nlsys`` systems.

Both are discrete-time systems with the controller's period dt (python-control interconnects
systems of one timebase only):

* ``plant``: state x (13), input [thrust, torque (3)], output x; its update is the simulator's
  RK4 over one period with the input held (zero-order hold) and the scenario's disturbances;
* ``controller``: state = the controller state (LAYOUT["state"]), input = the measurement x,
  output = [thrust, torque (3)]; the setpoint is the scenario's reference at time t.  Update and
  output both call the saved ``fxt_quav_step_kernel`` (.casadi) from generated/.

``closed_loop(scn, art)`` returns their ``control.interconnect``; ``input_output_response`` on it
reproduces :func:`fxtsym.sim.engine.simulate` (checked in the tests).
"""
from __future__ import annotations

import control as ct
import numpy as np

from ..core.errors import InputError
from ..baselines import controller_for
from .artifacts import RESET, STEP, Artifacts
from .model import initial_plant_state, period_function, reference_function

__all__ = ["plant_system", "controller_system", "closed_loop", "initial_state"]

STATE_NAMES = ["px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz"]
CMD_NAMES = ["thrust", "tau_x", "tau_y", "tau_z"]


def plant_system(scn, dt=None, h=None) -> ct.NonlinearIOSystem:
    """The plant as a discrete-time system; inputs thrust and torque (the wrench applied exactly)."""
    if scn.vehicle.rotors is not None:
        raise InputError(f"scenario {scn.name!r} has [vehicle.rotors]; rule: the python-control interop models the "
                         f"paper's ideal actuation only (no rotors)")
    dt = 1.0 / scn.simulation.control_rate if dt is None else dt
    h = scn.simulation.integration_step if h is None else h
    nsub = max(1, int(round(dt / h)))
    period = period_function(scn, dt / nsub, nsub)

    def upd(t, x, u, params):
        return np.array(period(x, u, t)).ravel()

    return ct.nlsys(upd, lambda t, x, u, params: x, inputs=CMD_NAMES, outputs=STATE_NAMES, states=STATE_NAMES,
                    dt=dt, name="plant")


def controller_system(scn, art: Artifacts, dt=None) -> ct.NonlinearIOSystem:
    dt = 1.0 / scn.simulation.control_rate if dt is None else dt
    step = art.function(STEP)
    ref = reference_function(scn)
    P = np.array(controller_for(scn).params_vector(scn))

    def call(t, x, u):
        sp_ = np.array(ref(t)[0]).ravel()
        xn, cmd = step(P, x, sp_, u, dt)
        return np.array(xn).ravel(), np.array(cmd).ravel()

    nx = art.size("state")
    return ct.nlsys(lambda t, x, u, params: call(t, x, u)[0], lambda t, x, u, params: call(t, x, u)[1][0:4],
                    inputs=STATE_NAMES, outputs=CMD_NAMES, states=[f"c{i}" for i in range(nx)], dt=dt,
                    name="controller")


def closed_loop(scn, art: Artifacts) -> ct.InterconnectedSystem:
    plant = plant_system(scn)
    ctrl = controller_system(scn, art)
    return ct.interconnect([plant, ctrl], inputs=[], outputs=STATE_NAMES, name="closed_loop")


def initial_state(scn, art: Artifacts) -> np.ndarray:
    xc0 = np.array(art.function(RESET)(np.array(controller_for(scn).params_vector(scn)))).ravel()
    return np.concatenate([initial_plant_state(scn), xc0])
