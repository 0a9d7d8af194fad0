"""The mixer's cost on the Cortex-M4F (issue 18): instructions per call of fxt_quav_mix, float build at -Os on
QEMU, on the recorded closed-loop flight of codegen/bench (replayed), for the shipped practical scenario
('+', four rotors) and, with --geometries, a hexacopter and a stretched X.

    .venv/bin/python bench/bench_mixer.py [--steps N] [--geometries]

The mixer's cost is (step + mix) - (step alone), both counted by codegen/bench.py's harness (one QEMU log line
per executed instruction between two markers, minus the empty harness).  Also printed: how many of the
replayed commands took the mixer's fast path (feasible as they are) -- the flight is a hover-like recording,
so mostly; a saturated command runs the priority stages too.  To measure the mixer before issue 18, run this
script with PYTHONPATH pointing at a checkout of that revision (``git archive <rev> | tar -x -C DIR``):
only the '+' scenario exists there.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "codegen"))

import bench as CB  # noqa: E402  (codegen/bench.py)

from fxtsym import scenarios as S  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402

PLUS = 'layout = "+"                             # choice: the paper\'s [25] flies a \'+\' quadrotor\narm = 0.315'


def _scenarios(tmp: Path, geometries: bool) -> dict:
    out = {"plus (shipped practical)": S.shipped("paper_vehicle_practical")}
    if not geometries:
        return out
    text = S.shipped("paper_vehicle_practical").read_text()
    hexa = [[round(0.4 * math.cos(math.radians(60 * i)), 12), round(0.4 * math.sin(math.radians(60 * i)), 12)]
            for i in range(6)]
    for name, pos, spin in (("hexa", hexa, [1, -1, 1, -1, 1, -1]),
                            ("stretched_x", [[0.25, 0.20], [-0.15, 0.20], [-0.15, -0.20], [0.25, -0.20]],
                             [1, -1, 1, -1])):
        p = tmp / f"{name}.toml"
        p.write_text(text.replace(PLUS, f"positions = {pos!r}").replace("spin = [1, -1, 1, -1]", f"spin = {spin!r}")
                     .replace('name = "paper_vehicle_practical"', f'name = "{name}"'))
        out[name] = p
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--geometries", action="store_true", help="also a hexacopter and a stretched X")
    a = ap.parse_args(argv)
    print("fxt_quav_mix on the Cortex-M4F (float, -Os, QEMU): instructions per call")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for label, path in _scenarios(tmp, a.geometries).items():
            gen = tmp / f"gen_{abs(hash(label))}"
            generate(gen, path)
            step, _, _ = CB.m4f_instructions(gen, tmp / f"w0_{gen.name}", a.steps, mix=False)
            both, per_fn, _ = CB.m4f_instructions(gen, tmp / f"w1_{gen.name}", a.steps, mix=True)
            mixfns = {k: round(v, 1) for k, v in sorted(per_fn.items(), key=lambda kv: -kv[1]) if "mix" in k}
            print(f"  {label:26s} step {step:7.1f}   step + mix {both:7.1f}   mix {both - step:7.1f}   "
                  f"(in functions named *mix*: {mixfns})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
