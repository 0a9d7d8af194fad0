"""Does ``fxtsym verify``'s flight prediction agree with flights?

    nice -n 10 .venv/bin/python bench/bench_flight_prediction.py [--quick] [--out DIR]

For each airframe below and every (motor lag, control rate) of the grid (lags 5-150 ms, rates
50-2000 Hz), the script

1. predicts: :func:`fxtsym.verification.flight_margin.predict_model` (the hover loop linearised, ZOH, rotor lag;
   stable when its spectral radius is below 1);
2. flies the same scenario in fxtsym's own simulator (the generated C, the ``c`` backend; rotors with
   the first-order lag, the mixer): hover at the origin, no disturbance, no noise, for :data:`DURATION` s,
   from two initial perturbations: **small** (1 mm along x, y and z, a 1 mrad tilt about x: what the
   linearisation is about) and **large** (5 cm, 50 mrad: beyond the linear region of the saturations P1,
   P7, P9, to show where the linear prediction stops);
3. classifies the flight: **converged** when it does not diverge, max |e_p| over the last :data:`WINDOW` s
   is at most the initial |e_p|, and it is below half of max |e_p| over [:data:`MID`, :data:`MID` +
   :data:`WINDOW`] s (still decaying) or below the floor max(1e-6 m, 2 L dt^2) that the differentiator's
   discrete-time chattering leaves (Levant: accuracy O(L dt^2); measured 1.5e-8 m at 500 Hz, 3e-5 m at
   50 Hz); otherwise **not converged** (diverged, growing, wandering, or a limit cycle: the same
   amplitude in both windows);

and prints a table per airframe and perturbation, the disagreements, and the agreement percentage
(prediction stable == flight converged) for each perturbation.  Target: >= 95% (on the small one,
the prediction's claim; the large one is reported beside it).  For the large perturbation a second
prediction is scored too: the linear one *and* the describing-function estimate of
:mod:`fxtsym.verification.flight_margin` (converges when stable and the flight's initial max |s_omega,i| is
below ``limit_cycle_s_omega``, the amplitude above which P9's saturation may hold a limit cycle).

Airframes (the practical variant, ``paper_vehicle_practical.toml``'s gains):

* ``paper vehicle``: the shipped practical scenario (4.34 kg, '+', gamma = 15 rad/s);
* ``crazyflie g15``: RotorPy's Crazyflie (``vehicle_from_quad_params``; 30 g, 'x', thrust/weight 1.9),
  thrust_headroom 0.05 as in ``examples/rotorpy_hummingbird.py``, the paper's gamma = 15 rad/s;
* ``crazyflie g5``: the same with gamma = 5 rad/s.

The controller of each airframe is generated once (the lag is the plant's and the rate the step's
dt, neither a generated constant).  ``--quick``: three lags and three rates (a smoke run).
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fxtsym import scenarios as S
from fxtsym.codegen import generate
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate
from fxtsym.verification.flight_margin import limit_cycle_amplitude, predict_model, reaching_gain_margin
from fxtsym.verification.linearise import hover_model

LAGS_MS = (5.0, 10.0, 20.0, 35.0, 50.0, 72.0, 100.0, 150.0)
RATES_HZ = (50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0)
QUICK_LAGS_MS = (10.0, 72.0, 150.0)
QUICK_RATES_HZ = (50.0, 500.0, 2000.0)
DURATION = 12.0          # s
WINDOW = 2.0             # s, the end of the flight that is judged
MID = 4.0                # s, start of the window the end is compared with
FLOOR_M = 1e-6           # m, the smallest floor (see the docstring)
TARGET = 0.95
#: initial perturbations: (offset along x, y, z in m, tilt about x in rad)
PERTURBATIONS = {"small": (0.001, 0.001), "large": (0.05, 0.05)}
H = 1e-4                 # s, RK4 step (divides every period of the grid)


def _airframes(tmp: Path) -> list:
    """(label, scenario file) of each airframe, written into tmp."""
    base = S.shipped("paper_vehicle_practical")
    out = [("paper vehicle", base)]
    from rotorpy.vehicles.crazyflie_params import quad_params

    from fxtsym.integrations.rotorpy import replace_vehicle, vehicle_from_quad_params
    text = base.read_text()
    assert "thrust_headroom = 0.2 " in text and "gamma = 15.0 " in text
    cf = vehicle_from_quad_params(quad_params)["vehicle"]
    cf_text = replace_vehicle(text.replace("thrust_headroom = 0.2 ", "thrust_headroom = 0.05 "), cf, name="crazyflie_g15")
    for label, gamma in (("crazyflie g15", None), ("crazyflie g5", 5.0)):
        t = cf_text if gamma is None else cf_text.replace("gamma = 15.0 ", f"gamma = {gamma!r} ").replace(
            'name = "crazyflie_g15"', 'name = "crazyflie_g5"')
        p = tmp / (label.replace(" ", "_") + ".toml")
        p.write_text(t)
        out.append((label, p))
    return out


def _hover(scn, lag, perturbation):
    """The flight scenario: hover at the origin from the offset, no disturbance, the given motor lag."""
    import sympy as sp
    Z = (sp.Integer(0),) * 3
    rot = scn.vehicle.rotors
    import dataclasses
    rotors = dataclasses.replace(rot, time_constant=lag)
    off, th = PERTURBATIONS[perturbation]
    return S.replace(scn, vehicle={"rotors": rotors},
                     trajectory={"p_d": Z, "psi_d": sp.Integer(0)}, disturbances={"d1": Z, "d2": Z, "d3": Z},
                     initial={"p": (off, off, off), "v": (0.0, 0.0, 0.0), "omega": (0.0, 0.0, 0.0),
                              "q": (math.cos(th / 2), math.sin(th / 2), 0.0, 0.0)})


def fly(scn, art, rate) -> dict:
    """One flight; returns converged (bool), max |e_p| (m) over the last and the middle window, and why."""
    r = simulate(scn, art, backend="c", duration=DURATION, control_rate=rate, h=H)
    if r.diverged or r.t.size == 0:
        return {"converged": False, "ep_end": math.inf, "ep_mid": math.nan, "s_omega0": math.nan,
                "why": r.message.split(":")[0] or "diverged"}
    ep = np.linalg.norm(r.cmd("e_p"), axis=1)
    s0 = float(np.abs(r.cmd("s_omega")[0]).max())
    e = float(ep[r.t >= r.t[-1] - WINDOW].max())
    mid = float(ep[(r.t >= MID) & (r.t < MID + WINDOW)].max())
    dt = 1.0 / rate
    floor = max(FLOOR_M, 2 * scn.differentiator.L * dt * dt)
    ok = e <= ep[0] and (e < floor or e < 0.5 * mid)
    return {"converged": ok, "ep_end": e, "ep_mid": mid, "s_omega0": s0,
            "why": f"max |e_p| {mid:.3g} m over [{MID:g}, {MID + WINDOW:g}] s, {e:.3g} m over the last {WINDOW:g} s"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="three lags x three rates")
    ap.add_argument("--out", type=Path, default=None, help="folder for the generated controllers (default: temporary)")
    args = ap.parse_args(argv)
    lags = QUICK_LAGS_MS if args.quick else LAGS_MS
    rates = QUICK_RATES_HZ if args.quick else RATES_HZ
    t_start = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory(prefix="fxtsym-flight-prediction-") as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        for label, path in _airframes(work):
            scn = S.load(path)
            gen = work / ("gen_" + label.replace(" ", "_"))
            generate(gen, path, force=True)
            art = load_artifacts(gen)
            model = hover_model(scn)
            preds = {(lag_ms, rate): model.loop(rate, lag_ms / 1e3).spectral_radius() for lag_ms in lags for rate in rates}
            pr = scn.practical
            a_star = {key: limit_cycle_amplitude(reaching_gain_margin(model, key[1], key[0] / 1e3), pr.attitude_s_linear,
                                                 pr.attitude_s_margin) for key in preds}
            for pert in PERTURBATIONS:
                print(f"\n{label} ({scn.vehicle.mass:g} kg, gamma {scn.attitude.gamma:g} rad/s), {pert} perturbation: "
                      f"predicted / flight  (S stable, U unstable; lower case = disagree; ok converged, no not)")
                print("  lag ms  " + "".join(f"{r:>9g}" for r in rates))
                for lag_ms in lags:
                    cells = []
                    for rate in rates:
                        rho = preds[(lag_ms, rate)]
                        pred = rho < 1.0
                        fl = fly(_hover(scn, lag_ms / 1e3, pert), art, rate)
                        agree = pred == fl["converged"]
                        a = a_star[(lag_ms, rate)]
                        pred_df = pred and fl["s_omega0"] < a
                        rows.append({"airframe": label, "perturbation": pert, "lag_ms": lag_ms, "rate_hz": rate,
                                     "rho": rho, "predicted": pred, **fl, "agree": agree, "a_star": a,
                                     "predicted_df": pred_df, "agree_df": pred_df == fl["converged"]})
                        mark = ("S" if pred else "U") if agree else ("s" if pred else "u")
                        cells.append(f"{mark}:{'ok' if fl['converged'] else 'no'}".rjust(9))
                    print(f"  {lag_ms:6g}  " + "".join(cells), flush=True)
            p = predict_model(model)
            print(f"  margins at the scenario's own {p.control_rate:g} Hz / {p.time_constant * 1e3:g} ms: largest stable "
                  f"lag {p.largest_stable_lag * 1e3:.4g} ms, lowest stable rate {p.lowest_stable_rate:.4g} Hz; "
                  f"warnings: {list(p.warnings) or 'none'}")
    print("\ndisagreements:" if not all(r["agree"] for r in rows) else "\ndisagreements: none")
    for r in rows:
        if not r["agree"]:
            print(f"  {r['airframe']}, {r['perturbation']}, {r['lag_ms']:g} ms, {r['rate_hz']:g} Hz: predicted "
                  f"{'stable' if r['predicted'] else 'unstable'} (rho = {r['rho']:.5f}), flight "
                  f"{'converged' if r['converged'] else 'did not converge'} ({r['why']})")
    print(f"\ncriterion: converged = no divergence, max |e_p| over the last {WINDOW:g} s of {DURATION:g} s at most the "
          f"initial |e_p| and below half its max over [{MID:g}, {MID + WINDOW:g}] s or below max({FLOOR_M:g} m, 2 L dt^2)")
    for pert, (off, th) in PERTURBATIONS.items():
        sel = [r for r in rows if r["perturbation"] == pert]
        n, k = len(sel), sum(r["agree"] for r in sel)
        conv = sum(r["converged"] for r in sel)
        stable = sum(r["predicted"] for r in sel)
        verdict = ("met" if k / n >= TARGET else "NOT met") if pert == "small" else "reported, no target"
        print(f"{pert} perturbation ({off * 100:g} cm, {th * 1e3:g} mrad): {n} flights, {stable} predicted stable, {conv} "
              f"converged; agreement {k}/{n} = {100 * k / n:.1f}%  (target >= {100 * TARGET:.0f}%: {verdict})")
    sel = [r for r in rows if r["perturbation"] == "large"]
    n, k = len(sel), sum(r["agree_df"] for r in sel)
    print(f"large perturbation, linear prediction and the describing-function threshold of |s_omega|: agreement "
          f"{k}/{n} = {100 * k / n:.1f}%; disagreements:")
    for r in sel:
        if not r["agree_df"]:
            print(f"  {r['airframe']}, {r['lag_ms']:g} ms, {r['rate_hz']:g} Hz: initial max |s_omega| "
                  f"{r['s_omega0']:.3g} rad/s, threshold {r['a_star']:.3g} rad/s, rho {r['rho']:.5f}: predicted "
                  f"{'converges' if r['predicted_df'] else 'does not'}, flight {'converged' if r['converged'] else 'did not'}")
    print(f"[{time.perf_counter() - t_start:.0f} s]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
