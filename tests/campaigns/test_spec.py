"""The campaign spec and its samples: validation like a scenario's, and samples that depend on
(seed, index) only.

* every malformed spec is one :class:`SpecError` naming the file, the key and the rule;
* grids are what the spec says (log spacing with the end points as written, Fibonacci directions that
  are unit vectors spread over the sphere), the group sizes multiply;
* the inputs of sample i do not change when other samples are added after it, or when its group
  gains repetitions elsewhere; random draws stay inside their ranges;
* the initial state matches its definition, checked against SciPy's rotations (an independent
  implementation): the body z axis is ``tilt_deg`` from the vertical, the yaw error is the heading
  change, |p(0) - p_d(0)| and |v(0) - v_d(0)| are the sampled magnitudes.
"""
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fxtsym import scenarios as S
from fxtsym.campaigns.samples import expand, fibonacci_directions, initial_state, reference_at_zero
from fxtsym.campaigns.spec import SpecError, load_spec

HEAD = '''name = "t"
scenario = "paper_vehicle_practical"
variants = ["paper", "practical"]
seed = 7
'''


def _spec(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = HEAD + '''
[[group]]
name = "position"
position_error = { from = 0.01, to = 10.0, count = 4, spacing = "log" }
position_direction = { count = 16 }

[[group]]
name = "mixed"
samples = 5
velocity_error = { from = 0.0, to = 10.0, distribution = "uniform" }
velocity_direction = "random"
tilt_deg = { from = 1.0, to = 150.0, distribution = "log_uniform" }
tilt_axis = "random"
mass_error_pct = { values = [-20, 20] }
'''


def test_grids_sizes_and_ranges(tmp_path):
    spec = load_spec(_spec(tmp_path, GOOD))
    assert [g.size for g in spec.groups] == [64, 10]
    assert spec.n_samples == 74 and spec.n_flights == 148
    base = S.load(spec.scenario)
    rows = expand(spec, base)
    assert [r["index"] for r in rows] == list(range(74))
    mags = sorted({r["position_error"] for r in rows if r["group"] == "position"})
    assert mags[0] == 0.01 and mags[-1] == 10.0
    assert np.allclose(np.diff(np.log10(mags)), 1.0)
    mixed = [r for r in rows if r["group"] == "mixed"]
    assert all(0.0 <= r["velocity_error"] <= 10.0 and 1.0 <= r["tilt_deg"] <= 150.0 for r in mixed)
    assert sorted({r["mass_error_pct"] for r in mixed}) == [-20.0, 20.0]
    for r in mixed:
        assert math.isclose(math.hypot(r["tilt_axis_x"], r["tilt_axis_y"]), 1.0, rel_tol=1e-12)
        assert math.isclose(np.linalg.norm([r["velocity_dir_x"], r["velocity_dir_y"], r["velocity_dir_z"]]), 1.0,
                            rel_tol=1e-12)
    # defaults: the scenario's rate and noise, the other errors 0, disturbance scale 1
    assert all(r["control_rate"] == 500.0 and r["integration_step"] == 1e-4 and r["disturbance_scale"] == 1.0
               for r in rows)
    assert len({r["seed"] for r in rows}) == 74


def test_fibonacci_directions_are_unit_and_spread():
    d = fibonacci_directions(400)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.abs(d.mean(axis=0)).max() < 0.01
    # every direction of the sphere is within 12 degrees of one of them
    probe = Rotation.random(2000, random_state=1).apply([0.0, 0.0, 1.0])
    worst = np.degrees(np.arccos(np.clip((probe @ d.T).max(axis=1), -1, 1))).max()
    assert worst < 12.0


def test_samples_depend_on_seed_and_index_only(tmp_path):
    a = expand(load_spec(_spec(tmp_path, GOOD, "a.toml")), S.load(S.shipped("paper_vehicle_practical")))
    more = GOOD + '''
[[group]]
name = "extra"
samples = 30
position_error = { from = 0.1, to = 1.0, distribution = "log_uniform" }
'''
    b = expand(load_spec(_spec(tmp_path, more, "b.toml")), S.load(S.shipped("paper_vehicle_practical")))
    assert b[:len(a)] == a
    other_seed = expand(load_spec(_spec(tmp_path, GOOD.replace("seed = 7", "seed = 8"), "c.toml")),
                        S.load(S.shipped("paper_vehicle_practical")))
    mixed = [r for r in a if r["group"] == "mixed"]
    assert all(x["velocity_error"] != y["velocity_error"] for x, y in zip(mixed, other_seed[64:]))


def test_initial_state_against_scipy(tmp_path):
    spec = load_spec(_spec(tmp_path, HEAD + '''
[[group]]
name = "g"
samples = 20
position_error = { from = 0.01, to = 10.0, distribution = "log_uniform" }
position_direction = "random"
velocity_error = { from = 0.0, to = 10.0, distribution = "uniform" }
velocity_direction = "random"
tilt_deg = { from = 0.0, to = 170.0, distribution = "uniform" }
tilt_axis = "random"
yaw_error_deg = { from = -170.0, to = 170.0, distribution = "uniform" }
'''))
    scn = S.load(spec.scenario)
    sig = scn.signals()(np.array([0.0]))
    ref0 = reference_at_zero(scn)
    assert np.allclose(ref0["p"], sig["p_d"][:, 0]) and np.allclose(ref0["v"], sig["v_d"][:, 0])
    for s in expand(spec, scn):
        init = initial_state(ref0, s)
        assert math.isclose(np.linalg.norm(np.array(init["p"]) - sig["p_d"][:, 0]), s["position_error"], rel_tol=1e-9,
                            abs_tol=1e-12)
        assert math.isclose(np.linalg.norm(np.array(init["v"]) - sig["v_d"][:, 0]), s["velocity_error"], rel_tol=1e-9,
                            abs_tol=1e-12)
        w, x, y, z = init["q"]
        R = Rotation.from_quat([x, y, z, w])                     # SciPy: scalar last
        zb = R.apply([0.0, 0.0, 1.0])
        assert math.isclose(math.degrees(math.acos(np.clip(zb[2], -1, 1))), s["tilt_deg"], abs_tol=1e-7)
        # R = Rz(yaw) * R_axis(tilt): removing the yaw leaves a rotation about the sampled horizontal axis
        rest = Rotation.from_euler("z", -math.radians(s["yaw_error_deg"])) * R
        rv = rest.as_rotvec()
        axis = np.array([s["tilt_axis_x"], s["tilt_axis_y"], 0.0])
        assert np.allclose(rv, math.radians(s["tilt_deg"]) * axis, atol=1e-9)
        assert init["omega"] == (0.0, 0.0, 0.0)


def _body(drop=(), extra="", group='[[group]]\nname = "g"\n'):
    head = "\n".join(ln for ln in HEAD.splitlines() if ln.split(" =")[0] not in drop)
    return head + "\n" + extra + ("\n" + group if group else "")


BAD = [
    (_body(drop=("scenario",)), "scenario", "missing key"),
    (_body(drop=("scenario",), extra='scenario = "nope"'), "scenario", "no shipped scenario"),
    (_body(drop=("variants",), extra='variants = ["paper", "lqr"]'), "variants[1]", "must be one of"),
    (_body(drop=("seed",), extra="seed = -1"), "seed", "integer in [0, 2^63)"),
    (_body(drop=("seed",), extra="seed = 1.5"), "seed", "integer in [0, 2^63)"),
    (_body(extra="duration = 0"), "duration", "must be in"),
    (_body(extra='colour = "red"'), "colour", "unknown key"),
    (_body(group=None), "group", "missing key"),
    (_body(group="[[group]]\nposition_error = -1\n"), "group[0].position_error", "must be in [0"),
    (_body(group="[[group]]\ntilt_deg = 181\n"), "group[0].tilt_deg", "must be in [0, 180]"),
    (_body(group='[[group]]\nposition_error = { from = 0, to = 1, count = 3, spacing = "log" }\n'),
     "group[0].position_error.from", "log spacing needs from > 0"),
    (_body(group="[[group]]\nposition_error = { from = 2, to = 1, count = 3 }\n"), "group[0].position_error.to",
     "must be >= from"),
    (_body(group="[[group]]\nposition_error = { from = 0, to = 1 }\n"), "group[0].position_error.count",
     "missing key"),
    (_body(group='[[group]]\nposition_error = { from = 0, to = 1, distribution = "normal" }\n'),
     "group[0].position_error.distribution", "'uniform' or 'log_uniform'"),
    (_body(group="[[group]]\nposition_direction = [0, 0, 0]\n"), "group[0].position_direction", "non-zero vector"),
    (_body(group="[[group]]\ntilt_axis = [1, 0, 0]\n"), "group[0].tilt_axis", "horizontal plane"),
    (_body(group="[[group]]\nsamples = 0\n"), "group[0].samples", "must be in [1"),
    (_body(group="[[group]]\nmass_error_pct = -100\n"), "group[0].mass_error_pct", "must be in [-90"),
    (_body(group="[[group]]\nwind = 3\n"), "group[0].wind", "unknown key"),
    (_body(group='[[group]]\nname = "a b"\n'), "group[0].name", "identifier"),
    (_body(group='[[group]]\nname = "a"\n[[group]]\nname = "a"\n'), "group", "unique"),
    (_body(group="[[group]]\nsamples = 6\nposition_error = { from = 0.1, to = 1, count = 100000 }\n" * 2),
     "group", "at most 1,000,000"),
    (_body(group="[[group]]\ncontrol_rate = 0.5\n"), "group[0].control_rate", "must be in [1"),
    (_body(extra="duration = 0.01", group="[[group]]\ncontrol_rate = 10\n"), "control_rate",
     "at least one control period"),
    (_body(drop=("variants",), extra='variants = ["geometric"]'), "variant_sections.geometric",
     "has no [geometric] section"),
]


@pytest.mark.parametrize("text,key,rule", BAD)
def test_bad_specs_name_file_key_and_rule(tmp_path, text, key, rule):
    p = _spec(tmp_path, text)
    with pytest.raises(SpecError) as ei:
        from fxtsym.campaigns.run import prepare
        prepare(p)
    msg = str(ei.value)
    assert msg.startswith(f"{p}: [{key}]"), msg
    assert rule in msg, msg


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(SpecError, match=r"\[-\] is not valid TOML"):
        load_spec(_spec(tmp_path, "name = \n"))
    with pytest.raises(SpecError, match="cannot read the file"):
        load_spec(tmp_path / "absent.toml")
    with pytest.raises(SpecError, match="not a regular file"):
        load_spec(tmp_path)


def test_scenario_paths_are_relative_to_the_spec(tmp_path):
    (tmp_path / "sub").mkdir()
    scn = tmp_path / "sub" / "mine.toml"
    scn.write_text(S.shipped("paper_section4").read_text())
    spec = load_spec(_spec(tmp_path, HEAD.replace('"paper_vehicle_practical"', '"sub/mine.toml"').replace(
        '["paper", "practical"]', '["paper"]') + '\n[[group]]\nname = "g"\n'))
    assert spec.scenario == scn
    assert Path(spec.scenario_label) == Path("sub/mine.toml")


def test_a_spec_that_is_a_fifo_or_too_large_is_refused_without_reading_it(tmp_path):
    """The spec is read like a scenario (fxtsym.scenarios.loader.read_toml): a FIFO is refused without waiting
    on it, and a file over 1 MiB is refused by its size."""
    import os
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    with pytest.raises(SpecError, match=r"\[-\] is not a regular file \(a FIFO"):
        load_spec(fifo)
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * (1 << 20) + b"\n")
    with pytest.raises(SpecError, match=r"bytes; rule: at most 1,048,576"):
        load_spec(big)
