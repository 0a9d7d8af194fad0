"""The typed values the public calls return (:mod:`fxtsym.api.calls`).

Each is a frozen dataclass whose fields are the figures the command line writes to its JSON files, so
that a script reads ``flight.metrics.t_track_1cm`` rather than a dict key.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["FlightMetrics", "Flight", "Generated"]


@dataclass(frozen=True)
class FlightMetrics:
    """The measured claims of one flight (the keys of ``metrics.json`` that every flight has).

    Times are in s, lengths in m, forces in N, torques in N m; None where a measure does not apply
    (e.g. ``t_track_1cm`` when |e_p| never stays below 1 cm, the rotor figures without rotors).
    """

    t_track_1cm: float | None
    t_track_5cm: float | None
    ev_plus_d1_rms: float | None
    ev_rms_last2s: float | None
    ep_rms_last2s: float | None
    ep_max_last2s: float | None
    position_settle_5pct_s: float | None
    attitude_settle_5pct_s: float | None
    attitude_error_max_rad: float | None
    peak_thrust: float | None
    rms_thrust: float | None
    min_thrust: float | None
    peak_torque: float | None
    rms_torque: float | None
    thrust_tv_per_s: float | None
    torque_tv_per_s: float | None
    ep_rms_after_3s: float | None
    max_tilt_deg: float | None
    rotor_saturation_fraction: float | None
    peak_rotor_thrust: float | None
    authority_limited_fraction: float | None
    variant: str
    nan: bool
    diverged: bool
    message: str
    simulated_s: float
    wall_s: float
    backend: str
    law: str
    control_rate_hz: float
    integration_step_s: float | None

    @classmethod
    def from_dict(cls, m: dict) -> "FlightMetrics":
        """The metrics of a ``metrics.json``-style dict.

        Parameters
        ----------
        m : dict
            The result of :meth:`fxtsym.sim.metrics.Accumulator.result` (extra keys, such as the command
            line's sweeps, are ignored; a missing key is an error).

        Returns
        -------
        FlightMetrics
        """
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [n for n in names if n not in m]
        if missing:
            raise KeyError(f"metrics without {missing}")
        return cls(**{n: m[n] for n in names})

    def to_dict(self) -> dict:
        """The metrics as a plain dict (the keys of ``metrics.json``)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Flight:
    """One simulated flight: its metrics and the whole trajectory.

    ``trajectory`` is a :class:`fxtsym.sim.engine.SimResult` (every control period: time, plant state,
    command, setpoint, the mixer's output with rotors).
    """

    metrics: FlightMetrics
    trajectory: Any


@dataclass(frozen=True)
class Generated:
    """What :func:`fxtsym.generate` wrote: the folder and its manifest (``manifest.json``)."""

    folder: Path
    manifest: dict

    @property
    def files(self) -> list:
        """The artifacts the manifest lists (paths relative to ``folder``)."""
        return [a["path"] for a in self.manifest.get("artifacts", [])]
