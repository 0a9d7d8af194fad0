"""fxtsym: the fixed-time controller of the paper, as checked symbolic mathematics.

Public numeric API: :func:`tau`, :func:`phi`, :func:`h` (float64 NumPy, exact at the
removable singularities, finite for every finite double).  The symbolic definitions
live in :mod:`fxtsym.scalar`; Section II.B in :mod:`fxtsym.general`; the quadrotor of
Section III in :mod:`fxtsym.quadrotor`; the scenario of Section IV in :mod:`fxtsym.scenario`.
"""
from .numeric import h, phi, tau
from .errors import FxtError, InputError, PlantError, ScenarioError

__version__ = "0.1.0"
__all__ = ["tau", "phi", "h", "FxtError", "InputError", "PlantError", "ScenarioError", "__version__"]
