"""RotorPy's stock vehicles (``rotorpy.vehicles.<name>_params``) as fxtsym vehicle files: ``rotorpy:NAME``.

Needs the optional extra ``fxtsym[rotorpy]``.  The conversion is
:func:`fxtsym.integrations.rotorpy.vehicle_from_quad_params`.
"""
from __future__ import annotations

import importlib
import math
import pkgutil
import re

from ..core.errors import InputError

__all__ = ["rotorpy_vehicle", "rotorpy_vehicle_names"]


def rotorpy_vehicle_names() -> list:
    """The vehicles RotorPy ships (the ``<name>`` of its ``rotorpy.vehicles.<name>_params`` modules).

    Returns
    -------
    list of str
    """
    try:
        import rotorpy.vehicles as rv
    except ImportError:
        raise InputError("rotorpy:NAME needs RotorPy: pip install 'fxtsym[rotorpy]'") from None
    return sorted(m.name[:-7] for m in pkgutil.iter_modules(rv.__path__) if m.name.endswith("_params"))


def rotorpy_vehicle(name: str):
    """A vehicle file of RotorPy's ``rotorpy.vehicles.<name>_params``, and its rotor drag at hover.

    Parameters
    ----------
    name : str
        The vehicle's name in RotorPy (``crazyflie``, ``hummingbird``, ...).

    Returns
    -------
    (fxtsym.scenarios.vehicles.VehicleFile, float)
        The vehicle, and the drag n k_d omega_hover of its rotors (N/(m/s)) at hover.

    Raises
    ------
    fxtsym.InputError
        The name is not one of RotorPy's vehicles, or RotorPy is not installed.
    """
    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]{0,40}", name):
        raise InputError(f"rotorpy:{str(name)[:60]!r}; rule: rotorpy:NAME with NAME a RotorPy vehicle (crazyflie, "
                         f"hummingbird)")
    names = rotorpy_vehicle_names()
    if name not in names:
        raise InputError(f"rotorpy:{name}: RotorPy has no vehicle {name!r}; rule: one of {', '.join(names)}")
    qp = importlib.import_module(f"rotorpy.vehicles.{name}_params").quad_params
    from ..scenarios.vehicles import vehicle_from_dict
    from .rotorpy import vehicle_from_quad_params
    conv = vehicle_from_quad_params(qp)
    vf = vehicle_from_dict({"name": name, "source": f"RotorPy rotorpy.vehicles.{name}_params (quad_params)",
                            "vehicle": conv["vehicle"]}, f"rotorpy:{name}")
    n = qp["num_rotors"]
    w_h = math.sqrt(qp["mass"] * 9.81 / (n * qp["k_eta"]))
    return vf, float(n * qp.get("k_d", 0.0) * w_h)
