#!/usr/bin/env python3
"""Benchmark of the generated controller step, against a baseline build of an earlier kernel.

    python codegen/bench.py [--gen DIR] [--fresh] [--baseline-rev REV | --no-baseline]
                            [--steps N] [--host-steps N] [--host-runs R] [--no-variants] [--json FILE]

The measured kernel is ``--gen`` (default: the repository's generated/); the baseline is the
generated/ folder of the git revision ``--baseline-rev`` (default: the merge-base of HEAD with
main, i.e. the kernel before the branch's changes; on main itself that is HEAD), extracted with
``git show REV:generated/...`` into a temporary folder and built and measured in the same run,
with the same harness, so that the ratios are what counts on a noisy machine.  For each of the
two it prints

  * the transcendental calls per step of the generated float step kernel (expf, expm1f, logf,
    log1pf, tanhf, sinf, cosf, sqrtf, ...; the kernels' own fxt__expf, ... counted as the calls they
    replace), counted in its C source (the kernel is straight-line code: every call in it runs once
    per step), and those of the kernel of the constants of the
    parameters and dt, which runs only when dt or those parameters change;
  * ns per fxt_quav_step on the host, double and float (gcc -O2): the median of all rounds of
    ``--host-runs`` processes per build, new and baseline processes interleaved, each process
    replaying a recorded flight in 7 rounds of ``--host-steps`` steps;
  * instructions per step of the Cortex-M4F float build, counted by QEMU mps2-an386 with one
    instruction per translation block and ``-d exec,nochain`` (one log line per executed
    instruction), between two marker calls around N steps, minus the same harness with 0
    steps, divided by N; split into the kernel and its wrapper (fxt_quav_step with the kernel
    inlined into it; before issue 14 phase 2 the exported kernel and the wrapper), the
    finiteness checks and struct copies they call (fxt__*_nan, memcpy; before, the pack/unpack
    functions; since h14c inlined into fxt_quav_step too), libm (everything else) and, for the new
    kernel, the functions they are spent in; and the same count with a parameter edited before
    every step (-DFXT_BENCH_EDIT: each step checks the parameters in full instead of comparing
    them with the state's record of checked parameters);
  * .text of the float library for the M4F (our two objects, and what linking
    fxt_quav_init + fxt_quav_step adds to a program, libm included);
  * stack: the -fstack-usage frames of fxt_quav_step and the kernel, and the high-water mark
    of one step measured on QEMU by painting the stack;
and compares the new figures with the targets (issue 14): M4F instructions, .text and stack no
larger than the baseline's, host time as a ratio to the baseline (judged only when the baseline is
c6e5ce6, the kernel whose times the host targets were set against; otherwise the ratio is printed).  Then (unless --no-variants) the
embedded cost of issue 9: the practical variant (fxtsym/scenarios/paper_vehicle_practical.toml) and,
for comparison, the geometric baseline (paper_vehicle_geometric.toml), each generated into a
temporary folder, one fxt_quav_step followed by fxt_quav_mix per period on the M4F: instructions,
stack, .text, and the check that the float library uses no double-precision code; targets for the
practical one: <= 10,000 instructions and <= 1 KiB of stack.  Every M4F figure is measured at -O2 (the
Makefile's) and at -Os (the Crazyflie firmware's).  Last, issue 19 (deliverable 3): the Crazyflie
firmware's controllers as reference rows (instructions per control call measured by an outside tester with
the firmware's flags; the firmware is GPL and not here, so they are quoted, not measured), fxtsym's figures
beside them and the targets at -Os: paper step <= 4,000, practical step + mix <= 5,000 instructions, stack
<= 700 bytes, linked .text no larger than the baseline's.  Exit status 0 even when a target is
missed (the report says so); 1 if something could not be measured.
"""
from __future__ import annotations

import argparse
import collections
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO))

from fxtsym.codegen import build as B  # noqa: E402
from fxtsym.codegen import generate  # noqa: E402

#: issue 14's targets for the paper's step.  The host targets are in ns on the machine where the
#: baseline (c6e5ce6) took 895 ns (double) and 740 ns (float) per step, so they are checked as
#: the ratio new/baseline measured in this run: 750/895 and 600/740.
TARGETS = {"m4f_instructions": 6000, "m4f_text_bytes": 24 * 1024, "m4f_stack_bytes": 1024,
           "host_double_ns": 750.0, "host_float_ns": 600.0}
HOST_REFERENCE_NS = {"double": 895.0, "float": 740.0}
#: the revision whose kernel took HOST_REFERENCE_NS: the host ratios are checked only against it
HOST_REFERENCE_REV = "c6e5ce684681"

#: issue 9's embedded cost: the practical variant's step plus the mixer on the Cortex-M4F; the geometric
#: baseline (same airframe) is measured beside it for comparison (variant, scenario file, has targets)
VARIANT_TARGETS = {"m4f_instructions": 10000, "m4f_stack_bytes": 1024}
VARIANTS = (("practical", "paper_vehicle_practical.toml", True), ("geometric", "paper_vehicle_geometric.toml", False))

#: issue 19, deliverable 3 (at -Os, the Crazyflie firmware's optimisation): the paper's step, the practical
#: step + mix, their stack, and .text (linked, libm included) no larger than the baseline's
STEP_COST_TARGETS = {"paper_Os": 4000, "practical_mix_Os": 5000, "m4f_stack_bytes": 700}
#: reference rows: instructions per control call of the Crazyflie firmware's controllers on the emulated
#: Cortex-M4F with the firmware's flags, measured by an outside tester (the firmware is GPL and not in this
#: repository; nothing of it is measured or copied here), next to fxtsym's figures of that measurement
CRAZYFLIE_REFERENCE = (
    ("Crazyflie Mellinger", 476), ("Crazyflie INDI", 1290), ("Crazyflie Brescianini", 1637),
    ("Crazyflie Lee", 2523), ("Crazyflie PID (position + attitude tick)", 3185),
)
OUTSIDE_FXTSYM = (("fxtsym practical step + mix, -O2 (before issue 19)", 9231),
                  ("fxtsym practical step + mix, -Os (before issue 19)", 9820),
                  ("fxtsym geometric baseline step + mix", 4544))

#: C functions counted as transcendental calls (float names get an "f" suffix), and the CasADi
#: helpers that wrap some of them
LIBM = ("exp", "expm1", "exp2", "log", "log1p", "log2", "log10", "pow", "tanh", "sinh", "cosh", "sin", "cos",
        "tan", "asin", "acos", "atan", "atan2", "asinh", "acosh", "atanh", "erf", "erfc", "cbrt", "hypot", "sqrt")
CASADI_HELPERS = {"casadi_log1p": "log1p", "casadi_expm1": "expm1"}
#: the float kernels' own functions (fxtsym/codegen/fmath.py), counted as the calls they replace
OWN_FLOAT_MATH = {"fxt__expf": "exp", "fxt__expm1f": "expm1", "fxt__logf": "log"}


# --------------------------------------------------------------------------- baseline from git
def git(*args) -> str:
    return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, check=True).stdout


def default_baseline_rev() -> str:
    return git("merge-base", "HEAD", "main").strip()


def extract_generated(rev: str, dest: Path) -> Path:
    """generated/ of git revision ``rev`` written to dest/generated; returns that folder."""
    commit = git("rev-parse", "--verify", f"{rev}^{{commit}}").strip()
    files = [f for f in git("ls-tree", "-r", "--name-only", commit, "--", "generated/").splitlines() if f]
    if not any(f.startswith("generated/float/") for f in files):
        raise RuntimeError(f"revision {rev} ({commit[:12]}) has no generated/float/")
    for f in files:
        blob = subprocess.run(["git", "-C", str(REPO), "show", f"{commit}:{f}"], capture_output=True,
                              check=True).stdout
        out = dest / f
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(blob)
    return dest / "generated"


def same_kernels(a: Path, b: Path) -> bool:
    names = ("fxt.c", "fxt.h", "fxt_kernels.c", "fxt_kernels.h")
    return all((a / p / n).read_bytes() == (b / p / n).read_bytes() for p in ("double", "float") for n in names)


# --------------------------------------------------------------------------- transcendental calls
#: the C step kernel: static in fxt.c since issue 14 phase 2 (field-wise, and the constants of the
#: parameters and dt in their own kernel), the exported vector kernel of fxt_kernels.c before
STEP_KERNEL, CONSTANTS_KERNEL, OLD_STEP_KERNEL = ("fxt_quav_step_core_kernel", "fxt_quav_step_constants_kernel",
                                                  "fxt_quav_step_kernel")


def _function_body(src: str, name: str) -> str | None:
    m = re.search(r"\nstatic int " + name + r"\(.*?\n\}\n", src, re.S)
    return m.group(0) if m else None


def kernel_body(gen: Path, precision: str, name: str = STEP_KERNEL) -> str | None:
    """The C body of a controller kernel of a generated folder (None if it has none of that name)."""
    body = _function_body((gen / precision / "fxt.c").read_text(), name)
    if body is None and name == STEP_KERNEL:
        src = (gen / precision / "fxt_kernels.c").read_text()
        m = re.search(r"\nint " + OLD_STEP_KERNEL + r"\(const[^{]*\{\s*return (casadi_f\d+)\(", src)
        if not m:
            raise RuntimeError(f"no step kernel in {gen / precision}")
        body = _function_body(src, m.group(1))
    return body


def transcendental_calls(gen: Path, precision: str = "float", name: str = STEP_KERNEL) -> dict:
    """{libm name: calls per step} of the generated step kernel (straight-line code: each call runs once)."""
    body = kernel_body(gen, precision, name)
    if body is None:
        return {}
    suffix = "f" if precision == "float" else ""
    calls = collections.Counter()
    for name in LIBM:
        n = len(re.findall(r"\b" + name + suffix + r"\(", body))
        if n:
            calls[name + suffix] += n
    for helper, name in list(CASADI_HELPERS.items()) + list(OWN_FLOAT_MATH.items()):
        n = len(re.findall(r"\b" + helper + r"\(", body))
        if n:
            calls[name + suffix] += n
    return dict(sorted(calls.items(), key=lambda kv: (-kv[1], kv[0])))


# --------------------------------------------------------------------------- host
def host_exe(gen: Path, precision: str, work: Path) -> Path:
    return B.compile_host(gen, precision, work / f"bench_host_{precision}", main=HERE / "bench" / "bench_host.c",
                          extra=["-I" + str(HERE / "bench")])


def host_rounds(exe: Path, steps: int) -> list:
    out = subprocess.run([str(exe), str(steps)], capture_output=True, text=True, check=True).stdout
    return [float(v) for v in re.search(r"round_ns ([0-9. ]+)", out).group(1).split()]


def host_medians(exes: dict, steps: int, runs: int) -> dict:
    """{build: median ns over all rounds of ``runs`` processes}, the builds' processes interleaved."""
    rounds = {k: [] for k in exes}
    for _ in range(runs):
        for k, exe in exes.items():
            rounds[k] += host_rounds(exe, steps)
    return {k: statistics.median(v) for k, v in rounds.items()}


# --------------------------------------------------------------------------- Cortex-M4F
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


#: the parts of the M4F count: the controller's code (since issue 14 phase 2 the kernels are inlined
#: into the API functions, so kernel and wrapper are one), the finiteness checks and struct copies the
#: API functions call (fxt__*_nan, memcpy; before, the packing fxt_quav_*_pack/unpack), libm, harness
SPLIT = ("kernel_and_wrapper", "params_check", "checks_and_copies", "float_math", "libm", "harness")
#: the float kernels' own exp, expm1, log (fxtsym/codegen/fmath.py), when the compiler does not inline them
FLOAT_MATH = ("fxt__expf", "fxt__expm1f", "fxt__logf")


def split_of(per_fn: dict) -> dict:
    """Instructions per step by part (:data:`SPLIT`; ``params_check``: the parameter rule check and the
    comparison with the state's record, where the compiler did not inline them into the step)."""
    parts = collections.Counter()
    for name, v in per_fn.items():
        if name.startswith("fxt_bench") or name == "main":
            parts["harness"] += v
        elif name in FLOAT_MATH:
            parts["float_math"] += v
        elif name.startswith("fxt__params") or name == "fxt_quav_params_check":
            parts["params_check"] += v
        elif (name.startswith("fxt__") and name.endswith("_nan")) or re.fullmatch(r"fxt_quav_\w+_(un)?pack", name) \
                or name in ("memcpy", "memset", "memmove"):
            parts["checks_and_copies"] += v
        elif name.startswith("fxt_") or name.startswith("casadi_"):
            parts["kernel_and_wrapper"] += v
        else:
            parts["libm"] += v
    return {k: round(parts[k], 1) for k in SPLIT}


def m4f_instructions(gen: Path, work: Path, steps: int, mix: bool = False, edit: bool = False, opt: str = "-O2"):
    """(instructions per step, {function: instructions per step}, stack bytes) of fxt_quav_step (and
    fxt_quav_mix after it, with ``mix``) replaying the recorded flight on QEMU; with ``edit`` a parameter
    is edited before every step (every step checks the parameters in full); ``opt``: -O2 (the Makefile's)
    or -Os (the Crazyflie firmware's)."""
    elf = B.compile_m4f(gen, work / f"bench_m4f{'_edit' if edit else ''}{opt}.elf",
                        main=HERE / "bench" / "bench_m4f.c",
                        extra=[opt, "-I" + str(HERE / "bench")] + (["-DFXT_BENCH_MIX"] if mix else []) +
                        (["-DFXT_BENCH_EDIT"] if edit else []))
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
    per_fn = {k: (v - counts[0][1].get(k, 0)) / steps for k, v in counts[steps][1].items()}
    return per_step, {k: v for k, v in per_fn.items() if v}, stack


def m4f_text(gen: Path, work: Path, opt: str = "-O2"):
    objs = B.compile_m4f_objects(gen, work / f"m4f_objs{opt}", extra=[opt])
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
        elf = B.compile_m4f(gen, work / f"size_{call}{opt}.elf", main=src, extra=[opt] + (["-DFXT_CALL"] if call else []))
        out = subprocess.run(["arm-none-eabi-size", str(elf)], capture_output=True, text=True, check=True).stdout
        texts[call] = int(out.splitlines()[1].split()[0])
    stack_frames = {}
    for su in (work / f"m4f_objs{opt}").glob("*.su"):
        for line in su.read_text().splitlines():
            loc, nbytes, _kind = line.rsplit("\t", 2)
            stack_frames[loc.rsplit(":", 1)[-1]] = int(nbytes)
    return lib_text, texts[True] - texts[False], stack_frames, ext


def measure_m4f(gen: Path, work: Path, steps: int, mix: bool = False, edit: bool = False) -> dict:
    """The M4F figures at -O2 (keys ``m4f_*``) and at -Os (the same keys under ``"Os"``)."""
    out = _measure_m4f_at(gen, work, steps, mix, edit, "-O2")
    out["Os"] = _measure_m4f_at(gen, work, steps, mix, edit, "-Os")
    return out


def _measure_m4f_at(gen: Path, work: Path, steps: int, mix: bool, edit: bool, opt: str) -> dict:
    work.mkdir(parents=True, exist_ok=True)
    per_step, per_fn, stack = m4f_instructions(gen, work, steps, mix, opt=opt)
    lib_text, linked_text, frames, ext = m4f_text(gen, work, opt)
    edited = m4f_instructions(gen, work, steps, mix, edit=True, opt=opt)[0] if edit else None
    return {
        "m4f_instructions": per_step,
        "m4f_instructions_params_edited": edited,
        "m4f_instructions_split": split_of(per_fn),
        "m4f_instructions_by_function": {k: round(v, 1) for k, v in
                                         sorted(per_fn.items(), key=lambda kv: -kv[1])[:14]},
        "m4f_stack_bytes": stack,
        "m4f_text_bytes": lib_text,
        "m4f_text_linked_bytes": linked_text,
        "m4f_stack_frames": {k: v for k, v in frames.items()
                             if k in ("fxt_quav_step", "fxt_quav_step_kernel", "fxt_quav_reset")},
        "m4f_external_symbols": ext,
    }


def measure_variants(work: Path, steps: int) -> dict:
    """{variant: M4F figures of step + mixer} for :data:`VARIANTS`, each generated into ``work``."""
    out = {}
    for name, toml, _ in VARIANTS:
        gen = work / f"gen_{name}"
        generate(gen, REPO / "fxtsym" / "scenarios" / toml)
        fig = {"scenario": toml, "calls": transcendental_calls(gen)}
        try:
            fig.update(measure_m4f(gen, work / f"m4f_{name}", steps, mix=True))
            fig["double_precision"] = None
        except RuntimeError as exc:
            if "precision" not in str(exc):
                raise
            fig["double_precision"] = str(exc).splitlines()[0]
        out[name] = fig
    return out


def report_variants(var: dict) -> tuple[list, list]:
    """Lines of the step + mixer report (issue 9) and the missed targets."""
    names = list(var)
    lines, missed = [], []
    lines.append("fxt_quav_step + fxt_quav_mix on the Cortex-M4F (issue 9), the variants generated from "
                 + ", ".join(f"{n}: {var[n]['scenario']}" for n in names))
    lines.append(f"  {'':<34}" + "".join(f"{n:>12}" for n in names))

    def row(label, get, fmt="{:.0f}"):
        lines.append(f"  {label:<34}" + "".join(f"{_fmt(get(var[n]), fmt):>12}" for n in names))

    row("M4F instructions/step (step + mix)", lambda f: f.get("m4f_instructions"))
    for part in SPLIT:
        row(f"  {part}", lambda f, part=part: f.get("m4f_instructions_split", {}).get(part))
    row("M4F stack high-water, one step", lambda f: f.get("m4f_stack_bytes"))
    row("M4F .text of the library", lambda f: f.get("m4f_text_bytes"))
    row("M4F instructions/step, -Os", lambda f: f.get("Os", {}).get("m4f_instructions"))
    for part in SPLIT:
        row(f"  {part} (-Os)", lambda f, part=part: f.get("Os", {}).get("m4f_instructions_split", {}).get(part))
    row("M4F stack high-water, -Os", lambda f: f.get("Os", {}).get("m4f_stack_bytes"))
    row("M4F .text of the library, -Os", lambda f: f.get("Os", {}).get("m4f_text_bytes"))
    row("M4F .text linked (init+step), -Os", lambda f: f.get("Os", {}).get("m4f_text_linked_bytes"))
    for n in names:
        calls = var[n]["calls"]
        lines.append(f"  {n}: transcendental calls per step of the float step kernel: " +
                     ", ".join(f"{k} {v}" for k, v in calls.items()) +
                     f" (without sqrtf: {sum(v for k, v in calls.items() if k != 'sqrtf')})")
        top = list(var[n].get("m4f_instructions_by_function", {}).items())[:6]
        lines.append(f"  {n}: where the instructions go: " + ", ".join(f"{k} {v:.0f}" for k, v in top))
    lines.append("targets (issue 9, the practical step + mixer):")
    for n, _, targets in VARIANTS:
        if not targets or n not in var:
            continue
        f = var[n]
        checks = [(f"M4F instructions/step <= {VARIANT_TARGETS['m4f_instructions']}",
                   f.get("m4f_instructions") is not None and f["m4f_instructions"] <= VARIANT_TARGETS["m4f_instructions"],
                   _fmt(f.get("m4f_instructions"), "{:.0f}")),
                  (f"M4F stack <= {VARIANT_TARGETS['m4f_stack_bytes']} bytes",
                   f.get("m4f_stack_bytes") is not None and f["m4f_stack_bytes"] <= VARIANT_TARGETS["m4f_stack_bytes"],
                   f"{f.get('m4f_stack_bytes')} bytes"),
                  ("no double-precision math in the float build", f["double_precision"] is None,
                   f["double_precision"] or "external symbols: " + " ".join(
                       x for x in f.get("m4f_external_symbols", []) if not x.startswith("fxt_")))]
        for label, ok, detail in checks:
            lines.append(f"  {n}: {label:<44} {'OK' if ok else 'MISSED'}  ({detail})")
            if not ok:
                missed.append(f"{n}: {label}")
    return lines, missed


def report_step_cost(res: dict, base: dict | None, variants: dict | None) -> tuple[list, list]:
    """Issue 19, deliverable 3: the Crazyflie firmware's controllers as reference rows, fxtsym's figures at
    -Os and -O2 beside them, and the targets (:data:`STEP_COST_TARGETS`)."""
    lines, missed = [], []
    b = base or {}
    var = variants or {}
    prac, geo = var.get("practical", {}), var.get("geometric", {})

    def m(fig, opt, key="m4f_instructions"):
        return (fig.get("Os", {}) if opt == "-Os" else fig).get(key)

    lines.append("instructions per control call on the Cortex-M4F (issue 19): reference rows measured by an outside "
                 "tester with the Crazyflie firmware's flags (the firmware is GPL and not in this repository: its "
                 "figures are quoted, not measured here)")
    for label, v in CRAZYFLIE_REFERENCE + OUTSIDE_FXTSYM:
        lines.append(f"  {label:<56} {v:>8}  (outside tester)")
    for label, fig in (("fxtsym paper step", res), ("fxtsym paper step, baseline", b),
                       ("fxtsym practical step + mix", prac), ("fxtsym geometric step + mix", geo)):
        if fig:
            lines.append(f"  {label + ', this run (-Os / -O2)':<56} {_fmt(m(fig, '-Os'), '{:.0f}'):>8} / "
                         f"{_fmt(m(fig, '-O2'), '{:.0f}')}")
    lines.append("targets (issue 19, deliverable 3, at -Os):")

    def verdict(name, ok, detail):
        lines.append(f"  {name:<44} {'OK' if ok else 'MISSED'}  ({detail})")
        if not ok:
            missed.append(name)

    v = m(res, "-Os")
    if v is not None:
        verdict(f"paper step <= {STEP_COST_TARGETS['paper_Os']} instructions", v <= STEP_COST_TARGETS["paper_Os"],
                f"{v:.0f}")
    v = m(prac, "-Os")
    if v is not None:
        verdict(f"practical step + mix <= {STEP_COST_TARGETS['practical_mix_Os']} instructions",
                v <= STEP_COST_TARGETS["practical_mix_Os"], f"{v:.0f}")
    for label, fig in (("paper step", res), ("practical step + mix", prac)):
        v = m(fig, "-Os", "m4f_stack_bytes")
        if v is not None:
            verdict(f"{label} stack <= {STEP_COST_TARGETS['m4f_stack_bytes']} bytes",
                    v <= STEP_COST_TARGETS["m4f_stack_bytes"], f"{v} bytes")
    v, w = m(res, "-Os", "m4f_text_linked_bytes"), m(b, "-Os", "m4f_text_linked_bytes")
    if v is not None and w is not None:
        verdict(".text linked (init+step, libm) <= baseline's", v <= w, f"{v} vs {w} bytes at -Os")
    return lines, missed


# --------------------------------------------------------------------------- report
def _fmt(v, fmt):
    return "-" if v is None else fmt.format(v)


def report(res: dict, base: dict | None, base_label: str, base_commit: str | None = None) -> list:
    """Lines of the report and the list of missed targets.  The host targets are ratios to the kernel
    of :data:`HOST_REFERENCE_REV`; against another baseline they are printed, not judged."""
    lines, missed = [], []
    b = base or {}

    def row(label, key, fmt="{:.0f}", unit=""):
        v, w = res.get(key), b.get(key)
        ratio = f"{v / w:.3f}" if v is not None and w else "-"
        lines.append(f"  {label:<34} {_fmt(v, fmt):>10} {_fmt(w, fmt):>10} {ratio:>9}  {unit}")

    lines.append(f"fxt_quav_step benchmark: new = the measured generated/, baseline = {base_label}")
    lines.append(f"  {'':<34} {'new':>10} {'baseline':>10} {'new/base':>9}")
    row("host double, ns/step (median)", "host_double_ns", "{:.1f}", "ns")
    row("host float, ns/step (median)", "host_float_ns", "{:.1f}", "ns")
    if "m4f_instructions" in res:
        row("Cortex-M4F instructions/step", "m4f_instructions", "{:.0f}", "instr")
        row("  params edited before every step", "m4f_instructions_params_edited", "{:.0f}", "instr")
        for part in SPLIT:
            v = res["m4f_instructions_split"][part]
            w = b.get("m4f_instructions_split", {}).get(part)
            ratio = f"{v / w:.3f}" if w else "-"
            lines.append(f"    {part:<32} {v:>10.0f} {_fmt(w, '{:.0f}'):>10} {ratio:>9}")
        os_, bos = res.get("Os", {}), b.get("Os", {})
        for label, key in (("Cortex-M4F instructions/step, -Os", "m4f_instructions"),
                           ("  -Os, params edited before every step", "m4f_instructions_params_edited")):
            v, w = os_.get(key), bos.get(key)
            ratio = f"{v / w:.3f}" if v is not None and w else "-"
            lines.append(f"  {label:<34} {_fmt(v, '{:.0f}'):>10} {_fmt(w, '{:.0f}'):>10} {ratio:>9}  instr")
        for part in SPLIT:
            v = os_.get("m4f_instructions_split", {}).get(part)
            w = bos.get("m4f_instructions_split", {}).get(part)
            ratio = f"{v / w:.3f}" if v is not None and w else "-"
            lines.append(f"    {part + ' (-Os)':<32} {_fmt(v, '{:.0f}'):>10} {_fmt(w, '{:.0f}'):>10} {ratio:>9}")
        row("M4F .text of the library", "m4f_text_bytes", "{:.0f}", "bytes")
        row("M4F .text linked (init+step, libm)", "m4f_text_linked_bytes", "{:.0f}", "bytes")
        row("M4F stack high-water, one step", "m4f_stack_bytes", "{:.0f}", "bytes")
        for label, key in ((".text of the library, -Os", "m4f_text_bytes"), (".text linked, -Os", "m4f_text_linked_bytes"),
                           ("stack high-water, -Os", "m4f_stack_bytes")):
            v, w = res.get("Os", {}).get(key), b.get("Os", {}).get(key)
            ratio = f"{v / w:.3f}" if v is not None and w else "-"
            lines.append(f"  {'M4F ' + label:<34} {_fmt(v, '{:.0f}'):>10} {_fmt(w, '{:.0f}'):>10} {ratio:>9}  bytes")
        fr, fb = res["m4f_stack_frames"], b.get("m4f_stack_frames", {})
        lines.append("    -fstack-usage frames (new / baseline): " +
                     ", ".join(f"{k} {v}/{fb.get(k, '-')}" for k, v in sorted(fr.items())) +
                     " (+ the libm callee's frame; the high-water mark includes it)")
    calls, bcalls = res["calls"], b.get("calls", {})
    names = list(calls) + [n for n in bcalls if n not in calls]
    lines.append("  transcendental calls per step of the float step kernel (new / baseline):")
    lines.append("    " + ", ".join(f"{n} {calls.get(n, 0)}/{bcalls.get(n, 0) if base else '-'}" for n in names))
    tot = sum(v for k, v in calls.items() if k != "sqrtf")
    btot = sum(v for k, v in bcalls.items() if k != "sqrtf")
    lines.append(f"    total without sqrtf: {tot} / {btot if base else '-'}")
    if res.get("calls_constants"):
        lines.append("    plus, only when dt or omega_d_dot_cutoff or gamma changes (the constants kernel): " +
                     ", ".join(f"{k} {v}" for k, v in res["calls_constants"].items()))
    if res.get("calls_double") is not None and res["calls_double"] != {k[:-1]: v for k, v in calls.items()}:
        lines.append(f"    double step kernel: {res['calls_double']}")
    if "m4f_instructions_by_function" in res:
        lines.append("  where the new kernel's M4F instructions go (per step):")
        for k, v in res["m4f_instructions_by_function"].items():
            lines.append(f"      {k:<28} {v:>8.1f}  ({100 * v / res['m4f_instructions']:.0f}%)")
        lines.append(f"  float library external symbols: {' '.join(res['m4f_external_symbols'])}")

    lines.append("targets (issue 14, the paper's step):")

    def verdict(name, ok, detail):
        lines.append(f"  {name:<40} {'OK' if ok else 'MISSED'}  ({detail})")
        if not ok:
            missed.append(name)

    if "m4f_instructions" in res:
        v = res["m4f_instructions"]
        verdict("M4F instructions/step <= 6000", v <= TARGETS["m4f_instructions"], f"{v:.0f}")
        for key, label in (("m4f_text_bytes", ".text"), ("m4f_stack_bytes", "stack")):
            v, w = res[key], b.get(key)
            ok = v is not None and v <= TARGETS[key] and (w is None or v <= w)
            verdict(f"M4F {label} no larger than the baseline", ok,
                    f"{v} vs {w if w is not None else 'no baseline'} bytes, limit {TARGETS[key]}")
    for prec in ("double", "float"):
        key = f"host_{prec}_ns"
        v, w, t = res[key], b.get(key), TARGETS[key]
        if w and not (base_commit or "").startswith(HOST_REFERENCE_REV):
            lines.append(f"  {f'host {prec} <= {t:.0f} ns':<40} n/a  (ratio {v / w:.3f} to this baseline; the target "
                         f"is a ratio to {HOST_REFERENCE_REV[:7]}: run with --baseline-rev {HOST_REFERENCE_REV[:7]})")
        elif w:
            r, rt = v / w, t / HOST_REFERENCE_NS[prec]
            verdict(f"host {prec} <= {t:.0f} ns (ratio <= {rt:.3f})", r <= rt,
                    f"ratio {r:.3f}, i.e. {r * HOST_REFERENCE_NS[prec]:.0f} ns at the reference "
                    f"{HOST_REFERENCE_NS[prec]:.0f} ns; here {v:.0f} ns")
        else:
            verdict(f"host {prec} <= {t:.0f} ns (no baseline: absolute)", v <= t, f"{v:.0f} ns")
    return lines, missed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gen", type=Path, default=REPO / "generated", help="generated folder (default: repo's)")
    ap.add_argument("--fresh", action="store_true", help="generate into a temporary folder first")
    ap.add_argument("--baseline-rev", help="git revision whose generated/ is the baseline "
                                           "(default: git merge-base HEAD main)")
    ap.add_argument("--no-baseline", action="store_true", help="measure the new kernel only")
    ap.add_argument("--steps", type=int, default=20, help="steps counted on QEMU (default 20)")
    ap.add_argument("--host-steps", type=int, default=200000, help="steps per host round (default 200000)")
    ap.add_argument("--host-runs", type=int, default=5, help="host processes per build (default 5, 7 rounds each)")
    ap.add_argument("--no-variants", action="store_true",
                    help="skip the practical and geometric step + mixer (issue 9)")
    ap.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)

    ok = True
    with tempfile.TemporaryDirectory(prefix="fxt-bench-") as tmp:
        work = Path(tmp)
        gens = {"new": args.gen}
        if args.fresh:
            gens["new"] = work / "generated"
            generate(gens["new"])
        base_label = "none (--no-baseline)"
        base_commit = None
        if not args.no_baseline:
            try:
                rev = args.baseline_rev or default_baseline_rev()
                gens["baseline"] = extract_generated(rev, work / "baseline")
                short = git("rev-parse", "--short=12", f"{rev}^{{commit}}").strip()
                base_commit = git("rev-parse", f"{rev}^{{commit}}").strip()
                base_label = (f"generated/ of {rev} ({short})" if args.baseline_rev else
                              f"generated/ of {short} (git merge-base HEAD main)")
                if same_kernels(gens["new"], gens["baseline"]):
                    base_label += ", identical to the measured kernels"
            except (subprocess.CalledProcessError, RuntimeError, OSError) as exc:
                err = exc.stderr.strip() if isinstance(exc, subprocess.CalledProcessError) and exc.stderr else exc
                print(f"baseline not available ({err}); measuring the new kernel only")
                base_label = "not available"
                ok = False
        res = {k: {"calls": transcendental_calls(g), "calls_double": transcendental_calls(g, "double"),
                   "calls_constants": transcendental_calls(g, "float", CONSTANTS_KERNEL)}
               for k, g in gens.items()}
        for prec in ("double", "float"):
            exes = {}
            for k, g in gens.items():
                try:
                    exes[k] = host_exe(g, prec, work / k)
                except (subprocess.CalledProcessError, RuntimeError) as exc:
                    if k == "new":
                        raise
                    print(f"baseline host {prec} build failed ({exc}); no host baseline")
                    ok = False
            for k, v in host_medians(exes, args.host_steps, args.host_runs).items():
                res[k][f"host_{prec}_ns"] = v
        missing = B.missing_m4f_tools()
        if missing:
            print(f"M4F figures skipped: install the Debian packages {', '.join(missing)}")
            ok = False
        else:
            for k, g in gens.items():
                try:
                    res[k].update(measure_m4f(g, work / f"m4f_{k}", args.steps, edit=True))
                except (subprocess.CalledProcessError, RuntimeError) as exc:
                    if k == "new":
                        raise
                    print(f"baseline M4F measurement failed ({exc})")
                    ok = False
        variants = None if missing or args.no_variants else measure_variants(work, args.steps)

    lines, missed = report(res["new"], res.get("baseline"), base_label, base_commit)
    if variants:
        vlines, vmissed = report_variants(variants)
        lines += vlines
        missed += vmissed
    if "m4f_instructions" in res["new"]:
        slines, smissed = report_step_cost(res["new"], res.get("baseline"), variants)
        lines += slines
        missed += smissed
    lines.append("all targets met" if not missed else f"targets MISSED: {', '.join(missed)}")
    print("\n".join(lines))
    if args.json:
        out = dict(res["new"])
        out["baseline"] = res.get("baseline")
        out["baseline_label"] = base_label
        out["targets_missed"] = missed
        out["variants"] = variants
        args.json.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
