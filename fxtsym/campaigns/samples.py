"""The samples of a campaign and each flight's inputs: a function of the spec and the seed only.

Sample ``index`` (0, 1, ... over the groups in the spec's order; within a group the Cartesian
product of its grids in the order of :data:`fxtsym.campaigns.spec.DIMENSIONS`, the first slowest,
then ``samples`` draws per grid point) draws its random dimensions from
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(index,)))`` in that same order, and its
measurement noise is seeded by the 63 bits of ``SeedSequence(seed, spawn_key=(index,)).generate_state``:
neither depends on how many samples there are, on which worker flies them or in which order.
Every variant flies every sample, so the variants are compared on the same flights.

The initial state of a sample is the reference at t = 0 moved by the sampled errors:

* p(0) = p_d(0) + position_error * u, v(0) = v_d(0) + velocity_error * w (u, w unit vectors);
* q(0) = q_z(psi_d(0) + yaw_error) * q_a(tilt): a tilt about the horizontal axis a, then the yaw,
  so the body z axis is tilt_deg from the vertical; omega(0) = 0.

Grid directions are ``{count = N}`` points of a Fibonacci sphere (near-uniform, deterministic);
horizontal axes are N evenly spaced angles; "random" draws uniformly on the sphere (circle).
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from ..core.errors import InputError
from ..scenarios.limits import timing
from .spec import DIMENSIONS, DIRECTIONS, Spec, SpecError

__all__ = ["expand", "flight_rng", "flight_seed", "fibonacci_directions", "horizontal_axes", "initial_state",
           "integration_step", "reference_at_zero", "flight_task", "INPUT_COLUMNS"]

#: columns of a sample, in order (the inputs of a flight's row)
INPUT_COLUMNS = ("index", "group", "rep", "seed", "position_error", "position_dir_x", "position_dir_y",
                 "position_dir_z", "velocity_error", "velocity_dir_x", "velocity_dir_y", "velocity_dir_z",
                 "tilt_deg", "tilt_axis_x", "tilt_axis_y", "yaw_error_deg", "disturbance_scale", "mass_error_pct",
                 "inertia_error_pct", "noise_p", "noise_v", "noise_q", "noise_omega", "control_rate",
                 "integration_step")

_DIR_COLUMNS = {"position_direction": ("position_dir_x", "position_dir_y", "position_dir_z"),
                "velocity_direction": ("velocity_dir_x", "velocity_dir_y", "velocity_dir_z"),
                "tilt_axis": ("tilt_axis_x", "tilt_axis_y")}


def flight_rng(seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def flight_seed(seed: int, index: int) -> int:
    """The seed of a flight's measurement noise (63 bits)."""
    return int(np.random.SeedSequence(seed, spawn_key=(index,)).generate_state(1, np.uint64)[0] >> np.uint64(1))


def fibonacci_directions(n: int) -> np.ndarray:
    """n unit vectors spread near-uniformly on the sphere (the Fibonacci lattice), (n, 3)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def horizontal_axes(n: int) -> np.ndarray:
    """n unit axes in the x-y plane at angles 2 pi k / n, (n, 3)."""
    a = 2.0 * math.pi * np.arange(n) / n
    return np.column_stack([np.cos(a), np.sin(a), np.zeros(n)])


def _grid_values(d):
    if d.name in DIRECTIONS:
        return list(horizontal_axes(d.count) if DIRECTIONS[d.name][1] else fibonacci_directions(d.count))
    return list(d.values)


def _draw(d, rng):
    if d.name in DIRECTIONS:
        if DIRECTIONS[d.name][1]:
            a = rng.uniform(0.0, 2.0 * math.pi)
            return np.array([math.cos(a), math.sin(a), 0.0])
        v = rng.standard_normal(3)
        return v / np.linalg.norm(v)
    if d.distribution == "uniform":
        return float(rng.uniform(d.low, d.high))
    return float(math.exp(rng.uniform(math.log(d.low), math.log(d.high))))


def integration_step(h0: float, rate: float) -> float:
    """The scenario's step h0 rounded so that it divides the control period 1/rate."""
    dt = 1.0 / rate
    return dt / max(1, int(round(dt / h0)))


def expand(spec: Spec, base) -> list[dict]:
    """Every sample of ``spec`` as a dict of :data:`INPUT_COLUMNS` (``base``: the base Scenario, whose
    noise and control rate are the defaults)."""
    sim = base.simulation
    defaults = {"noise_p": sim.noise.p, "noise_v": sim.noise.v, "noise_q": sim.noise.q,
                "noise_omega": sim.noise.omega, "control_rate": sim.control_rate}
    duration = spec.duration if spec.duration is not None else sim.duration
    out, index = [], 0
    order = list(DIMENSIONS) + list(DIRECTIONS)
    for gi, g in enumerate(spec.groups):
        dims = {d.name: d for d in g.dims}
        grids = [n for n in order if n in dims and dims[n].kind == "grid"]
        values = [_grid_values(dims[n]) for n in grids]
        for combo in itertools.product(*values):
            at = dict(zip(grids, combo))
            for rep in range(g.samples):
                rng = flight_rng(spec.seed, index)
                row = {"index": index, "group": g.name, "rep": rep, "seed": flight_seed(spec.seed, index)}
                for name in order:
                    d = dims.get(name)
                    if d is None:
                        val = (defaults[name] if DIMENSIONS[name][3] is None else DIMENSIONS[name][3]) \
                            if name in DIMENSIONS else np.array([1.0, 0.0, 0.0])
                    elif d.kind == "fixed":
                        val = np.array(d.values[0]) if name in DIRECTIONS else d.values[0]
                    elif d.kind == "grid":
                        val = at[name]
                    else:
                        val = _draw(d, rng)
                    if name in DIRECTIONS:
                        for c, x in zip(_DIR_COLUMNS[name], val):
                            row[c] = float(x)
                    else:
                        row[name] = float(val)
                row["integration_step"] = integration_step(sim.integration_step, row["control_rate"])
                out.append(row)
                index += 1
    for rate in sorted({r["control_rate"] for r in out}):
        try:
            timing(duration, rate, integration_step(sim.integration_step, rate))
        except InputError as exc:
            raise SpecError(spec.file, "control_rate", f"{rate:g} Hz with duration {duration:g} s: {exc}") from None
    return out


def _quat_axis(axis, angle):
    h = 0.5 * angle
    return np.array([math.cos(h), *(math.sin(h) * np.asarray(axis, dtype=float))])


def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def reference_at_zero(base) -> dict:
    """p_d(0), v_d(0) and psi_d(0) of a scenario (exact SymPy, evaluated once)."""
    from ..scenarios import T
    p, v, _ = base.reference()
    return {"p": np.array([float(e.subs(T, 0)) for e in p]), "v": np.array([float(e.subs(T, 0)) for e in v]),
            "psi": float(base.trajectory.psi_d.subs(T, 0))}


def initial_state(ref0: dict, s: dict) -> dict:
    """The ``[initial]`` values (p, v, q, omega) of sample ``s`` (module docstring); ``ref0`` from
    :func:`reference_at_zero`."""
    u = np.array([s["position_dir_x"], s["position_dir_y"], s["position_dir_z"]])
    w = np.array([s["velocity_dir_x"], s["velocity_dir_y"], s["velocity_dir_z"]])
    a = np.array([s["tilt_axis_x"], s["tilt_axis_y"], 0.0])
    q = _quat_mul(_quat_axis((0.0, 0.0, 1.0), ref0["psi"] + math.radians(s["yaw_error_deg"])),
                  _quat_axis(a, math.radians(s["tilt_deg"])))
    q = q / np.linalg.norm(q)
    return {"p": tuple(map(float, ref0["p"] + s["position_error"] * u)),
            "v": tuple(map(float, ref0["v"] + s["velocity_error"] * w)),
            "q": tuple(map(float, q)), "omega": (0.0, 0.0, 0.0)}


def flight_task(sample: dict, ref0: dict, duration: float, converged_below: float = 0.05,
                keep_trajectory: bool = False) -> dict:
    """The task dict :func:`fxtsym.campaigns.flight.fly` takes, for one sample."""
    init = initial_state(ref0, sample)
    return {**init, "noise": (sample["noise_p"], sample["noise_v"], sample["noise_q"], sample["noise_omega"],
                              sample["seed"]),
            "mass_factor": 1.0 + sample["mass_error_pct"] / 100.0,
            "inertia_factor": 1.0 + sample["inertia_error_pct"] / 100.0,
            "disturbance_scale": sample["disturbance_scale"], "control_rate": sample["control_rate"],
            "integration_step": sample["integration_step"], "duration": duration, "converged_below": converged_below,
            "keep_trajectory": keep_trajectory, "index": sample["index"]}    # index (and variant): labels only
