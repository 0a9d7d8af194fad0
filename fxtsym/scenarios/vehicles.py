"""Vehicle files: an airframe on its own, ``fxtsym/vehicles/<name>.toml`` for the shipped presets.

A vehicle file holds the top-level ``name`` and ``source`` (where its numbers come from) and the
``[vehicle]`` and ``[vehicle.rotors]`` tables with exactly the scenario's schema (:mod:`.loader`; the same
reader and the same parameter rules, so a vehicle file the loader accepts gives a scenario vehicle the
loader accepts).  :func:`load_vehicle` takes a path or the name of a shipped preset
(:func:`preset_names`).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..core.errors import ScenarioError
from .loader import _Reader, _vehicle, read_toml
from .model import Vehicle

__all__ = ["VehicleFile", "load_vehicle", "load_vehicle_file", "preset_names", "preset_path", "vehicle_from_dict"]

_NAME = re.compile(r"[a-z0-9][a-z0-9_]{0,63}")


@dataclass(frozen=True)
class VehicleFile:
    """A vehicle file read: its ``name``, its ``source`` and the :class:`~fxtsym.scenarios.model.Vehicle`."""
    name: str
    source: str
    vehicle: Vehicle
    path: str = ""


def _folder():
    return resources.files("fxtsym.vehicles")


def preset_names() -> tuple:
    """The names of the shipped vehicle files, sorted."""
    return tuple(sorted(p.name[:-5] for p in _folder().iterdir() if p.name.endswith(".toml")))


def preset_path(name: str) -> Path:
    """The path of the shipped vehicle file ``name``; ScenarioError naming the presets when there is none."""
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name not in preset_names():
        raise ScenarioError(str(name), "-", f"is not a vehicle file nor a preset; rule: a path to a vehicle TOML "
                                            f"file or one of {', '.join(preset_names())}")
    return Path(str(_folder() / f"{name}.toml"))


def vehicle_from_dict(data: dict, file="<dict>") -> VehicleFile:
    """A vehicle file's table, validated (unknown keys, the schema and the rules of the scenario's vehicle)."""
    r = _Reader(file, data)
    extra = sorted(set(data) - {"name", "source", "vehicle"})
    if extra:
        raise r.err(extra[0], "unknown section or key (allowed: name, source, vehicle)")
    for key in ("name", "source"):
        if key not in data:
            raise r.err(key, "missing key")
        if not isinstance(data[key], str) or not data[key].strip():
            raise r.err(key, f"must be a non-empty string, got {data[key]!r}")
    vehicle = _vehicle(r)
    if vehicle.rotors is None:
        raise r.err("vehicle.rotors", "missing section (a vehicle file describes its rotors)")
    return VehicleFile(data["name"], data["source"], vehicle, str(file))


def load_vehicle_file(path_or_preset) -> VehicleFile:
    """Read a vehicle file (a path, or the name of a preset: a name without '/' or '.toml')."""
    text = str(path_or_preset)
    if "/" not in text and not text.endswith(".toml") and not Path(text).exists():
        file = preset_path(text)
    else:
        file = Path(text)
    return vehicle_from_dict(read_toml(file, what="vehicle file"), file)


def load_vehicle(path_or_preset) -> Vehicle:
    """The :class:`~fxtsym.scenarios.model.Vehicle` of a vehicle file or a preset (:func:`load_vehicle_file`).

    Parameters
    ----------
    path_or_preset : str or os.PathLike
        A vehicle TOML file, or a preset's name (:func:`preset_names`).

    Returns
    -------
    Vehicle
    """
    return load_vehicle_file(path_or_preset).vehicle
