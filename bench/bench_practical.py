"""The flight-ready variant's targets, measured; the paper's law on the same airframe beside each figure.

    .venv/bin/python bench/bench_practical.py [--out DIR] [--quick]

Everything runs through generated code (C backend): the practical controller of
``fxtsym/scenarios/paper_vehicle_practical.toml`` (500 Hz, rotors with 20 ms lag, mixer), and the
paper's law generated from the same scenario with ``variant = "paper"`` (same airframe, same rate).

1. Tracking on the shipped scenario: diverged?, time after which |e_p| < 5 cm, RMS |e_p| after 3 s,
   rotor saturation share, thrust total variation per second -- and the ratio of the last to the
   paper's law at 1 kHz on the paper's own scenario (ideal actuation: ``fxtsym simulate``'s default).
   Targets: no divergence, 5 cm within 3 s, RMS <= 5 mm, saturation <= 0.05, TV ratio >= 10.
2. Region of convergence: initial position error 0.01-10 m (8 directions each), velocity error up
   to 10 m/s, tilt up to 150 degrees about x, y and a diagonal, yaw error 180 degrees; every run must
   reach |e_p| < 5 cm.  A table and a log-x plot of the settling time against the initial error.
3. Control rate: 100 Hz to 2 kHz; the lowest rate that meets the tracking target (target <= 250 Hz).

Figures and tables go to --out (default: a new temporary folder, printed).
"""
from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate
from fxtsym.sim.metrics import metrics

SHIPPED = S.shipped("paper_vehicle_practical")
TARGET = {"t5": 3.0, "rms": 0.005, "sat": 0.05, "tv_ratio": 10.0, "rate": 250.0}


def _gen(scn_path: Path, out: Path):
    generate(out, scn_path)
    return load_artifacts(out)


def _paper_on_airframe(tmp: Path) -> Path:
    text = SHIPPED.read_text()
    assert 'variant = "practical"' in text
    p = tmp / "paper_law_on_the_airframe.toml"
    p.write_text(text.replace('variant = "practical"', 'variant = "paper"', 1).replace(
        'name = "paper_vehicle_practical"', 'name = "paper_law_on_the_airframe"', 1))
    return p


def _fly(scn, art, **kw):
    r = simulate(scn, art, backend="c", **kw)
    m = metrics(r)
    m["ep_max"] = float(np.linalg.norm(r.cmd("e_p"), axis=1).max()) if r.t.size else math.nan
    return m


def _meets(m):
    return (not m["diverged"] and m["t_track_5cm"] is not None and m["t_track_5cm"] <= TARGET["t5"]
            and m["ep_rms_after_3s"] is not None and m["ep_rms_after_3s"] <= TARGET["rms"]
            and (m["rotor_saturation_fraction"] or 0.0) <= TARGET["sat"])


def _f(v, d=4):
    if v is None:
        return "never"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{v:.{d}g}"


def _verdict(m):
    if m["diverged"]:
        return "diverged: " + m["message"].split(":")[0]
    if m["t_track_5cm"] is None:
        return f"no convergence (max |e_p| {m['ep_max']:.3g} m)"
    return f"converged, 5 cm after {m['t_track_5cm']:.3g} s"


def tracking(prac, art_p, paper, art_q, paper4, art_4):
    print("\n## 1. Tracking on the shipped scenario (500 Hz, rotors, 20 ms motor lag)\n")
    mp = _fly(prac, art_p)
    mq = _fly(paper, art_q)
    m4 = _fly(paper4, art_4)
    rows = [("practical variant", mp), ("paper's law, same airframe", mq),
            ("paper's law, paper scenario (1 kHz, ideal actuation)", m4)]
    print("| controller | stopped by the divergence guard | converged | 5 cm after (s) | RMS e_p after 3 s (m) | rotor saturation | peak rotor "
          "thrust (N) | thrust TV (N/s) | peak torque (N m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, m in rows:
        print(f"| {name} | {_f(m['diverged'])} | {_verdict(m)} | {_f(m['t_track_5cm'])} | {_f(m['ep_rms_after_3s'])} | "
              f"{_f(m['rotor_saturation_fraction'])} | {_f(m['peak_rotor_thrust'])} | {_f(m['thrust_tv_per_s'])} | "
              f"{_f(m['peak_torque'])} |")
    ratio = m4["thrust_tv_per_s"] / mp["thrust_tv_per_s"]
    print(f"\nthrust TV ratio, paper's law at 1 kHz / practical: {ratio:.1f}x (target >= {TARGET['tv_ratio']:g}x)")
    ok = _meets(mp) and ratio >= TARGET["tv_ratio"]
    print(f"tracking target (no divergence, 5 cm within {TARGET['t5']:g} s, RMS <= {TARGET['rms'] * 1e3:g} mm, "
          f"saturation <= {TARGET['sat']:g}, TV ratio >= {TARGET['tv_ratio']:g}): {'MET' if ok else 'NOT MET'}")
    print(f"paper's law on the same airframe: {_verdict(mq)}")
    return ok


def _cases(quick):
    base = S.load(SHIPPED)
    p0 = np.zeros(3)
    v0 = np.array([0.4 * 2 * math.pi / 3, 0.6 * 2 * math.pi / 6, 0.4 * 0.75])   # v_d(0)
    out = []
    mags = (0.01, 0.1, 1.0, 3.0, 10.0)
    ndir = 3 if quick else 8
    for r in mags:
        for k in range(ndir):
            a = 2 * math.pi * k / 8
            d = np.array([math.cos(a), math.sin(a), 0.5 if k % 2 else -0.5])
            d /= np.linalg.norm(d)
            out.append(("position", r, f"{r:g} m, dir {k}", {"p": tuple(p0 + r * d), "v": tuple(v0)}))
    for v in ((2.0, 5.0, 10.0) if not quick else (10.0,)):
        for name, d in (("+x", (1, 0, 0)), ("-z", (0, 0, -1)), ("+y+z", (0, 1 / math.sqrt(2), 1 / math.sqrt(2)))):
            out.append(("velocity", v, f"{v:g} m/s {name}", {"p": tuple(p0), "v": tuple(v0 + v * np.array(d))}))
    for ang in ((30, 60, 90, 120, 150) if not quick else (150,)):
        for name, ax in (("x", (1, 0, 0)), ("y", (0, 1, 0)), ("xy", (1 / math.sqrt(2), 1 / math.sqrt(2), 0))):
            th = math.radians(ang)
            q = (math.cos(th / 2),) + tuple(math.sin(th / 2) * c for c in ax)
            out.append(("tilt", ang, f"{ang} deg about {name}", {"p": tuple(p0), "v": tuple(v0), "q": q}))
    th = math.radians(180.0)
    out.append(("yaw", 180, "180 deg yaw", {"p": tuple(p0), "v": tuple(v0), "q": (math.cos(th / 2), 0.0, 0.0,
                                                                                   math.sin(th / 2))}))
    return base, out


def region(art_p, art_q, out: Path, quick):
    print("\n## 2. Region of convergence (20 s flights; target: every run reaches |e_p| < 5 cm)\n")
    base, cases = _cases(quick)
    scn_q = S.load(_PAPER_PATH)
    print("| kind | initial error | practical: 5 cm after (s) | practical: max tilt (deg) | paper's law, same airframe |")
    print("|---|---|---|---|---|")
    rows, all_ok = [], True
    for kind, mag, label, init in cases:
        s = S.replace(base, initial=init, simulation={"duration": 20.0})
        sq = S.replace(scn_q, initial=init, simulation={"duration": 20.0})
        m = _fly(s, art_p)
        mq = _fly(sq, art_q)
        ok = not m["diverged"] and m["t_track_5cm"] is not None
        all_ok &= ok
        rows.append((kind, mag, m["t_track_5cm"], mq))
        print(f"| {kind} | {label} | {_f(m['t_track_5cm'])} | {_f(m['max_tilt_deg'], 3)} | {_verdict(mq)} |", flush=True)
    print(f"\nregion-of-convergence target (every run converges): {'MET' if all_ok else 'NOT MET'}")
    _plot(rows, out / "practical_settling_vs_initial_error.png")
    return all_ok


def _plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.8), sharey=True)
    for a, kind, unit in zip(ax, ("position", "velocity", "tilt"), ("m", "m/s", "deg")):
        xs = [r[1] for r in rows if r[0] == kind and r[2] is not None]
        ys = [r[2] for r in rows if r[0] == kind and r[2] is not None]
        a.semilogx(xs, ys, "o", label="practical")
        paper_ok = [(r[1], r[3]["t_track_5cm"]) for r in rows if r[0] == kind and r[3]["t_track_5cm"] is not None]
        if paper_ok:
            a.semilogx(*zip(*paper_ok), "x", label="paper's law (converged runs)")
        a.set_xlabel(f"initial {kind} error ({unit})")
        a.grid(True, which="both", alpha=0.3)
    ax[0].set_ylabel("time to |e_p| < 5 cm for good (s)")
    ax[0].legend(fontsize=8)
    fig.suptitle("Practical variant: settling time against the initial error (paper's law on the same airframe: x)")
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    print(f"plot: {path}")


def rates(art_p, art_q):
    print("\n## 3. Control rate (tracking target at each rate)\n")
    prac = S.load(SHIPPED)
    paper = S.load(_PAPER_PATH)
    print("| rate (Hz) | practical meets target | 5 cm after (s) | RMS after 3 s (m) | paper's law, same airframe |")
    print("|---|---|---|---|---|")
    lowest = None
    for rate in (100.0, 125.0, 150.0, 200.0, 250.0, 500.0, 1000.0, 2000.0):
        period = 1.0 / rate
        h = period / max(1, round(period / 1e-4))
        m = _fly(prac, art_p, control_rate=rate, h=h)
        mq = _fly(paper, art_q, control_rate=rate, h=h)
        ok = _meets(m)
        if ok and lowest is None:
            lowest = rate
        print(f"| {rate:g} | {'yes' if ok else 'no'} | {_f(m['t_track_5cm'])} | {_f(m['ep_rms_after_3s'])} | "
              f"{_verdict(mq)} |", flush=True)
    print(f"\nlowest rate meeting the tracking target: {lowest:g} Hz (target <= {TARGET['rate']:g} Hz): "
          f"{'MET' if lowest is not None and lowest <= TARGET['rate'] else 'NOT MET'}")
    return lowest is not None and lowest <= TARGET["rate"]


_PAPER_PATH = None


def main(argv=None):
    global _PAPER_PATH
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="folder for the figures (default: a new temporary folder)")
    ap.add_argument("--quick", action="store_true", help="fewer region-of-convergence cases")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="fxtsym-bench-practical-"))
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-") as td:
        td = Path(td)
        _PAPER_PATH = _paper_on_airframe(td)
        art_p = _gen(SHIPPED, td / "practical")
        art_q = _gen(_PAPER_PATH, td / "paper_airframe")
        art_4 = _gen(S.default_path(), td / "paper")
        ok1 = tracking(S.load(SHIPPED), art_p, S.load(_PAPER_PATH), art_q, S.load(), art_4)
        ok2 = region(art_p, art_q, out, a.quick)
        ok3 = rates(art_p, art_q)
    print(f"\nall targets met: {ok1 and ok2 and ok3} ({time.perf_counter() - t0:.0f} s; figures in {out})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
