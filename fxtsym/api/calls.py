"""The public calls: values in, values out (``import fxtsym`` re-exports them).

A scenario argument is a :class:`fxtsym.scenarios.Scenario`, the path of a scenario file, the name of a
shipped scenario (``"paper_vehicle_practical"``) or None (the paper's Section IV scenario).  A folder is
written only where the caller names one (``out``); what a call needs on disk besides (the scenario text
for the code generator, the code of a flight that names no ``generated`` folder) goes into a temporary
folder that is removed when the call returns.  Every heavy import happens inside the call, so that
``import fxtsym`` stays light.
"""
from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path

from .results import Flight, FlightMetrics, Generated

__all__ = ["design", "load_scenario", "generate", "verify", "simulate", "campaign", "load"]


def design(vehicle, requirements=None, *, name=None, strict: bool = False):
    """Design the flight-ready controller's gains and limits for an airframe, each by a stated rule.

    Parameters
    ----------
    vehicle : str, pathlib.Path or fxtsym.scenarios.model.Vehicle
        A preset (``"crazyflie"``, ``"crazyflie21"``, ``"hummingbird"``, ``"hexacopter"``, ``"stretched_x"``,
        ``"paper_vehicle"``), a vehicle file, ``"rotorpy:NAME"`` (one of RotorPy's vehicles, converted; needs the
        ``rotorpy`` extra), or a Vehicle with rotors.
    requirements : fxtsym.gain_design.Requirements or None
        The control rate, the disturbance and wind to reject, the model error to tolerate (default:
        ``Requirements()``, with the rotors' drag of a RotorPy vehicle).
    name : str or None
        The scenario's name (default: ``<vehicle>_designed``).
    strict : bool
        Refuse a design for which one of the paper's gain conditions does not hold.

    Returns
    -------
    fxtsym.gain_design.Design
        ``scenario`` (a complete :class:`Scenario`), ``rules`` (the rule of every chosen value),
        ``bandwidths``, ``conditions``, ``prediction``; ``to_toml()`` writes it with each rule beside its value.

    Raises
    ------
    fxtsym.gain_design.DesignError
        A requirement no gains meet: which one, and by how much.
    """
    from ..gain_design import Requirements, design as run_design
    from ..scenarios.model import Vehicle
    from ..scenarios.vehicles import load_vehicle_file
    drag = None
    if isinstance(vehicle, Vehicle):
        label, veh = "vehicle", vehicle
    elif isinstance(vehicle, str) and vehicle.startswith("rotorpy:"):
        from ..integrations.rotorpy_vehicles import rotorpy_vehicle
        vf, drag = rotorpy_vehicle(vehicle[len("rotorpy:"):])
        label, veh = vf.name, vf.vehicle
    else:
        vf = load_vehicle_file(vehicle)
        label, veh = vf.name, vf.vehicle
    if requirements is None:
        requirements = Requirements(drag=drag)
    return run_design(veh, requirements, name=name or f"{label}_designed", strict=strict)


def load_scenario(source=None, *, check_gains: bool = True):
    """Read and validate a scenario.

    Parameters
    ----------
    source : str, pathlib.Path or None
        A scenario file, the name of a shipped scenario (``fxtsym/scenarios/<name>.toml``), the TOML text
        of a scenario (a string holding a newline), or None for the paper's scenario.
    check_gains : bool
        Refuse gains that break the paper's conditions (False: keep them, to report them with
        :func:`verify`).

    Returns
    -------
    fxtsym.scenarios.Scenario
        The frozen, validated scenario.

    Raises
    ------
    fxtsym.ScenarioError
        One line naming the file, the key and the rule a value breaks.
    """
    from .. import scenarios
    from ..scenarios.loader import from_dict, read_toml_text
    if source is None:
        return scenarios.load(None, check_gains=check_gains)
    if isinstance(source, str) and "\n" in source:
        return from_dict(read_toml_text(source, "<text>"), "<text>", check_gains=check_gains)
    return scenarios.load(_scenario_path(source), check_gains=check_gains)


def _scenario_path(source) -> Path:
    from .. import scenarios
    if isinstance(source, str) and "/" not in source and not source.endswith(".toml"):
        return scenarios.shipped(source)
    return Path(source)


@contextlib.contextmanager
def _scenario_file(scenario):
    """A scenario file for ``scenario``: its own file when it is one (or was read from one, unchanged),
    else its :meth:`~fxtsym.scenarios.Scenario.to_toml` text in a temporary folder."""
    from .. import scenarios
    if scenario is None or isinstance(scenario, (str, Path)):
        yield scenarios.default_path() if scenario is None else _scenario_path(scenario)
        return
    if not isinstance(scenario, scenarios.Scenario):
        from ..core.errors import InputError
        raise InputError(f"scenario={type(scenario).__name__}: rule: a Scenario, a scenario file, a shipped "
                         f"scenario's name or None")
    src = Path(scenario.source) if scenario.source else None
    if src is not None and src.is_file():
        with contextlib.suppress(Exception):
            if scenarios.load(src, check_gains=False) == scenario:
                yield src
                return
    with tempfile.TemporaryDirectory(prefix="fxtsym-scenario-") as tmp:
        path = Path(tmp) / f"{scenario.name}.toml"
        path.write_text(scenario.to_toml(), encoding="utf-8")
        yield path


def generate(scenario, out, *, force: bool = False) -> Generated:
    """Generate the controller's C (double and float), CasADi Functions and manifest into ``out``.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or None
        The scenario (see the module docstring).
    out : str or pathlib.Path
        The folder to write: new, empty, or one an earlier generation wrote.
    force : bool
        Replace a non-empty folder that holds no earlier generation (its content is lost).

    Returns
    -------
    Generated
        The folder and its manifest.
    """
    from ..codegen import generate as codegen_generate
    with _scenario_file(scenario) as path:
        manifest = codegen_generate(out, path, force=force)
    return Generated(folder=Path(out), manifest=manifest)


def verify(scenario=None, *, lam: float = 3.0):
    """Audit the paper, certify phi, and check the scenario's gains, bounds and airframe.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or None
        The scenario (see the module docstring); its gains are reported, not refused.
    lam : float
        The lambda of the phi certificate (the scenario's own lambdas are certified too).

    Returns
    -------
    fxtsym.verification.report.VerifyResult
        ``ok``, ``failures`` (one line each) and ``report`` (what ``report.json`` holds).
    """
    from ..verification.report import verify as run_verify
    with _scenario_file(scenario) as path:
        return run_verify(path, lam)


def simulate(scenario=None, *, generated=None, backend: str = "c", duration=None) -> Flight:
    """Fly the scenario's closed loop through its generated controller; every period is kept in memory.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or None
        The scenario (see the module docstring).
    generated : str, pathlib.Path or None
        A folder written by :func:`generate` for this scenario; None generates one in a temporary folder.
    backend : {"c", "casadi"}
        Run the generated C library (needs gcc) or the generated CasADi Functions.
    duration : float or None
        Seconds to fly (default: the scenario's ``[simulation] duration``).

    Returns
    -------
    Flight
        ``metrics`` (:class:`FlightMetrics`) and ``trajectory`` (:class:`fxtsym.sim.engine.SimResult`).
    """
    from ..sim import engine, metrics
    from ..sim.artifacts import load_artifacts
    scn = scenario if _is_scenario(scenario) else load_scenario(scenario)
    with contextlib.ExitStack() as stack:
        if generated is None:
            tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="fxtsym-generated-")))
            generated = generate(scn, tmp / "generated").folder
        result = engine.simulate(scn, load_artifacts(generated), backend=backend, duration=duration)
    return Flight(metrics=FlightMetrics.from_dict(metrics.metrics(result)), trajectory=result)


def _is_scenario(value) -> bool:
    from ..scenarios import Scenario
    return isinstance(value, Scenario)


def campaign(spec, out, *, workers=None, scheduler=None, force: bool = False) -> dict:
    """Fly every sample of a campaign spec with each of its controller variants, on Dask.

    Parameters
    ----------
    spec : str or pathlib.Path
        The campaign spec (TOML; see :mod:`fxtsym.campaigns.spec`).
    out : str or pathlib.Path
        The campaign's folder (``flights.parquet``, ``report.md``, ``campaign.json``, part files); a rerun
        into it flies only what is missing.
    workers : int or None
        Worker processes of the LocalCluster the call starts (default: the cores).
    scheduler : str or None
        The address of an existing Dask scheduler instead (``tcp://HOST:8786``).
    force : bool
        Write into a folder holding files the campaign did not write.

    Returns
    -------
    dict
        The summary written to ``campaign.json``.
    """
    from ..campaigns.run import run_campaign
    return run_campaign(spec, out, workers=workers, scheduler=scheduler, force=force, progress=False)


def load(generated, precision: str = "double"):
    """The generated controller as a Python object, through the C library (the Python binding).

    Parameters
    ----------
    generated : str or pathlib.Path
        A folder written by :func:`generate`.
    precision : {"double", "float"}
        Which build of the C to load.

    Returns
    -------
    fxtsym.integrations.binding.Controller
        ``params``, ``reset()``, ``step(setpoint, meas, dt)``, ``mix(command)``.
    """
    from ..integrations import load as load_binding
    return load_binding(generated, precision)
