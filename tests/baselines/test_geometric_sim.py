"""The geometric baseline in closed loop (fxtsym.sim.engine.simulate through freshly generated artifacts):
it tracks the paper's trajectory without disturbances, its Omega_c is the derivative of its R_c, and the
paper's disturbances leave it a steady error (it has no disturbance estimate).  Measured figures are printed."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

from fxtsym import scenarios as S
from fxtsym.baselines import geometric as G
from fxtsym.codegen import generate
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate
from fxtsym.sim.metrics import metrics

Z = (sp.Integer(0),) * 3


def quiet(scn):
    return S.replace(scn, disturbances={"d1": Z, "d2": Z, "d3": Z})


@pytest.fixture(scope="module")
def arts(tmp_path_factory):
    d = tmp_path_factory.mktemp("geometric_sim")
    out = {}
    for name in ("paper_section4_geometric", "paper_vehicle_geometric"):
        generate(d / name, S.shipped(name))
        out[name] = (S.load(S.shipped(name)), load_artifacts(d / name))
    return out


@pytest.mark.parametrize("name", ["paper_section4_geometric", "paper_vehicle_geometric"])
def test_tracks_the_paper_trajectory_without_disturbances(arts, name):
    scn, art = arts[name]
    m = metrics(simulate(quiet(scn), art))
    print(f"{name}, no disturbances: RMS |e_p| after 3 s = {m['ep_rms_after_3s'] * 1e3:.3f} mm, "
          f"t_track_1cm = {m['t_track_1cm']} s, rotor saturation share = {m['rotor_saturation_fraction']}")
    assert not m["diverged"] and not m["nan"]
    assert m["ep_rms_after_3s"] <= 0.02
    assert m["t_track_1cm"] is not None and m["t_track_1cm"] < 3.0
    if scn.vehicle.rotors is not None:
        assert m["rotor_saturation_fraction"] == 0.0


def _omega_c_from_finite_differences(r):
    """Omega_c = vee(R_c' R_c') with R_c = R R_e' rebuilt from the logged plant attitude and q_e, central differences."""
    def rot(q):
        return Rotation.from_quat(np.column_stack([q[:, 1:4], q[:, 0]])).as_matrix()
    Rc = rot(r.x[:, 6:10]) @ np.transpose(rot(r.cmd("q_e")), (0, 2, 1))
    W = np.einsum("kji,kjl->kil", Rc[1:-1], (Rc[2:] - Rc[:-2]) / (2 * r.dt))
    return 0.5 * np.column_stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0], W[:, 1, 0] - W[:, 0, 1]])


@pytest.mark.parametrize("cutoff,rtol", [(None, 0.02), (1e6, 2e-3)])
def test_omega_c_is_the_derivative_of_the_desired_attitude(arts, cutoff, rtol):
    """Ideal actuation, no disturbances: the nominal model is the truth, so Omega_c and Omega_c' (computed,
    not differenced) match central differences of R_c and Omega_c along the flight, up to the lag of the
    jerk and snap estimates (the scenario's cut-off; 1e6 rad/s leaves the backward differences' dt/2)."""
    scn, art = arts["paper_section4_geometric"]
    P = np.array(G.params_vector(scn))
    names = [k for k, n in G.layout_for(scn)["params"] for _ in range(n)]
    if cutoff is not None:
        P[names.index("reference_derivative_cutoff")] = cutoff
    r = simulate(quiet(scn), art, params=P)
    sel = r.t[1:-1] >= 0.5
    w = r.cmd("omega_d")[1:-1][sel]
    e1 = np.abs(_omega_c_from_finite_differences(r)[sel] - w).max() / np.abs(w).max()
    wd = r.cmd("omega_d_dot")[1:-1][sel]
    e2 = np.abs(((r.cmd("omega_d")[2:] - r.cmd("omega_d")[:-2]) / (2 * r.dt))[sel] - wd).max() / np.abs(wd).max()
    print(f"cut-off {cutoff or scn.geometric.reference_derivative_cutoff:g} rad/s: max |Omega_c - FD| / max |Omega_c| = "
          f"{e1:.3g}, Omega_c' {e2:.3g} (max |Omega_c| = {np.abs(w).max():.3g} rad/s)")
    assert np.abs(w).max() > 0.3 and np.abs(wd).max() > 1.0          # the feed-forward is not trivial here
    assert e1 < rtol and e2 < rtol


@pytest.mark.parametrize("name", ["paper_section4_geometric", "paper_vehicle_geometric"])
def test_paper_disturbances_leave_a_steady_error(arts, name):
    """No disturbance estimate: the paper's d1, d2, d3 leave a persistent error of several cm (the paper's
    law, which rejects them, stays under 1 cm after 1.483 s on paper_section4)."""
    scn, art = arts[name]
    m = metrics(simulate(scn, art))
    print(f"{name}, paper disturbances: RMS |e_p| after 3 s = {m['ep_rms_after_3s'] * 1e3:.1f} mm, max over the "
          f"last 2 s = {m['ep_max_last2s'] * 1e3:.1f} mm, t_track_5cm = {m['t_track_5cm']}")
    assert not m["diverged"]
    assert 0.03 < m["ep_rms_after_3s"] < 0.3 and m["t_track_1cm"] is None
