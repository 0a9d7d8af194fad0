"""The campaign's report: ``report.md`` with its figures, computed from the rows of every flight.

* **Answers** (numbers, computed here from the rows): is the settling time bounded independently
  of the initial condition (for which variant, in which region); where each variant stops
  converging; the variants' tracking error under the paper's disturbances;
* success rate per variant and per region of the sampled space (each sampled dimension of each
  group, in bins: the grid's values, or decades / quintiles of a random dimension) -- a table and
  ``fig_success_<group>.png``;
* ``fig_settling.png``: the settling time (|e_p| < 1 cm for good, and < the convergence threshold)
  against the initial position error, log x, per variant, with the bounds of ``fxtsym verify`` that
  are finite: (24) T_s,max and the practical form of (25) (time to |e_p,i| <= 1 cm); (25) itself is
  infinite (g_inf diverges);
* the region-of-convergence table; the same flights side by side for the variants (a table of
  every grid point of the position group, and ``fig_side_by_side.png``: |e_p|(t) of a few flights,
  flown again here -- they are deterministic -- with each variant);
* ``fig_tracking.png``: RMS |e_p| over the last 2 s per variant, converged flights, per disturbance scale.

The errors are the true ones (plant state minus reference, see :mod:`.flight`).

"Converged" is the spec's criterion (|e_p| < ``converged_below`` from ``converged_within`` on);
"settled" times are the metrics t_track_1cm and t_track_5cm of :mod:`fxtsym.sim.metrics`.
"""
from __future__ import annotations

import math

import numpy as np

from .spec import DIMENSIONS, DIRECTIONS

__all__ = ["write_report", "verify_bounds"]

_COLORS = {"paper": "C3", "practical": "C0", "geometric": "C2", "geometric_flown": "C1", "cascaded": "C4",
           "fixed_time": "C5"}
_MARK = {"paper": "o", "practical": "s", "geometric": "^", "geometric_flown": "v", "cascaded": "D", "fixed_time": "P"}


# ----------------------------------------------------------------------------- numbers

def verify_bounds(prep) -> dict:
    """The settling-time bounds of ``fxtsym verify`` for the campaign's scenario (paper's gains), the practical
    variant's ultimate bounds, and the notes saying what is infinite or where they apply."""
    from .. import scenarios as S
    from ..scenarios.loader import from_dict
    from ..verification import gains as G
    import tomllib
    out = {"notes": []}
    v0 = "paper" if "paper" in prep.texts else next(iter(prep.texts))
    scn = from_dict(tomllib.loads(prep.texts[v0]), f"<{v0}>")
    bounds = G.disturbance_bounds(scn)
    rep = G.scenario_conditions(scn, bounds, a=0.01)
    pos = [(a, b) for a, b in rep.settling if a.startswith("position")]
    t24 = [b.value for _, b in pos if b.id == "(24)"]
    t25 = [b.value for _, b in pos if b.id == "(25)"]
    t25p = [b.value for _, b in pos if b.id == "(25) practical"]
    out["T24"] = max(t24) if t24 and all(map(math.isfinite, t24)) else math.inf
    out["T25"] = max(t25) if t25 else math.inf
    out["T25_practical_1cm"] = max(t25p) if t25p else math.inf
    out["conditions_hold"] = not rep.violated
    if not rep.violated:
        out["notes"].append(f"(24) T_s,max = {out['T24']:.3g} s bounds the time for the sliding variable s to reach 0 "
                            f"(largest axis); (25) is infinite: g_inf of (10) diverges (fxtsym verify's audit), so it "
                            f"is not drawn; the practical form of (25) bounds the time to |e_p,i| <= 1 cm at "
                            f"{out['T25_practical_1cm']:.3g} s. All assume the paper's ideal actuation and e_p' known, "
                            f"and the scenario's disturbances (scale 1).")
    else:
        out["notes"].append("the gain conditions of Theorem 2.1 do not all hold for this scenario ("
                            + "; ".join(f"{a}: {c.id}" for a, c in rep.violated) + "), so (24), (25) give no bound")
    if "practical" in prep.texts:
        from ..verification.certificate import certify_phi
        from ..verification.practical_bounds import practical_guarantees
        sp = from_dict(tomllib.loads(prep.texts["practical"]), "<practical>")
        bp = G.disturbance_bounds(sp)
        pos_ok = bool(certify_phi(sp.position.lambda_x1).positive and certify_phi(sp.attitude.lambda_omega).positive)
        g = practical_guarantees(sp, bp, pos_ok)
        e_m = max(r["e_p_bound_beta_M"] for r in g["axes"])
        e_0 = max(r["e_p_bound_beta_m"] for r in g["axes"])
        out["practical_ep_bound"] = e_m
        out["practical_ep_bound_all_t"] = e_0
        out["practical_region"] = g["region"]
        out["notes"].append(f"practical variant (fxtsym verify): inside its region L ({g['region']}) |e_p,i| is "
                            f"ultimately at most {e_m * 1e3:.3g} mm (beta_M; {e_0 * 1e3:.3g} mm with beta_m), so "
                            f"|e_p| <= {math.sqrt(3) * e_m * 1e3:.3g} mm -- a distance, not a time (drawn in the "
                            f"side-by-side figure): no settling-time bound is claimed for it")
    return out


def _f(v, d=3, unit=""):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{d}g}{unit}"


def _n(x) -> str:
    """A sampled value for the text: whole numbers as they are (1000, not 1e+03), others to 3 digits."""
    x = float(x)
    return str(int(x)) if x == round(x) and abs(x) < 1e6 else f"{x:.3g}"


def _pct(k, n):
    return f"{k}/{n} ({100.0 * k / n:.0f}%)" if n else "-"


def _col(rows, name):
    return np.array([np.nan if r.get(name) is None else float(r[name]) for r in rows], dtype=float)


def _ok(rows):
    return [r for r in rows if r.get("status") == "ok"]


def _varied(group):
    """The scalar dimensions a group samples (grid with > 1 value, or random), in DIMENSIONS order."""
    out = []
    for d in group.dims:
        if d.name in DIMENSIONS and (d.kind == "random" or (d.kind == "grid" and len(d.values) > 1)):
            out.append(d)
    return out


def _bins(dim, values):
    """[(label, lo, hi)] bins of a dimension: the grid's values, or decades / 5 equal bins of a random range."""
    if dim.kind == "grid":
        return [(_n(v), v, v) for v in dim.values]
    lo, hi = dim.low, dim.high
    if dim.distribution == "log_uniform" and hi > lo:
        a, b = math.floor(math.log10(lo) + 1e-12), math.ceil(math.log10(hi) - 1e-12)
        edges = [max(lo, 10.0 ** k) for k in range(a, b + 1)]
        edges = sorted(set([lo] + [e for e in edges if lo < e < hi] + [hi]))
    else:
        edges = list(np.linspace(lo, hi, 6)) if hi > lo else [lo, hi]
    return [(f"{_f(x, 3)}-{_f(y, 3)}", x, y) for x, y in zip(edges[:-1], edges[1:])]


def _in_bin(v, lo, hi, last):
    if lo == hi:
        return abs(v - lo) <= 1e-12 * max(1.0, abs(lo))
    return lo <= v < hi or (last and v == hi)


def _fit_per_decade(r, t):
    """Least-squares slope of t against log10 r, with its standard error; (nan, nan) for < 3 distinct r."""
    ok = np.isfinite(r) & np.isfinite(t) & (r > 0)
    x, y = np.log10(r[ok]), t[ok]
    if np.unique(x).size < 3:
        return math.nan, math.nan
    A = np.column_stack([x, np.ones_like(x)])
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = max(1, x.size - 2)
    s2 = float(np.sum((y - A @ coef) ** 2)) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(math.sqrt(max(cov[0, 0], 0.0)))


def _defaults(prep):
    sim = prep.base.simulation
    d = {k: v[3] for k, v in DIMENSIONS.items()}
    d.update(noise_p=sim.noise.p, noise_v=sim.noise.v, noise_q=sim.noise.q, noise_omega=sim.noise.omega,
             control_rate=sim.control_rate)
    return d


def _only(rows, prep, free):
    """Rows whose scalar inputs other than ``free`` are at their defaults."""
    d = _defaults(prep)
    keep = []
    for r in rows:
        if all(abs(float(r[k]) - float(d[k])) <= 1e-12 * max(1.0, abs(float(d[k]))) for k in DIMENSIONS if k not in free):
            keep.append(r)
    return keep


# ----------------------------------------------------------------------------- figures

class _Figures:
    """pyplot's ``subplots`` and ``close`` on :class:`matplotlib.figure.Figure`: no global backend is chosen (a
    notebook that runs a campaign keeps its own); ``savefig`` draws the PNG with the Agg canvas."""

    @staticmethod
    def subplots(nrows=1, ncols=1, *, figsize=None, **kwargs):
        from matplotlib.figure import Figure
        fig = Figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, **kwargs)

    @staticmethod
    def close(fig):
        """Nothing to release: the figure is not registered with pyplot."""


def _plt():
    return _Figures


def _save(fig, folder, name):
    plt = _plt()
    fig.tight_layout()
    with folder.open(name) as fh:
        fig.savefig(fh, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return name


def _fig_success(folder, prep, rows, group):
    dims = _varied(group)
    if not dims:
        return None
    plt = _plt()
    fig, axs = plt.subplots(1, len(dims), figsize=(4.2 * len(dims), 3.4), squeeze=False)
    g_rows = [r for r in rows if r["group"] == group.name]
    for ax, d in zip(axs[0], dims):
        bins = _bins(d, None)
        xs = np.arange(len(bins))
        for v in prep.spec.variants:
            rv = [r for r in g_rows if r["variant"] == v]
            rate = []
            for k, (_, lo, hi) in enumerate(bins):
                inb = [r for r in rv if _in_bin(float(r[d.name]), lo, hi, k == len(bins) - 1)]
                rate.append(100.0 * sum(bool(r["converged"]) for r in inb) / len(inb) if inb else np.nan)
            ax.plot(xs, rate, marker=_MARK.get(v, "o"), color=_COLORS.get(v), label=v)
        ax.set_xticks(xs)
        ax.set_xticklabels([b[0] for b in bins], rotation=45 if len(bins) > 5 else 0, fontsize=7)
        unit = DIMENSIONS[d.name][0]
        ax.set_xlabel(d.name + (f" ({unit})" if unit else ""))
        ax.set_ylim(-5, 105)
        ax.grid(True, alpha=0.3)
    axs[0][0].set_ylabel("converged (%)")
    axs[0][0].legend(fontsize=8)
    fig.suptitle(f"group {group.name!r}: share of flights converged (|e_p| < {prep.converged_below:g} m from "
                 f"{prep.converged_within:g} s on)", fontsize=9)
    return _save(fig, folder, f"fig_success_{group.name}.png")


def _fig_settling(folder, prep, rows, vb):
    plt = _plt()
    pos = [r for r in _ok(rows) if r["position_error"] > 0]
    if not pos:
        return None
    variants = prep.spec.variants
    dur = prep.duration
    metrics_ = (("t_track_1cm", "1 cm"), ("t_track_converged", f"{prep.converged_below * 100:g} cm"))
    fig, axs = plt.subplots(2, len(variants), figsize=(4.3 * len(variants), 7.2), sharey=True, sharex=True,
                            squeeze=False)
    for row, (col, lab) in enumerate(metrics_):
        for ax, v in zip(axs[row], variants):
            rv = [r for r in pos if r["variant"] == v]
            pure = _only(rv, prep, {"position_error"})
            other = [r for r in rv if r not in pure]
            for sub, alpha, what in ((other, 0.25, "other inputs sampled too"), (pure, 0.9, "position error only")):
                r_, t = _col(sub, "position_error"), _col(sub, col)
                ok = np.isfinite(t)
                if ok.any():
                    ax.semilogx(r_[ok], t[ok], _MARK.get(v, "o"), ms=4, alpha=alpha, color=_COLORS.get(v),
                                label=f"settled ({what})")
                if (~ok).any():
                    ax.semilogx(r_[~ok], np.full(int((~ok).sum()), dur * 1.04), "x", ms=4, alpha=alpha, color="k",
                                label=f"never ({what})")
            if row == 0 and math.isfinite(vb.get("T24", math.inf)):
                ax.axhline(vb["T24"], color="C1", ls="--", lw=1, label=f"(24) T_s,max = {vb['T24']:.3g} s")
            if row == 0 and math.isfinite(vb.get("T25_practical_1cm", math.inf)):
                ax.axhline(vb["T25_practical_1cm"], color="C4", ls=":", lw=1.2,
                           label=f"(25) practical, 1 cm: {vb['T25_practical_1cm']:.3g} s")
            ax.set_title(f"{v}: time to |e_p| < {lab} for good", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=6, loc="upper left")
            if row == 1:
                ax.set_xlabel("initial position error |e_p(0)| (m)")
        axs[row][0].set_ylabel("settling time (s)")
    fig.suptitle("settling time against the initial error (x at the top: never within the flight); (25) is "
                 "infinite (g_inf diverges) and not drawn", fontsize=9)
    return _save(fig, folder, "fig_settling.png")


def _fig_tracking(folder, prep, rows):
    plt = _plt()
    conv = [r for r in rows if r["converged"] and r.get("ep_rms_last2s") is not None]
    if not conv:
        return None
    scales = sorted({float(r["disturbance_scale"]) for r in conv})
    variants = [v for v in prep.spec.variants if any(r["variant"] == v for r in conv)]
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    w = 0.8 / max(1, len(variants))
    for j, v in enumerate(variants):
        data, pos = [], []
        for k, sc in enumerate(scales):
            y = _col([r for r in conv if r["variant"] == v and float(r["disturbance_scale"]) == sc], "ep_rms_last2s")
            if y.size:
                data.append(np.maximum(y, 1e-6))
                pos.append(k + (j - (len(variants) - 1) / 2) * w)
        if data:
            bp = ax.boxplot(data, positions=pos, widths=w * 0.8, whis=(10, 90), showfliers=True, patch_artist=True,
                            flierprops={"markersize": 2, "alpha": 0.4})
            for b in bp["boxes"]:
                b.set_facecolor(_COLORS.get(v, "C7"))
                b.set_alpha(0.5)
            ax.plot([], [], "s", color=_COLORS.get(v, "C7"), label=v)
    ax.set_yscale("log")
    ax.set_xticks(range(len(scales)))
    ax.set_xticklabels([f"{sc:g}" for sc in scales])
    ax.set_xlabel("disturbance scale (1 = the paper's d1, d2, d3)")
    ax.set_ylabel("RMS |e_p| over the last 2 s (m)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("tracking error of the converged flights (box: quartiles, whiskers: 10-90%)", fontsize=9)
    return _save(fig, folder, "fig_tracking.png")


def _side_samples(prep, rows):
    """A few samples to fly again side by side: the smallest and largest position errors of the position
    groups, the largest velocity and tilt errors (pure samples where there are)."""
    picks = []
    samples = {r["index"]: r for r in rows}
    by = sorted(samples.values(), key=lambda r: r["index"])

    def pure_max(dim, want_min=False):
        cand = [r for r in _only(by, prep, {dim}) if float(r[dim]) > 0]
        if not cand:
            return None
        return (min if want_min else max)(cand, key=lambda r: (float(r[dim]), -r["index"]))

    for dim, lo in (("position_error", True), ("position_error", False), ("velocity_error", False),
                    ("tilt_deg", False)):
        r = pure_max(dim, lo)
        if r is not None and r["index"] not in [p["index"] for p in picks]:
            picks.append(r)
    if len(picks) < 4:
        mid = [r for r in _only(by, prep, {"position_error"}) if 0.5 <= float(r["position_error"]) <= 2.0]
        if mid:
            picks.insert(1, mid[0])
    return picks[:5]


def _fig_side_by_side(folder, prep, rows, vb):
    """Fly the picked samples again with every variant (in this process) and draw |e_p|(t)."""
    from pathlib import Path
    from .flight import fly, install_bundle
    from .samples import flight_task
    from .variants import bundle_files, bundle_key
    picks = _side_samples(prep, rows)
    if not picks:
        return None, []
    keys = {}
    for v in prep.spec.variants:
        files = bundle_files(Path(folder.path) / "generated" / v, prep.texts[v])
        keys[v] = bundle_key(files)
        install_bundle(keys[v], files)
    plt = _plt()
    fig, axs = plt.subplots(1, len(picks), figsize=(3.6 * len(picks), 3.4), sharey=True, squeeze=False)
    table = []
    for ax, s in zip(axs[0], picks):
        task = flight_task(s, prep.ref0, prep.duration, prep.converged_below, keep_trajectory=True)
        for v in prep.spec.variants:
            out = fly(keys[v], task)
            if out.get("status") != "ok" or "trajectory" not in out:
                continue
            L = out["trajectory"]
            from ..sim.trajectory import trajectory_columns
            cols = trajectory_columns(out["trajectory_layout"])
            ep = L[[cols.index(f"e_p_{i}") for i in range(3)]]
            ax.semilogy(L[0], np.maximum(np.linalg.norm(ep, axis=0), 1e-5), color=_COLORS.get(v), lw=1, label=v)
        ax.axhline(0.01, color="0.6", lw=0.6, ls=":")
        ax.axhline(prep.converged_below, color="0.6", lw=0.6, ls="--")
        if vb.get("practical_ep_bound") and math.isfinite(vb["practical_ep_bound"]):
            b = math.sqrt(3.0) * vb["practical_ep_bound"]
            ax.axhline(b, color=_COLORS["practical"], lw=0.8, ls="-.",
                       label=f"practical's ultimate bound (fxtsym verify): |e_p| <= {b * 1e3:.3g} mm"
                       if ax is axs[0][0] else None)
        ax.set_title(f"#{s['index']} ({s['group']}): " + _label(s), fontsize=7)
        ax.set_xlabel("t (s)")
        ax.grid(True, which="both", alpha=0.3)
        table.append(s)
    axs[0][0].set_ylabel("|e_p| (m)")
    axs[0][0].set_ylim(1e-4, 1e3)
    axs[0][0].legend(fontsize=7)
    fig.suptitle("the same flights, each variant (dotted: 1 cm; dashed: the convergence threshold; dash-dot: the "
                 "flight-ready variant's ultimate bound inside its region L, sqrt(3) x the per-axis bound)", fontsize=8)
    return _save(fig, folder, "fig_side_by_side.png"), table


def _label(s):
    parts = []
    for k, short, unit in (("position_error", "|e_p0|", "m"), ("velocity_error", "|e_v0|", "m/s"),
                           ("tilt_deg", "tilt", "deg"), ("yaw_error_deg", "yaw", "deg")):
        if float(s[k]):
            parts.append(f"{short} {float(s[k]):.3g} {unit}")
    return ", ".join(parts) or "on the reference"


# ----------------------------------------------------------------------------- the answers

def _thresholds(prep):
    """(column, label) of the settling times, finest first."""
    return (("t_track_1cm", "1 cm"), ("t_track_5cm", "5 cm"),
            ("t_track_converged", f"{prep.converged_below * 100:g} cm (the convergence threshold)"))


def _settling_sentence(v, rv, col, label, dur):
    r_ = _col(rv, "position_error")
    t = _col(rv, col)
    settled = np.isfinite(t)
    rs, ts = r_[settled], t[settled]
    small = rs <= 1.0
    s1, e1 = _fit_per_decade(rs[small], ts[small])
    s2, e2 = _fit_per_decade(rs[~small], ts[~small])
    s_all, e_all = _fit_per_decade(rs, ts)
    by_r = {}
    for x, y in zip(r_, t):
        by_r.setdefault(float(x), []).append(y)
    med = [(x, float(np.median(ys)) if np.all(np.isfinite(ys)) else math.inf) for x, ys in sorted(by_r.items())]
    ok_r = [x for x, m in med if math.isfinite(m)]
    first_fail = next((x for x, ys in sorted(by_r.items()) if not np.all(np.isfinite(ys))), None)
    up = lambda a, e: math.isfinite(a) and a > max(0.05, 2 * e)          # noqa: E731
    fits = [a for a in (s1, s2, s_all) if math.isfinite(a)]
    parts = []
    if ok_r:
        parts.append(f"median {dict(med)[ok_r[0]]:.3g} s at |e_p(0)| = {ok_r[0]:.3g} m")
        if ok_r[-1] != ok_r[0]:
            parts.append(f"{dict(med)[ok_r[-1]]:.3g} s at {ok_r[-1]:.3g} m")
    slope = [f"{a:+.2f} +- {e:.2f} s per decade {where}" for a, e, where in
             ((s1, e1, "up to 1 m"), (s2, e2, "above 1 m")) if math.isfinite(a)]
    if not fits:
        kind, verdict = "unfit", "cannot be fitted against the initial error (fewer than 3 distinct initial errors settle)"
    elif up(s2, e2) or (not math.isfinite(s2) and up(s_all, e_all)):
        kind, verdict = "grows", ("keeps growing with the initial error up to the largest error that settles: no bound "
                                  "independent of the initial condition shows (a fixed-time bound would make it level off)")
    elif up(s1, e1) or up(s_all, e_all):
        kind, verdict = "levels", ("grows with the initial error up to 1 m and levels off above it: consistent with a "
                                   "bound independent of the initial condition over the errors above 1 m that settle")
    else:
        kind, verdict = "flat", "shows no measurable growth with the initial error over the range where it settles"
    tail = (f"; from |e_p(0)| = {first_fail:.3g} m on, some flights never get there within {dur:g} s, so no bound "
            f"holds beyond" if first_fail is not None else "")
    text = (f"time to |e_p| < {label} for good: " + ", ".join(parts) + (f" ({'; '.join(slope)})" if slope else "")
            + f"; it {verdict}; largest {float(np.max(ts)):.3g} s{tail}")
    return text, kind, (first_fail if first_fail is not None else (ok_r[-1] if ok_r else None))


def _settling_answer(prep, rows, vb):
    lines, kinds = [], {}
    dur = prep.duration
    for v in prep.spec.variants:
        rv = _only([r for r in _ok(rows) if r["variant"] == v and r["position_error"] > 0], prep, {"position_error"})
        if not rv:
            continue
        shares = [(c, lab, int(np.isfinite(_col(rv, c)).sum())) for c, lab in _thresholds(prep)]
        use = next(((c, lab, k) for c, lab, k in shares if k * 2 >= len(rv)), None)
        head = f"* **{v}** ({len(rv)} flights, |e_p(0)| {min(r['position_error'] for r in rv):.3g}-" \
               f"{max(r['position_error'] for r in rv):.3g} m): "
        counts = ", ".join(f"{k} settle to {lab.split(' (')[0]}" for c, lab, k in shares)
        if use is None:
            lines.append(head + f"{counts} within {dur:g} s: fewer than half settle even to "
                         f"{prep.converged_below * 100:g} cm, so there is no settling time to bound.")
            kinds[v] = ("none", None, None)
            continue
        text, kind, edge = _settling_sentence(v, rv, use[0], use[1], dur)
        kinds[v] = (kind, use[1].split(" (")[0], edge)
        lines.append(head + counts + "; " + text + ".")
    summary = []
    for v, (kind, lab, edge) in kinds.items():
        if kind == "none":
            summary.append(f"{v}: no (it does not settle)")
        elif kind == "grows":
            summary.append(f"{v}: no (its time to {lab} grows with the initial error"
                           + (f"; not every flight settles from {edge:.3g} m on" if edge is not None else "") + ")")
        elif kind == "levels":
            summary.append(f"{v}: possibly above 1 m (its time to {lab} levels off there)")
        elif kind == "flat" and not lab.startswith("1 cm"):
            summary.append(f"{v}: not shown (it never settles to 1 cm; its time to {lab}, flat in the initial "
                           f"error, is that of its steady tracking error under the disturbances)")
        elif kind == "flat":
            summary.append(f"{v}: yes over the errors that settle (no growth measured, up to {edge:.3g} m)")
        else:
            summary.append(f"{v}: undecided (too few errors settle)")
    if summary:
        lines.insert(0, "* In short -- " + "; ".join(summary) + ".")
    bound = []
    if math.isfinite(vb.get("T24", math.inf)):
        bound.append(f"(24) T_s,max = {vb['T24']:.3g} s")
    if math.isfinite(vb.get("T25_practical_1cm", math.inf)):
        bound.append(f"the practical form of (25) (|e_p,i| <= 1 cm) {vb['T25_practical_1cm']:.3g} s")
    if bound:
        lines.append(f"* For comparison, fxtsym verify's finite bounds: {', '.join(bound)}; (25) itself is infinite "
                     f"(g_inf diverges), and these assume ideal actuation and the scenario's disturbances.")
    return lines


def _limit_of(d, src):
    """One sentence: where flights ``src`` (rows of one variant, one group) stop converging along ``d``."""
    unit = DIMENSIONS[d.name][0]
    u = f" {unit}" if unit else ""
    conv = lambda rs: sum(bool(r["converged"]) for r in rs)         # noqa: E731
    if d.kind == "grid":
        vals = sorted({float(r[d.name]) for r in src})
        at = {x: [r for r in src if float(r[d.name]) == x] for x in vals}
        fails = [x for x in vals if conv(at[x]) < len(at[x])]
        if not fails:
            return f"{d.name}: every flight converges ({_n(vals[0])}-{_n(vals[-1])}{u})"
        if all(conv(at[x]) == 0 for x in vals):
            return f"{d.name}: no flight converges ({_n(vals[0])}-{_n(vals[-1])}{u})"
        ok_runs, run = [], []
        for x in vals:                                   # the ranges of values where every flight converges
            if x in fails:
                if run:
                    ok_runs.append(run)
                run = []
            else:
                run.append(x)
        if run:
            ok_runs.append(run)
        span = ", ".join(_n(r[0]) if len(r) == 1 else f"{_n(r[0])}-{_n(r[-1])}" for r in ok_runs)
        shown = fails if len(fails) <= 4 else fails[:2] + fails[-1:]
        lst = ", ".join(f"{conv(at[x])}/{len(at[x])} at {_n(x)}" for x in shown)
        return (f"{d.name}: every flight converges at {span}{u}" if ok_runs else f"{d.name}: ") + \
            ("; " if ok_runs else "") + f"not all at {len(fails)} value{'s' if len(fails) > 1 else ''}: {lst}" + \
            (" ..." if len(shown) < len(fails) else "") + u
    x = _col(src, d.name)
    ok = np.array([bool(r["converged"]) for r in src])
    if ok.all():
        return f"{d.name}: all {len(src)} random flights converge ({float(x.min()):.3g}-{float(x.max()):.3g}{u})"
    if not ok.any():
        return f"{d.name}: none of {len(src)} random flights converges ({float(x.min()):.3g}-{float(x.max()):.3g}{u})"
    return (f"{d.name}: {int(ok.sum())}/{len(src)} random flights converge; the smallest value among those that "
            f"do not is {float(np.min(x[~ok])):.3g}{u}, the largest among those that do {float(np.max(x[ok])):.3g}{u}")


def _limits_answer(prep, rows):
    lines = []
    for v in prep.spec.variants:
        rv = [r for r in rows if r["variant"] == v and r.get("status") == "ok"]
        pieces = []
        for g in prep.spec.groups:
            g_rows = [r for r in rv if r["group"] == g.name]
            for d in _varied(g):
                pure = _only(g_rows, prep, {d.name})
                src = pure if pure else g_rows
                if src:
                    pieces.append(_limit_of(d, src) + f" (group {g.name}"
                                  + ("" if pure else ", other inputs sampled too") + ")")
        lines.append(f"* **{v}**: " + ("; ".join(pieces) if pieces else "no sampled dimension") + ".")
    return lines


def _tracking_answer(prep, rows):
    lines = []
    nominal = {}
    for v in prep.spec.variants:
        rv = [r for r in _ok(rows) if r["variant"] == v and float(r["disturbance_scale"]) == 1.0]
        conv = [r for r in rv if r["converged"]]
        t5 = _col(rv, "t_track_5cm")
        pure = _only([r for r in _ok(rows) if r["variant"] == v], prep, set())
        nom3, nom2 = _col(pure, "ep_rms_after_3s"), _col(pure, "ep_rms_last2s")
        nominal[v] = float(np.median(nom3)) if np.isfinite(nom3).any() else math.nan
        head = (f"started on the reference ({len(pure)} flight{'s' if len(pure) > 1 else ''}), RMS |e_p| after 3 s "
                f"{_f(float(np.median(nom3)) * 1e3)} mm, over the last 2 s {_f(float(np.median(nom2)) * 1e3)} mm"
                if pure and np.isfinite(nom3).any() else "no flight started on the reference")
        if not conv:
            lines.append(f"* **{v}**: {head}; none of its {len(rv)} flights with the paper's disturbances (scale 1) "
                         f"converges.")
            continue
        y = _col(conv, "ep_rms_last2s")
        lines.append(f"* **{v}**: {head}; over its {len(conv)} converged flights (of {len(rv)}) with the paper's "
                     f"disturbances (scale 1), RMS |e_p| over the last 2 s has median {np.median(y) * 1e3:.3g} mm "
                     f"(90th percentile {np.percentile(y, 90) * 1e3:.3g} mm); {int(np.isfinite(t5).sum())} of "
                     f"{len(rv)} reach and keep |e_p| < 5 cm, {int(np.isfinite(_col(rv, 't_track_1cm')).sum())} "
                     f"< 1 cm.")
    fin = {v: x for v, x in nominal.items() if math.isfinite(x) and x < prep.converged_below}
    if len(fin) > 1:
        best = min(fin, key=fin.get)
        lines.append(f"* Started on the reference, with the scenario's disturbances, RMS |e_p| after 3 s against the "
                     f"best ({best}): " + ", ".join(f"{v} {x / fin[best]:.3g}x" for v, x in fin.items() if v != best)
                     + ".")
    quiet = {}
    for v in prep.spec.variants:
        q = [r for r in _only([r for r in _ok(rows) if r["variant"] == v], prep, {"disturbance_scale"})
             if float(r["disturbance_scale"]) == 0.0 and r["converged"]]
        e = _col(q, "ep_rms_after_3s")
        if np.isfinite(e).any():
            quiet[v] = float(np.median(e[np.isfinite(e)]))
    if len(quiet) > 1:
        best = min(quiet, key=quiet.get)
        lines.append(f"* Started on the reference **without disturbances** (disturbance scale 0), RMS |e_p| after 3 s: "
                     + ", ".join(f"{v} {x * 1e3:.3g} mm" for v, x in quiet.items()) + f"; against the best ({best}): "
                     + ", ".join(f"{v} {x / quiet[best]:.3g}x" for v, x in quiet.items() if v != best) + ".")
        if fin:
            b1 = min(fin, key=fin.get)
            if b1 != best:
                lines.append(f"* So the ranking depends on the condition: {best} tracks best without disturbances, "
                             f"{b1} with the scenario's; the per-group table below (\"Tracking error per group\") "
                             f"gives every other condition.")
    return lines


def _tracking_table(prep, rows):
    """Median RMS |e_p| after 3 s of the converged flights, per group and grid value, variants side by side; the
    lowest of each row in bold, and per group how many rows each variant has the lowest."""
    out = []
    variants = prep.spec.variants
    for g in prep.spec.groups:
        g_rows = [r for r in _ok(rows) if r["group"] == g.name]
        if not g_rows:
            continue
        grid = [d for d in g.dims if d.kind == "grid" and d.name in DIMENSIONS]
        keys = sorted({tuple(float(r[d.name]) for d in grid) for r in g_rows})
        head = ", ".join(d.name for d in grid) if grid else "(random draws)"
        out.append(f"\n**Group `{g.name}`** -- {head}: median RMS |e_p| after 3 s (mm) of the converged flights "
                   f"(converged / flown)\n")
        out.append(f"| {head} | " + " | ".join(variants) + " |")
        out.append("|---|" + "---|" * len(variants))
        wins = {v: 0 for v in variants}
        for key in keys:
            sel = [r for r in g_rows if tuple(float(r[d.name]) for d in grid) == key]
            med, cells = {}, {}
            for v in variants:
                rv = [r for r in sel if r["variant"] == v]
                e = _col([r for r in rv if r["converged"]], "ep_rms_after_3s")
                e = e[np.isfinite(e)]
                if e.size:
                    med[v] = float(np.median(e))
                cells[v] = (f"{med[v] * 1e3:.3g}" if v in med else "-") + \
                    f" ({sum(bool(r['converged']) for r in rv)}/{len(rv)})"
            if med:
                b = min(med, key=med.get)
                wins[b] += 1
                cells[b] = f"**{cells[b]}**"
            out.append(f"| {', '.join(_n(x) for x in key) if key else 'all'} | " + " | ".join(cells[v] for v in variants)
                       + " |")
        out.append("")
        out.append("Lowest median in " + ", ".join(f"{v} {k} of {len(keys)}" for v, k in wins.items() if k)
                   + " rows of this group.")
    return out


# ----------------------------------------------------------------------------- tables

def _roc_table(prep, rows):
    out = []
    for g in prep.spec.groups:
        dims = _varied(g)
        g_rows = [r for r in rows if r["group"] == g.name]
        if not g_rows:
            continue
        out.append(f"\n**Group `{g.name}`** ({g.size} samples x {len(prep.spec.variants)} variants)\n")
        if not dims:
            out.append("| variant | converged | settled to 5 cm | median t_track_1cm (s) |")
            out.append("|---|---|---|---|")
            for v in prep.spec.variants:
                rv = [r for r in g_rows if r["variant"] == v]
                t1 = _col(rv, "t_track_1cm")
                out.append(f"| {v} | {_pct(sum(bool(r['converged']) for r in rv), len(rv))} | "
                           f"{_pct(int(np.isfinite(_col(rv, 't_track_5cm')).sum()), len(rv))} | "
                           f"{_f(float(np.nanmedian(t1)) if np.isfinite(t1).any() else None)} |")
            continue
        for d in dims:
            unit = DIMENSIONS[d.name][0]
            out.append(f"| {d.name}{f' ({unit})' if unit else ''} | "
                       + " | ".join(f"{v}: converged / median, max t_1cm (s)" for v in prep.spec.variants) + " |")
            out.append("|---|" + "---|" * len(prep.spec.variants))
            bins = _bins(d, None)
            for k, (lab, lo, hi) in enumerate(bins):
                cells = []
                if not any(_in_bin(float(r[d.name]), lo, hi, k == len(bins) - 1) for r in g_rows):
                    continue
                for v in prep.spec.variants:
                    inb = [r for r in g_rows if r["variant"] == v and _in_bin(float(r[d.name]), lo, hi, k == len(bins) - 1)]
                    t1 = _col(inb, "t_track_1cm")
                    fin = t1[np.isfinite(t1)]
                    cells.append(f"{_pct(sum(bool(r['converged']) for r in inb), len(inb))} / "
                                 f"{_f(float(np.median(fin)) if fin.size else None)}, {_f(float(fin.max()) if fin.size else None)}")
                out.append(f"| {lab} | " + " | ".join(cells) + " |")
            out.append("")
    return out


def _side_table(prep, rows):
    """Every grid point of the groups that sample position_error, variants side by side."""
    out = []
    g = next((g for g in prep.spec.groups if g.dim("position_error") is not None
              and g.dim("position_error").kind == "grid"), None)
    if g is None:
        return out
    out.append(f"Group `{g.name}`, per initial position error (all its directions): converged, median time to 5 cm "
               f"and to 1 cm, median RMS |e_p| after 3 s.\n")
    out.append("| initial position error (m) | " + " | ".join(prep.spec.variants) + " |")
    out.append("|---|" + "---|" * len(prep.spec.variants))
    for x in g.dim("position_error").values:
        cells = []
        for v in prep.spec.variants:
            rv = [r for r in rows if r["group"] == g.name and r["variant"] == v and float(r["position_error"]) == x]
            t5, t1, e = _col(rv, "t_track_5cm"), _col(rv, "t_track_1cm"), _col(rv, "ep_rms_after_3s")
            med = lambda a: float(np.median(a[np.isfinite(a)])) if np.isfinite(a).any() else None   # noqa: E731
            div = sum(bool(r.get("diverged")) for r in rv)
            cells.append(f"{sum(bool(r['converged']) for r in rv)}/{len(rv)}; {_f(med(t5))} s, {_f(med(t1))} s; "
                         f"{_f(med(e) * 1e3 if med(e) is not None else None)} mm" + (f"; {div} diverged" if div else ""))
        out.append(f"| {_n(x)} | " + " | ".join(cells) + " |")
    return out


# ----------------------------------------------------------------------------- report.md

def write_report(folder, prep, rows) -> dict:
    """Write report.md and the figures into ``folder`` (an OutputFolder); return {"files", "answers", "bounds"}."""
    spec = prep.spec
    vb = verify_bounds(prep)
    files = []
    answers = {"settling": _settling_answer(prep, rows, vb), "limits": _limits_answer(prep, rows),
               "tracking": _tracking_answer(prep, rows)}
    figs = {}
    for g in spec.groups:
        f = _fig_success(folder, prep, rows, g)
        if f:
            figs[f"success_{g.name}"] = f
    figs["settling"] = _fig_settling(folder, prep, rows, vb)
    figs["tracking"] = _fig_tracking(folder, prep, rows)
    try:
        figs["side"], side = _fig_side_by_side(folder, prep, rows, vb)
    except Exception as exc:             # e.g. no compiler on the client of a remote cluster
        figs["side"], side = None, []
        answers.setdefault("notes", []).append(f"the side-by-side figure was not drawn: {type(exc).__name__}: {exc}")
    files += [f for f in figs.values() if f]
    n = len(rows)
    ok = _ok(rows)
    L = [f"# Campaign `{spec.name}`", "",
         f"Made by `fxtsym campaign --spec {spec.file}` (a copy is `spec.toml` in the campaign's folder): base "
         f"scenario `{spec.scenario_label}`, "
         f"variants {', '.join(f'`{v}`' for v in spec.variants)}, seed {spec.seed}, {len(prep.samples)} samples x "
         f"{len(spec.variants)} variants = {n} flights of {prep.duration:g} s ({len(ok)} flown, "
         f"{n - len(ok)} failed to fly). Each variant's scenario is `scenarios/<variant>.toml`, its generated "
         f"controller `generated/<variant>/`; every flight is a row of `flights.parquet`.", "",
         f"*Converged*: |e_p| < {prep.converged_below:g} m from t = {prep.converged_within:g} s (or earlier) to the end, "
         f"without divergence. *Settling time*: `t_track_1cm` (`t_track_5cm`), the time after which |e_p| stays "
         f"below 1 cm (5 cm) until the end. Errors are relative to the reference at t = 0.", "",
         "## Answers", "",
         "**Is the settling time bounded independently of the initial condition?** (flights where only the initial "
         "position error is sampled)", ""]
    L += answers["settling"]
    L += ["", "**Where does each variant stop converging?** (per sampled dimension; flights where only that "
              "dimension differs from the defaults, where there are)", ""]
    L += answers["limits"]
    L += ["", "**How do the variants compare in tracking error, with the paper's disturbances and without?**", ""]
    L += answers["tracking"]
    L += ["", "Bounds of `fxtsym verify` used here:", ""] + [f"* {x}" for x in vb["notes"]]
    for x in answers.get("notes", []):
        L += [f"* {x}"]
    L += ["", "## Success rate per variant and per region", ""]
    L += ["| group | flights per variant | " + " | ".join(spec.variants) + " |",
          "|---|---|" + "---|" * len(spec.variants)]
    for g in spec.groups:
        cells = []
        for v in spec.variants:
            rv = [r for r in rows if r["group"] == g.name and r["variant"] == v]
            cells.append(_pct(sum(bool(r["converged"]) for r in rv), len(rv)))
        L.append(f"| {g.name} | {g.size} | " + " | ".join(cells) + " |")
    tot = [_pct(sum(bool(r["converged"]) for r in rows if r["variant"] == v), sum(1 for r in rows if r["variant"] == v))
           for v in spec.variants]
    L.append("| all | " + str(len(prep.samples)) + " | " + " | ".join(tot) + " |")
    L.append("")
    for g in spec.groups:
        if f"success_{g.name}" in figs:
            L.append(f"![success {g.name}]({figs[f'success_{g.name}']})")
    L += ["", "## Settling time against the initial error", ""]
    if figs["settling"]:
        L.append(f"![settling]({figs['settling']})")
    L += ["", "## Region of convergence", "", "Per group and sampled dimension: flights converged, and the median and "
          "largest settling time to 1 cm of those that settle.", ""]
    L += _roc_table(prep, rows)
    L += ["", "## The same flights side by side", ""]
    L += _side_table(prep, rows)
    if figs.get("side"):
        L += ["", f"![side by side]({figs['side']})", "",
              "Flown again for this figure (deterministic): " + "; ".join(f"#{s['index']}: {_label(s)}" for s in side)
              + "."]
    L += ["", "## Tracking error per group", "", "Every variant on every group (a row: the flights that share the "
          "group's grid values); a variant that tracks best in one row may not in another.", ""]
    L += _tracking_table(prep, rows)
    L += ["", "## Tracking error", ""]
    if figs["tracking"]:
        L.append(f"![tracking]({figs['tracking']})")
    else:
        L.append("No flight converged: no figure.")
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        L += ["", "## Flights that could not be flown", "", "| variant | index | reason |", "|---|---|---|"]
        L += [f"| {r['variant']} | {r['index']} | {str(r.get('failure_reason', ''))[:200]} |" for r in failed[:50]]
    text = "\n".join(L) + "\n"
    folder.write_text("report.md", text)
    files.append("report.md")
    return {"files": files, "answers": answers, "bounds": {k: (v if not isinstance(v, float) or math.isfinite(v)
                                                               else None) for k, v in vb.items()}}
