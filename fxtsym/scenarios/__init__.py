"""Scenarios: the TOML loader and the shipped scenario files.

* :mod:`.model`   the typed, frozen dataclasses of a scenario (one per TOML section)
* :mod:`.loader`  :func:`load` and its validation (file, key and rule named on every error)
* :mod:`.expressions`  the bounded expression language of the time signals, parsed without eval
* :mod:`.limits`  the derived integers of a run (substeps, periods, logged rows), checked in one place
* :mod:`.vehicles`  vehicle files and the shipped presets (``fxtsym/vehicles/``): :func:`load_vehicle`
* :mod:`.writer`  a scenario as TOML (:meth:`Scenario.to_toml`), the one writer of scenario files
* ``paper_section4.toml``  Section IV of the paper, the default of every command
"""
from .loader import default_path, from_dict, load, shipped
from .model import T, Scenario, field_names, replace
from .vehicles import load_vehicle

__all__ = ["load", "from_dict", "default_path", "shipped", "Scenario", "T", "replace", "field_names", "load_vehicle"]
