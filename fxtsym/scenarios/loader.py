"""Reading and validating scenario files (TOML).

:func:`load` reads and validates a scenario and returns a frozen :class:`~fxtsym.scenarios.model.Scenario`.
Every problem is reported as :class:`fxtsym.core.errors.ScenarioError` naming the file, the key
(``section.key``) and the rule broken; unknown keys are errors too (a typo must not silently
fall back to a default).  The shipped default is ``fxtsym/scenarios/paper_section4.toml``.

Time signals (trajectory, disturbances) are expressions in ``t`` written with + - * / ** ( ),
numbers, ``pi``, ``e`` and the functions sin cos tan exp log sqrt tanh sinh cosh atan abs.
They are parsed into exact SymPy expressions without eval, within bounds of size, depth and
magnitude, and checked with the derivatives the pipeline takes (v_d and a_d, d1', psi_d'):
:mod:`.expressions`.

Every value the loader accepts is one that generate, verify and simulate can use, so that no
error comes later: the file is a regular file of at most :data:`MAX_FILE_BYTES`; every number is
finite and within the limits of :data:`PARAM_RANGE` (positive parameters, well inside single
precision, so the float C holds them and their products), :data:`MAX_STATE` (initial state);
the simulation's derived integers are checked by :func:`fxtsym.scenarios.limits.timing`.

The parameters the scenario gives its controller must satisfy the parameter rules of
:mod:`fxtsym.quadrotor.rules` (mass, inertia, the paper's gain conditions that do not depend on the
disturbance, the practical variant's limits, the rotors): the same rule objects the generated C's
``fxt_quav_params_check`` is rendered from, so a scenario the loader accepts is one whose C runs.
A broken rule is a :class:`ScenarioError` under the scenario key of the member it names
(:data:`RULE_KEYS`); an inertia that breaks the triangle inequality by less than the rules'
tolerance (2%, rounding of measured values) is accepted with a :class:`ScenarioWarning`.
``load(path, check_gains=False)`` (used by ``fxtsym verify``, which reports them itself) skips the
rules on the gains.
"""
from __future__ import annotations

import dataclasses
import math
import os
import stat
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

import warnings

from ..baselines import VARIANTS, controller_for, param_rules
from ..core.errors import InputError, ScenarioError, ScenarioWarning
from ..quadrotor import rules as R
from ..quadrotor.controller import rotor_param_values
from ..quadrotor.rotors import LAYOUT_ANGLES_DEG, MAX_ROTORS, allocation_numeric
from . import expressions as X
from . import rotorpy_names as RN
from .limits import timing
from .model import (AttitudeGains, Cascaded, Controller, Differentiator, Disturbances, FixedTime, Geometric, Initial,
                    Noise, PositionGains,
                    Practical, Rotors, Scenario, Simulation, Trajectory, Vehicle, Wind)

__all__ = ["load", "from_dict", "default_path", "shipped"]

#: the largest scenario file read
MAX_FILE_BYTES = 1 << 20
#: every positive parameter (masses, gains, rates, bounds) and each inertia eigenvalue (one definition, in the
#: parameter rules, which apply it to the controller's parameters as the C does)
PARAM_RANGE = R.PARAM_RANGE
#: the fewest rotors of an airframe (four: thrust and three torques)
MIN_ROTORS = 4
#: |x|, |y| of a rotor position (m)
MAX_POSITION = 1e3
#: |initial p, v, omega| entries
MAX_STATE = 1e6
#: derivatives of each signal the pipeline takes (labels: the signal and its derivatives)
SIGNAL_DERIVATIVES = {"trajectory.p_d": ("p_d", "v_d", "a_d"), "trajectory.psi_d": ("psi_d", "psi_d'"),
                      "disturbances.d1": ("d1", "d1'")}


def shipped(name: str) -> Path:
    """Path of a scenario shipped with fxtsym (``fxtsym/scenarios/<name>.toml``)."""
    return Path(str(resources.files("fxtsym.scenarios") / f"{name}.toml"))


def default_path() -> Path:
    """The shipped default scenario: Section IV of the paper, ``paper_section4.toml``."""
    return shipped("paper_section4")


# ----------------------------------------------------------------------------- parsing

class _Reader:
    def __init__(self, file, data):
        self.file, self.data = file, data
        self.signals = []            # (key, expression, labels) checked numerically by check_signals

    def in_range(self, full, v, lo, hi):
        if not (lo <= abs(v) <= hi):
            raise self.err(full, f"must be in [{lo:g}, {hi:g}] in magnitude (generate's float C and the simulator "
                                 f"need values well inside single precision), got {v!r}")
        return v

    def err(self, key, rule):
        return ScenarioError(self.file, key, rule)

    def section(self, name, allowed, optional=(), data=None):
        """The table ``name`` (of ``data``, default the file): every key of ``allowed`` present, the keys
        of ``optional`` allowed, nothing else.  ``name`` may be dotted ("vehicle.rotors") for messages."""
        src = self.data if data is None else data
        sec = src.get(name.rpartition(".")[2])
        if sec is None:
            raise self.err(name, "missing section")
        if not isinstance(sec, dict):
            raise self.err(name, "must be a table")
        extra = sorted(set(sec) - set(allowed) - set(optional))
        if extra:
            raise self.err(f"{name}.{extra[0]}", f"unknown key (allowed: {', '.join(tuple(allowed) + tuple(optional))})")
        for k in allowed:
            if k not in sec:
                raise self.err(f"{name}.{k}", "missing key")
        return sec

    def number(self, sec, name, key, *, positive=True, finite=True, nonneg=False, bounded=True):
        v = sec[key]
        full = f"{name}.{key}"
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.err(full, f"must be a number, got {v!r}")
        try:
            v = float(v)
        except OverflowError:
            raise self.err(full, f"must be finite, got an integer of {len(str(sec[key]))} digits") from None
        if finite and not math.isfinite(v):
            raise self.err(full, f"must be finite, got {v!r}")
        if positive and not nonneg and not v > 0:
            raise self.err(full, f"must be > 0, got {v!r}")
        if nonneg and not v >= 0:
            raise self.err(full, f"must be >= 0, got {v!r}")
        if bounded and v != 0:
            self.in_range(full, v, *PARAM_RANGE)
        return v

    def vector(self, sec, name, key, n, *, positive=False):
        v = sec[key]
        full = f"{name}.{key}"
        if not isinstance(v, list) or len(v) != n:
            raise self.err(full, f"must be a list of {n} numbers, got {v!r}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(_float(x)):
                raise self.err(f"{full}[{i}]", f"must be a finite number, got {x!r}")
            if positive and not float(x) > 0:
                raise self.err(f"{full}[{i}]", f"must be > 0, got {x!r}")
            if positive:
                self.in_range(f"{full}[{i}]", float(x), *PARAM_RANGE)
            elif abs(float(x)) > MAX_STATE:
                raise self.err(f"{full}[{i}]", f"must be at most {MAX_STATE:g} in magnitude, got {x!r}")
            out.append(float(x))
        return tuple(out)

    def choice(self, sec, name, key, options):
        v = sec[key]
        if v not in options:
            raise self.err(f"{name}.{key}", f"must be one of {', '.join(map(repr, options))}, got {v!r}")
        return v

    def expr(self, value, full):
        try:
            ex = X.parse(value)
        except X.ExpressionError as exc:
            raise self.err(full, str(exc)) from None
        base = full.split("[")[0]
        labels = SIGNAL_DERIVATIVES.get(base, (base.split(".")[-1],))
        idx = full[len(base):]
        labels = tuple(f"{lab}{idx}" for lab in labels)
        try:
            X.derivatives(ex, len(labels) - 1)
        except X.ExpressionError as exc:
            raise self.err(full, f"{value!r}: {exc}") from None
        self.signals.append((full, ex, labels, value))
        return ex

    def check_signals(self, horizon):
        """The numeric check of every signal and its derivatives over [0, horizon] (after parsing)."""
        for full, ex, labels, text in self.signals:
            try:
                X.check_signal(ex, len(labels) - 1, horizon, labels)
            except X.ExpressionError as exc:
                raise self.err(full, f"expression {text!r}: {exc}") from None

    def named_signal(self, full, ex):
        """A signal built by name (:mod:`.rotorpy_names`): checked with its derivatives as a parsed one."""
        base = full.split("[")[0]
        labels = SIGNAL_DERIVATIVES.get(base, (base.split(".")[-1],))
        idx = full[len(base):]
        labels = tuple(f"{lab}{idx}" for lab in labels)
        self.signals.append((full, ex, labels, str(ex)))

    def exprs(self, sec, name, key, n):
        v = sec[key]
        full = f"{name}.{key}"
        if not isinstance(v, list) or len(v) != n:
            raise self.err(full, f"must be a list of {n} expression strings, got {v!r}")
        return tuple(self.expr(x, f"{full}[{i}]") for i, x in enumerate(v))


def _float(x) -> float:
    try:
        return float(x)
    except OverflowError:
        return math.inf


def _inertia(r: _Reader, sec):
    v = sec["inertia"]
    key = "vehicle.inertia"
    if isinstance(v, list) and len(v) == 3 and all(isinstance(x, list) for x in v):
        rows = []
        for i, row in enumerate(v):
            if len(row) != 3 or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in row):
                raise r.err(f"{key}[{i}]", f"each row must be 3 numbers, got {row!r}")
            if any(not math.isfinite(_float(x)) or abs(_float(x)) > PARAM_RANGE[1] for x in row):
                raise r.err(f"{key}[{i}]", f"entries must be finite and at most {PARAM_RANGE[1]:g} in magnitude, "
                                           f"got {row!r}")
            rows.append(tuple(float(x) for x in row))
        M = np.array(rows)
    else:
        diag = r.vector(sec, "vehicle", "inertia", 3, positive=True)
        M = np.diag(diag)
    # symmetry, positive definiteness and the triangle inequality: the parameter rules (_check_rules)
    return tuple(tuple(float(x) for x in row) for row in M)


def read_toml(file: Path, error=ScenarioError, what: str = "scenario") -> dict:
    """The table of a TOML file: a regular file (a FIFO or a device is never waited on) of at most
    MAX_FILE_BYTES, UTF-8, valid TOML, not nested too deeply; otherwise ``error(file, "-", rule)``.  The one
    reader of scenario files and of campaign specs (``error=SpecError, what="campaign spec"``)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(file, flags)
    except OSError as exc:
        raise error(file, "-", f"cannot read the file: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = ("a folder, not a regular file" if stat.S_ISDIR(st.st_mode) else
                    "not a regular file (a FIFO, a device or a socket)")
            raise error(file, "-", f"is {kind}; rule: a {what} is a regular TOML file")
        if st.st_size > MAX_FILE_BYTES:
            raise error(file, "-", f"is {st.st_size:,} bytes; rule: at most {MAX_FILE_BYTES:,}")
        chunks, total = [], 0
        while True:
            b = os.read(fd, 1 << 16)
            if not b:
                break
            chunks.append(b)
            total += len(b)
            if total > MAX_FILE_BYTES:
                raise error(file, "-", f"is larger than {MAX_FILE_BYTES:,} bytes; rule: at most that")
        raw = b"".join(chunks)
    except OSError as exc:
        raise error(file, "-", f"cannot read the file: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise error(file, "-", "is not UTF-8 text") from None
    return read_toml_text(text, file, error, what)


def read_toml_text(text: str, file="<text>", error=ScenarioError, what: str = "scenario") -> dict:
    """The table of TOML text (at most MAX_FILE_BYTES of UTF-8, valid TOML, not nested too deeply); otherwise
    ``error(file, "-", rule)``."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise error(file, "-", f"is larger than {MAX_FILE_BYTES:,} bytes; rule: at most that")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(file, "-", f"is not valid TOML: {exc}") from None
    except (RecursionError, MemoryError):
        raise error(file, "-", f"nests arrays or tables too deeply; rule: a flat {what} file") from None


def load(path=None, *, check_gains: bool = True) -> Scenario:
    """Read and validate a scenario file; ``None`` loads the shipped paper scenario.

    ``check_gains=False`` skips the parameter rules on the gains (the paper's conditions), for ``fxtsym verify``."""
    file = Path(path) if path is not None else default_path()
    return from_dict(read_toml(file), file, check_gains=check_gains)


_SECTIONS = ("vehicle", "position", "attitude", "differentiator", "trajectory", "disturbances", "initial",
             "simulation", "controller", "practical", "geometric", "cascaded", "fixed_time")
_OPTIONAL_SECTIONS = ("controller", "practical", "geometric", "cascaded", "fixed_time")


def from_dict(data: dict, file="<dict>", *, check_gains: bool = True) -> Scenario:
    r = _Reader(file, data)
    extra = sorted(set(data) - set(_SECTIONS) - {"name"})
    if extra:
        raise r.err(extra[0], f"unknown section or key (allowed: name, {', '.join(_SECTIONS)})")
    name = data.get("name", Path(str(file)).stem)
    if not isinstance(name, str) or not name:
        raise r.err("name", f"must be a non-empty string, got {name!r}")

    vehicle = _vehicle(r)

    s = r.section("position", ("lambda_x1", "lambda_s", "k_s1", "K_s", "beta_m", "beta_M", "lambda_beta", "law"))
    pos = PositionGains(
        r.number(s, "position", "lambda_x1"), r.number(s, "position", "lambda_s"), r.number(s, "position", "k_s1"),
        r.vector(s, "position", "K_s", 3, positive=True), r.number(s, "position", "beta_m"),
        r.number(s, "position", "beta_M"), r.number(s, "position", "lambda_beta"),
        r.choice(s, "position", "law", ("derived", "paper44")))

    s = r.section("attitude", ("lambda_omega", "k_eps", "gamma", "K0", "omega_d_dot_cutoff"))
    att = AttitudeGains(
        r.number(s, "attitude", "lambda_omega"), r.number(s, "attitude", "k_eps"), r.number(s, "attitude", "gamma"),
        r.vector(s, "attitude", "K0", 3, positive=True),
        r.number(s, "attitude", "omega_d_dot_cutoff", nonneg=True))

    s = r.section("differentiator", ("kind", "L", "lambda0", "lambda1"))
    diff = Differentiator(r.choice(s, "differentiator", "kind", ("levant_velocity_aided", "levant")),
                          r.number(s, "differentiator", "L"), r.number(s, "differentiator", "lambda0"),
                          r.number(s, "differentiator", "lambda1"))

    traj = _trajectory(r, data)

    s = r.section("disturbances", ("d1", "d2", "d2_units", "d3", "d3_units"))
    dist = Disturbances(r.exprs(s, "disturbances", "d1", 3), r.exprs(s, "disturbances", "d2", 3),
                        r.choice(s, "disturbances", "d2_units", ("N", "m/s^2")),
                        r.exprs(s, "disturbances", "d3", 3),
                        r.choice(s, "disturbances", "d3_units", ("N*m", "rad/s^2")))

    s = r.section("initial", ("p", "v", "q", "omega"))
    q = np.array(r.vector(s, "initial", "q", 4))
    nq = float(np.linalg.norm(q))
    if abs(nq - 1) > 1e-6:
        raise r.err("initial.q", f"must be a unit quaternion (scalar first), |q| = {nq:.9g}")
    init = Initial(r.vector(s, "initial", "p", 3), r.vector(s, "initial", "v", 3), tuple((q / nq).tolist()),
                   r.vector(s, "initial", "omega", 3))

    s = r.section("simulation", ("duration", "control_rate", "integration_step"), optional=("noise", "wind", "sim_rate"))
    sim = Simulation(r.number(s, "simulation", "duration", bounded=False),
                     r.number(s, "simulation", "control_rate", bounded=False),
                     r.number(s, "simulation", "integration_step", bounded=False), _noise(r, s), _wind(r, s),
                     r.number(s, "simulation", "sim_rate", bounded=False) if "sim_rate" in s else None)
    _simulation_limits(r, sim)
    _sim_rate(r, sim)
    r.check_signals(max(100.0, sim.duration))
    controller = Controller()
    if "controller" in data:
        c = r.section("controller", ("variant",))
        controller = Controller(r.choice(c, "controller", "variant", VARIANTS))
    practical = _practical(r, data) if "practical" in data else None
    if controller.variant == "practical":
        if vehicle.rotors is None:
            raise r.err("controller.variant", "'practical' needs a [vehicle.rotors] section: its thrust and torque "
                                              "limits come from the rotors")
        if practical is None:
            raise r.err("practical", "missing section (controller.variant = 'practical' reads its limits there)")
    if controller.variant == "cascaded" and vehicle.rotors is None:
        raise r.err("controller.variant", "'cascaded' needs a [vehicle.rotors] section: its thrust limits come from "
                                          "the rotors")
    geometric = _geometric(r, data, controller)
    if geometric is not None and geometric.form == "flown" and controller.variant == "geometric" \
            and vehicle.rotors is None:
        raise r.err("geometric.form", "'flown' needs a [vehicle.rotors] section: its thrust limits come from the rotors")
    scn = Scenario(name, str(file), vehicle, pos, att, diff, traj, dist, init, sim, controller, practical,
                   geometric, _cascaded(r, data, controller), _fixed_time(r, data, controller, vehicle, practical))
    _check_controller(r, scn, check_gains)
    return scn


#: the scenario key of each parameter member (what a broken rule is reported under)
RULE_KEYS = {
    "mass": "vehicle.mass", "gravity": "vehicle.gravity", "inertia": "vehicle.inertia",
    "lambda_x1": "position.lambda_x1", "lambda_s": "position.lambda_s", "k_s1": "position.k_s1",
    "K_s": "position.K_s", "beta_m": "position.beta_m", "beta_M": "position.beta_M",
    "lambda_beta": "position.lambda_beta", "lambda_omega": "attitude.lambda_omega", "k_eps": "attitude.k_eps",
    "gamma": "attitude.gamma", "K0": "attitude.K0", "omega_d_dot_cutoff": "attitude.omega_d_dot_cutoff",
    "diff_L": "differentiator.L", "diff_lambda0": "differentiator.lambda0", "diff_lambda1": "differentiator.lambda1",
    "max_tilt": "practical.max_tilt_deg",
    "rotor_x": "vehicle.rotors.arm", "rotor_y": "vehicle.rotors.arm", "rotor_yaw": "vehicle.rotors.spin",
    "rotor_pinv": "vehicle.rotors",
    "rotor_thrust_min": "vehicle.rotors.thrust_min", "rotor_thrust_max": "vehicle.rotors.thrust_max",
    "rotor_k_f": "vehicle.rotors.k_f",
}


def _rule_key(member: str, variant: str) -> str:
    own = variant if variant in ("geometric", "cascaded") else "practical"
    if variant in ("geometric", "cascaded") and member in ("max_tilt", "thrust_headroom"):
        return f"{own}.{'max_tilt_deg' if member == 'max_tilt' else member}"
    if member in RULE_KEYS:
        return RULE_KEYS[member]
    return f"{own}.{member}"


def _shown(member, vals):
    v = vals[member]
    if member == "inertia":
        ev = np.linalg.eigvalsh(np.array(v).reshape(3, 3))
        return f"inertia rows {np.array(v).reshape(3, 3).tolist()} (principal moments {ev.tolist()})"
    if member == "rotor_pinv":
        return _geometry_shown(vals)
    return f"{member} = {v[0]!r}" if len(v) == 1 else f"{member} = {v!r}"


def _geometry_shown(vals) -> str:
    """The allocation's rank, condition and (rank < 4) a wrench direction no rotor thrusts make."""
    A = allocation_numeric(vals["rotor_x"], vals["rotor_y"], vals["rotor_yaw"])
    An = A / np.linalg.norm(A, axis=1, keepdims=True).clip(1e-300)
    U, sv, _ = np.linalg.svd(An)
    rank = int(np.sum(sv > 1e-9 * sv[0]))
    if rank < 4:
        w = U[:, -1] / np.linalg.norm(A, axis=1).clip(1e-300)
        w = w / np.abs(w).max() + 0.0
        return (f"allocation rank {rank} of 4: no rotor thrusts make the wrench direction (thrust, tau_x, tau_y, "
                f"tau_z) = {np.array2string(w, precision=3, suppress_small=True)}")
    cond = float(np.sqrt(np.sum(sv ** 2) * np.sum(sv ** -2.0)) / 4)
    return f"allocation condition {cond:.4g} (row-normalised singular values {np.array2string(sv, precision=3)})"


def _apply_rules(r: _Reader, rules, vals, variant: str):
    """Raise the ScenarioError of the first broken rule; warn about the loader-only WARNINGS."""
    bad = R.first_broken(rules, vals)
    if bad is not None:
        raise r.err(_rule_key(bad.member, variant), f"{bad.text} [{bad.source}]; got {_shown(bad.member, vals)}")
    # every rule in float too, as the float C evaluates it (near a threshold single precision may decide the
    # other way): a scenario the loader accepts is accepted by both builds of the C
    bad = R.first_broken(rules, vals, "float")
    if bad is not None:
        raise r.err(_rule_key(bad.member, variant), f"{bad.text} [{bad.source}], evaluated in single precision "
                                                    f"(the float C); got {_shown(bad.member, vals)}")
    if "inertia" in vals:
        warn = R.first_broken(R.WARNINGS, vals)
        if warn is not None:
            ev = np.linalg.eigvalsh(np.array(vals["inertia"]).reshape(3, 3))
            excess = 100 * (ev[2] / (ev[0] + ev[1]) - 1)
            warnings.warn(ScenarioWarning(r.file, "vehicle.inertia", (
                f"the principal moments {ev.tolist()} break the triangle inequality of a rigid body by {excess:.3g}%; "
                f"accepted as rounding of measured values (tolerance {100 * R.INERTIA_TRIANGLE_TOLERANCE:g}%)")),
                stacklevel=4)


def _vehicle(r: _Reader) -> Vehicle:
    """``[vehicle]`` (and ``[vehicle.rotors]``), checked by the vehicle's parameter rules: of a scenario or a
    vehicle file (:func:`fxtsym.scenarios.vehicles.load_vehicle`)."""
    s = r.section("vehicle", ("mass", "inertia", "gravity"), optional=("rotors",))
    vehicle = Vehicle(r.number(s, "vehicle", "mass"), _inertia(r, s), r.number(s, "vehicle", "gravity"))
    if "rotors" in s:
        vehicle = Vehicle(vehicle.mass, vehicle.inertia, vehicle.gravity, _rotors(r, s))
    _check_vehicle(r, vehicle)
    return vehicle


def _check_vehicle(r: _Reader, vehicle: Vehicle):
    """The vehicle's parameter rules (inertia, rotors) as soon as it is read, then the inertia's range."""
    fields = [("mass", 1), ("gravity", 1), ("inertia", 9)]
    vals = {"mass": [vehicle.mass], "gravity": [vehicle.gravity], "inertia": [x for row in vehicle.inertia for x in row]}
    if vehicle.rotors is not None:
        rv = rotor_param_values(vehicle)
        vals.update(rv)
        fields += [(k, len(v)) for k, v in rv.items()]
    _apply_rules(r, R.for_layout(fields), vals, "paper")     # with the range of the principal moments


def _check_controller(r: _Reader, scn: Scenario, check_gains: bool):
    """Every parameter rule of the scenario's controller, on the parameters it gives it (default_params)."""
    mod = controller_for(scn)
    rules = [x for x in param_rules(mod, scn) if check_gains or x.kind != "gain"]
    _apply_rules(r, rules, mod.default_params(scn), scn.controller.variant)


def _positions(r: _Reader, s, name) -> tuple:
    """``positions``: n >= 4 rows [x, y] (m), finite, at most MAX_POSITION in magnitude, distinct."""
    v = s["positions"]
    key = f"{name}.positions"
    if not isinstance(v, list) or not MIN_ROTORS <= len(v) <= MAX_ROTORS:
        raise r.err(key, f"must be a list of {MIN_ROTORS} to {MAX_ROTORS} rows [x, y] (m), got "
                         f"{len(v) if isinstance(v, list) else repr(v)}{' rows' if isinstance(v, list) else ''}")
    rows = []
    for i, row in enumerate(v):
        if (not isinstance(row, list) or len(row) != 2
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(_float(x))
                       for x in row)):
            raise r.err(f"{key}[{i}]", f"must be a row [x, y] of two finite numbers (m), got {row!r}")
        if max(abs(float(x)) for x in row) > MAX_POSITION:
            raise r.err(f"{key}[{i}]", f"must be at most {MAX_POSITION:g} m from the centre of mass, got {row!r}")
        rows.append((float(row[0]), float(row[1])))
    for i in range(len(rows)):
        for j in range(i):
            if rows[i] == rows[j]:
                raise r.err(f"{key}[{i}]", f"equals positions[{j}] = {list(rows[j])}; rule: the rotors are at "
                                           f"distinct places")
    return tuple(rows)


def _rotors(r: _Reader, vehicle_sec) -> Rotors:
    """``[vehicle.rotors]`` (that the airframe can hover and is physical: the parameter rules, _check_vehicle).

    The geometry is ``layout`` and ``arm`` (four rotors, '+' or 'x') or ``positions`` (n rows [x, y]); ``spin``
    has one entry per rotor."""
    name = "vehicle.rotors"
    s = r.section(name, ("thrust_min", "c_tau_f", "spin", "time_constant"),
                  optional=("layout", "arm", "positions", "thrust_max", "k_f", "omega_max", "k_d", "k_z"),
                  data=vehicle_sec)
    if "positions" in s:
        for k in ("layout", "arm"):
            if k in s:
                raise r.err(f"{name}.{k}", "give layout and arm, or positions, not both")
        positions, layout, arm = _positions(r, s, name), None, None
        n = len(positions)
    else:
        for k in ("layout", "arm"):
            if k not in s:
                raise r.err(f"{name}.{k}", "missing key (or give positions = [[x1, y1], [x2, y2], ...], m)")
        layout = r.choice(s, name, "layout", tuple(LAYOUT_ANGLES_DEG))
        arm = r.number(s, name, "arm")
        positions, n = None, len(LAYOUT_ANGLES_DEG[layout])
    f_min = r.number(s, name, "thrust_min", nonneg=True)
    c_tau_f = r.number(s, name, "c_tau_f")
    tau_m = r.number(s, name, "time_constant", nonneg=True)
    spin = s["spin"]
    if (not isinstance(spin, list) or len(spin) != n
            or any(isinstance(x, bool) or x not in (1, -1) for x in spin)):
        raise r.err(f"{name}.spin", f"must be a list of {n} values +1 or -1 (one per rotor), got {spin!r}")
    k_f = r.number(s, name, "k_f") if "k_f" in s else None
    omega_max = r.number(s, name, "omega_max") if "omega_max" in s else None
    if omega_max is not None and k_f is None:
        raise r.err(f"{name}.omega_max", "needs k_f (N/(rad/s)^2) to give a thrust")
    if (k_f is None) != (omega_max is None) and "thrust_max" not in s:
        raise r.err(name, "give thrust_max (N), or k_f and omega_max (f_max = k_f omega_max^2)")
    if "thrust_max" in s:
        f_max = r.number(s, name, "thrust_max")
        if omega_max is not None and abs(k_f * omega_max ** 2 - f_max) > 1e-9 * f_max:
            raise r.err(f"{name}.thrust_max", f"{f_max:g} N disagrees with k_f omega_max^2 = {k_f * omega_max ** 2:g} N; "
                                              f"give one of the two")
    elif omega_max is not None:
        f_max = k_f * omega_max ** 2
    else:
        raise r.err(f"{name}.thrust_max", "missing key (or give k_f and omega_max)")
    drag = {k: r.number(s, name, k, nonneg=True) for k in ("k_d", "k_z") if k in s}
    nonzero = [k for k, v in drag.items() if v != 0]      # no drag (0, as the writer writes it) needs no k_f
    if nonzero and k_f is None:
        raise r.err(f"{name}.{nonzero[0]}", "needs k_f (N/(rad/s)^2): rotor drag is per rad/s of rotor speed")
    # f_min < f_max, the hover thrusts and the geometry (rank, condition): the parameter rules (_check_vehicle)
    return Rotors(layout, arm, f_min, f_max, c_tau_f, tuple(int(x) for x in spin), tau_m, k_f, omega_max, positions,
                  **drag)


def _practical(r: _Reader, data) -> Practical:
    name = "practical"
    keys = ("position_boundary", "error_linear", "error_margin", "s_cap", "thrust_headroom", "max_tilt_deg",
            "attitude_rate_linear", "attitude_rate_margin", "desired_input", "thrust")
    s = r.section(name, keys, optional=("attitude_s_linear", "attitude_s_margin", "integral_gain", "integral_limit"))
    for k in ("attitude_s_linear", "attitude_s_margin"):
        if k not in s:
            raise r.err(f"{name}.{k}", "missing key")
    pr = Practical(
        r.number(s, name, "position_boundary"), r.number(s, name, "error_linear", nonneg=True),
        r.number(s, name, "error_margin"), r.number(s, name, "s_cap"),
        r.number(s, name, "thrust_headroom", nonneg=True), r.number(s, name, "max_tilt_deg"),
        r.number(s, name, "attitude_rate_linear", nonneg=True), r.number(s, name, "attitude_rate_margin"),
        r.choice(s, name, "desired_input", ("direct", "paper39")), r.choice(s, name, "thrust", ("projected", "norm")),
        r.number(s, name, "attitude_s_linear", nonneg=True), r.number(s, name, "attitude_s_margin"),
        r.number(s, name, "integral_gain", nonneg=True) if "integral_gain" in s else 0.0,
        r.number(s, name, "integral_limit", nonneg=True) if "integral_limit" in s else 0.0)
    if pr.integral_gain > 0 and pr.integral_limit == 0:
        raise r.err(f"{name}.integral_limit", "must be > 0 (m/s^2) when integral_gain > 0: the integral's anti-windup "
                                              "bound (P10)")
    # thrust_headroom < 0.5, max_tilt in (0, 90) degrees, the collective range: the parameter rules
    return pr


def _geometric(r: _Reader, data, controller: Controller) -> Geometric | None:
    """``[geometric]``: the geometric baseline's gains (required when controller.variant = 'geometric')."""
    name = "geometric"
    if name not in data:
        if controller.variant == "geometric":
            raise r.err(name, "missing section (controller.variant = 'geometric' reads its gains there)")
        return None
    flown_keys = ("position_error_max", "max_tilt_deg", "thrust_headroom", "k_i_per_mass", "integral_limit")
    base = ("k_x_per_mass", "k_v_per_mass", "k_R", "k_Omega", "reference_derivative_cutoff", "desired_rates")
    raw = data.get(name)
    form = raw.get("form", "paper25") if isinstance(raw, dict) else "paper25"
    s = r.section(name, base + (flown_keys if form == "flown" else ()), optional=("form",))
    form = r.choice(s, name, "form", ("paper25", "flown")) if "form" in s else "paper25"
    g = Geometric(r.number(s, name, "k_x_per_mass"), r.number(s, name, "k_v_per_mass"), r.number(s, name, "k_R"),
                  r.number(s, name, "k_Omega"), r.number(s, name, "reference_derivative_cutoff", nonneg=True),
                  r.choice(s, name, "desired_rates", ("model", "zero")), form)
    if form != "flown":
        return g
    return dataclasses.replace(
        g, position_error_max=r.number(s, name, "position_error_max"), max_tilt_deg=r.number(s, name, "max_tilt_deg"),
        thrust_headroom=r.number(s, name, "thrust_headroom", nonneg=True),
        k_i_per_mass=r.number(s, name, "k_i_per_mass", nonneg=True),
        integral_limit=r.number(s, name, "integral_limit", nonneg=True))


def _cascaded(r: _Reader, data, controller: Controller) -> Cascaded | None:
    """``[cascaded]``: the cascaded baseline's gains and limits (required when controller.variant = 'cascaded')."""
    name = "cascaded"
    if name not in data:
        if controller.variant == "cascaded":
            raise r.err(name, "missing section (controller.variant = 'cascaded' reads its gains there)")
        return None
    vectors = ("pos_p", "vel_p", "vel_i", "vel_d", "vel_int_limit", "att_p", "rate_max", "rate_p", "rate_i",
               "rate_d", "rate_int_limit")
    scalars = ("vel_max_xy", "vel_max_z", "max_tilt_deg", "thrust_headroom", "yaw_weight", "derivative_cutoff")
    s = r.section(name, vectors + scalars)
    vals = {k: r.vector(s, name, k, 3) for k in vectors}
    vals.update({k: r.number(s, name, k, nonneg=k == "thrust_headroom") for k in scalars})
    # signs and ranges of each gain: the controller's parameter rules (fxtsym.baselines.cascaded.PARAM_RULES)
    return Cascaded(**vals)


def _fixed_time(r: _Reader, data, controller: Controller, vehicle: Vehicle, practical) -> FixedTime | None:
    """``[fixed_time]`` (optional): the fixed-time variant's surface term; its defaults when absent and the variant
    is 'fixed_time'.  ``limits`` defaults to "practical" when the scenario has rotors and a [practical] section."""
    name = "fixed_time"
    if name not in data and controller.variant != "fixed_time":
        return None
    s = r.section(name, (), optional=("kappa_x1", "a_x1", "x1_floor", "limits"), data={name: data.get(name, {})})
    from ..quadrotor.fixed_time import DEFAULTS
    vals = {k: r.number(s, name, k) if k in s else DEFAULTS[k] for k in ("kappa_x1", "a_x1", "x1_floor")}
    default_limits = "practical" if (practical is not None and vehicle.rotors is not None) else "none"
    limits = r.choice(s, name, "limits", ("none", "practical")) if "limits" in s else default_limits
    if limits == "practical" and (practical is None or vehicle.rotors is None):
        raise r.err("fixed_time.limits", "'practical' needs a [practical] section and [vehicle.rotors]")
    # 1/2 <= a < 1, kappa > 0, the floor: the parameter rules (fxtsym.quadrotor.fixed_time.PARAM_RULES)
    return FixedTime(**vals, limits=limits)


def _noise(r: _Reader, sim_sec) -> Noise:
    if "noise" not in sim_sec:
        return Noise()
    name = "simulation.noise"
    s = r.section(name, (), optional=("p", "v", "q", "omega", "seed"), data=sim_sec)
    vals = {k: r.number(s, name, k, nonneg=True) for k in ("p", "v", "q", "omega") if k in s}
    seed = s.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
        raise r.err(f"{name}.seed", f"must be an integer in [0, 2^63), got {seed!r}")
    return Noise(**vals, seed=seed)


def _wind(r: _Reader, sim_sec) -> Wind:
    if "wind" not in sim_sec:
        return Wind()
    name = "simulation.wind"
    sec = sim_sec["wind"]
    model = sec.get("rotorpy") if isinstance(sec, dict) else None
    if model is not None:
        if model not in RN.WINDS:
            raise r.err(f"{name}.rotorpy", f"must be one of {', '.join(map(repr, RN.WINDS))} (RotorPy's wind models by "
                                           f"name), got {model!r}")
        spec = RN.WINDS[model]
        s = r.section(name, ("rotorpy",), optional=("drag",) + tuple(spec), data=sim_sec)
        if "velocity" in s:
            raise r.err(f"{name}.velocity", "give velocity or rotorpy, not both")
        keys = _named_keys(r, s, name, spec)
        vel = RN.wind(model, keys)
        for i, e in enumerate(vel):
            r.named_signal(f"{name}.velocity[{i}]", e)
        drag = r.number(s, name, "drag", nonneg=True) if "drag" in s else 0.0
        return Wind(vel, drag, (model, tuple(sorted(keys.items()))))
    s = r.section(name, (), optional=("velocity", "drag"), data=sim_sec)
    vel = r.exprs(s, name, "velocity", 3) if "velocity" in s else Wind().velocity
    drag = r.number(s, name, "drag", nonneg=True) if "drag" in s else 0.0
    return Wind(vel, drag)


def _named_keys(r: _Reader, s, name, spec) -> dict:
    """The keys of a RotorPy class given by name, with their defaults (:mod:`.rotorpy_names`)."""
    out = {}
    for k, (kind, default) in spec.items():
        if k not in s:
            out[k] = default
        elif kind == "bool":
            if not isinstance(s[k], bool):
                raise r.err(f"{name}.{k}", f"must be true or false, got {s[k]!r}")
            out[k] = s[k]
        elif kind == "vec3":
            out[k] = r.vector(s, name, k, 3)
        else:
            v = s[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(_float(v)) \
                    or abs(float(v)) > MAX_STATE:
                raise r.err(f"{name}.{k}", f"must be a finite number of magnitude at most {MAX_STATE:g}, got {v!r}")
            out[k] = float(v)
    return out


def _trajectory(r: _Reader, data) -> Trajectory:
    """``[trajectory]``: ``p_d`` and ``psi_d`` (expressions in t), or ``rotorpy = NAME`` and NAME's keys."""
    name = "trajectory"
    sec = data.get(name)
    kind = sec.get("rotorpy") if isinstance(sec, dict) else None
    if kind is None:
        s = r.section(name, ("p_d", "psi_d"))
        return Trajectory(r.exprs(s, name, "p_d", 3), r.expr(s["psi_d"], "trajectory.psi_d"))
    if kind not in RN.TRAJECTORIES:
        hint = " (RotorPy's MinSnap has no closed form here: give it as p_d expressions)" if kind == "minsnap" else ""
        raise r.err(f"{name}.rotorpy", f"must be one of {', '.join(map(repr, RN.TRAJECTORIES))} (RotorPy's "
                                       f"trajectories by name), got {kind!r}{hint}")
    spec = RN.TRAJECTORIES[kind][1]
    s = r.section(name, ("rotorpy",), optional=tuple(spec) + ("p_d", "psi_d"))
    for k in ("p_d", "psi_d"):
        if k in s:
            raise r.err(f"{name}.{k}", "give p_d and psi_d, or rotorpy, not both")
    keys = _named_keys(r, s, name, spec)
    p_d, psi_d = RN.trajectory(kind, keys)
    for i, e in enumerate(p_d):
        r.named_signal(f"{name}.p_d[{i}]", e)
    r.named_signal(f"{name}.psi_d", psi_d)
    return Trajectory(p_d, psi_d, (kind, tuple(sorted(keys.items()))))


def _sim_rate(r: _Reader, sim: Simulation):
    """``[simulation] sim_rate`` (the RotorPy engine's step, Hz): an integer multiple of the control rate."""
    if sim.sim_rate is None:
        return
    key = "simulation.sim_rate"
    if sim.sim_rate < sim.control_rate:
        raise r.err(key, f"{sim.sim_rate:g} Hz is below control_rate = {sim.control_rate:g} Hz; rule: a control period "
                         f"({1 / sim.control_rate:g} s) is not shorter than RotorPy's simulation step "
                         f"({1 / sim.sim_rate:g} s): the controller would run several times on one measurement")
    k = sim.sim_rate / sim.control_rate
    if abs(k - round(k)) > 1e-9 * k or round(k) > 10_000:
        raise r.err(key, f"{sim.sim_rate:g} Hz is {k:.6g} x control_rate = {sim.control_rate:g} Hz; rule: an integer "
                         f"multiple (at most 10000), so that every control instant is a simulation step")


def _simulation_limits(r: _Reader, sim: Simulation):
    """The derived integers (substeps, periods) of :func:`fxtsym.scenarios.limits.timing`, under the scenario's keys."""
    names = {k: f"simulation.{k}" for k in ("duration", "control_rate", "integration_step")}
    try:
        timing(sim.duration, sim.control_rate, sim.integration_step, names=names)
    except InputError as exc:
        msg = str(exc)
        key = next((v for v in names.values() if msg.startswith(v + "=")), "simulation")
        raise r.err(key, msg[len(key) + 1:] if msg.startswith(key + "=") else msg) from None
