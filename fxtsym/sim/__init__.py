"""Closed-loop simulation of the quadrotor through the generated controller artifacts.

* :mod:`.artifacts`    the controller from a generated folder (manifest, .casadi Functions, C sources)
* :mod:`.model`        the simulator's truth model: plant, RK4, reference and disturbances
* :mod:`.engine`       the closed loop (casadi and c backends), in chunks (``Flight`` streams them), with
  divergence detection and Ctrl-C at the next chunk
* :mod:`.cbackend`     the generated C compiled for the host, with a C loop around it
* :mod:`.metrics`      the paper's claims measured on a trajectory, on the fly from every period
* :mod:`.trajectory`   trajectory.npz (and .csv on request) streamed to disk at the log rate
* :mod:`.experiments`  step halving, response times, the designer's sweeps
* :mod:`.figures`      the paper's Figures 2-4 and the commands
* :mod:`.interop`      python-control systems of the plant and the controller
* :mod:`.run`          one flight into an output folder (what ``fxtsym simulate`` does)
"""
