#!/usr/bin/env python3
"""Benchmark of the generated controller step.

    python codegen/bench.py [--gen DIR] [--fresh] [--steps N] [--json FILE]

Prints
  * ns per fxt_quav_step on the host, double and float (gcc -O2, best of 7 rounds);
  * instructions per step of the Cortex-M4F float build, counted by QEMU mps2-an386 with one
    instruction per translation block and ``-d exec,nochain`` (one log line per executed
    instruction), between two marker calls around N steps, minus the same harness with 0
    steps, divided by N; plus which functions the instructions are spent in;
  * .text of the float library for the M4F (our two objects, and what linking
    fxt_quav_init + fxt_quav_step adds to a program, libm included);
  * stack: the -fstack-usage frames of fxt_quav_step and the kernel, and the high-water mark
    of one step measured on QEMU by painting the stack;
and compares each with its target.  Exit status 0 even when a target is missed (the report
says so); 1 if something could not be measured.
"""
from __future__ import annotations

import argparse
import collections
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from fxtsym.codegen import build as B  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402

TARGETS = {"host_double_ns": 1000.0, "m4f_instructions": 10000, "m4f_text_bytes": 24 * 1024,
           "m4f_stack_bytes": 1024}


def host_ns(gen: Path, precision: str, work: Path, steps: int) -> float:
    exe = B.compile_host(gen, precision, work / f"bench_host_{precision}", main=HERE / "bench" / "bench_host.c",
                         extra=["-I" + str(HERE / "bench")])
    out = subprocess.run([str(exe), str(steps)], capture_output=True, text=True, check=True).stdout
    return float(re.search(r"ns_per_step ([0-9.]+)", out).group(1))


def count_between_markers(log: Path):
    """(instructions between the marker calls, Counter of function names)."""
    inside, n, per = False, 0, collections.Counter()
    with open(log, "r", errors="replace") as fh:
        for line in fh:
            if not line.startswith("Trace"):
                continue
            name = line.rsplit("] ", 1)[-1].strip()
            if not inside:
                if name == "fxt_bench_mark_begin":
                    inside = True
                continue
            if name == "fxt_bench_mark_end":
                break
            n += 1
            per[name] += 1
    return n, per


def m4f_instructions(gen: Path, work: Path, steps: int):
    elf = B.compile_m4f(gen, work / "bench_m4f.elf", main=HERE / "bench" / "bench_m4f.c",
                        extra=["-I" + str(HERE / "bench")])
    counts = {}
    stack = None
    for n in (0, steps):
        log = work / f"qemu_exec_{n}.log"
        out = B.run_qemu(elf, [str(n)], log=log, timeout=1200)
        m = re.search(r"stack_bytes (\d+)", out)
        stack = int(m.group(1)) if m else None
        if "status 0" not in out:
            raise RuntimeError(f"M4F bench reported a failure:\n{out}")
        counts[n] = count_between_markers(log)
        log.unlink()
    per_step = (counts[steps][0] - counts[0][0]) / steps
    return per_step, counts[steps][1], stack


def m4f_text(gen: Path, work: Path):
    objs = B.compile_m4f_objects(gen, work / "m4f_objs")
    ext = B.check_single_precision(objs)
    size = subprocess.run(["arm-none-eabi-size", *map(str, objs)], capture_output=True, text=True,
                          check=True).stdout
    lib_text = sum(int(line.split()[0]) for line in size.splitlines()[1:])
    # what fxt_quav_init + fxt_quav_step add to a program (libm included), gc-sections
    src = work / "size_main.c"
    src.write_text('#include <string.h>\n#include "fxt.h"\nint main(void)\n{\n#ifdef FXT_CALL\n'
                   '    fxt_quav_params p; fxt_quav_state x; fxt_quav_setpoint r; '
                   'fxt_quav_measurement y; fxt_quav_command u;\n'
                   '    memset(&r, 0, sizeof r); memset(&y, 0, sizeof y);\n'
                   '    fxt_quav_init(&p, &x);\n    return fxt_quav_step(&p, &x, &r, &y, 0.001F, &u);\n'
                   '#else\n    return 0;\n#endif\n}\n')
    texts = {}
    for call in (False, True):
        elf = B.compile_m4f(gen, work / f"size_{call}.elf", main=src, extra=["-DFXT_CALL"] if call else [])
        out = subprocess.run(["arm-none-eabi-size", str(elf)], capture_output=True, text=True, check=True).stdout
        texts[call] = int(out.splitlines()[1].split()[0])
    stack_frames = {}
    for su in (work / "m4f_objs").glob("*.su"):
        for line in su.read_text().splitlines():
            loc, nbytes, _kind = line.rsplit("\t", 2)
            stack_frames[loc.rsplit(":", 1)[-1]] = int(nbytes)
    return lib_text, texts[True] - texts[False], stack_frames, ext


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gen", type=Path, default=HERE.parent / "generated", help="generated folder (default: repo's)")
    ap.add_argument("--fresh", action="store_true", help="generate into a temporary folder first")
    ap.add_argument("--steps", type=int, default=20, help="steps counted on QEMU (default 20)")
    ap.add_argument("--host-steps", type=int, default=200000)
    ap.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)

    res = {}
    ok = True
    with tempfile.TemporaryDirectory(prefix="fxt-bench-") as tmp:
        work = Path(tmp)
        gen = args.gen
        if args.fresh:
            gen = work / "generated"
            generate(gen)
        for prec in ("double", "float"):
            res[f"host_{prec}_ns"] = host_ns(gen, prec, work, args.host_steps)
        missing = B.missing_m4f_tools()
        if missing:
            print(f"M4F figures skipped: install the Debian packages {', '.join(missing)}")
            ok = False
        else:
            per_step, per_fn, stack = m4f_instructions(gen, work, args.steps)
            res["m4f_instructions"] = per_step
            res["m4f_stack_bytes"] = stack
            res["m4f_instructions_by_function"] = {k: round(v / args.steps, 1) for k, v in per_fn.most_common(12)}
            lib_text, linked_text, frames, ext = m4f_text(gen, work)
            res["m4f_text_bytes"] = lib_text
            res["m4f_text_linked_bytes"] = linked_text
            res["m4f_stack_frames"] = {k: v for k, v in frames.items()
                                       if k in ("fxt_quav_step", "fxt_quav_step_kernel", "fxt_quav_reset")}
            res["m4f_external_symbols"] = ext

    def verdict(key, unit, fmt="{:.0f}"):
        if key not in res or res[key] is None:
            return f"  {key}: not measured"
        v, t = res[key], TARGETS[key]
        mark = "OK" if v <= t else "MISSED"
        return f"  {key:<18} {fmt.format(v):>10} {unit:<6} target <= {fmt.format(t)} {unit}: {mark}"

    print("fxt_quav_step benchmark")
    print(verdict("host_double_ns", "ns", "{:.1f}"))
    print(f"  host_float_ns      {res['host_float_ns']:>10.1f} ns")
    print(verdict("m4f_instructions", "instr"))
    if "m4f_instructions_by_function" in res:
        print("    where the M4F instructions go (per step):")
        for k, v in res["m4f_instructions_by_function"].items():
            print(f"      {k:<28} {v:>8.1f}  ({100 * v / res['m4f_instructions']:.0f}%)")
        print(verdict("m4f_text_bytes", "bytes"))
        print(f"    .text added to a program by fxt_quav_init + fxt_quav_step, libm included: "
              f"{res['m4f_text_linked_bytes']} bytes")
        print(verdict("m4f_stack_bytes", "bytes"))
        fr = res["m4f_stack_frames"]
        print("    -fstack-usage frames: " + ", ".join(f"{k} {v}" for k, v in sorted(fr.items())) +
              " (+ the libm callee's frame; the measured figure includes it)")
        print(f"    float library external symbols: {' '.join(res['m4f_external_symbols'])}")
    missed = [k for k in TARGETS if k in res and res[k] is not None and res[k] > TARGETS[k]]
    print("all targets met" if not missed else f"targets MISSED: {', '.join(missed)}")
    if args.json:
        args.json.write_text(json.dumps(res, indent=2, sort_keys=True) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
