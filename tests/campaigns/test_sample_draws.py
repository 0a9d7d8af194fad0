"""Every random column of every sample, recomputed from its seed and its global index alone.

The reference is written from the documented rule of :mod:`fxtsym.campaigns.samples` (sample ``index``
draws from ``default_rng(SeedSequence(seed, spawn_key=(index,)))``, its random dimensions in the order
position_error, velocity_error, tilt_deg, yaw_error_deg, ..., then the directions), with NumPy only, and
checked on groups that mix grid points and several samples per point, where an index taken per group or
per grid point instead of globally gives other values.
"""
import math

import numpy as np
import pytest

from fxtsym import scenarios
from fxtsym.campaigns.samples import expand
from fxtsym.campaigns.spec import load_spec

SPEC = '''name = "draws"
scenario = "paper_vehicle_practical"
variants = ["practical"]
seed = 20261218

[[group]]
name = "first"
samples = 3
position_error = { values = [0.1, 1.0] }
velocity_error = { from = 0.0, to = 2.0, distribution = "uniform" }
tilt_deg = { from = 1.0, to = 60.0, distribution = "log_uniform" }
velocity_direction = "random"
tilt_axis = "random"

[[group]]
name = "second"
samples = 4
mass_error_pct = { values = [-30, 0, 30] }
yaw_error_deg = { from = -180.0, to = 180.0, distribution = "uniform" }
position_error = { from = 0.01, to = 2.0, distribution = "log_uniform" }
position_direction = "random"
'''

# the random dimensions of each group, in the documented draw order, with (low, high, distribution)
DRAWS = {
    "first": [("velocity_error", 0.0, 2.0, "uniform"), ("tilt_deg", 1.0, 60.0, "log_uniform"),
              ("velocity_direction", None, None, "sphere"), ("tilt_axis", None, None, "circle")],
    "second": [("position_error", 0.01, 2.0, "log_uniform"), ("yaw_error_deg", -180.0, 180.0, "uniform"),
               ("position_direction", None, None, "sphere")],
}
COLUMNS = {"velocity_direction": ("velocity_dir_x", "velocity_dir_y", "velocity_dir_z"),
           "position_direction": ("position_dir_x", "position_dir_y", "position_dir_z"),
           "tilt_axis": ("tilt_axis_x", "tilt_axis_y")}


def reference_draws(seed, index, draws):
    """The random columns of sample ``index``, from the documented rule (independent of fxtsym)."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(index,))))
    out = {}
    for name, low, high, kind in draws:
        if kind == "uniform":
            out[name] = rng.uniform(low, high)
        elif kind == "log_uniform":
            out[name] = math.exp(rng.uniform(math.log(low), math.log(high)))
        elif kind == "circle":
            a = rng.uniform(0.0, 2.0 * math.pi)
            out.update(zip(COLUMNS[name], (math.cos(a), math.sin(a))))
        else:
            v = rng.standard_normal(3)
            out.update(zip(COLUMNS[name], v / np.linalg.norm(v)))
    return out


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "draws.toml"
    path.write_text(SPEC)
    spec = load_spec(path)
    return spec, expand(spec, scenarios.load(spec.scenario))


def test_every_random_column_is_its_global_index_draw(rows):
    spec, samples = rows
    assert [r["index"] for r in samples] == list(range(6 + 12))
    for row in samples:
        ref = reference_draws(spec.seed, row["index"], DRAWS[row["group"]])
        for column, value in ref.items():
            assert row[column] == pytest.approx(value, rel=1e-15, abs=1e-15), (row["index"], column)


def test_grid_columns_and_repetitions(rows):
    _, samples = rows
    first = [r for r in samples if r["group"] == "first"]
    assert [r["position_error"] for r in first] == [0.1] * 3 + [1.0] * 3
    assert [r["rep"] for r in first] == [0, 1, 2] * 2
    second = [r for r in samples if r["group"] == "second"]
    assert [r["mass_error_pct"] for r in second] == [-30.0] * 4 + [0.0] * 4 + [30.0] * 4
    assert [r["index"] for r in second] == list(range(6, 18))
    # no two samples share their draws: the index is global, not per group or per grid point
    assert len({r["yaw_error_deg"] for r in second}) == 12
    assert len({(r["velocity_error"], r["tilt_deg"]) for r in first}) == 6


def test_the_noise_seed_is_the_global_index_seed(rows):
    spec, samples = rows
    for row in samples:
        state = np.random.SeedSequence(spec.seed, spawn_key=(row["index"],)).generate_state(1, np.uint64)[0]
        assert row["seed"] == int(state) >> 1
