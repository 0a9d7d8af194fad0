"""``fxtsym generate --target crazyflie``: the controller as a Crazyflie out-of-tree controller app.

The target is configuration (:data:`FIRMWARE`: what the firmware's documented interface fixes) plus
templates (``templates/crazyflie/``): the app's ``Makefile``, ``Kbuild``, ``src/Kbuild`` and
``app-config`` as the firmware's ``examples/app_out_of_tree_controller`` has them, the glue
``src/fxt_crazyflie.{c,h}`` and the float controller (``src/fxt.c`` ... from :mod:`.pipeline`).
Names, sizes and units of the PARAM and LOG entries come from the plan's layout and units (the
manifest); the conversions from the firmware's conventions (:data:`MEASUREMENT_MAP`) to fxtsym's
(:mod:`fxtsym.quadrotor.conventions`) are tables here, rendered into the glue.

Rules (each violation is an :class:`~fxtsym.core.errors.InputError` naming the value and the rule):
the scenario's control rate is one of the firmware's ``RATE_*`` that divides its main loop; the
scenario has rotors in the geometry of the firmware's force/torque power distribution (layout ``x``,
spins of motors M4, M3, M2, M1); every PARAM and LOG group and name fits the firmware's table
(group + name <= 24 characters); the layout has the setpoint and measurement members the glue maps.

:func:`stub_headers` renders fxtsym's own minimal firmware headers (``templates/crazyflie/stubs/``), which
the tests compile the app against: the firmware is GPL-3 and not a package, so none of it is used.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import InputError
from ..quadrotor import conventions
from .emit import float_literal
from .output import MARKER, write_tree

__all__ = ["default_scenario", "FIRMWARE", "Firmware", "AppPlan", "plan_app", "render_app", "generate_app", "stub_headers",
           "template_files", "element_names", "param_entries", "log_entries", "STUB_HEADERS", "TEMPLATES",
           "MEASUREMENT_MAP", "SETPOINT_MEMBERS", "DEFAULT_HOLD_TICKS"]


@dataclass(frozen=True)
class Firmware:
    """What the Crazyflie firmware's documented interface fixes (bitcraze/crazyflie-firmware, ``commit``)."""

    commit: str
    #: RATE_MAIN_LOOP and the RATE_* macros of stabilizer_types.h
    main_loop_hz: int
    rates: tuple
    #: param_logic.c / log.c refuse (ASSERT) a TOC entry with len(group) + len(name) + 2 > 26
    max_group_name: int
    #: index of ControllerTypeOot in controller.h's ControllerType (the value of stabilizer.controller)
    controller_index: int
    #: physicalConstants.h GRAVITY_MAGNITUDE: m/s^2 per G
    gravity: float
    #: the rotor geometry of powerDistributionForceTorque, as fxtsym's layout and spins
    rotor_layout: str
    rotor_spin: tuple


FIRMWARE = Firmware(commit="2a18fc299d7b48cf094d26c38a79f33dec64b5d7", main_loop_hz=1000,
                    rates=(1000, 500, 250, 100, 50, 25), max_group_name=24, controller_index=6, gravity=9.81,
                    rotor_layout="x", rotor_spin=(1, -1, 1, -1))

#: the PARAM group of the controller's parameters, the LOG groups of its command and of its inputs, the app's group
PARAM_GROUP, LOG_GROUP, IN_GROUP, APP_GROUP = "fxt", "fxt", "fxtIn", "fxtApp"
#: names of the app's own PARAM and LOG entries (fxt_crazyflie.c.in), checked against the name rule too
APP_NAMES = ("holdTicks", "maxLead", "mode", "status", "failures")
DEFAULT_HOLD_TICKS = 0
MAX_LEAD_M, MAX_LEAD_LIMIT_M = 1.0, 100.0
YAW_BOUND_RAD = 16 * 3.141592653589793
#: |velocity setpoint| (m/s) and |acceleration estimate| (G) clamped to this before rotating or scaling
INPUT_LIMIT = 1e6

#: the setpoint members the glue writes (fxt_crazyflie.c.in), with their sizes
SETPOINT_MEMBERS = (("p_d", 3), ("v_d", 3), ("a_d", 3), ("psi_d", 1), ("psi_d_dot", 1))
#: measurement member -> the firmware's values, element by element, as (C expression, factor to SI, unit)
MEASUREMENT_MAP = {
    "p": ([f"state->position.{a}" for a in "xyz"], None, "m, world"),
    "v": ([f"state->velocity.{a}" for a in "xyz"], None, "m/s, world"),
    # quaternion_t is scalar last (x, y, z, w); fxtsym's q is scalar first (conventions.QUATERNION_ORDER)
    "q": ([f"state->attitudeQuaternion.{a}" for a in conventions.QUATERNION_ORDER], None, "body to world"),
    # sensorData_t.gyro: deg/s about the body axes (x forward, y left, z up: not the legacy pitch)
    "omega": ([f"sensors->gyro.{a}" for a in "xyz"], "FXT_CF_DEG2RAD", "rad/s, body (gyro in deg/s)"),
}

TEMPLATE_DIR = "crazyflie"
#: app file -> template
TEMPLATES = {"Makefile": "Makefile.in", "Kbuild": "Kbuild.in", "app-config": "app-config.in",
             "src/Kbuild": "src_Kbuild.in", "src/fxt_crazyflie.h": "fxt_crazyflie.h.in",
             "src/fxt_crazyflie.c": "fxt_crazyflie.c.in", "README.md": "README.md.in"}
STUB_HEADERS = ("autoconf.h", "stabilizer_types.h", "controller.h", "controller_pid.h", "param.h", "log.h")
#: the controller's files (float) copied into src/
LIBRARY_FILES = ("fxt.c", "fxt.h", "fxt_kernels.c", "fxt_kernels.h")


def _template_path(name: str) -> Path:
    from importlib import resources
    return Path(str(resources.files("fxtsym.codegen") / "templates" / TEMPLATE_DIR / name))


def template_files() -> list:
    """The target's template files (hashed with the sources)."""
    return [_template_path(t) for t in TEMPLATES.values()] + [_template_path(f"stubs/{h}.in") for h in STUB_HEADERS]


def _render(name: str, **values) -> str:
    import string
    return string.Template(_template_path(name).read_text(encoding="utf-8")).substitute(values)


def element_names(name: str, size: int) -> list:
    """PARAM/LOG names of a layout member's elements: the name, or name_x/_y/_z (3), name_w.._z (a
    quaternion, in :data:`conventions.QUATERNION_ORDER`), name_xx .. name_zz (3x3 row-major), name_0 .. (others)."""
    if size == 1:
        return [name]
    if size == 3:
        return [f"{name}_{a}" for a in "xyz"]
    if size == 4 and name in ("q", "q_e"):
        return [f"{name}_{a}" for a in conventions.QUATERNION_ORDER]
    if size == 9:
        return [f"{name}_{r}{c}" for r in "xyz" for c in "xyz"]
    return [f"{name}_{i}" for i in range(size)]


def _check_name(group: str, name: str):
    if len(group) + len(name) > FIRMWARE.max_group_name:
        raise InputError(f"PARAM/LOG entry {group}.{name} has {len(group) + len(name)} characters; rule: group + "
                         f"name <= {FIRMWARE.max_group_name} (the firmware's TOC, param_logic.c/log.c, asserts it)")


def _entries(kind: str, struct, units: dict, group: str, where: str, macro: str, typ: str) -> list:
    rows = []
    for name, n in struct.fields:
        for i, ename in enumerate(element_names(name, n)):
            _check_name(group, ename)
            member = f"{where}.{name}" if n == 1 else f"{where}.{name}[{i}]"
            rows.append({"group": group, "name": ename, "member": f"{kind}.{name}", "element": i, "size": n,
                         "unit": units.get(name, ""), "c": f"{macro}({typ}, {ename}, &{member})"})
    return rows


def param_entries(structs: dict, units: dict) -> list:
    """One PARAM_FLOAT per element of every parameter: [{group, name, member, element, unit, c}]."""
    return _entries("params", structs["params"], units, PARAM_GROUP, "fxt_cf_the_app.params", "PARAM_ADD",
                    "PARAM_FLOAT")


def log_entries(structs: dict, units: dict) -> tuple:
    """(command entries, input entries): one LOG_FLOAT per element of every command output, and of the
    setpoint and measurement given to the step plus the estimator's acceleration and Euler angles."""
    cmd = _entries("command", structs["command"], units, LOG_GROUP, "fxt_cf_the_app.command", "LOG_ADD", "LOG_FLOAT")
    ins = (_entries("setpoint", structs["setpoint"], units, IN_GROUP, "fxt_cf_the_app.setpoint", "LOG_ADD", "LOG_FLOAT")
           + _entries("meas", structs["meas"], units, IN_GROUP, "fxt_cf_the_app.meas", "LOG_ADD", "LOG_FLOAT"))
    from .capi import CStruct
    extra = CStruct("meas", (("acc", 3), ("rpy", 3)))
    ins += _entries("app", extra, {"acc": "m/s^2, world (the estimator's, from G)",
                                   "rpy": "rad, roll pitch yaw, right-handed (legacy pitch sign undone)"},
                    IN_GROUP, "fxt_cf_the_app", "LOG_ADD", "LOG_FLOAT")
    return cmd, ins


def _c_entries(rows) -> str:
    out = []
    for r in rows:
        unit = f" ({r['unit']})" if r["unit"] else ""
        out.append(f"/** @brief {r['member'].split('.', 1)[1]}"
                   f"{'[' + str(r['element']) + ']' if r['size'] > 1 else ''}{unit.replace('*/', '* /')} */")
        out.append(r["c"])
    return "\n".join(out)


@dataclass
class AppPlan:
    library: object          # pipeline.Plan
    rate_hz: int
    hold_ticks: int
    params: list
    logs: list
    inputs: list


def _check_scenario(sc) -> int:
    """The rules of the target on the scenario (before the slow build); returns the rate in Hz."""
    rate = float(sc.simulation.control_rate)
    if rate != int(rate) or int(rate) not in FIRMWARE.rates or FIRMWARE.main_loop_hz % int(rate):
        raise InputError(f"control rate {rate:g} Hz of the scenario; rule: the crazyflie target runs the step "
                         f"at one of the firmware's RATE_* that divides its {FIRMWARE.main_loop_hz} Hz loop: "
                         f"{', '.join(str(r) for r in FIRMWARE.rates)} Hz ([simulation] control_rate)")
    rotors = getattr(sc.vehicle, "rotors", None)
    if rotors is None:
        raise InputError("the scenario has no [vehicle.rotors]; rule: the crazyflie target needs the rotors of the "
                         "firmware's force/torque power distribution (e.g. fxtsym/vehicles/crazyflie21.toml)")
    if rotors.layout != FIRMWARE.rotor_layout or tuple(rotors.spin) != FIRMWARE.rotor_spin:
        raise InputError(f"[vehicle.rotors] layout {rotors.layout!r}, spin {list(rotors.spin)}; rule: the firmware's "
                         f"power distribution (power_distribution_quadrotor.c) mixes for layout "
                         f"{FIRMWARE.rotor_layout!r}, spin {list(FIRMWARE.rotor_spin)} (motors M4, M3, M2, M1)")
    for name in APP_NAMES:
        _check_name(APP_GROUP, name)
    return int(rate)


def _check_layout(lib):
    have = dict(lib.structs["setpoint"].fields)
    for name, n in SETPOINT_MEMBERS:
        if have.get(name) != n:
            raise InputError(f"the controller's setpoint has {name}={have.get(name)}; rule: the crazyflie glue maps "
                             f"{', '.join(f'{k}[{m}]' for k, m in SETPOINT_MEMBERS)}")
    meas = dict(lib.structs["meas"].fields)
    for name, (exprs, _, _) in MEASUREMENT_MAP.items():
        if meas.get(name) != len(exprs):
            raise InputError(f"the controller's measurement has {name}={meas.get(name)}; rule: the crazyflie glue "
                             f"maps {', '.join(f'{k}[{len(v[0])}]' for k, v in MEASUREMENT_MAP.items())}")
    if "thrust" not in dict(lib.structs["command"].fields) or dict(lib.structs["command"].fields).get("torque") != 3:
        raise InputError("the controller's command lacks thrust[1] or torque[3]; rule: control_t's force/torque mode "
                         "takes them")


def default_scenario() -> Path:
    """The shipped scenario of the app: the Crazyflie 2.1 (``fxtsym/scenarios/crazyflie21_practical.toml``)."""
    from importlib import resources
    return Path(str(resources.files("fxtsym.scenarios") / "crazyflie21_practical.toml"))


def plan_app(scenario_path=None, *, hold_ticks: int = DEFAULT_HOLD_TICKS, controller=None) -> AppPlan:
    """Build and check everything for the app (nothing is written); the scenario defaults to
    :func:`default_scenario`."""
    from .. import scenarios as scenario_mod
    from .pipeline import plan
    if isinstance(hold_ticks, bool) or not isinstance(hold_ticks, int) or not 0 <= hold_ticks <= 65535:
        raise InputError(f"hold ticks {hold_ticks!r}; rule: an integer 0 .. 65535 (control ticks)")
    if scenario_path is None:
        scenario_path = default_scenario()
    rate = _check_scenario(scenario_mod.load(scenario_path))
    lib = plan(scenario_path, controller=controller)
    _check_layout(lib)
    logs, inputs = log_entries(lib.structs, lib.units)
    return AppPlan(library=lib, rate_hz=rate, hold_ticks=hold_ticks, params=param_entries(lib.structs, lib.units),
                   logs=logs, inputs=inputs)


def _meas_map() -> str:
    lines = []
    for name, (exprs, factor, unit) in MEASUREMENT_MAP.items():
        lines.append(f"    /* {name}: {unit} */")
        for i, e in enumerate(exprs):
            lines.append(f"    app->meas.{name}[{i}] = {e}{' * ' + factor if factor else ''};")
    return "\n".join(lines)


def _entries_md(rows) -> str:
    out = ["| entry | member | unit |", "|---|---|---|"]
    for r in rows:
        el = f"[{r['element']}]" if r["size"] > 1 else ""
        out.append(f"| `{r['group']}.{r['name']}` | `{r['member']}{el}` | {r['unit'].replace('|', chr(92) + '|')} |")
    return "\n".join(out)


def render_app(p: AppPlan) -> dict:
    """All files of the app: {relative path: bytes} (with manifest.json, the output folder's marker)."""
    from .pipeline import render
    lib_files = render(p.library)
    lib_manifest = json.loads(lib_files[MARKER])
    files = {f"src/{name}": lib_files[f"float/{name}"] for name in LIBRARY_FILES}
    common = dict(scenario=p.library.scenario_name, firmware_commit=FIRMWARE.commit, rate_hz=p.rate_hz,
                  rate_macro=f"RATE_{p.rate_hz}_HZ", dt=float_literal(1.0 / p.rate_hz), hold_ticks=p.hold_ticks,
                  max_lead=float_literal(MAX_LEAD_M), max_lead_limit=float_literal(MAX_LEAD_LIMIT_M),
                  yaw_bound=float_literal(YAW_BOUND_RAD), input_limit=float_literal(INPUT_LIMIT),
                  param_group=PARAM_GROUP, log_group=LOG_GROUP,
                  in_group=IN_GROUP, app_group=APP_GROUP, gravity_si=float_literal(FIRMWARE.gravity), app="fxtsym")
    objects = " ".join(sorted(Path(n).stem + ".o" for n in ("fxt_crazyflie.c",) + LIBRARY_FILES if n.endswith(".c")))
    text = {
        "Makefile": _render(TEMPLATES["Makefile"], **common),
        "Kbuild": _render(TEMPLATES["Kbuild"]),
        "app-config": _render(TEMPLATES["app-config"]),
        "src/Kbuild": _render(TEMPLATES["src/Kbuild"], objects=objects),
        "src/fxt_crazyflie.h": _render(TEMPLATES["src/fxt_crazyflie.h"], **common),
        "src/fxt_crazyflie.c": _render(TEMPLATES["src/fxt_crazyflie.c"], **common, meas_map=_meas_map(),
                                       param_entries=_c_entries(p.params), log_entries=_c_entries(p.logs),
                                       in_entries=_c_entries(p.inputs)),
        "README.md": _render(TEMPLATES["README.md"], **common, scenario_file=p.library.scenario_file,
                             n_params=len(p.params), n_logs=len(p.logs), n_inputs=len(p.inputs),
                             controller_index=FIRMWARE.controller_index, params_md=_entries_md(p.params),
                             logs_md=_entries_md(p.logs), inputs_md=_entries_md(p.inputs),
                             main_loop=FIRMWARE.main_loop_hz, rates=", ".join(f"RATE_{r}_HZ" for r in FIRMWARE.rates),
                             objects=objects),
    }
    files.update({k: v.encode("utf-8") for k, v in text.items()})
    artifacts = [{"path": k, "sha256": hashlib.sha256(v).hexdigest()} for k, v in sorted(files.items())]
    manifest = dict(lib_manifest)
    manifest["artifacts"] = artifacts
    from .sources import hash_files, source_files
    app_sha, _ = hash_files(source_files(["fxtsym.codegen.crazyflie"], extra=template_files()))
    manifest["target"] = {"name": "crazyflie", "firmware_commit": FIRMWARE.commit, "rate_hz": p.rate_hz,
                          "source_sha256": app_sha,
                          "rate_macro": f"RATE_{p.rate_hz}_HZ", "hold_ticks": p.hold_ticks,
                          "param": [{k: r[k] for k in ("group", "name", "member", "element", "unit")} for r in p.params],
                          "log": [{k: r[k] for k in ("group", "name", "member", "element", "unit")}
                                  for r in p.logs + p.inputs]}
    files[MARKER] = (json.dumps(manifest, indent=2, sort_keys=True, allow_nan=False) + "\n").encode("utf-8")
    return dict(sorted(files.items()))


def generate_app(out, scenario_path=None, *, hold_ticks: int = DEFAULT_HOLD_TICKS, force: bool = False) -> dict:
    """Write the app into ``out`` (the rules of :mod:`.output`); return its manifest."""
    from .output import check_target
    check_target(out, force)
    files = render_app(plan_app(scenario_path, hold_ticks=hold_ticks))
    write_tree(out, files, force)
    return json.loads(files[MARKER])


def stub_headers() -> dict:
    """fxtsym's minimal firmware headers, {file name: text}, for compiling the app without the firmware."""
    return {h: _render(f"stubs/{h}.in", firmware_commit=FIRMWARE.commit) for h in STUB_HEADERS}
