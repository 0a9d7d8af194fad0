"""One compiled loop reused across flights, and the disturbance scale given at run time.

* the C loop's library is generated once per process for a scenario's plant values: flights that
  differ in their initial state, noise, parameters or disturbance scale do not generate code again,
  a different disturbance does; a reused library gives the same flight, bit for bit;
* a run cut into chunks is the run in one chunk, bit for bit (the loop's times are dt k);
* ``disturbance_scale`` = k flies the same as a scenario whose d1, d2, d3 are written k times larger
  (an independent path: the expressions are rewritten in the scenario, so the kernels are generated
  and compiled from them), in both backends.
"""
from pathlib import Path

import numpy as np
import pytest

from fxtsym import scenarios as S
from fxtsym.baselines import controller_for
from fxtsym.core.errors import InputError
from fxtsym.sim import artifacts as A, cbackend, engine as E

from conftest import require_tool

REPO = Path(__file__).resolve().parents[2]
SCN = S.load()


@pytest.fixture(scope="module")
def art():
    return A.load_artifacts(REPO / "generated")


def _scaled_scenario(k):
    d = SCN.disturbances
    mul = lambda xs: tuple(k * x for x in xs)            # noqa: E731
    return S.replace(SCN, disturbances={"d1": mul(d.d1), "d2": mul(d.d2), "d3": mul(d.d3)})


def test_library_is_generated_once_per_plant(art, monkeypatch):
    require_tool("gcc", "gcc")
    calls = []
    real = cbackend.rollout_sources
    monkeypatch.setattr(cbackend, "rollout_sources", lambda *a: calls.append(1) or real(*a))
    cbackend.clear_library_cache()
    r0 = E.simulate(SCN, art, backend="c", duration=0.5)
    assert len(calls) == 1
    moved = S.replace(SCN, initial={"p": (1.0, -0.5, 0.2)},
                      simulation={"noise": S.model.Noise(p=1e-3, seed=4), "duration": 3.0})
    params = np.array(controller_for(SCN).params_vector(SCN))
    params[0] *= 1.1                                      # another controller parameter vector
    E.simulate(moved, art, backend="c", duration=0.5, control_rate=500.0, h=2e-4, params=params,
               disturbance_scale=0.5)
    assert len(calls) == 1, "a flight differing only in run-time values generated the loop again"
    r1 = E.simulate(SCN, art, backend="c", duration=0.5)
    assert len(calls) == 1
    assert np.array_equal(r0.x, r1.x) and np.array_equal(r0.command, r1.command)
    E.simulate(_scaled_scenario(2), art, backend="c", duration=0.1)
    assert len(calls) == 2, "a different disturbance must give a different library"
    cbackend.clear_library_cache()
    r2 = E.simulate(SCN, art, backend="c", duration=0.5)
    assert len(calls) == 3
    assert np.array_equal(r0.x, r2.x)


@pytest.mark.parametrize("k", [0.0, 2.5])
@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_disturbance_scale_equals_rewritten_disturbances(art, backend, k):
    if backend == "c":
        require_tool("gcc", "gcc")
    dur = 1.0 if backend == "c" else 0.3
    ref = E.simulate(_scaled_scenario(k), art, backend=backend, duration=dur)
    got = E.simulate(SCN, art, backend=backend, duration=dur, disturbance_scale=k)
    assert np.abs(got.x - ref.x).max() <= 1e-9
    assert np.abs(got.d1 - ref.d1).max() <= 1e-12
    plain = E.simulate(SCN, art, backend=backend, duration=dur)
    assert np.abs(plain.x - got.x).max() > 1e-6, "the scale had no effect"


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), True, "2"])
def test_disturbance_scale_is_checked(art, bad):
    with pytest.raises(InputError, match="disturbance_scale"):
        E.Flight(SCN, art, backend="casadi", duration=0.01, disturbance_scale=bad)


@pytest.mark.parametrize("backend,chunks", [("c", (2000, 5000)), ("casadi", (100, 350, 700))])
def test_a_run_cut_into_chunks_is_the_run_in_one_chunk(art, backend, chunks):
    """t_k = dt k whatever the chunk (not t_chunk + dt j): chunked and single-chunk runs agree bit for bit."""
    if backend == "c":
        require_tool("gcc", "gcc")
    dur = 5.0 if backend == "c" else 0.7
    runs = [E.simulate(SCN, art, backend=backend, duration=dur, chunk=c) for c in chunks]
    for r in runs[1:]:
        assert np.array_equal(r.t, runs[0].t) and np.array_equal(r.x, runs[0].x)
        assert np.array_equal(r.command, runs[0].command)
    assert np.array_equal(runs[0].t, np.arange(runs[0].t.size) * (1.0 / SCN.simulation.control_rate))
