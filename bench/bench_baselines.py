"""The baselines' targets, measured: one table of every variant on the paper's vehicle with rotors.

    .venv/bin/python bench/bench_baselines.py [--campaign DIR] [--steps N] [--no-m4f]

Columns, per variant (the flight-ready ``practical``, the geometric baseline of [25] as printed
``geometric``, the geometric controller as flown ``geometric_flown``, the PX4-structure ``cascaded``, and
``fixed_time`` when that variant is registered), each through its generated C (the c backend, 500 Hz, rotors
with 20 ms lag, the mixer):

* RMS |e_p| after 3 s started on the reference, with the paper's disturbances and without (scale 0);
* the success rate (converged: |e_p| < 25 cm from t = 8 s on) over the flights of the shipped campaign
  ``campaigns/fixed_time`` (``--campaign`` for another folder holding a ``flights.parquet``), when it flew
  the variant; target for ``cascaded`` and ``geometric_flown``: >= 95 %;
* M4F instructions per step of fxt_quav_step + fxt_quav_mix (QEMU, the same measurement as
  ``codegen/bench.py``; ``--no-m4f`` skips it, and it is skipped when the toolchain is missing).
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

from fxtsym import scenarios as S  # noqa: E402
from fxtsym.baselines import VARIANTS  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402
from fxtsym.sim.artifacts import load_artifacts  # noqa: E402
from fxtsym.sim.engine import simulate  # noqa: E402
from fxtsym.sim.metrics import metrics  # noqa: E402

#: label -> shipped scenario (the variant and its section are the scenario's)
ROWS = {"practical": "paper_vehicle_practical", "geometric": "paper_vehicle_geometric",
        "geometric_flown": "paper_vehicle_geometric_flown", "cascaded": "paper_vehicle_cascaded"}
if "fixed_time" in VARIANTS and S.shipped("paper_vehicle_fixed_time").is_file():
    ROWS["fixed_time"] = "paper_vehicle_fixed_time"
#: the success-rate target of these rows
SUCCESS_TARGET = {"cascaded": 0.95, "geometric_flown": 0.95}


def _codegen_bench():
    spec = importlib.util.spec_from_file_location("codegen_bench", REPO / "codegen" / "bench.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def on_reference(scn):
    """The scenario started on the reference (p = p_d(0), v = v_d(0), level, at rest), as the campaign's rows."""
    import sympy as sp
    p0 = tuple(float(e.subs(S.T, 0)) for e in scn.trajectory.p_d)
    v0 = tuple(float(sp.diff(e, S.T).subs(S.T, 0)) for e in scn.trajectory.p_d)
    return S.replace(scn, initial={"p": p0, "v": v0, "q": (1.0, 0.0, 0.0, 0.0), "omega": (0.0, 0.0, 0.0)})


def rms(name: str, work: Path) -> tuple[list, Path]:
    """RMS |e_p| after 3 s: [on the reference with the scenario's disturbances, without, from the scenario's own
    initial state (0.68 m off) without], and the generated folder."""
    path = S.shipped(name)
    gen = work / name
    generate(gen, path)
    scn, art = S.load(path), load_artifacts(gen)
    out = []
    for s, scale in ((on_reference(scn), 1.0), (on_reference(scn), 0.0), (scn, 0.0)):
        m = metrics(simulate(s, art, backend="c", disturbance_scale=scale))
        out.append(math.inf if m["diverged"] else m["ep_rms_after_3s"])
    return out, gen


def success(campaign: Path) -> dict:
    """{label: (converged, flown)} from a campaign's flights.parquet ({} when there is none)."""
    f = campaign / "flights.parquet"
    if not f.is_file():
        return {}
    import pyarrow.parquet as pq
    t = pq.read_table(f, columns=["variant", "converged", "status"]).to_pydict()
    out = {}
    for v, c, st in zip(t["variant"], t["converged"], t["status"]):
        k, n = out.get(v, (0, 0))
        out[v] = (k + int(bool(c) and st == "ok"), n + 1)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--campaign", type=Path, default=REPO / "campaigns" / "fixed_time",
                    help="campaign folder whose flights.parquet gives the success rates")
    ap.add_argument("--steps", type=int, default=20, help="steps counted on QEMU (default 20)")
    ap.add_argument("--no-m4f", action="store_true", help="skip the Cortex-M4F measurement")
    args = ap.parse_args(argv)
    cb = _codegen_bench()
    from fxtsym.codegen import build as B
    m4f = not args.no_m4f and not B.missing_m4f_tools(True)
    rates = success(args.campaign)
    rows, missed = [], []
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-baselines-") as tmp:
        work = Path(tmp)
        for label, name in ROWS.items():
            (dist, quiet, start), gen = rms(name, work)
            ins = cb.measure_m4f(gen, work / f"m4f_{label}", args.steps, mix=True)["m4f_instructions"] if m4f else None
            k, n = rates.get(label, (None, None))
            rows.append((label, dist, quiet, start, k, n, ins))
            t = SUCCESS_TARGET.get(label)
            if t is not None and n and k / n < t:
                missed.append(f"{label}: success {k}/{n} = {100 * k / n:.1f} % < {100 * t:.0f} %")
    print(f"Baselines on the paper's vehicle with rotors (500 Hz, 20 ms motor lag, the mixer); success rates from "
          f"{args.campaign / 'flights.parquet'}" + ("" if rates else " (missing: not shown)"))
    print(f"  {'variant':<16}{'RMS, disturbances':>19}{'RMS, none':>12}{'none, 0.68 m off':>18}{'success':>18}"
          f"{'M4F instr/step':>16}")
    for label, dist, quiet, start, k, n, ins in rows:
        s = f"{k}/{n} ({100 * k / n:.1f}%)" if n else "-"
        print(f"  {label:<16}{dist * 1e3:>16.3g} mm{quiet * 1e3:>9.3g} mm{start * 1e3:>15.3g} mm{s:>18}"
              f"{(f'{ins:.0f}' if ins is not None else '-'):>16}")
    print("  (RMS |e_p| after 3 s: started on the reference with the paper's disturbances and without, and without "
          "from the paper's initial state p(0) = (0.4, 0.55, 0) m; M4F: fxt_quav_step + fxt_quav_mix, float, QEMU)")
    if not m4f:
        print("  M4F column skipped: " + ("--no-m4f" if args.no_m4f else f"missing {B.missing_m4f_tools(True)}"))
    for t in SUCCESS_TARGET:
        print(f"target: {t} converges in >= {100 * SUCCESS_TARGET[t]:.0f} % of the campaign's flights")
    print("missed: " + ("; ".join(missed) if missed else "none"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
