"""The binding refuses what is not a real number: complex, bool, object and text values in
``setpoint``, ``meas``, a struct member or ``dt``, and any ``dt`` that is not a finite positive real, with an
InputError naming the argument and the rule -- never a ComplexWarning and status OK, never True read as 1.0,
never a ctypes ArgumentError.  The reference for what must be refused is the type of the value given (Python's
and NumPy's own classification), not the binding; for accepted values the C's status and state are compared with
those of the same step given plain floats.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import REPO, require_tool
from fuzz import FUZZ

from fxtsym.core.errors import InputError
from fxtsym.integrations import ControllerError, Status, load

GEN = REPO / "generated"


@pytest.fixture(scope="module")
def ctl():
    require_tool("gcc", "gcc")
    return load(GEN)


def _meas(c):
    return c.new("meas").update(q=[1, 0, 0, 0]).array.astype(float).copy()


@pytest.mark.parametrize("bad, kind", [
    (lambda m: m.astype(complex) + 1e-3j, "complex"),
    (lambda m: m.astype(complex), "complex"),                       # imaginary part 0: still not a real array
    (lambda m: np.ones(m.size, dtype=bool), "bool"),
    (lambda m: [None] * m.size, "object"),
    (lambda m: [10 ** 400] * m.size, "object"),
    (lambda m: ["0.0"] * m.size, "str"),
])
def test_complex_bool_object_and_text_meas_are_refused(ctl, bad, kind):
    m = _meas(ctl)
    ctl.reset()
    state = ctl.state.array.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")                              # no ComplexWarning on the way
        with pytest.raises(InputError, match=r"meas.*rule: real numbers") as ei:
            ctl.step(ctl.setpoint, bad(m), 1e-3)
    assert "\n" not in str(ei.value) and len(str(ei.value)) < 400
    assert np.array_equal(ctl.state.array, state)                   # the C was not called


def test_complex_and_bool_members_and_mappings_are_refused(ctl):
    with pytest.raises(InputError, match=r"meas\.p=.*complex"):
        ctl.new("meas").p = [1 + 0j, 0, 0]
    with pytest.raises(InputError, match=r"params\.mass=.*bool"):
        ctl.params.mass = True
    assert ctl.params.mass == 4.34
    sp = ctl.setpoint.as_dict()
    sp["p_d"] = np.array([1j, 0, 0])
    with pytest.raises(InputError, match="setpoint.p_d"):
        ctl.step(sp, ctl.meas, 1e-3)


@pytest.mark.parametrize("dt", ["0.001", None, np.array([1e-3]), [1e-3], 10 ** 400, True, False, np.bool_(True),
                                1e-3 + 0j, object()])
def test_a_dt_that_is_not_a_real_number_is_refused_naming_dt(ctl, dt):
    ctl.reset()
    for call in (ctl.step, ctl.step_status):
        with pytest.raises(InputError, match=r"^dt=.*rule: a finite positive real number") as ei:
            call(ctl.setpoint, _meas(ctl), dt)
        assert len(str(ei.value)) < 300


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.inf, -math.inf, math.nan, 0])
def test_a_real_dt_that_is_not_finite_positive_is_refused_with_the_safe_command(ctl, dt):
    ctl.reset()
    with pytest.raises(InputError, match=r"^dt=.*rule: a finite positive real number") as ei:
        ctl.step(ctl.setpoint, _meas(ctl), dt)
    e = ei.value
    assert isinstance(e, ControllerError) and e.status in (Status.DT, Status.NONFINITE)
    assert e.command.thrust == pytest.approx(ctl.params.mass * ctl.params.gravity)


def test_float_controller_refuses_a_dt_that_float_cannot_hold(ctl):
    c = load(GEN, "float")
    for dt in (1e-50, 1e300):                                       # 0 and inf in float
        c.reset()
        with pytest.raises(InputError, match="in float"):
            c.step(c.setpoint, _meas(c), dt)


def test_integer_and_numpy_real_values_are_accepted_as_floats(ctl):
    m = _meas(ctl)
    ctl.reset()
    ctl.step(ctl.setpoint, m, 1e-3)
    ref = ctl.command.array.copy()
    ctl.reset()
    ctl.step(ctl.setpoint, m.astype(np.float32).astype(np.float64), np.float64(1e-3))
    assert np.array_equal(ctl.command.array, ref)
    ctl.reset()
    assert ctl.step_status(ctl.setpoint, np.rint(m).astype(np.int64), 1) is Status.OK


scalars = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(min_value=-2 ** 70, max_value=2 ** 70),
                    st.complex_numbers(), st.booleans(), st.none(), st.text(max_size=4),
                    st.just(np.float32(1e-3)), st.just(np.int8(3)), st.just(np.complex64(1)), st.just(np.bool_(0)))


@FUZZ
@given(dt=scalars, value=scalars, where=st.integers(0, 12))
def test_fuzz_step_arguments(ctl, dt, value, where):
    """Any scalar as dt and as one entry of meas: an InputError (naming dt or meas, one line) for anything not a
    real number, and for a real dt that is not finite positive; otherwise the C's status, exactly as for floats."""
    m = _meas(ctl)
    vals = list(m)
    vals[where] = value

    def real(x):
        return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))

    ctl.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            st_ = ctl.step_status(ctl.setpoint, np.array(vals, dtype=object) if not real(value) else vals, dt)
        except InputError as exc:
            text = str(exc)
            assert "\n" not in text and len(text) < 400
            assert not real(dt) or not real(value) or (isinstance(dt, int) and abs(dt) > 1e308)
            assert text.startswith("dt=") or text.startswith("meas=")
            return
    assert real(dt) and real(value)
    mf = np.array([float(v) for v in vals])
    ctl.reset()
    want = ctl.step_status(ctl.setpoint, mf, float(dt))
    assert st_ is want


@pytest.mark.parametrize("rate", ["fast", None, -1, 0, float("nan"), True, [1000], 10 ** 400])
def test_a_malformed_control_rate_in_the_manifest_names_the_file_and_key(tmp_path, rate):
    require_tool("gcc", "gcc")
    import json
    import shutil
    gen = tmp_path / "generated"
    shutil.copytree(GEN, gen)
    man = json.loads((gen / "manifest.json").read_text())
    man["control_rate_hz"] = rate
    (gen / "manifest.json").write_text(json.dumps(man))
    if rate is None:                                     # absent: no default period, not an error
        assert load(gen).dt is None
        return
    with pytest.raises(InputError, match=r"manifest\.json: control_rate_hz = .*rule: a finite positive number"):
        load(gen)
