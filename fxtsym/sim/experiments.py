"""Experiments around the main run: RK4 step halving, response times, and the designer's sweeps.

* :func:`step_halving`: the same run with h/2; the difference estimates the integration error
  (``fxtsym simulate`` computes the same figures while streaming, :mod:`fxtsym.sim.run`).
* :func:`response_times`: two step experiments without disturbances (a 0.1 rad tilt at hover, and
  a 0.1 m position offset at hover), each measured by the time its error first falls to 1/e of
  its initial value.  The paper's "the attitude subsystem responds faster than the position
  subsystem" is then a comparison of two measured numbers.
* :func:`run_sweeps`: the control rate (100 Hz to 10 kHz; the lowest rate that stays bounded and
  tracks), the values the paper leaves open (beta_m, beta_M, the differentiator) and the printed
  (44) against the law derived from (20).
"""
from __future__ import annotations

import json
import math

import numpy as np
import sympy as sp

from .. import scenarios as S
from .engine import simulate
from .figures import new_figure
from .metrics import metrics

__all__ = ["step_halving", "response_times", "run_sweeps", "RATES"]

RATES = (100.0, 200.0, 250.0, 500.0, 750.0, 1000.0, 2000.0, 5000.0, 10000.0)


def step_halving(scn, art, backend, r) -> dict:
    """Rerun with h/2 at the same control rate; the largest differences at the control instants."""
    r2 = simulate(scn, art, backend=backend, h=r.h / 2, duration=r.t.size * r.dt)
    n = min(r.t.size, r2.t.size)
    dp = np.abs(r.x[:n, 0:3] - r2.x[:n, 0:3]).max() if n else math.nan
    dq = np.abs(r.x[:n, 6:10] - r2.x[:n, 6:10]).max() if n else math.nan
    dw = np.abs(r.x[:n, 10:13] - r2.x[:n, 10:13]).max() if n else math.nan
    # over the first 0.1 s, before sign switching amplifies round-off-size differences
    k = min(n, int(round(0.1 / r.dt)))
    dp01 = np.abs(r.x[:k, 0:3] - r2.x[:k, 0:3]).max() if k else math.nan
    return {"h": r.h, "h_half": r2.h, "max_position_diff_m": float(dp), "max_quaternion_diff": float(dq),
            "max_omega_diff_rad_s": float(dw), "max_position_diff_first_0.1s_m": float(dp01)}


def _quiet(scn):
    Z = (sp.Integer(0),) * 3
    return S.replace(scn, trajectory={"p_d": Z, "psi_d": sp.Integer(0)}, disturbances={"d1": Z, "d2": Z, "d3": Z})


def _t_inv_e(t, e):
    i = np.flatnonzero(e <= e[0] / math.e)
    return float(t[i[0]]) if i.size else None


def response_times(scn, art, backend) -> dict:
    q = _quiet(scn)
    th = 0.1
    att = S.replace(q, initial={"p": (0.0, 0.0, 0.0), "v": (0.0, 0.0, 0.0), "omega": (0.0, 0.0, 0.0),
                                "q": (math.cos(th / 2), math.sin(th / 2), 0.0, 0.0)})
    pos = S.replace(q, initial={"p": (0.1, 0.0, 0.0), "v": (0.0, 0.0, 0.0), "omega": (0.0, 0.0, 0.0),
                                "q": (1.0, 0.0, 0.0, 0.0)})
    ra = simulate(att, art, backend=backend, duration=2.0)
    qe = ra.cmd("q_e")
    a = 2 * np.arcsin(np.clip(np.linalg.norm(qe[:, 1:4], axis=1), 0, 1))
    rp = simulate(pos, art, backend=backend, duration=3.0)
    ep = np.linalg.norm(rp.cmd("e_p"), axis=1)
    ta, tp = _t_inv_e(ra.t, a), _t_inv_e(rp.t, ep)
    return {"attitude_time_constant_s": ta, "position_time_constant_s": tp,
            "attitude_faster": bool(ta is not None and tp is not None and ta < tp),
            "response_experiment": "0.1 rad tilt and 0.1 m offset at hover, no disturbances; time to 1/e"}


def _row(label, m):
    return {"case": label, "diverged": m["diverged"], "t_track_1cm": m["t_track_1cm"], "t_track_5cm": m["t_track_5cm"],
            "ep_max_last2s": m["ep_max_last2s"], "ev_plus_d1_rms": m["ev_plus_d1_rms"], "peak_torque": m["peak_torque"],
            "rms_torque": m["rms_torque"], "torque_tv_per_s": m["torque_tv_per_s"], "peak_thrust": m["peak_thrust"],
            "wall_s": m["wall_s"]}


def _tracks(m):
    return (not m["diverged"]) and m["ep_max_last2s"] is not None and m["ep_max_last2s"] < 0.05


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    return str(v)


def _table(rows, keys):
    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    out += ["| " + " | ".join(_fmt(r.get(k)) for k in keys) + " |" for r in rows]
    return "\n".join(out)


def _h_for(rate, h0):
    dt = 1.0 / rate
    return dt / max(1, math.ceil(dt / h0 - 1e-9))


def rate_sweep(scn, art, backend, rates=RATES):
    rows = []
    for rate in rates:
        r = simulate(scn, art, backend=backend, control_rate=rate, h=_h_for(rate, scn.simulation.integration_step))
        m = metrics(r)
        row = _row(f"{rate:g} Hz", m)
        row.update(rate_hz=rate, tracks=_tracks(m), message=m["message"])
        rows.append(row)
    ok = [r["rate_hz"] for r in rows if r["tracks"]]
    # lowest rate from which every higher swept rate also tracks
    lowest = None
    for r in reversed(rows):
        if r["tracks"]:
            lowest = r["rate_hz"]
        else:
            break
    return {"rows": rows, "lowest_tracking_rate_hz": lowest, "tracking_rates_hz": ok,
            "criterion": "not diverged and max |e_p| over the last 2 s < 5 cm"}


def _variants(scn):
    pg, dg = scn.position, scn.differentiator
    out = []
    for bm in (0.5, 2.0):
        if bm < pg.beta_M:
            out.append((f"beta_m = {bm:g}", S.replace(scn, position={"beta_m": bm})))
    for bM in (2.0, 5.0):
        if bM > pg.beta_m:
            out.append((f"beta_M = {bM:g}", S.replace(scn, position={"beta_M": bM})))
    for lb in (0.5, 10.0):
        out.append((f"lambda_beta = {lb:g}", S.replace(scn, position={"lambda_beta": lb})))
    for L in (0.3, 10.0):
        out.append((f"{dg.kind}, L = {L:g}", S.replace(scn, differentiator={"L": L})))
    for L in (10.0, 30.0, 100.0):
        out.append((f"levant (plain), L = {L:g}", S.replace(scn, differentiator={"kind": "levant", "L": L})))
    for c in (0.0, 50.0):
        out.append((f"omega_d_dot_cutoff = {c:g}", S.replace(scn, attitude={"omega_d_dot_cutoff": c})))
    return out


def parameter_sweep(scn, art, backend):
    rows = [_row("default", metrics(simulate(scn, art, backend=backend)))]
    for label, v in _variants(scn):
        rows.append(_row(label, metrics(simulate(v, art, backend=backend))))
    return {"rows": rows}


def law_sweep(scn, art):
    missing = [law for law in ("derived", "paper44") if not art.casadi_path(art.step_name(law)).is_file()]
    if missing:
        return {"rows": [], "note": f"no step kernel for law {missing[0]!r} in the generated folder"}
    rows = []
    for law in ("derived", "paper44"):
        rows.append(_row(law, metrics(simulate(scn, art, backend="casadi", law=law))))
    return {"rows": rows, "note": "casadi backend (the C API is built with the scenario's law only)"}


def _plot(rows, xkey, ykeys, folder, name, xlabel, logx=False):
    fig, ax = new_figure(len(ykeys), 1, figsize=(7, 2.2 * len(ykeys)), sharex=True)
    ax = np.atleast_1d(ax)
    xs = [r[xkey] for r in rows]
    for a, k in zip(ax, ykeys):
        ys = [r[k] if r[k] is not None else np.nan for r in rows]
        if isinstance(xs[0], str):
            a.bar(range(len(xs)), ys)
            a.set_xticks(range(len(xs)), xs, rotation=60, ha="right", fontsize=7)
        else:
            a.plot(xs, ys, "o-")
            if logx:
                a.set_xscale("log")
        a.set_ylabel(k, fontsize=8)
        a.grid(True, alpha=0.3)
    ax[-1].set_xlabel(xlabel)
    fig.tight_layout()
    with folder.open(name) as fh:
        fig.savefig(fh, format="png", dpi=100, metadata={"Software": None})


def run_sweeps(scn, art, backend, out) -> dict:
    """The sweeps; their files go into ``out``, an :class:`~fxtsym.core.files.OutputFolder`."""
    res = {"rate": rate_sweep(scn, art, backend), "parameters": parameter_sweep(scn, art, backend),
           "law": law_sweep(scn, art)}
    keys = ["case", "diverged", "t_track_1cm", "t_track_5cm", "ep_max_last2s", "ev_plus_d1_rms", "peak_torque",
            "rms_torque", "torque_tv_per_s"]
    md = ["# Sweeps", "", "## Control rate", "",
          f"Criterion: {res['rate']['criterion']}. Lowest rate from which every higher swept rate tracks: "
          f"**{_fmt(res['rate']['lowest_tracking_rate_hz'])} Hz**.", "",
          _table(res["rate"]["rows"], keys + ["tracks"]), "",
          "## Values the paper leaves open (one at a time from the scenario)", "",
          _table(res["parameters"]["rows"], keys), "",
          "## (44) as printed against the law derived from (20)", "",
          res["law"].get("note", ""), "", _table(res["law"]["rows"], keys) if res["law"]["rows"] else ""]
    out.write_text("sweeps.md", "\n".join(md) + "\n")
    out.write_text("sweeps.json", json.dumps(res, indent=2, sort_keys=True, default=float) + "\n")
    _plot(res["rate"]["rows"], "rate_hz", ["ep_max_last2s", "rms_torque", "torque_tv_per_s"],
          out, "sweep_rate.png", "control rate (Hz)", logx=True)
    _plot(res["parameters"]["rows"], "case", ["t_track_1cm", "ev_plus_d1_rms", "rms_torque"],
          out, "sweep_parameters.png", "")
    if res["law"]["rows"]:
        _plot(res["law"]["rows"], "case", ["t_track_1cm", "ep_max_last2s", "rms_torque"], out, "sweep_law.png", "")
    return {"lowest_tracking_rate_hz": res["rate"]["lowest_tracking_rate_hz"], "files": ["sweeps.md", "sweeps.json"]}
