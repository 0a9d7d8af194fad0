"""The closed loop of fxtsym.sim.engine against an independent closed loop.

The reference runs the same generated controller (the .casadi step of generated/; it is what the
simulator is meant to run) in a plain Python loop: setpoint and disturbances from the scenario's
SymPy signals (lambdify, not the simulator's CasADi path), measurement = state, the command held over
each period, and the plant (31)-(34) written again with NumPy/SciPy and integrated by solve_ivp
(DOP853, rtol = atol = 1e-13) -- no fxtsym plant, integrator or loop code.  Over the compared horizon
the two runs agree to 1e-13 from the paper's initial state and 5e-11 from the tilted one (measured); the tolerance 1e-9 leaves room for the RK4 truncation error
(h = 0.1 ms) and for the controller's sign(s) seeing last-digit differences, but a wrong RK4 weight,
a disturbance at the wrong time, a wrong gravity sign or a stale command shift the state by far more.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fxtsym import scenarios
from fxtsym.quadrotor.controller import params_vector
from fxtsym.sim import artifacts as A, engine as E
from fxtsym.sim.metrics import metrics

from conftest import REPO
from test_model_reference import ref_rhs

SCN = scenarios.load()
TILTED = scenarios.replace(SCN, initial={
    "p": (0.1, -0.3, 0.6), "v": (0.5, -0.3, 0.2),
    "q": tuple(np.array([0.97, 0.2, -0.12, 0.05]) / np.linalg.norm([0.97, 0.2, -0.12, 0.05])),
    "omega": (1.0, -0.5, 0.3)})


@pytest.fixture(scope="module")
def art():
    return A.load_artifacts(REPO / "generated")


def reference_loop(scn, art, n):
    step = art.function(art.step_name(art.law))
    P = np.array(params_vector(scn), float)
    xc = np.array(art.function(A.RESET)(P)).ravel()
    sig = scn.signals()
    M = np.array(scn.vehicle.inertia)
    m, g = scn.vehicle.mass, scn.vehicle.gravity
    dt = 1.0 / scn.simulation.control_rate
    i = scn.initial
    x = np.concatenate([i.p, i.v, i.q, i.omega]).astype(float)

    def d(t):
        s = sig(np.array(t))
        return np.concatenate([s["d1"], s["d2"], s["d3"], np.zeros(3)]).ravel()

    xs, cmds = [], []
    for k in range(n):
        t = k * dt
        s = sig(np.array(t))
        sp_ = np.concatenate([s[k_] for k_ in ("p_d", "v_d", "a_d", "psi_d", "psi_d_dot")]).ravel()
        xc_next, cmd = step(P, xc, sp_, x, dt)
        cmd = np.array(cmd).ravel()
        xs.append(x)
        cmds.append(cmd)
        sol = solve_ivp(lambda tt, y: ref_rhs(y, cmd[0], cmd[1:4], d(tt), m, g, M), (t, t + dt), x,
                        method="DOP853", rtol=1e-13, atol=1e-13)
        x = sol.y[:, -1]
        x[6:10] /= np.linalg.norm(x[6:10])
        xc = np.array(xc_next).ravel()
    return np.array(xs), np.array(cmds), x


@pytest.mark.parametrize("scn", [SCN, TILTED], ids=["paper_initial", "tilted_spinning_moving"])
def test_simulator_matches_an_independent_closed_loop(art, scn):
    n = 250
    xs, cmds, x_end = reference_loop(scn, art, n)
    r = E.simulate(scn, art, backend="casadi", duration=n / scn.simulation.control_rate)
    assert r.t.size == n and not r.diverged
    assert np.abs(r.x - xs).max() <= 1e-9, np.abs(r.x - xs).max()
    assert np.abs(r.x_final - x_end).max() <= 1e-9
    assert np.abs(r.command - cmds).max() <= 1e-9 * max(1.0, np.abs(cmds).max())
    if scn is TILTED:                  # it does start away from hover: 27 degrees of tilt, 1.16 rad/s
        assert np.degrees(np.arccos(1 - 2 * (xs[0, 7] ** 2 + xs[0, 8] ** 2))) > 25
        assert np.linalg.norm(xs[0, 10:13]) > 1.1


def test_c_backend_matches_the_independent_closed_loop_away_from_hover(art):
    from conftest import require_tool
    require_tool("gcc", "gcc")
    n = 120
    xs, cmds, _ = reference_loop(TILTED, art, n)
    r = E.simulate(TILTED, art, backend="c", duration=n / TILTED.simulation.control_rate)
    assert np.abs(r.x - xs).max() <= 1e-9
    assert np.abs(r.command - cmds).max() <= 1e-9 * max(1.0, np.abs(cmds).max())


def test_tilted_start_recovers_and_tracks(art):
    """From a 27 degree tilt, spinning at 1.16 rad/s and moving, the paper's claim (|e_p| < 1 cm within 3 s)
    still holds, and once both runs slide, the tracking error no longer depends on the start: the RMS of |e_p|
    over [3, 4] s is that of the run from the paper's initial state within 10% (measured 3%)."""
    m = metrics(E.simulate(TILTED, art, backend="casadi", duration=4.0))
    m0 = metrics(E.simulate(SCN, art, backend="casadi", duration=4.0))
    assert not m["nan"] and not m["diverged"]
    assert m["t_track_1cm"] is not None and m["t_track_1cm"] < 3.0
    assert m["t_track_1cm"] > m0["t_track_1cm"]              # the harder start takes longer
    assert m["ep_rms_after_3s"] == pytest.approx(m0["ep_rms_after_3s"], rel=0.1)
