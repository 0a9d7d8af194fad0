"""The fixed-time variant's targets, measured through generated code; the certified T_max beside them.

    .venv/bin/python bench/bench_fixed_time.py [--out DIR] [--quick]

Every flight is fxtsym's simulator running the generated C (c backend) of ``paper_section4_fixed_time.toml``
(ideal actuation: the wrench applied exactly, the paper's disturbances, the paper's trajectory) or of the paper's
vehicle with rotors (``paper_vehicle_practical.toml`` with ``variant = "fixed_time"``: the flight-ready limits
on top).  The initial state is the reference at t = 0 (position and velocity) plus a position error e0 along a
direction; the settling time to a threshold is the time after which |e_p| stays below it.

1. T_max of Theorem F for the scenario (``fxtsym verify``'s settling certificate, re-checked).
2. Ideal actuation, 10 kHz: the settling time to ``THRESHOLD`` from e0 = 1e-3 .. 10 m and beyond (4 directions);
   every one against T_max; the spread of the settling times from 3 m and from 10 m (target <= 10 %).  The
   paper's law beside it (same scenario, variant "paper").
3. The floor: max |e_p| over the last 2 s of a 6 s flight from 0.1 m at 0.5, 1, 2, 10 kHz, with and without the
   disturbances.
4. The largest initial error from which the loop converges (to the threshold within 6 s, all 4 directions), at
   1 and 10 kHz (a log grid 0.5 .. 100 m).
5. The rotor vehicle: the variant with the flight-ready limits against the flight-ready variant: time to 5 cm and
   RMS |e_p| after 3 s under the paper's disturbances from the shipped initial condition, and from e0 = 0.1 .. 10 m.
6. The rotor vehicle: the region R in which T_max can hold (:mod:`fxtsym.verification.fixed_time_region`, derived from the
   rotors' limits), on the paper's trajectory and on hover; flights from inside and outside it, with and without
   the boundary layer P1.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from fxtsym import scenarios as S
from fxtsym.campaigns.variants import dump_toml
from fxtsym.codegen import generate
from fxtsym.sim.artifacts import load_artifacts
from fxtsym.sim.engine import simulate
from fxtsym.sim.metrics import metrics

IDEAL = S.shipped("paper_section4_fixed_time")
ROTOR = S.shipped("paper_vehicle_practical")
#: m, the settling threshold of the ideal-actuation measurements (above the floor of item 3)
THRESHOLD = 0.01
DIRECTIONS = [np.array(v, float) / np.linalg.norm(v) for v in ((1, 1, 1), (1, -1, 0.5), (-1, 0.3, -1), (0, 1, -1))]


def _variant_file(base: Path, variant: str, name: str, tmp: Path) -> Path:
    d = tomllib.loads(base.read_text())
    d["name"] = name
    d["controller"] = {"variant": variant}
    if variant != "fixed_time":
        d.pop("fixed_time", None)
    p = tmp / f"{name}.toml"
    p.write_text(dump_toml(d))
    return p


def _gen(path: Path, tmp: Path):
    out = tmp / (path.stem + "_gen")
    generate(out, path)
    return S.load(path), load_artifacts(out)


def _start(scn, e0, d):
    p0, v0, _ = (np.array([float(x.subs(S.T, 0)) for x in e]) for e in scn.reference())
    init = dataclasses.replace(scn.initial, p=tuple((p0 + e0 * d).tolist()), v=tuple(v0.tolist()))
    return dataclasses.replace(scn, initial=init)


def _settle(r, thr):
    ep = np.linalg.norm(r.cmd("e_p"), axis=1)
    above = np.nonzero(ep >= thr)[0]
    if r.diverged:
        return math.inf, ep
    if not above.size:
        return 0.0, ep
    k = above[-1] + 1
    return (float(r.t[k]) if k < len(r.t) else math.inf), ep


def _fly(scn, art, e0, d, rate, duration=6.0, ds=1.0):
    sc = dataclasses.replace(_start(scn, e0, d), simulation=dataclasses.replace(scn.simulation, duration=duration))
    return simulate(sc, art, backend="c", control_rate=rate, h=min(1e-4, 1.0 / rate), disturbance_scale=ds)


def certified(scn) -> float:
    from fxtsym.verification.certificate import certify_phi
    from fxtsym.verification.settling_certificate import certify_settling
    from fxtsym.verification.settling_checker import check_settling_certificate
    phi = certify_phi(scn.position.lambda_x1, with_min=False)
    c = certify_settling(scn, phi_cert=phi)
    ok = check_settling_certificate(json.loads(json.dumps(c.to_dict())), json.loads(json.dumps(phi.to_dict())))
    print(f"1. Theorem F, {scn.name}: T_max = {c.T_max:.4g} s (proved: {c.proved}, checker: {'accepted' if ok else 'REJECTED'})")
    return c.T_max


def settling_curve(variants, e0s, rate, T_max, rows):
    print(f"\n2. ideal actuation, {rate:g} Hz: time to |e_p| < {THRESHOLD * 100:g} cm (s), max over {len(DIRECTIONS)} "
          f"directions ('div': diverged or not settled in 6 s); T_max = {T_max:.4g} s")
    print("   e0 (m)   " + "   ".join(f"{v:>12s}" for v in variants))
    curve = {v: {} for v in variants}
    for e0 in e0s:
        cells = []
        for v, (scn, art) in variants.items():
            ts = [_settle(_fly(scn, art, e0, d, rate), THRESHOLD)[0] for d in DIRECTIONS]
            t = max(ts)
            curve[v][e0] = ts
            rows.append(dict(item="settling", variant=v, rate=rate, e0=e0, t_settle=ts, threshold=THRESHOLD,
                             below_T_max=bool(t <= T_max)))
            cells.append(f"{t:12.3f}" if math.isfinite(t) else f"{'div':>12s}")
        print(f"   {e0:<8g} " + "   ".join(cells), flush=True)
    ft = curve["fixed_time"]
    fin = {e: max(t) for e, t in ft.items() if all(math.isfinite(x) for x in t)}
    print(f"   fixed_time: every settling time below T_max for e0 in "
          f"{sorted(e for e, t in fin.items() if t <= T_max)} m; above it or diverged: "
          f"{sorted(e for e in ft if e not in fin or fin[e] > T_max)}")
    if 3.0 in fin and 10.0 in fin:
        print(f"   3 m vs 10 m: {fin[3.0]:.3f} s vs {fin[10.0]:.3f} s, spread {abs(fin[10.0] / fin[3.0] - 1) * 100:.1f} % "
              f"(target <= 10 %)")
    else:
        print("   3 m vs 10 m: not both converged (target not met)")
    return curve


def floors(scn, art, rates, rows):
    print("\n3. the floor: max |e_p| over the last 2 s of 6 s from 0.1 m (direction 1), mm")
    for rate in rates:
        vals = []
        for ds in (1.0, 0.0):
            r = _fly(scn, art, 0.1, DIRECTIONS[0], rate, 6.0, ds)
            ep = np.linalg.norm(r.cmd("e_p"), axis=1)
            f = math.inf if r.diverged else float(ep[r.t >= 4.0].max())
            vals.append(f)
            rows.append(dict(item="floor", rate=rate, disturbance_scale=ds, floor=f))
        print(f"   {rate:>7g} Hz: {vals[0] * 1e3:8.3f} (paper's disturbances)   {vals[1] * 1e3:8.3f} (none)", flush=True)


def largest(scn, art, rates, rows):
    print(f"\n4. largest initial error converging (to {THRESHOLD * 100:g} cm within 6 s, all directions)")
    grid = [0.5 * 10 ** (k / 8) for k in range(0, 18)]
    for rate in rates:
        best, first_fail = None, None
        for e0 in grid:
            ok = all(math.isfinite(_settle(_fly(scn, art, e0, d, rate), THRESHOLD)[0]) for d in DIRECTIONS)
            if ok:
                best = e0
            else:
                first_fail = e0
                break
        rows.append(dict(item="largest", rate=rate, largest=best, first_fail=first_fail))
        print(f"   {rate:>7g} Hz: converges from {best:.3g} m; the next grid value {first_fail:.3g} m fails"
              if first_fail else f"   {rate:>7g} Hz: converges from every value up to {best:.3g} m", flush=True)


def rotor(variants, rows, e0s):
    print("\n5. rotor vehicle (500 Hz, rotors with lag, mixer): time to 5 cm (s) / RMS |e_p| after 3 s (mm)")
    for v, (scn, art) in variants.items():
        m = metrics(simulate(scn, art, backend="c"))
        rows.append(dict(item="rotor", variant=v, e0="shipped", t5=m["t_track_5cm"], rms3=m["ep_rms_after_3s"]))
        print(f"   {v:>11s}, shipped initial condition: {m['t_track_5cm']} / "
              f"{(m['ep_rms_after_3s'] or math.nan) * 1e3:.3f}", flush=True)
    for e0 in e0s:
        cells = []
        for v, (scn, art) in variants.items():
            sc = dataclasses.replace(_start(scn, e0, DIRECTIONS[0]),
                                     simulation=dataclasses.replace(scn.simulation, duration=12.0))
            m = metrics(simulate(sc, art, backend="c"))
            rows.append(dict(item="rotor", variant=v, e0=e0, t5=m["t_track_5cm"], rms3=m["ep_rms_after_3s"],
                             diverged=m["diverged"]))
            cells.append(f"{v}: {m['t_track_5cm']} / {(m['ep_rms_after_3s'] or math.nan) * 1e3:.2f}")
        print(f"   e0 = {e0:g} m: " + ";  ".join(cells), flush=True)


def region_flights(tmp, rows):
    """Item 6: the region R of :func:`fxtsym.verification.fixed_time_region.fixed_time_region`, flown from inside and outside."""
    from fxtsym.quadrotor import controller as C
    from fxtsym.verification.fixed_time_region import fixed_time_region
    print("\n6. rotor vehicle, the region R where T_max can hold (fxtsym verify); max |e_p| after T_max (20 s flights, "
          "e_p'(0) = 0), with the boundary layer P1 (eps 0.1 m/s, flight-ready) and without it (eps 1e-4: sign(s))")
    for label, traj in (("paper's trajectory", None), ("hover", ["0", "0", "1"])):
        d = tomllib.loads(ROTOR.read_text())
        d["controller"], d["name"] = {"variant": "fixed_time"}, "paper_vehicle_fixed_time_region"
        if traj:
            d["trajectory"]["p_d"] = traj
        p = tmp / f"region_{len(rows)}.toml"
        p.write_text(dump_toml(d))
        scn, art = _gen(p, tmp)
        reg = fixed_time_region(scn)
        r = reg["r"]
        T_max = certified(scn)
        print(f"   {label}: {reg['statement']}")
        sig = scn.signals()(np.array([0.0]))
        p0 = np.array([float(x.subs(S.T, 0)) for x in scn.reference()[0]])
        v0 = sig["v_d"][:, 0] - sig["d1"][:, 0]
        for eps in (0.1, 1e-4):
            vals = C.default_params(scn)
            vals["position_boundary"] = [eps]
            P = [x for k, _ in C.layout_for(scn)["params"] for x in vals[k]]
            cells = []
            for e0 in (0.5 * r, r, 10 * r, 100 * r):
                sc = dataclasses.replace(scn, initial=dataclasses.replace(
                    scn.initial, p=tuple(p0 + e0 * DIRECTIONS[0]), v=tuple(v0)),
                    simulation=dataclasses.replace(scn.simulation, duration=20.0))
                res = simulate(sc, art, backend="c", params=P)
                ep = np.linalg.norm(res.cmd("e_p"), axis=1)
                last = math.inf if res.diverged else float(ep[res.t >= T_max].max())
                rows.append(dict(item="region", trajectory=label, r=r, eps=eps, e0_axis=e0 / math.sqrt(3),
                                 inside=bool(e0 / math.sqrt(3) <= r), max_after_T_max=last))
                cells.append(f"|e_i| {e0 / math.sqrt(3) * 1e3:.3g} mm ({'in' if e0 / math.sqrt(3) <= r else 'out'}): "
                             f"{last * 1e3:.2f} mm")
            print(f"      eps = {eps:g}: " + "; ".join(cells), flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--quick", action="store_true", help="fewer initial errors and rates")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="bench_fixed_time_"))
    ideal = {"fixed_time": _gen(IDEAL, tmp),
             "paper": _gen(_variant_file(IDEAL, "paper", "paper_section4_paper", tmp), tmp)}
    rows: list = []
    T_max = certified(ideal["fixed_time"][0])
    e0s = [1e-3, 1e-2, 0.1, 1.0, 3.0, 10.0] if a.quick else [1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 2.0, 3.0, 5.0, 10.0,
                                                             20.0, 30.0]
    settling_curve(ideal, e0s, 10_000.0, T_max, rows)
    scn, art = ideal["fixed_time"]
    floors(scn, art, [500.0, 1000.0, 2000.0, 10_000.0], rows)
    largest(scn, art, [1000.0, 10_000.0], rows)
    rot = {"fixed_time": _gen(_variant_file(ROTOR, "fixed_time", "paper_vehicle_fixed_time", tmp), tmp),
           "practical": _gen(ROTOR, tmp)}
    rotor(rot, rows, [0.1, 0.3, 1.0, 3.0, 10.0] if not a.quick else [0.3, 3.0])
    region_flights(tmp, rows)
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "rows.json").write_text(json.dumps({"T_max": T_max, "threshold": THRESHOLD, "rows": rows}, indent=1,
                                                    default=lambda x: None if not math.isfinite(x) else x) + "\n")


if __name__ == "__main__":
    main()
