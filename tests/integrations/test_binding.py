"""The Python binding of the generated C (fxtsym.integrations.binding) against the CasADi Functions.

References: the saved .casadi Functions of the same folder (CasADi's evaluation of the symbolic law, not the
C); tolerances as tests/codegen: double 1e-12 relative, float each field within 1e-3 of its norm.  The
parameter check is compared with the rule data evaluated in Python (the same rules rendered in C must
decide the same, bit for bit in float too) and with independent criteria (NumPy eigenvalues).
"""
from __future__ import annotations

import json
import math
import shutil

import casadi as ca
import numpy as np
import pytest

from conftest import REPO

from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.core.errors import InputError
from fxtsym.integrations import ControllerError, Status, load
from fxtsym.quadrotor import rules as R

GEN = REPO / "generated"
DOUBLE_RTOL = 1e-12
STEP_FLOAT_RTOL = 1e-3


@pytest.fixture(scope="module")
def ctl():
    return load(GEN)


@pytest.fixture(scope="module")
def ctl_float():
    return load(GEN, "float")


@pytest.fixture(scope="module")
def prac_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("binding_practical") / "generated"
    generate(out, S.shipped("paper_vehicle_practical"))
    return out


def _casadi(folder, name):
    return ca.Function.load(str(folder / "casadi" / "double" / f"{name}.casadi"))


def _random_inputs(rng, c, n):
    """(state, setpoint, meas, dt) around flight conditions, from the controller's own layouts."""
    out = []
    for _ in range(n):
        x = c.new("state")
        x.array[:] = 0.3 * rng.standard_normal(x.array.size)
        x.t = abs(rng.standard_normal()) * 5
        x.u_f = [0.3 * rng.standard_normal(), 0.3 * rng.standard_normal(), 9.81 + rng.standard_normal()]
        x.initialized = float(rng.random() < 0.8)
        r = rng.standard_normal(c.setpoint.array.size)
        y = rng.standard_normal(c.meas.array.size)
        dt = 10 ** rng.uniform(-4, -2)
        out.append((x.array.astype(float).copy(), r, y, dt))
    return out


def _fields_close(c, kind, got, ref, rtol):
    """Field-wise closeness; ``t_lo`` (the rounding error of t in the working precision, which differs by
    precision by design) is compared on the scale of t, as in tests/codegen/test_codegen_common.py."""
    bad = []
    members = c._layouts[kind].members
    for name, (off, n) in members.items():
        g, r = got[off:off + n], ref[off:off + n]
        scale = np.linalg.norm(r)
        if name == "t_lo" and "t" in members:
            scale = max(scale, abs(float(ref[members["t"][0]])))
        if not np.linalg.norm(g - r) <= rtol * max(scale, 1e-30):
            bad.append((f"{kind}.{name}", g.tolist(), r.tolist()))
    return bad


def test_params_have_named_members_and_the_manifest_defaults(ctl):
    man = json.loads((GEN / "manifest.json").read_text())
    for name, vals in man["default_params"].items():
        got = getattr(ctl.params, name)
        assert (np.asarray(got).ravel().tolist() == vals), name
    assert ctl.params.mass == 4.34 and ctl.params.inertia.shape == (9,)
    assert ctl.dt == pytest.approx(1e-3) and ctl.has_mixer is False
    with pytest.raises(AttributeError, match="no member 'masss'"):
        ctl.params.masss
    with pytest.raises(InputError, match="3 values given; rule: 9"):
        ctl.params.inertia = [1, 2, 3]


@pytest.mark.parametrize("prec", ["double", "float"])
def test_step_equals_the_casadi_function(prec, ctl, ctl_float):
    c = ctl if prec == "double" else ctl_float
    step = _casadi(GEN, "fxt_quav_step_kernel")
    rng = np.random.default_rng(41)
    P = c.params.array.astype(float).copy()
    bad = []
    for x, r, y, dt in _random_inputs(rng, c, 200):
        if prec == "float":
            x, r, y = (v.astype(np.float32).astype(float) for v in (x, r, y))
            dt = float(np.float32(dt))
        c.state.array[:] = x
        cmd = c.step(r, y, dt)                       # flat vectors in, the command struct out
        xn_ref, u_ref = (np.array(v).ravel() for v in step(P, x, r, y, dt))
        tol = DOUBLE_RTOL if prec == "double" else STEP_FLOAT_RTOL
        bad += _fields_close(c, "state", c.state.array.astype(float), xn_ref, tol)
        bad += _fields_close(c, "command", cmd.array.astype(float), u_ref, tol)
    c.reset()
    assert not bad, bad[:5]


def test_structs_mappings_and_flat_vectors_give_the_same_step(ctl):
    r = {"p_d": [0.1, -0.2, 1.0], "v_d": [0.0, 0.1, 0.0], "a_d": [0.0, 0.0, 0.2], "psi_d": 0.3, "psi_d_dot": 0.0}
    y = {"p": [0.0, 0.0, 0.9], "v": [0.0, 0.0, 0.0], "q": [1.0, 0.0, 0.0, 0.0], "omega": [0.0, 0.0, 0.0]}
    outs = []
    for kind in ("mapping", "struct", "vector"):
        ctl.reset()
        if kind == "mapping":
            sp_, m = r, y
        elif kind == "struct":
            sp_, m = ctl.new("setpoint").update(r), ctl.new("meas").update(y)
        else:
            sp_ = np.concatenate([np.ravel(r[n]) for n in ctl.setpoint.names])
            m = np.concatenate([np.ravel(y[n]) for n in ctl.meas.names])
        outs.append(ctl.step(sp_, m, 1e-3).copy().array)
        assert ctl.time == pytest.approx(1e-3)
    assert np.array_equal(outs[0], outs[1]) and np.array_equal(outs[0], outs[2])
    with pytest.raises(InputError, match="lacks"):
        ctl.step({"p_d": [0, 0, 0]}, y, 1e-3)
    with pytest.raises(InputError, match="13 values given|rule: 13"):
        ctl.step(r, np.zeros(12), 1e-3)
    with pytest.raises(InputError, match="meas struct was given as the setpoint"):
        ctl.step(ctl.meas, ctl.meas, 1e-3)
    ctl.reset()


def test_reset_restarts_the_clock_and_the_filter(ctl):
    ctl.reset()
    assert ctl.state.t == 0.0 and ctl.state.initialized == 0.0
    assert np.array_equal(ctl.state.u_f, [0.0, 0.0, ctl.params.gravity])       # hover: a level desired attitude
    for _ in range(5):
        ctl.step(ctl.setpoint, ctl.new("meas").update(q=[1, 0, 0, 0]), 2e-3)
    assert ctl.time == pytest.approx(1e-2) and ctl.state.initialized == 1.0
    ctl.reset()
    assert ctl.time == 0.0


def test_bad_dt_and_nan_raise_with_the_safe_command(ctl):
    ctl.reset()
    m = ctl.new("meas").update(q=[1, 0, 0, 0])
    before = ctl.state.array.copy()
    with pytest.raises(ControllerError) as ei:
        ctl.step(ctl.setpoint, m, 0.0)
    e = ei.value
    assert e.status is Status.DT and "DT (3)" in str(e)
    assert e.command.thrust == pytest.approx(ctl.params.mass * ctl.params.gravity)     # hover thrust
    assert np.all(e.command.torque == 0) and np.array_equal(ctl.state.array, before)    # state not modified
    m.p = [math.nan, 0, 0]
    assert ctl.step_status(ctl.setpoint, m, 1e-3) is Status.NONFINITE
    assert ctl.command.thrust == pytest.approx(ctl.params.mass * ctl.params.gravity)


def test_unphysical_params_are_refused_by_step_reset_and_check(ctl):
    m = ctl.new("meas").update(q=[1, 0, 0, 0])
    try:
        ctl.params.lambda_x1 = 1.5                  # breaks (17): lambda_x1 > 1.5/tanh(1) = 1.97
        with pytest.raises(ControllerError) as ei:
            ctl.step(ctl.setpoint, m, 1e-3)
        e = ei.value
        assert e.status is Status.PARAMS and e.member == "lambda_x1" and "(17)" in str(e)
        assert e.command.thrust == pytest.approx(ctl.params.mass * ctl.params.gravity)
        with pytest.raises(ControllerError, match="fxt_quav_reset returned PARAMS"):
            ctl.reset()
        ctl.default_params()
        ctl.params.mass = -1.0
        with pytest.raises(ControllerError, match="mass breaks rule 0, mass > 0"):
            ctl.check_params()
        ctl.default_params()
        ctl.params.inertia = [1e-5, 0, 0, 0, 1e-5, 0, 0, 0, 2.5e-5]        # Izz 25% over Ixx + Iyy
        with pytest.raises(ControllerError, match=r"inertia\[8\] breaks rule .*triangle"):
            ctl.check_params()
        ctl.params.inertia = [1.43e-5, 0, 0, 0, 1.43e-5, 0, 0, 0, 2.89e-5]   # RotorPy's Crazyflie: 1.05% over
        ctl.check_params()
        ctl.params.inertia = [1.0, 0.2, 0, 0.3, 1.0, 0, 0, 0, 1.5]           # not symmetric
        with pytest.raises(ControllerError, match=r"inertia\[1\] breaks .*symmetric"):
            ctl.check_params()
    finally:
        ctl.default_params()
        ctl.reset()


def _check(c, p):
    c.params.array[:] = p
    rule, _ = c.broken_rule()
    return None if rule is None else rule["rule"]


@pytest.mark.parametrize("prec", ["double", "float"])
def test_c_check_decides_as_the_rule_data(prec, ctl, ctl_float):
    """The rules rendered in C and the same rules evaluated in Python (in the C's precision) report the same
    first broken rule, for parameters near the defaults and far from them."""
    c = ctl if prec == "double" else ctl_float
    fields = list(c._layouts["params"].fields)
    rules = R.for_layout(fields)
    P0 = c.params.array.astype(float).copy()
    rng = np.random.default_rng(7)
    seen = set()
    try:
        for k in range(3000):
            p = P0 * np.exp(rng.normal(0, 0.8 if k % 2 else 0.2, P0.size))
            p[rng.random(P0.size) < 0.05] *= -1
            if k % 7 == 0:
                p[2:11] = rng.standard_normal(9) * 0.1
            if k % 5:                                             # the switches 0 or 1 (R.FLAGS), mostly
                for name in R.FLAGS:
                    if name in c._layouts["params"].members:
                        j = c._layouts["params"].members[name][0]
                        p[j] = P0[j]
            if prec == "float":
                p = p.astype(np.float32).astype(float)
            py = R.first_broken(rules, R.values_of(fields, p), prec)
            want = None if py is None else rules.index(py)
            assert _check(c, p) == want, (k, py and py.id)
            seen.add(want)
    finally:
        c.default_params()
    assert None in seen and len(seen) > 10                        # both outcomes and many different rules


def _record(c):
    """(record of checked parameters, its flag) that the C keeps in the state after the layout's members."""
    lay = c._layouts["state"]
    mem = np.frombuffer(c.state._buf, dtype=c._dtype, count=lay.c_size)
    (o, n), (ov, _) = lay.internal["checked_params"], lay.internal["checked_params_valid"]
    return mem[o:o + n].copy(), float(mem[ov])


@pytest.mark.parametrize("prec", ["double", "float"])
def test_params_edited_between_steps_are_checked_on_every_step(prec, ctl, ctl_float):
    """Parameters edited at run time, between steps of one flight (no reset): every step decides as the
    rule data evaluated in Python (NaN/Inf -> NONFINITE, a broken rule -> PARAMS, with the state unchanged
    and the safe command), however small the edit: one bit across a rule's boundary is caught.  The state's
    record of checked parameters holds, bit for bit, the last parameters a step or reset accepted."""
    c = ctl if prec == "double" else ctl_float
    fields = list(c._layouts["params"].fields)
    rules = R.for_layout(fields)
    off = c._layouts["params"].members
    dt = np.float32 if prec == "float" else np.float64
    P0 = c.params.array.astype(float).copy()
    m = c.new("meas").update(q=[1, 0, 0, 0], p=[0.1, -0.1, 0.05])
    rng = np.random.default_rng(3)
    seen = []
    try:
        c.reset()
        rec, valid = _record(c)
        assert valid == 1.0 and np.array_equal(rec.view(np.uint8), c.params.array.view(np.uint8))
        accepted = c.params.array.copy()
        lam = off["lambda_x1"][0]
        for k in range(400):
            p = accepted.astype(float).copy()
            kind = k % 8
            if kind == 0:       # lambda_x1 at the end of the proven window, then one bit beyond it
                p[lam] = float(dt(R.LAMBDA_PHI_MAX))
                if k % 16 == 8:
                    p[lam] = float(np.nextafter(dt(p[lam]), dt(np.inf)))
            elif kind == 1:     # a small edit across the boundary: 8.1344 -> 8.13441
                p[lam] = 8.13441 if k % 16 == 9 else 8.1344
            elif kind == 2:     # NaN or +-Inf in any member
                p[rng.integers(P0.size)] = rng.choice([np.nan, np.inf, -np.inf])
            elif kind == 3:     # a sign flipped (mass, a gain, an inertia entry, ...)
                p[rng.integers(P0.size)] *= -1
            elif kind == 4:     # the inertia slightly asymmetric, or its triangle inequality broken
                j = off["inertia"][0]
                p[j + 1] += P0[j] * (1e-8 if k % 16 == 4 else 5e-10)
                p[j + 3] = P0[j + 3]
            elif kind == 5:     # the smallest change of one member (the last bit)
                i = rng.integers(P0.size)
                p[i] = float(np.nextafter(dt(p[i]), dt(np.inf)))
            else:               # back to the defaults, or nearby valid gains
                p = P0 * np.exp(rng.normal(0, 0.02, P0.size)) if kind == 6 else P0.copy()
                p[off["diff_velocity_aided"][0]] = P0[off["diff_velocity_aided"][0]]
                j = off["inertia"][0]
                p[j:j + 9] = P0[j:j + 9]
            c.params.array[:] = p
            p = c.params.array.astype(float)             # as the C holds it (float: rounded)
            if not np.all(np.isfinite(p)):
                want = Status.NONFINITE
            else:
                want = Status.OK if R.first_broken(rules, R.values_of(fields, p), prec) is None else Status.PARAMS
            state_before = c.state.array.copy()
            rec_before = _record(c)
            got = c.step_status(c.setpoint, m, 1e-3)
            assert got is want, (k, kind, got, want)
            if k % 16 in (8, 9, 4):     # one bit beyond 8.1344, 8.13441, an asymmetric inertia: refused
                assert want is Status.PARAMS, k
            seen.append(got)
            rec, valid = _record(c)
            if got is Status.OK:
                assert valid == 1.0 and np.array_equal(rec.view(np.uint8), c.params.array.view(np.uint8)), k
                accepted = c.params.array.copy()
            else:
                assert np.array_equal(c.state.array, state_before, equal_nan=True), k
                assert np.array_equal(rec.view(np.uint8), rec_before[0].view(np.uint8)) and valid == rec_before[1]
                assert c.command.thrust == pytest.approx(c.params.mass * c.params.gravity) or \
                    not (np.isfinite(c.params.mass) and np.isfinite(c.params.gravity) and c.params.mass > 0
                         and c.params.gravity > 0)
                assert np.all(c.command.torque == 0)
        assert {Status.OK, Status.PARAMS, Status.NONFINITE} <= set(seen)
        assert sum(s is Status.PARAMS for s in seen) > 30 and sum(s is Status.OK for s in seen) > 100
    finally:
        c.default_params()
        c.reset()


def test_a_state_without_a_record_checks_the_parameters(ctl):
    """A zero-initialised state (no record: flag 0) with all-zero parameters -- equal to the zero record bit
    for bit -- is refused by the rules (PARAMS), not run; so is a state from fxt_quav_state_unpack."""
    import ctypes
    p, x, u = ctl.new("params"), ctl.new("state"), ctl.new("command")
    m = ctl.new("meas").update(q=[1, 0, 0, 0])
    assert np.all(p.array == 0) and np.all(np.frombuffer(x._buf, dtype=np.float64) == 0)
    st = ctl._step(p._ptr, x._ptr, ctl.setpoint._ptr, m._ptr, ctypes.c_double(1e-3), u._ptr)
    assert st == Status.PARAMS and np.all(np.frombuffer(x._buf, dtype=np.float64) == 0)
    # a record equal to the parameters bit for bit counts only with its flag set (reset and step set it)
    lay = ctl._layouts["state"]
    o, n = lay.internal["checked_params"]
    ov = lay.internal["checked_params_valid"][0]
    mem = np.frombuffer(x._buf, dtype=np.float64)
    p.mass = -1.0
    mem[o:o + n] = p.array
    for flag in (0.0, 2.0, np.nan):
        mem[ov] = flag
        st = ctl._step(p._ptr, x._ptr, ctl.setpoint._ptr, m._ptr, ctypes.c_double(1e-3), u._ptr)
        assert st == Status.PARAMS, flag


def test_inertia_rules_agree_with_eigenvalues(ctl):
    """Independent reference: a symmetric matrix is refused iff it is not positive definite or its principal
    moments (NumPy eigenvalues) break l_i <= 1.02 (l_j + l_k); away from the boundary."""
    rng = np.random.default_rng(3)
    fields = list(ctl._layouts["params"].fields)
    P0 = ctl.params.array.copy()
    off = R.offsets(fields)["inertia"]
    n_ref = n_ok = 0
    try:
        for _ in range(3000):
            A = rng.standard_normal((3, 3))
            Q, _ = np.linalg.qr(A)
            ev = np.exp(rng.normal(-3, 0.6, 3)) * rng.choice([1, 1, 1, -1], 3)
            J = Q @ np.diag(ev) @ Q.T
            J = (J + J.T) / 2
            lam = np.linalg.eigvalsh(J)
            pd = lam.min() > 0
            margin = (1 + R.INERTIA_TRIANGLE_TOLERANCE) * (lam.sum() - lam) - lam
            if pd and np.abs(margin).min() < 1e-6 * lam.max():
                continue
            p = P0.copy()
            p[off:off + 9] = J.ravel()
            refused = _check(ctl, p) is not None
            assert refused == (not pd or margin.min() < 0), (lam, margin)
            n_ref += refused
            n_ok += not refused
    finally:
        ctl.default_params()
    assert n_ref > 100 and n_ok > 100


def test_mixer_equals_the_casadi_function(prac_dir):
    c = load(prac_dir)
    mix = _casadi(prac_dir, "fxt_quav_mix_kernel")
    rng = np.random.default_rng(5)
    P = c.params.array.copy()
    for _ in range(100):
        cmd = c.new("command")
        cmd.thrust = 42.6 * rng.uniform(0.2, 2.5)
        cmd.torque = rng.standard_normal(3) * 10 ** rng.uniform(-2, 1)
        out = c.mix(cmd)
        ref = np.array(mix(P, cmd.array)).ravel()
        assert np.allclose(out.array, ref, rtol=DOUBLE_RTOL, atol=1e-14)
    assert c.rotor_command.rotor_speed[0] == pytest.approx(math.sqrt(c.rotor_command.rotor_thrust[0] / 2.66e-5))


def test_the_manifest_layout_is_checked_against_the_c(tmp_path):
    """A manifest whose layout disagrees with the C (two members swapped) is refused before any call."""
    bad = tmp_path / "generated"
    shutil.copytree(GEN, bad)
    man = json.loads((bad / "manifest.json").read_text())
    cmd = man["layout"]["command"]
    cmd[1], cmd[2] = cmd[2], cmd[1]                    # torque <-> s (both 3 values: sizes still add up)
    (bad / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(InputError, match=r"offsetof\(command, s\)"):
        load(bad)


def test_bad_precision_and_folder():
    with pytest.raises(InputError, match="precision='half'"):
        load(GEN, "half")
    with pytest.raises(InputError, match="manifest.json: missing"):
        load(REPO / "codegen")
