"""``fxtsym design``: a complete practical-variant scenario for a vehicle, every value from a stated rule.

The work is :func:`fxtsym.gain_design.design`; this module reads the vehicle (a vehicle file, a preset, or
``rotorpy:NAME``: RotorPy's ``rotorpy.vehicles.NAME_params.quad_params`` through
:func:`fxtsym.integrations.rotorpy.vehicle_from_quad_params`), the requirements from the flags, and writes
the scenario file (:func:`fxtsym.core.files.write_owned_file`: never over a file fxtsym design did not write).
A requirement no gains can meet is one line naming it and by how much, exit status 2.
"""
from __future__ import annotations

import sys

HELP = "design the practical controller's gains for a vehicle -> a complete scenario file, each value's rule beside it"

__all__ = ["HELP", "configure", "run"]

_DIST_KEYS = {"force": "m/s^2", "torque": "N m", "wind": "m/s", "drag": "N/(m/s)"}
_ERROR_KEYS = {"mass": "mass_error", "inertia": "inertia_error"}


def configure(p):
    p.add_argument("--vehicle", metavar="FILE_OR_PRESET", required=True,
                   help="a vehicle TOML file, a preset name (paper_vehicle, hummingbird, crazyflie, ...), or "
                        "rotorpy:NAME (RotorPy's rotorpy.vehicles.NAME_params)")
    p.add_argument("--rate", metavar="HZ", default="500", help="control rate, Hz (default 500)")
    p.add_argument("--disturbance", metavar="KEY=VALUE", action="append", default=[],
                   help="force=M/S^2 (per axis; default 5%% of g), torque=N*M (roll/pitch; default the weight at 3%% "
                        "of the arm), wind=M/S (constant), drag=N/(M/S) (linear drag in wind; default the rotors' "
                        "n k_d omega_hover); repeat or separate by commas")
    p.add_argument("--model-error", metavar="KEY=VALUE", action="append", default=[],
                   help="mass=FRACTION, inertia=FRACTION the controller's model may be off by (default 0.3 each)")
    p.add_argument("--name", default=None, help="the scenario's name (default: <vehicle>_designed)")
    p.add_argument("--strict", action="store_true",
                   help="refuse (exit 2) when one of the paper's gain conditions does not hold for the result")
    p.add_argument("--out", metavar="SCENARIO.toml", required=True, help="the scenario file to write")
    p.add_argument("--force", action="store_true", help="replace a file fxtsym design did not write")


def _pairs(items, keys, flag):
    from ..core.errors import InputError
    out = {}
    for item in items:
        for part in item.split(","):
            k, sep, v = part.partition("=")
            k = k.strip()
            if not sep or k not in keys:
                raise InputError(f"{flag} {part!r}; rule: KEY=VALUE with KEY one of {', '.join(keys)}")
            try:
                x = float(v)
            except ValueError:
                raise InputError(f"{flag} {part!r}: {v!r} is not a number") from None
            out[k] = x
    return out


def rotorpy_vehicle(name: str):
    """A VehicleFile of RotorPy's ``rotorpy.vehicles.<name>_params`` and its rotor drag at hover (N/(m/s));
    errors name the flag."""
    from ..core.errors import InputError
    from ..integrations.rotorpy_vehicles import rotorpy_vehicle as convert
    try:
        return convert(name)
    except InputError as exc:
        raise InputError(f"--vehicle {exc}") from None


def run(args) -> int:
    from ..core.errors import InputError
    from ..core.files import owned_marker, write_owned_file
    from ..gain_design import Requirements, design
    from ..scenarios.vehicles import load_vehicle_file
    drag_default = None
    if args.vehicle.startswith("rotorpy:"):
        vf, drag_default = rotorpy_vehicle(args.vehicle[len("rotorpy:"):])
    else:
        vf = load_vehicle_file(args.vehicle)
    try:
        rate = float(args.rate)
    except ValueError:
        raise InputError(f"--rate {args.rate!r} is not a number; rule: a control rate in Hz") from None
    dist = _pairs(args.disturbance, _DIST_KEYS, "--disturbance")
    err = _pairs(args.model_error, _ERROR_KEYS, "--model-error")
    req = Requirements(control_rate=rate, force=dist.get("force"), torque=dist.get("torque"),
                       wind=dist.get("wind", 0.0), drag=dist.get("drag", drag_default),
                       **{_ERROR_KEYS[k]: v for k, v in err.items()})
    name = args.name or f"{vf.name}_designed"
    d = design(vf.vehicle, req, name=name, strict=args.strict)
    held = sum(1 for _, c in d.conditions if c.held)
    header = "\n".join([owned_marker("design")[2:] + f" for the vehicle {vf.name!r}",
                        f"vehicle source: {vf.source}",
                        f"requirements: control rate {req.control_rate:g} Hz, force {_fmt(req.force)} m/s^2, torque "
                        f"{_fmt(req.torque)} N m, wind {req.wind:g} m/s, drag {_fmt(req.drag)} N/(m/s), model error mass "
                        f"+-{req.mass_error:g}, inertia +-{req.inertia_error:g}",
                        *[d.bandwidths.explain(loop) for loop in ("rate", "attitude", "position")],
                        f"the paper's gain conditions: {held} of {len(d.conditions)} held",
                        *[f"NOT HELD: {line}" for line in d.unmet],
                        *d.prediction_lines,
                        "Each value's rule is beside it (fxtsym/gain_design/rules.py); a deviation of the law is P1-P9."])
    write_owned_file(args.out, d.to_toml(header), "design", force=args.force)
    for line in d.unmet + [x for x in d.prediction_lines if "warning" in x]:
        print(f"fxtsym design: warning: {line}", file=sys.stderr)
    s = d.scenario
    print(f"fxtsym design: wrote {args.out} ({name}): {d.bandwidths.explain('attitude')}; K0 {s.attitude.K0[0]:.4g}, "
          f"k_eps {s.attitude.k_eps:.4g}, gamma {s.attitude.gamma:.4g}, beta_M {s.position.beta_M:.4g}, "
          f"K_s {s.position.K_s[0]:.4g}; the paper's conditions {held} of {len(d.conditions)} held")
    return 0


def _fmt(v):
    return "default" if v is None else f"{v:g}"
