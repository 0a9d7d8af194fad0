"""The generated C of a hexacopter and a stretched X (issue 18), through the binding: fxt_quav_mix against the
saved CasADi mixer, in double (1e-12) and float (1e-4 of the rotor range); the fast path (a command that fits
as it is) and the priority stages both taken; fxt_quav_params_check against the rule data (in the C's
precision) and against NumPy: a geometry edited without its pseudo-inverse, or rank-deficient, is refused.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.integrations import ControllerError, Status, load
from fxtsym.quadrotor import rules as R

PRACTICAL = S.shipped("paper_vehicle_practical").read_text()
PLUS = 'layout = "+"                             # choice: the paper\'s [25] flies a \'+\' quadrotor\narm = 0.315'
HEXA = [[round(0.4 * math.cos(math.radians(60 * i)), 12), round(0.4 * math.sin(math.radians(60 * i)), 12)]
        for i in range(6)]
STRETCHED = [[0.25, 0.20], [-0.15, 0.20], [-0.15, -0.20], [0.25, -0.20]]
AIRFRAMES = {"hexa": (HEXA, [1, -1, 1, -1, 1, -1]), "stretched": (STRETCHED, [1, -1, 1, -1])}


def scenario_text(name):
    pos, spin = AIRFRAMES[name]
    assert PLUS in PRACTICAL
    return (PRACTICAL.replace(PLUS, f"positions = {pos!r}").replace("spin = [1, -1, 1, -1]", f"spin = {spin!r}")
            .replace('name = "paper_vehicle_practical"', f'name = "{name}"'))


@pytest.fixture(scope="module", params=sorted(AIRFRAMES))
def folder(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"geometry_{request.param}")
    path = tmp / f"{request.param}.toml"
    path.write_text(scenario_text(request.param))
    S.load(path)                                   # the loader accepts it
    out = tmp / "generated"
    generate(out, path)
    return request.param, out


def _alloc(name):
    pos, spin = AIRFRAMES[name]
    pos = np.asarray(pos, float)
    return np.vstack([np.ones(len(pos)), pos[:, 1], -pos[:, 0], 0.0244 * np.asarray(spin, float)])


@pytest.mark.parametrize("prec", ["double", "float"])
def test_mixer_c_equals_the_casadi_function_on_both_paths(folder, prec):
    name, out = folder
    c = load(out, prec)
    n = len(AIRFRAMES[name][1])
    assert list(c.rotor_command.rotor_thrust).__len__() == n
    mix = ca.Function.load(str(out / "casadi" / "double" / "fxt_quav_mix_kernel.casadi"))
    rng = np.random.default_rng(11)
    P = c.params.array.astype(float).copy()
    paths = {0: 0, 1: 0}
    for k in range(300):
        cmd = c.new("command")
        cmd.thrust = 42.6 * rng.uniform(0.3, 2.2)
        cmd.torque = rng.standard_normal(3) * 10 ** rng.uniform(-2.5, 1)
        got = c.mix(cmd).array.astype(float)
        ref = np.array(mix(P, cmd.array.astype(float))).ravel()
        if prec == "double":
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
        else:
            np.testing.assert_allclose(got[:n], ref[:n], atol=1e-4 * 26.6)
        paths[int(ref[-1])] += 1
        f = got[:n]
        assert np.all(f >= 0.0 - 1e-6) and np.all(f <= 26.6 * (1 + 1e-6))
        if ref[-1] == 0:                                # nothing saturated: the command's wrench exactly
            w = np.r_[cmd.thrust, cmd.torque]
            np.testing.assert_allclose(_alloc(name) @ f, w, rtol=1e-10 if prec == "double" else 1e-4,
                                       atol=1e-10 if prec == "double" else 1e-4)
    assert paths[0] > 50 and paths[1] > 50, paths


@pytest.mark.parametrize("prec", ["double", "float"])
def test_c_check_decides_as_the_rule_data_for_the_rotors(folder, prec):
    name, out = folder
    c = load(out, prec)
    fields = list(c._layouts["params"].fields)
    rules = R.for_layout(fields)
    names = [f for f, _ in fields]
    off = {f: sum(k for _, k in fields[:i]) for i, (f, _) in enumerate(fields)}
    P0 = c.params.array.astype(float).copy()
    n = len(AIRFRAMES[name][1])
    null = scipy.linalg.null_space(_alloc(name))          # n x (n - 4)
    rng = np.random.default_rng(3)
    seen = set()
    try:
        for k in range(1500):
            p = P0.copy()
            f = ["rotor_x", "rotor_y", "rotor_yaw", "rotor_pinv", "rotor_thrust_min", "rotor_thrust_max"][k % 6]
            size = dict(fields)[f]
            j = off[f] + rng.integers(size)
            p[j] = p[j] * (1 + rng.normal(0, [1e-7, 1e-4, 0.3][k % 3])) + rng.normal(0, 1e-9)
            if k % 5 == 4 and len(null):
                # rotor_pinv plus a null-space part: still A B = I, no longer the pseudo-inverse (B A not symmetric)
                B = np.reshape(P0[off["rotor_pinv"]:off["rotor_pinv"] + 4 * n], (4, n)).T
                B = B + null @ rng.normal(0, 10 ** rng.uniform(-7, -1), (null.shape[1], 4))
                p = P0.copy()
                p[off["rotor_pinv"]:off["rotor_pinv"] + 4 * n] = B.T.ravel()
            if prec == "float":
                p = p.astype(np.float32).astype(float)
            py = R.first_broken(rules, R.values_of(fields, p), prec)
            want = None if py is None else rules.index(py)
            c.params.array[:] = p
            rule, _ = c.broken_rule()
            assert (None if rule is None else rule["rule"]) == want, (k, f, py and py.id)
            seen.add(None if py is None else py.id.rstrip("0123456789_"))
    finally:
        c.default_params()
    assert None in seen and "rotor_rank" in seen and (n == 4 or "rotor_pinv_sym" in seen), seen
    assert names.index("rotor_pinv") > names.index("rotor_yaw")


def test_a_geometry_edited_without_its_pseudo_inverse_is_refused(folder):
    name, out = folder
    c = load(out)
    try:
        c.check_params()
        x = list(c.params.rotor_x)
        x[0] += 0.05                                   # a rotor moved, rotor_pinv not recomputed
        c.params.rotor_x = x
        with pytest.raises(ControllerError) as ei:
            c.check_params()
        assert ei.value.status == Status.PARAMS and "rank" in ei.value.rule["text"]
        cmd = c.new("command")
        cmd.thrust = 42.6
        with pytest.raises(ControllerError):
            c.mix(cmd)
        # the pseudo-inverse recomputed with NumPy: accepted again
        A = np.vstack([np.ones(len(x)), c.params.rotor_y, -np.asarray(x), c.params.rotor_yaw])
        c.params.rotor_pinv = np.linalg.pinv(A).T.ravel()
        c.check_params()
        # all rotors on one line: rank 3 (NumPy), refused whatever rotor_pinv is
        c.params.rotor_y = np.zeros(len(x))
        A = np.vstack([np.ones(len(x)), c.params.rotor_y, -np.asarray(x), c.params.rotor_yaw])
        assert np.linalg.matrix_rank(A) == 3
        c.params.rotor_pinv = np.linalg.pinv(A).T.ravel()
        with pytest.raises(ControllerError) as ei:
            c.check_params()
        assert "rank" in ei.value.rule["text"]
    finally:
        c.default_params()
