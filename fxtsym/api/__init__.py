"""The public calls of fxtsym, re-exported by the package (``fxtsym.generate``, ``fxtsym.simulate``, ...).

* :mod:`.calls`    design, load_scenario, generate, verify, simulate, campaign, load: values in, values out
* :mod:`.results`  the typed values they return: Generated, Flight, FlightMetrics

The command line (:mod:`fxtsym.cli`) is the layer above; it alone speaks of flags and exit codes.
"""
from .calls import campaign, design, generate, load, load_scenario, simulate, verify
from .results import Flight, FlightMetrics, Generated

__all__ = ["design", "load_scenario", "generate", "verify", "simulate", "campaign", "load", "Scenario", "Flight",
           "FlightMetrics", "Generated"]


def __getattr__(name):
    if name == "Scenario":              # imported on first use: the scenario model needs SymPy
        from ..scenarios import Scenario
        return Scenario
    raise AttributeError(f"module 'fxtsym.api' has no attribute {name!r}")
