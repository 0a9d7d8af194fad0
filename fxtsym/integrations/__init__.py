"""Using the generated controller from other code and other simulators.

* :mod:`.binding`  the Python binding of the generated C library: :func:`load` (``fxtsym.integrations.load``),
  :class:`~.binding.Controller`, :class:`~.binding.Struct`, :class:`~.binding.Status`,
  :class:`~.binding.ControllerError`
* :mod:`.rotorpy`  the controller as a RotorPy controller (``update(t, state, flat_output)``), RotorPy's
  ``quad_params`` from a scenario and back, a RotorPy flight of a scenario (``fxtsym simulate --engine
  rotorpy``); needs the optional extra ``fxtsym[rotorpy]``

The names are imported on first use, so that ``import fxtsym.integrations`` stays light.
"""
from __future__ import annotations

__all__ = ["load", "Controller", "Struct", "Status", "ControllerError"]


def __getattr__(name):
    if name in __all__:
        from . import binding
        return getattr(binding, name)
    raise AttributeError(f"module 'fxtsym.integrations' has no attribute {name!r}")
