"""Float64 NumPy evaluation of the scalar functions, through their safe CasADi form.

The public functions :func:`fxtsym.tau`, :func:`fxtsym.phi` and :func:`fxtsym.h`
accept real numbers or array-likes of real numbers (integer or floating dtype: complex values,
booleans, dates, strings and objects are refused with an InputError) and a real lambda, and
return float64 arrays of the same shape.  They
evaluate exactly the CasADi expressions that code generation emits, so the
accuracy tests against mpmath also cover the generated kernels.
"""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from . import scalar as S
from .errors import InputError, is_real_number, positive_finite

__all__ = ["tau", "phi", "h", "scalar_function", "check_lambda"]


def check_lambda(lam, name: str = "lam") -> float:
    """Return ``lam`` as a float if it is a positive finite number, else raise InputError."""
    return positive_finite(name, lam)


@functools.lru_cache(maxsize=None)
def scalar_function(name: str, precision: str = "double") -> ca.Function:
    """CasADi Function ``fxt_<name>(x, lam) -> y`` for name in {tau, phi, h}."""
    backend = {"double": S.CASADI_DOUBLE, "float": S.CASADI_FLOAT}[precision]
    fn = {"tau": S.tau, "phi": S.phi, "h": S.h}[name]
    x = ca.SX.sym("x")
    lam = ca.SX.sym("lam")
    return ca.Function(f"fxt_{name}", [x, lam], [fn(x, lam, backend)], ["x", "lam"], ["y"], {"cse": True})


def _real_array(x, name="x") -> np.ndarray:
    """``x`` as a float64 array if it holds real numbers only (integer or floating dtype)."""
    if isinstance(x, (str, bytes)):
        raise InputError(f"{name}={x!r} is a string; rule: real numbers only (int or float, or arrays of them)")
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} is not an array of real numbers ({exc}); rule: real numbers only") from None
    if arr.dtype.kind not in "iuf":
        what = {"c": "complex", "b": "boolean", "M": "datetime", "m": "timedelta", "U": "string", "S": "bytes",
                "O": "object"}.get(arr.dtype.kind, str(arr.dtype))
        raise InputError(f"{name} has {what} values (dtype {arr.dtype}); rule: real numbers only (int or float)")
    return arr.astype(np.float64, copy=False)


def _evaluate(name: str, x, lam) -> np.ndarray:
    if not is_real_number(lam):
        raise InputError(f"lam={lam!r} ({type(lam).__name__}) is not a real number; rule: a positive finite real "
                         f"number (int or float)")
    lam = check_lambda(lam)
    arr = _real_array(x)
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].flat[0]
        raise InputError(f"x contains {bad!r}; the scalar functions are defined for finite real x")
    flat = arr.reshape(1, -1)
    if flat.size == 0:
        return np.zeros(arr.shape)
    out = np.asarray(scalar_function(name)(flat, lam), dtype=np.float64)
    return out.reshape(arr.shape)


def tau(x, lam) -> np.ndarray:
    """tau(x, lambda) of (5) (reconstructed), elementwise.

    Parameters
    ----------
    x : array_like
        The argument (float64; broadcast against ``lam``).
    lam : array_like
        lambda of (5), the exponent's rate (the paper's lambda_x1, lambda_s, ...).

    Returns
    -------
    numpy.ndarray
        tau(x, lambda); finite for every finite input, saturating at +-DBL_MAX where the true value exceeds it.
    """
    return _evaluate("tau", x, lam)


def phi(x, lam) -> np.ndarray:
    """phi_lambda(x) of (11) = d tau/dx, elementwise.

    Parameters
    ----------
    x : array_like
        The argument (float64; broadcast against ``lam``).
    lam : array_like
        lambda of (5) and (11).

    Returns
    -------
    numpy.ndarray
        phi_lambda(x), exact at the removable singularity: phi(0) = 1/tanh(1).
    """
    return _evaluate("phi", x, lam)


def h(s, lam) -> np.ndarray:
    """h(s) = |s|^(lambda tanh(s^2)) of (21), elementwise.

    Parameters
    ----------
    s : array_like
        The sliding variable (float64; broadcast against ``lam``).
    lam : array_like
        lambda of (21) (the paper's lambda_s).

    Returns
    -------
    numpy.ndarray
        h(s), exact at the removable singularity: h(0) = 1.
    """
    return _evaluate("h", s, lam)
