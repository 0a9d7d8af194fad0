"""The paper's claims about Section IV, each measured on a simulated trajectory.

* "trajectory tracking in less than 3 s": ``t_track_1cm``, ``t_track_5cm`` = the time after which
  |e_p| stays below 1 cm (5 cm) until the end of the run (None if it never does);
* "e_v tends to -d1": ``ev_plus_d1_rms`` = RMS of |e_v + d1| over the last 2 s;
* "the attitude subsystem responds faster than the position subsystem": measured by two step
  experiments (:func:`fxtsym.sim.experiments.response_times`); on the scenario run itself the
  attitude error is dominated by the switching of sign(s) (see ``attitude_settle_5pct_s``);
* what a practitioner asks too: peak and RMS thrust and torque, chattering as the total
  variation of the commands per second, and whether any NaN appeared;
* on an airframe with rotors: ``rotor_saturation_fraction`` (the share of control periods in which
  the mixer changed the command to fit the rotors), ``peak_rotor_thrust``; for the practical
  variant ``authority_limited_fraction`` (the share of periods in which its own wrench limit P8
  changed the demand);
* ``ep_rms_after_3s`` (RMS of |e_p| over t in [3, duration]) and ``max_tilt_deg`` (the largest
  angle between the body z axis and the vertical).

The rows of a log are those of :class:`fxtsym.sim.engine.LogLayout` (the generated controller's
command layout, with the mixer's output when the scenario has rotors).
"""
from __future__ import annotations

import math

import numpy as np

from .engine import LogLayout, SimResult

__all__ = ["metrics", "claims_table", "settle_time", "Accumulator", "log_of", "StaysBelow"]


def settle_time(t, err, thr):
    """First time after which err < thr holds until the end; None if the last sample is >= thr."""
    err = np.asarray(err)
    if err.size == 0 or not err[-1] < thr:
        return None
    above = np.flatnonzero(~(err < thr))
    if above.size == 0:
        return float(t[0])
    i = above[-1] + 1
    return float(t[i])


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if np.size(x) else None


def _rows(fields, start):
    out, i = {}, start
    for name, k in fields:
        out[name] = slice(i, i + k)
        i += k
    return out


class _LastAbove:
    """settle_time(t, err, thr) for a fixed thr, fed chunk by chunk: O(1) memory."""

    def __init__(self, thr):
        self.thr, self.any_above, self.t_after, self.pending, self.last_ok, self.t0 = thr, False, None, False, False, None

    def add(self, t, err):
        if not t.size:
            return
        if self.t0 is None:
            self.t0 = float(t[0])
        if self.pending:
            self.t_after, self.pending = float(t[0]), False
        above = np.flatnonzero(~(err < self.thr))
        if above.size:
            self.any_above = True
            j = int(above[-1])
            if j + 1 < t.size:
                self.t_after = float(t[j + 1])
            else:
                self.pending = True
        self.last_ok = bool(err[-1] < self.thr)

    def result(self):
        if self.t0 is None or not self.last_ok:
            return None
        return self.t_after if self.any_above else self.t0


#: :func:`settle_time` for one threshold, fed chunk by chunk (``add(t, err)``, ``result()``)
StaysBelow = _LastAbove


class _RelativeSettle:
    """settle_time(t, err, frac * max(err)) fed chunk by chunk, exactly.

    Keeps the strict suffix maxima of err that are >= frac * (running max): the last sample with
    err >= thr for the final thr is one of them (a later sample >= it would dominate it), and the
    threshold only grows as the max does.  For a tracking error that chatters this stack is short."""

    def __init__(self, frac):
        self.frac = frac
        self.vals = np.zeros(0)
        self.t_next = np.zeros(0)          # t of the sample after each entry (nan: not seen yet)
        self.t0, self.last, self.nan = None, None, False

    def add(self, t, err):
        if not t.size:
            return
        if self.t0 is None:
            self.t0 = float(t[0])
        if np.isnan(err).any():
            self.nan = True
        if self.t_next.size and np.isnan(self.t_next[-1]):
            self.t_next[-1] = t[0]
        # candidates of this chunk: err[j] > max(err[j+1:])
        after = np.empty_like(err)
        after[-1] = -np.inf
        if err.size > 1:
            after[:-1] = np.maximum.accumulate(err[::-1])[::-1][1:]
        cand = np.flatnonzero(err > after)
        cmax = float(err.max()) if err.size else -np.inf
        keep = self.vals > cmax                          # entries not dominated by this chunk
        vals = np.concatenate([self.vals[keep], err[cand]])
        tn = np.empty(cand.size)
        inside = cand + 1 < t.size
        tn[inside] = t[cand[inside] + 1]
        tn[~inside] = np.nan
        t_next = np.concatenate([self.t_next[keep], tn])
        gmax = vals[0] if vals.size else -np.inf
        useful = vals >= self.frac * gmax
        self.vals, self.t_next = vals[useful], t_next[useful]
        self.last = float(err[-1])

    def result(self):
        if self.t0 is None or self.nan or not self.vals.size:
            return None
        gmax = float(self.vals[0])
        if not gmax > 0:
            return None
        thr = self.frac * gmax
        if not self.last < thr:
            return None
        above = int(np.count_nonzero(self.vals >= thr))
        if above == 0:
            return self.t0
        return float(self.t_next[above - 1])


class Accumulator:
    """The metrics of a run, computed on the fly from every control period (full rate), in O(1) memory
    in the duration (a window of the last 2 s is kept for the end-of-run claims).

    ``add(log)`` takes a chunk of a :class:`~fxtsym.sim.engine.Flight` ((NLOG, k) rows);
    :meth:`result` gives the dict of :func:`metrics`.  Feeding the whole run as one chunk or in
    pieces gives the same settle times, maxima and last-2-s values; sums (RMS, total variation)
    agree to rounding (~1e-15 relative)."""

    WINDOW_S = 2.0
    AFTER_S = 3.0                                       # ep_rms_after_3s

    def __init__(self, dt, layout: LogLayout, variant: str = "paper"):
        self.dt, self.lay, self.variant = dt, layout, variant
        sl = layout.slices()
        self.sx, self.scmd, self.sd1 = sl["x"], sl["command"], sl["d1"]
        self.cmd = _rows(layout.command, sl["command"].start)
        self.rot = _rows(layout.rotor, sl["rotor"].start)
        self.n = 0
        self.t_first = self.t_last = None
        self.track = {0.01: _LastAbove(0.01), 0.05: _LastAbove(0.05)}
        self.pos_settle, self.att_settle = _RelativeSettle(0.05), _RelativeSettle(0.05)
        self.att_max = -np.inf
        self.peak_thrust = self.peak_torque = 0.0
        self.min_thrust = np.inf
        self.sum_thrust2 = self.sum_torque2 = 0.0
        self.tv_thrust = self.tv_torque = 0.0
        self.prev_thrust = self.prev_torque = None
        self.finite = True
        self.window_rows = int(math.ceil(self.WINDOW_S / dt)) + 2
        self.window = np.zeros((4, 0))               # t, |e_v + d1|, |e_v|, |e_p|
        self.sum_ep2_after, self.n_after = 0.0, 0
        self.min_cz = np.inf
        self.n_saturated, self.peak_rotor = 0, -np.inf
        self.n_limited = 0

    def add(self, log):
        t = log[0]
        k = t.size
        if not k:
            return
        C = self.cmd
        e_p = log[C["e_p"]].T
        e_v = log[C["e_v"]].T
        q_e = log[C["q_e"]].T
        thrust = log[C["thrust"]][0]
        torque = log[C["torque"]].T
        d1 = log[self.sd1].T
        if self.t_first is None:
            self.t_first = float(t[0])
        self.t_last = float(t[-1])
        self.n += k
        nep = np.linalg.norm(e_p, axis=1)
        for acc in self.track.values():
            acc.add(t, nep)
        att = 2 * np.arcsin(np.clip(np.linalg.norm(q_e[:, 1:4], axis=1), 0, 1))
        self.pos_settle.add(t, nep)
        self.att_settle.add(t, att)
        self.att_max = max(self.att_max, float(att.max()))
        self.peak_thrust = max(self.peak_thrust, float(np.abs(thrust).max()))
        self.min_thrust = min(self.min_thrust, float(thrust.min()))
        self.peak_torque = max(self.peak_torque, float(np.abs(torque).max()))
        tn = np.linalg.norm(torque, axis=1)
        self.sum_thrust2 += float(np.sum(np.square(thrust)))
        self.sum_torque2 += float(np.sum(np.square(tn)))
        th = thrust if self.prev_thrust is None else np.concatenate([[self.prev_thrust], thrust])
        tq = torque if self.prev_torque is None else np.vstack([self.prev_torque, torque])
        self.tv_thrust += float(np.abs(np.diff(th)).sum())
        self.tv_torque += float(np.abs(np.diff(tq, axis=0)).sum())
        self.prev_thrust, self.prev_torque = float(thrust[-1]), torque[-1].copy()
        x = log[self.sx]
        cmd = log[self.scmd]
        self.finite = self.finite and bool(np.all(np.isfinite(x)) and np.all(np.isfinite(cmd)))
        after = t >= self.AFTER_S
        self.sum_ep2_after += float(np.sum(np.square(nep[after])))
        self.n_after += int(np.count_nonzero(after))
        q = x[6:10]
        # z_b . e3 = 1 - 2 (q1^2 + q2^2) for a unit quaternion (scalar first)
        self.min_cz = min(self.min_cz, float(np.min(1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2))))
        if self.rot:
            self.n_saturated += int(np.count_nonzero(log[self.rot["saturated"]][0] > 0.5))
            self.peak_rotor = max(self.peak_rotor, float(log[self.rot["rotor_thrust"]].max()))
        if "demand" in C:
            demand = log[C["demand"]].T
            w = np.column_stack([thrust, torque])
            scale = np.maximum(1.0, np.abs(demand).max(axis=1))
            self.n_limited += int(np.count_nonzero(np.abs(demand - w).max(axis=1) > 1e-9 * scale))
        w = np.vstack([t, np.linalg.norm(e_v + d1, axis=1), np.linalg.norm(e_v, axis=1), nep])
        self.window = np.concatenate([self.window, w], axis=1)[:, -self.window_rows:]

    def result(self, *, diverged=False, message="", wall_s=0.0, backend="", law="", h=None) -> dict:
        has = self.n > 0
        dur = float(self.t_last - self.t_first + self.dt) if has else 0.0
        if has:
            W = self.window
            last = W[0] >= (self.t_last - self.WINDOW_S)
            evd, ev, nep = W[1, last], W[2, last], W[3, last]
        m = {
            "t_track_1cm": self.track[0.01].result(),
            "t_track_5cm": self.track[0.05].result(),
            "ev_plus_d1_rms": _rms(evd) if has else None,
            "ev_rms_last2s": _rms(ev) if has else None,
            "ep_rms_last2s": _rms(nep) if has else None,
            "ep_max_last2s": float(nep.max()) if has else None,
            "position_settle_5pct_s": self.pos_settle.result() if has else None,
            "attitude_settle_5pct_s": self.att_settle.result() if has and self.att_max > 0 else None,
            "attitude_error_max_rad": float(self.att_max) if has else None,
            "peak_thrust": float(self.peak_thrust) if has else None,
            "rms_thrust": float(math.sqrt(self.sum_thrust2 / self.n)) if has else None,
            "min_thrust": float(self.min_thrust) if has else None,
            "peak_torque": float(self.peak_torque) if has else None,
            "rms_torque": float(math.sqrt(self.sum_torque2 / self.n)) if has else None,
            "thrust_tv_per_s": float(self.tv_thrust / dur) if self.n > 1 else None,
            "torque_tv_per_s": float(self.tv_torque / dur) if self.n > 1 else None,
            "ep_rms_after_3s": float(math.sqrt(self.sum_ep2_after / self.n_after)) if self.n_after else None,
            "max_tilt_deg": float(math.degrees(math.acos(max(-1.0, min(1.0, self.min_cz))))) if has else None,
            "rotor_saturation_fraction": (self.n_saturated / self.n) if has and self.rot else None,
            "peak_rotor_thrust": float(self.peak_rotor) if has and self.rot else None,
            "authority_limited_fraction": (self.n_limited / self.n) if has and "demand" in self.cmd else None,
            "variant": self.variant,
            "nan": bool(not self.finite) or diverged,
            "diverged": diverged,
            "message": message,
            "simulated_s": dur,
            "wall_s": wall_s,
            "backend": backend,
            "law": law,
            "control_rate_hz": 1.0 / self.dt,
            "integration_step_s": h,
        }
        return m


def log_of(r: SimResult) -> np.ndarray:
    """The rows of :class:`fxtsym.sim.engine.LogLayout` for a result in memory."""
    x = r.x if r.rotor_state is None else np.column_stack([r.x, r.rotor_state])
    parts = [r.t[None, :], x.T, r.command.T, r.setpoint.T, r.d1.T] + ([r.rotor.T] if r.rotor is not None else [])
    return np.vstack(parts)


def metrics(r: SimResult) -> dict:
    """The paper's claims measured on a whole run in memory (one chunk of :class:`Accumulator`)."""
    acc = Accumulator(r.dt, r.layout, r.variant)
    if r.t.size:
        acc.add(log_of(r))
    return acc.result(diverged=r.diverged, message=r.message, wall_s=r.wall_s, backend=r.backend, law=r.law, h=r.h)


def _fmt(v, unit=""):
    if v is None:
        return "never"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float) and math.isfinite(v):
        return f"{v:.4g}{unit}"
    return str(v)


def claims_table(m: dict) -> str:
    rows = [
        ("Tracking in under 3 s (|e_p| stays < 1 cm after)", _fmt(m["t_track_1cm"], " s"),
         "holds" if m["t_track_1cm"] is not None and m["t_track_1cm"] < 3 else "does not hold"),
        ("Tracking in under 3 s (|e_p| stays < 5 cm after)", _fmt(m["t_track_5cm"], " s"),
         "holds" if m["t_track_5cm"] is not None and m["t_track_5cm"] < 3 else "does not hold"),
        ("e_v tends to -d1: RMS |e_v + d1| over the last 2 s", _fmt(m["ev_plus_d1_rms"], " m/s"),
         f"(RMS |e_v| = {_fmt(m['ev_rms_last2s'], ' m/s')}, |d1| ~ 0.1 m/s)"),
        ("Attitude faster than position (time to 1/e after a 0.1 rad tilt / a 0.1 m offset at hover)",
         f"attitude {_fmt(m.get('attitude_time_constant_s'), ' s')}, "
         f"position {_fmt(m.get('position_time_constant_s'), ' s')}",
         "not measured" if "attitude_time_constant_s" not in m else
         ("holds" if m["attitude_faster"] else "does not hold")),
        ("Peak / RMS thrust", f"{_fmt(m['peak_thrust'], ' N')} / {_fmt(m['rms_thrust'], ' N')}", ""),
        ("Peak / RMS torque", f"{_fmt(m['peak_torque'], ' N m')} / {_fmt(m['rms_torque'], ' N m')}", ""),
        ("Chattering: total variation per second", f"thrust {_fmt(m['thrust_tv_per_s'], ' N/s')}, "
                                                   f"torque {_fmt(m['torque_tv_per_s'], ' N m/s')}", ""),
        ("NaN or divergence", _fmt(m["nan"]), m["message"] or ""),
    ]
    if m.get("rotor_saturation_fraction") is not None:
        rows.insert(-1, ("Rotors: share of periods the mixer clipped / peak rotor thrust",
                         f"{_fmt(m['rotor_saturation_fraction'])} / {_fmt(m['peak_rotor_thrust'], ' N')}", ""))
    if m.get("ep_rms_after_3s") is not None:
        rows.insert(2, ("RMS |e_p| after 3 s / largest tilt", f"{_fmt(m['ep_rms_after_3s'], ' m')} / "
                        f"{_fmt(m['max_tilt_deg'], ' deg')}", ""))
    lines = ["| claim | measured | verdict |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines)
