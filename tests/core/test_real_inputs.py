"""The public functions accept real numbers only, and say so.

fxtsym 0.1.0 returned tau(0.5) for 0.5+2j (with only a ComplexWarning), read dates as days since
1970 and took lam=True as 1.0."""
import datetime
import warnings

import numpy as np
import pytest

import fxtsym
from fxtsym import InputError


@pytest.mark.parametrize("x", [np.array([0.5 + 2j]), 0.5 + 0j, np.array([np.datetime64("2020-01-01")]),
                               datetime.date(2020, 1, 1), np.array([np.timedelta64(3, "s")]), "0.5", b"1",
                               np.array([True, False]), [0.5, None], {"x": 1}])
@pytest.mark.parametrize("fn", [fxtsym.tau, fxtsym.phi, fxtsym.h])
def test_non_real_x_is_refused(fn, x):
    with warnings.catch_warnings():
        warnings.simplefilter("error")              # no ComplexWarning on the way to the error
        with pytest.raises(InputError, match="real numbers only|not an array of real"):
            fn(x, 3.0)


@pytest.mark.parametrize("lam", [True, False, 3 + 0j, np.complex128(3), "3", datetime.date(2020, 1, 1),
                                 np.datetime64("2020-01-01"), np.bool_(True), None, [3.0]])
def test_non_real_lambda_is_refused(lam):
    with pytest.raises(InputError, match="real number"):
        fxtsym.tau(0.5, lam)


def test_real_inputs_of_every_real_dtype_are_accepted():
    ref = fxtsym.tau(np.array([0.5, 2.0]), 3.0)
    for x in ([0.5, 2.0], np.array([0.5, 2.0], dtype=np.float32), (0.5, 2)):
        assert np.allclose(fxtsym.tau(x, 3.0), ref, rtol=1e-7)
    assert fxtsym.tau(np.array([1, 2], dtype=np.int8), np.int64(3)).dtype == np.float64
    assert fxtsym.phi(np.float32(0.5), np.float16(3)).shape == ()
