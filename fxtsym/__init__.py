"""fxtsym: the fixed-time sliding-mode quadrotor controller of the paper, as checked mathematics, embedded C and
simulations.

The calls (values in, values out; a folder is written only where the caller names one):

* :func:`design`         an airframe (a preset, a vehicle file, ``rotorpy:NAME``) -> a designed scenario
* :func:`load_scenario`  a scenario file, a shipped scenario's name or TOML text -> :class:`Scenario`
* :func:`generate`       a scenario -> C99 (double, float), CasADi Functions and manifest in a folder
* :func:`verify`         the paper audit, the phi certificate, the scenario's gains, bounds and airframe
* :func:`simulate`       a scenario flown through its generated controller -> :class:`Flight`
* :func:`campaign`       many flights of a campaign spec on Dask -> the summary
* :func:`load`           a generated folder -> the controller as a Python object (the binding of the C)

The types: :class:`Scenario` (frozen; ``Scenario.to_toml()``, ``fxtsym.scenarios.replace``),
:class:`Flight`, :class:`FlightMetrics`, :class:`Generated`; the scalar functions of the paper
:func:`tau` (5), :func:`phi` (11), :func:`h` (21) (float64 NumPy, exact at the removable singularities,
finite for every finite double); the errors :class:`FxtError`, :class:`InputError`, :class:`PlantError`,
:class:`ScenarioError`.

The package is laid out as the pipeline; data flows one way (``tests/test_layout.py`` checks it):
:mod:`fxtsym.core` (Section II) -> :mod:`fxtsym.quadrotor` (Section III) -> :mod:`fxtsym.baselines` ->
:mod:`fxtsym.scenarios` -> :mod:`fxtsym.verification`, :mod:`fxtsym.codegen` -> :mod:`fxtsym.sim` ->
:mod:`fxtsym.campaigns`, :mod:`fxtsym.integrations` -> :mod:`fxtsym.api` -> :mod:`fxtsym.cli`.
Heavy libraries (CasADi, SymPy) are imported on first use, so that ``fxtsym --help`` stays fast.
"""
from .api import Flight, FlightMetrics, Generated, campaign, design, generate, load, load_scenario, simulate, verify
from .core.errors import FxtError, InputError, PlantError, ScenarioError
from .core.version import __version__

__all__ = ["design", "load_scenario", "generate", "verify", "simulate", "campaign", "load", "Scenario", "Flight",
           "FlightMetrics", "Generated", "tau", "phi", "h", "FxtError", "InputError", "PlantError", "ScenarioError",
           "__version__"]


def __getattr__(name):
    if name in ("tau", "phi", "h"):
        from .core import numeric
        return getattr(numeric, name)
    if name == "Scenario":
        from . import api
        return api.Scenario
    raise AttributeError(f"module 'fxtsym' has no attribute {name!r}")
