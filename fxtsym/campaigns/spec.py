"""The campaign spec (TOML): read and validated like a scenario, every problem named by file, key and rule.

A spec names the base scenario, the controller variants that fly it, the seed, and groups of
flights; each group says which dimensions of the initial condition, the disturbances, the
controller's model and the loop are sampled, and how::

    name = "fixed_time"
    scenario = "paper_vehicle_practical"        # a shipped scenario, or a path relative to the spec
    variants = ["paper", "practical", "geometric"]
    seed = 11
    duration = 10.0                             # s, every flight (default: the scenario's)
    converged_below = 0.05                      # m } converged: |e_p| < converged_below from converged_within
    converged_within = 8.0                      # s } on to the end (defaults: 0.05 m, duration/2)

    [variant_sections]                          # where a variant's own section comes from when the
    geometric = "paper_vehicle_geometric"       # base scenario lacks it ([geometric] gains, [practical] limits)

    [variant_of]                                # optional: a label in ``variants`` that flies a registered
    geometric_flown = "geometric"               # variant with its own section (variant_sections.<label>)

    [[group]]
    name = "position"
    position_error = { from = 0.01, to = 10.0, count = 13, spacing = "log" }    # m: a grid
    position_direction = { count = 16 }                                         # 16 directions: a grid
    samples = 1                                                                 # draws per grid point

A dimension is a number (fixed), ``{values = [...]}`` or ``{from, to, count, spacing = "log" |
"linear"}`` (a grid: the group flies the Cartesian product of its grids), or ``{from, to,
distribution = "uniform" | "log_uniform"}`` (drawn per flight from the flight's seed).  A
direction is ``{count = N}`` (N near-uniform directions), ``"random"`` or a vector (default: +x,
and the x axis for ``tilt_axis``).  The
dimensions, their units and defaults are :data:`DIMENSIONS`.  The errors are relative to the
reference at t = 0 (see :mod:`.samples`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import ScenarioError, excerpt

__all__ = ["SpecError", "Dimension", "Group", "Spec", "load_spec", "DIMENSIONS", "DIRECTIONS", "VARIANT_SECTION",
           "MAX_FLIGHTS"]

#: scalar dimensions: name -> (unit, lower bound, upper bound, default (None: the scenario's), meaning)
DIMENSIONS = {
    "position_error": ("m", 0.0, 1e3, 0.0, "|p(0) - p_d(0)|"),
    "velocity_error": ("m/s", 0.0, 1e3, 0.0, "|v(0) - v_d(0)|"),
    "tilt_deg": ("deg", 0.0, 180.0, 0.0, "angle of the body z axis from the vertical at t = 0"),
    "yaw_error_deg": ("deg", -180.0, 180.0, 0.0, "yaw at t = 0 minus psi_d(0)"),
    "disturbance_scale": ("", 0.0, 1e3, 1.0, "factor on the scenario's d1, d2, d3"),
    "mass_error_pct": ("%", -90.0, 900.0, 0.0, "the controller's mass = plant mass (1 + pct/100)"),
    "inertia_error_pct": ("%", -90.0, 900.0, 0.0, "the controller's inertia = plant inertia (1 + pct/100)"),
    "noise_p": ("m", 0.0, 1e3, None, "std of the position measurement noise"),
    "noise_v": ("m/s", 0.0, 1e3, None, "std of the velocity measurement noise"),
    "noise_q": ("rad", 0.0, 3.0, None, "std of the attitude measurement noise (rotation angle per axis)"),
    "noise_omega": ("rad/s", 0.0, 1e3, None, "std of the angular-rate measurement noise"),
    "control_rate": ("Hz", 1.0, 1e6, None, "control rate (the integration step is the scenario's, rounded "
                                           "to divide the period)"),
}
#: direction dimensions: name -> (what it orients, whether it is horizontal (an axis in the x-y plane))
DIRECTIONS = {
    "position_direction": ("position_error", False),
    "velocity_direction": ("velocity_error", False),
    "tilt_axis": ("tilt_deg", True),
}
#: the section a variant reads its own values from
VARIANT_SECTION = {"practical": "practical", "geometric": "geometric", "cascaded": "cascaded"}
#: flights of one campaign (samples x variants), a guard against a typo in a count
MAX_FLIGHTS = 1_000_000
#: values of one grid
MAX_GRID = 100_000


class SpecError(ScenarioError):
    """A campaign spec is malformed: the message gives the file, the key and the rule broken."""


@dataclass(frozen=True)
class Dimension:
    """One dimension of a group: ``kind`` "fixed" (``values`` = (v,)), "grid" (``values``) or "random"
    (``low``, ``high``, ``distribution``); directions: "fixed" (a unit vector), "grid" (``count``), "random"."""
    name: str
    kind: str
    values: tuple = ()
    low: float = math.nan
    high: float = math.nan
    distribution: str = ""
    count: int = 0

    def as_dict(self) -> dict:
        d = {"kind": self.kind}
        if self.kind == "random":
            d.update(low=self.low, high=self.high, distribution=self.distribution)
        elif self.count:
            d["count"] = self.count
        else:
            d["values"] = list(self.values)
        return d


@dataclass(frozen=True)
class Group:
    name: str
    samples: int                # draws per grid point
    dims: tuple                 # of Dimension, in the order of DIMENSIONS then DIRECTIONS

    def grid_size(self) -> int:
        n = 1
        for d in self.dims:
            if d.kind == "grid":
                n *= d.count if d.name in DIRECTIONS else len(d.values)
        return n

    @property
    def size(self) -> int:
        return self.grid_size() * self.samples

    def dim(self, name) -> Dimension | None:
        return next((d for d in self.dims if d.name == name), None)


@dataclass(frozen=True)
class Spec:
    file: str
    name: str
    scenario: Path               # resolved path of the base scenario
    scenario_label: str          # as written in the spec
    variants: tuple
    variant_sections: dict       # variant -> resolved path
    seed: int
    duration: float | None
    converged_within: float | None
    converged_below: float
    groups: tuple
    variant_of: dict = None      # label -> registered variant, for a label of ``variants`` that is not one

    def variant(self, label: str) -> str:
        """The registered variant a label of ``variants`` flies (the label itself unless ``[variant_of]`` maps it)."""
        return (self.variant_of or {}).get(label, label)

    @property
    def n_samples(self) -> int:
        return sum(g.size for g in self.groups)

    @property
    def n_flights(self) -> int:
        return self.n_samples * len(self.variants)

    def as_dict(self) -> dict:
        """The spec's values (for the campaign's identity and its report; paths as written)."""
        return {"name": self.name, "scenario": self.scenario_label, "variants": list(self.variants),
                "variant_sections": {k: v.name for k, v in sorted(self.variant_sections.items())},
                **({"variant_of": dict(sorted(self.variant_of.items()))} if self.variant_of else {}),
                "seed": self.seed, "duration": self.duration, "converged_within": self.converged_within,
                "converged_below": self.converged_below,
                "groups": [{"name": g.name, "samples": g.samples, "flights": g.size,
                            "dimensions": {d.name: d.as_dict() for d in g.dims}} for g in self.groups]}


def _cut(key: str, n: int = 40) -> str:
    """A key as written, cut to ``n`` characters (a key of 500 KB is quoted as its start)."""
    key = " ".join(str(key).split())
    return key if len(key) <= n else f"{key[:n]}... ({len(key)} characters)"


def _scenario_path(file: Path, key: str, value) -> Path:
    """A shipped scenario's name, or a path relative to the spec's folder."""
    from ..scenarios import shipped
    if not isinstance(value, str) or not value:
        raise SpecError(file, key, f"must be a shipped scenario's name or a path to a TOML file, got {excerpt(value)}")
    if "/" not in value and not value.endswith(".toml"):
        p = shipped(value)
        if not p.is_file():
            raise SpecError(file, key, f"no shipped scenario {excerpt(value)}; rule: a name of fxtsym/scenarios/*.toml "
                                       f"or a path ending in .toml")
        return p
    p = Path(value)
    if not p.is_absolute():
        p = file.parent / p
    if not p.is_file():
        raise SpecError(file, key, f"{excerpt(value)}: no such file (paths are relative to the spec's folder)")
    return p


def _number(file, key, v, lo=-math.inf, hi=math.inf, *, integer=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpecError(file, key, f"must be a number, got {excerpt(v)}")
    if integer and not isinstance(v, int):
        raise SpecError(file, key, f"must be an integer, got {excerpt(v)}")
    try:
        x = float(v)
    except OverflowError:
        raise SpecError(file, key, f"must be finite, got an integer of {v.bit_length()} bits") from None
    if not math.isfinite(x):
        raise SpecError(file, key, f"must be finite, got {excerpt(v)}")
    if not lo <= x <= hi:
        raise SpecError(file, key, f"must be in [{lo:g}, {hi:g}], got {excerpt(v)}")
    return int(v) if integer else x


def _table(file, key, v, allowed):
    if not isinstance(v, dict):
        raise SpecError(file, key, f"must be a table, got {excerpt(v)}")
    extra = sorted(set(v) - set(allowed))
    if extra:
        raise SpecError(file, f"{key}.{_cut(extra[0])}", f"unknown key (allowed: {', '.join(allowed)})")
    return v


def _scalar_dim(file, key, name, v) -> Dimension:
    unit, lo, hi, _default, _ = DIMENSIONS[name]
    if not isinstance(v, dict):
        return Dimension(name, "fixed", (_number(file, key, v, lo, hi),))
    if "values" in v:
        _table(file, key, v, ("values",))
        vals = v["values"]
        if not isinstance(vals, list) or not vals or len(vals) > MAX_GRID:
            raise SpecError(file, f"{key}.values", f"must be a list of 1 to {MAX_GRID} numbers, got {excerpt(vals)}")
        return Dimension(name, "grid", tuple(_number(file, f"{key}.values[{i}]", x, lo, hi) for i, x in enumerate(vals)))
    if "distribution" in v:
        _table(file, key, v, ("from", "to", "distribution"))
    else:
        _table(file, key, v, ("from", "to", "count", "spacing"))
    for k in ("from", "to"):
        if k not in v:
            raise SpecError(file, f"{key}.{k}", "missing key (a range needs from and to)")
    a = _number(file, f"{key}.from", v["from"], lo, hi)
    b = _number(file, f"{key}.to", v["to"], lo, hi)
    if not b >= a:
        raise SpecError(file, f"{key}.to", f"must be >= from = {a:g}, got {b:g}")
    if "distribution" in v:
        dist = v["distribution"]
        if dist not in ("uniform", "log_uniform"):
            raise SpecError(file, f"{key}.distribution", f"must be 'uniform' or 'log_uniform', got {excerpt(dist)}")
        if dist == "log_uniform" and not a > 0:
            raise SpecError(file, f"{key}.from", f"a log_uniform range needs from > 0, got {a:g}")
        return Dimension(name, "random", low=a, high=b, distribution=dist)
    if "count" not in v:
        raise SpecError(file, f"{key}.count", "missing key (a grid needs count; a random dimension needs distribution)")
    n = _number(file, f"{key}.count", v["count"], 1, MAX_GRID, integer=True)
    spacing = v.get("spacing", "linear")
    if spacing not in ("linear", "log"):
        raise SpecError(file, f"{key}.spacing", f"must be 'linear' or 'log', got {excerpt(spacing)}")
    if spacing == "log" and not a > 0:
        raise SpecError(file, f"{key}.from", f"log spacing needs from > 0, got {a:g}")
    if n == 1:
        vals = (a,)
    elif spacing == "linear":
        vals = tuple(a + (b - a) * i / (n - 1) for i in range(n))
    else:
        la, lb = math.log10(a), math.log10(b)
        vals = tuple(10 ** (la + (lb - la) * i / (n - 1)) for i in range(n))
    if n > 1:
        vals = (a,) + vals[1:-1] + (b,)                 # the end points exactly as written
    return Dimension(name, "grid", vals)


def _direction_dim(file, key, name, v) -> Dimension:
    horizontal = DIRECTIONS[name][1]
    if v == "random":
        return Dimension(name, "random")
    if isinstance(v, dict):
        _table(file, key, v, ("count",))
        if "count" not in v:
            raise SpecError(file, f"{key}.count", "missing key")
        return Dimension(name, "grid", count=_number(file, f"{key}.count", v["count"], 1, MAX_GRID, integer=True))
    n = 2 if horizontal else 3
    if isinstance(v, list) and len(v) == n:
        xs = [_number(file, f"{key}[{i}]", x, -1e6, 1e6) for i, x in enumerate(v)]
        norm = math.sqrt(sum(x * x for x in xs))
        if not norm > 0:
            raise SpecError(file, key, "must be a non-zero vector")
        unit = tuple(x / norm for x in xs) + ((0.0,) if horizontal else ())
        return Dimension(name, "fixed", (unit,))
    what = "an axis [x, y] in the horizontal plane" if horizontal else "a vector [x, y, z]"
    raise SpecError(file, key, f"must be {{count = N}}, 'random' or {what}, got {excerpt(v)}")


def _group(file, i, g) -> Group:
    key = f"group[{i}]"
    allowed = ("name", "samples") + tuple(DIMENSIONS) + tuple(DIRECTIONS)
    _table(file, key, g, allowed)
    name = g.get("name", f"group{i}")
    if not isinstance(name, str) or not name.isidentifier():
        raise SpecError(file, f"{key}.name", f"must be an identifier (letters, digits, _), got {excerpt(name)}")
    samples = _number(file, f"{key}.samples", g.get("samples", 1), 1, MAX_FLIGHTS, integer=True)
    dims = []
    for d in DIMENSIONS:
        if d in g:
            dims.append(_scalar_dim(file, f"{key}.{d}", d, g[d]))
    for d in DIRECTIONS:
        if d in g:
            dims.append(_direction_dim(file, f"{key}.{d}", d, g[d]))
    out = Group(name, samples, tuple(dims))
    if out.size > MAX_FLIGHTS:
        raise SpecError(file, key, f"has {out.size:,} flights; rule: at most {MAX_FLIGHTS:,}")
    return out


_TOP = ("name", "scenario", "variants", "seed", "duration", "converged_within", "converged_below", "variant_sections",
        "variant_of", "group")


def load_spec(path) -> Spec:
    """Read and validate a campaign spec (see the module docstring)."""
    from ..baselines import VARIANTS
    from ..scenarios.loader import read_toml
    file = Path(path)
    data = read_toml(file, SpecError, "campaign spec")
    extra = sorted(set(data) - set(_TOP))
    if extra:
        raise SpecError(file, _cut(extra[0]), f"unknown key (allowed: {', '.join(_TOP)})")
    for k in ("scenario", "variants", "seed", "group"):
        if k not in data:
            raise SpecError(file, k, "missing key")
    name = data.get("name", file.stem)
    if not isinstance(name, str) or not name.isidentifier():
        raise SpecError(file, "name", f"must be an identifier (letters, digits, _), got {excerpt(name)}")
    scenario = _scenario_path(file, "scenario", data["scenario"])
    variants = data["variants"]
    if not isinstance(variants, list) or not variants:
        raise SpecError(file, "variants", f"must be a non-empty list of variants {list(VARIANTS)}, got {excerpt(variants)}")
    labels = data.get("variant_of", {})
    if not isinstance(labels, dict):
        raise SpecError(file, "variant_of", f"must be a table label = variant, got {excerpt(labels)}")
    for k, v in labels.items():
        if not k.isidentifier() or k in VARIANTS:
            raise SpecError(file, f"variant_of.{k}", "a label is an identifier that is not a registered variant")
        if v not in VARIANTS:
            raise SpecError(file, f"variant_of.{k}", f"must be one of {', '.join(VARIANTS)}, got {excerpt(v)}")
        if k not in variants:
            raise SpecError(file, f"variant_of.{k}", f"labels no entry of variants {excerpt(variants)}")
    for i, v in enumerate(variants):
        if v not in VARIANTS and v not in labels:
            raise SpecError(file, f"variants[{i}]", f"must be one of {', '.join(VARIANTS)} or a label of "
                                                     f"[variant_of], got {excerpt(v)}")
    if len(set(variants)) != len(variants):
        raise SpecError(file, "variants", f"lists a variant twice: {excerpt(variants)}")
    with_section = tuple(VARIANT_SECTION) + tuple(k for k, v in labels.items() if v in VARIANT_SECTION)
    secs = _table(file, "variant_sections", data.get("variant_sections", {}), with_section)
    sections = {v: _scenario_path(file, f"variant_sections.{v}", p) for v, p in secs.items()}
    seed = data["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
        raise SpecError(file, "seed", f"must be an integer in [0, 2^63), got {excerpt(seed)}")
    duration = _number(file, "duration", data["duration"], 1e-3, 1e5) if "duration" in data else None
    conv = _number(file, "converged_within", data["converged_within"], 0.0, 1e5) if "converged_within" in data \
        else None
    below = _number(file, "converged_below", data.get("converged_below", 0.05), 1e-6, 1e3)
    if conv is not None and duration is not None and not conv <= duration:
        raise SpecError(file, "converged_within", f"must be <= duration = {duration:g} s, got {conv:g}")
    groups = data["group"]
    if not isinstance(groups, list) or not groups:
        raise SpecError(file, "group", "must be one or more [[group]] tables")
    gs = tuple(_group(file, i, g) for i, g in enumerate(groups))
    names = [g.name for g in gs]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup:
        raise SpecError(file, "group", f"two groups are named {dup!r}; rule: group names are unique")
    spec = Spec(str(file), name, scenario, data["scenario"], tuple(variants), sections, seed, duration, conv, below,
                gs, dict(labels))
    if spec.n_flights > MAX_FLIGHTS:
        raise SpecError(file, "group", f"the campaign has {spec.n_flights:,} flights; rule: at most {MAX_FLIGHTS:,}")
    return spec
