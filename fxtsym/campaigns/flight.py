"""One flight of a campaign, as a worker runs it: the task function :func:`fly` (no Dask in here).

A worker gets the files of each variant (its *bundle*: the scenario and the generated C, see
:mod:`.variants`) once, through :func:`install_bundle` (called by the worker plugin of
:mod:`.runner`, also on a worker that replaces a dead one), and keeps per process what does not
change between flights: the scenario, the generated controller and -- inside
:mod:`fxtsym.sim.cbackend` -- the compiled C loop.  A flight then only builds its initial state,
noise, controller parameters and disturbance scale, and streams the loop through the metrics
(:class:`fxtsym.sim.metrics.Accumulator`), fed the true tracking errors (plant state minus reference,
identical to the controller's e_p, e_v without measurement noise); nothing is written on the worker.

:func:`fly` never raises for a flight that cannot be flown: it returns a row with ``status =
"failed"`` and the reason, so that one bad flight is one row, not a lost campaign.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["fly", "install_bundle", "remove_bundle", "OUTCOME_KEYS", "METRIC_KEYS", "trajectory_stride"]

#: metrics of :class:`fxtsym.sim.metrics.Accumulator` kept in a campaign's rows
METRIC_KEYS = ("t_track_1cm", "t_track_5cm", "ep_rms_after_3s", "ep_rms_last2s", "ev_plus_d1_rms", "peak_thrust",
               "peak_torque", "rotor_saturation_fraction", "authority_limited_fraction", "max_tilt_deg", "simulated_s")
#: every key of the outcome a flight returns
OUTCOME_KEYS = ("status", "failure_reason", "diverged", "diverged_at", "diverge_message") + METRIC_KEYS + (
    "t_track_converged", "ep_max", "ep_final")

#: control periods per call of the C loop (a 10 s flight at 1 kHz in one call: the per-chunk work of the
#: metrics in NumPy is paid once, not five times)
CHUNK = 10_000
#: bundle key -> folder holding its files, in this process
_BUNDLES: dict = {}
#: bundle key -> _Context, in this process
_CONTEXTS: dict = {}


def install_bundle(key: str, files: dict, root=None) -> Path:
    """Write a bundle's files ({relative path: bytes}) into a private folder under ``root`` (default: the
    system's temporary folder) once per process; return the folder."""
    have = _BUNDLES.get(key)
    if have is not None and have.is_dir():
        return have
    base = Path(root) if root is not None else Path(tempfile.gettempdir())
    base.mkdir(parents=True, exist_ok=True)
    folder = Path(tempfile.mkdtemp(prefix=f"fxtsym-bundle-{key[:12]}-", dir=base))   # mode 0700
    for rel, data in files.items():
        parts = Path(rel).parts
        if not parts or Path(rel).is_absolute() or any(x in ("", ".", "..") for x in parts):
            raise ValueError(f"bundle file name {rel!r}; rule: a relative path inside the bundle")
        p = folder.joinpath(*parts)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    _BUNDLES[key] = folder
    return folder


def remove_bundle(key: str):
    folder = _BUNDLES.pop(key, None)
    _CONTEXTS.pop(key, None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)


@dataclass
class _Context:
    scn: object
    art: object
    params: np.ndarray
    mass: slice
    inertia: slice


def _context(key: str) -> _Context:
    ctx = _CONTEXTS.get(key)
    if ctx is not None:
        return ctx
    folder = _BUNDLES.get(key)
    if folder is None:
        raise RuntimeError(f"the campaign's files (bundle {key[:12]}) are not on this worker (pid {os.getpid()}); "
                           f"the worker plugin of fxtsym campaign did not run here")
    from .. import scenarios as S
    from ..baselines import controller_for
    from ..sim.artifacts import load_artifacts
    scn = S.load(folder / "scenario.toml")
    art = load_artifacts(folder / "generated")
    offsets, i = {}, 0
    for name, k in art.fields("params"):
        offsets[name] = slice(i, i + k)
        i += k
    ctx = _Context(scn, art, np.array(controller_for(scn).params_vector(scn), dtype=float),
                   offsets["mass"], offsets["inertia"])
    _CONTEXTS[key] = ctx
    return ctx


def trajectory_stride(control_rate: float, log_rate: float = 100.0) -> int:
    from ..scenarios.limits import log_stride
    return log_stride(control_rate, log_rate)


def fly(key: str, task: dict) -> dict:
    """Fly one task (a dict: the initial state ``p, v, q, omega``, ``noise`` (p, v, q, omega, seed),
    ``mass_factor``, ``inertia_factor``, ``disturbance_scale``, ``control_rate``, ``integration_step``,
    ``duration``, ``converged_below``, ``keep_trajectory``) with the variant of bundle ``key``; return the outcome
    (:data:`OUTCOME_KEYS`, plus ``trajectory`` (rows at 100 Hz) when ``keep_trajectory``)."""
    try:
        return _fly(_context(key), task)
    except KeyboardInterrupt:
        raise
    except Exception as exc:          # one row with the reason, not a lost campaign
        return {"status": "failed", "failure_reason": f"{type(exc).__name__}: {exc}"[:1000]}


def _fly(ctx: _Context, t: dict) -> dict:
    from .. import scenarios as S
    from ..scenarios.model import Noise
    from ..sim.engine import Flight
    from ..sim.metrics import Accumulator, StaysBelow
    np_, nv, nq, nw, seed = t["noise"]
    scn = S.replace(ctx.scn, initial={"p": tuple(t["p"]), "v": tuple(t["v"]), "q": tuple(t["q"]),
                                      "omega": tuple(t["omega"])},
                    simulation={"noise": Noise(p=np_, v=nv, q=nq, omega=nw, seed=int(seed))})
    P = ctx.params.copy()
    P[ctx.mass] *= t["mass_factor"]
    P[ctx.inertia] *= t["inertia_factor"]
    fl = Flight(scn, ctx.art, backend="c", duration=t["duration"], control_rate=t["control_rate"],
                h=t["integration_step"], params=P, disturbance_scale=t["disturbance_scale"], chunk=CHUNK)
    acc = Accumulator(fl.dt, fl.layout, fl.variant)
    below = StaysBelow(t["converged_below"])
    ep_rows, ev_rows = acc.cmd["e_p"], acc.cmd["e_v"]
    sl = fl.layout.slices()
    x0, s0 = sl["x"].start, sl["setpoint"].start
    sp = {}
    for name, k in ctx.art.fields("setpoint"):
        sp[name] = slice(s0, s0 + k)
        s0 += k
    ep_max, ep_final = 0.0, None
    stride = trajectory_stride(1.0 / fl.dt) if t.get("keep_trajectory") else 0
    kept, seen = [], 0
    for log, _status in fl:
        if stride:
            kept.append(log[:, (-seen) % stride::stride].copy())
            seen += log.shape[1]
        # the outcome is measured on the true errors, plant state minus reference (the controller's e_p, e_v
        # are the same without measurement noise, bit for bit; with noise they are the measured ones)
        log[ep_rows] = log[x0:x0 + 3] - log[sp["p_d"]]
        log[ev_rows] = log[x0 + 3:x0 + 6] - log[sp["v_d"]]
        acc.add(log)
        nep = np.linalg.norm(log[ep_rows], axis=0)
        below.add(log[0], nep)
        if nep.size:
            ep_max = max(ep_max, float(np.nanmax(nep)) if np.isfinite(nep).any() else ep_max)
            ep_final = float(nep[-1])
    if fl.interrupted:
        raise KeyboardInterrupt
    m = acc.result(diverged=fl.diverged, message=fl.message, backend="c", law=fl.law, h=fl.h)
    out = {"status": "ok", "failure_reason": "", "diverged": bool(fl.diverged),
           "diverged_at": fl.done * fl.dt if fl.diverged else None, "diverge_message": fl.message}
    out.update({k: m.get(k) for k in METRIC_KEYS})
    out["t_track_converged"] = below.result()
    out["ep_max"] = ep_max if fl.done else None
    out["ep_final"] = ep_final
    if stride:
        out["trajectory"] = np.concatenate(kept, axis=1) if kept else np.zeros((fl.layout.width, 0))
        out["trajectory_layout"] = fl.layout
    return out
