"""The float build on the Cortex-M4F: strict flags, single precision only, runs on QEMU mps2-an386 and
agrees with the host float build; and codegen/Makefile.

Tests that need arm-none-eabi-gcc, newlib or qemu-system-arm skip naming the Debian package, or
fail if the environment variable CI is set.
"""
from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from test_codegen_common import (ROOT, STEP_FLOAT_RTOL, float_close, gen_dir, host_driver,  # noqa: F401
                                 layout_sizes, random_step_inputs, require_m4f, step_fields_close)

from fxtsym.codegen import build as B
from fxtsym.core.numeric import scalar_function

pytestmark = pytest.mark.qemu            # every test here builds for or runs on the emulated Cortex-M4F (the `make test-fast` tier leaves it out)


@pytest.fixture(scope="module")
def m4f_elf(gen_dir, tmp_path_factory):  # noqa: F811
    require_m4f()
    return B.compile_m4f(gen_dir, tmp_path_factory.mktemp("m4f") / "driver.elf")


def test_float_library_builds_for_m4f_with_single_precision_only(gen_dir, tmp_path):  # noqa: F811
    require_m4f(need_qemu=False)
    objs = B.compile_m4f_objects(gen_dir, tmp_path)
    ext = B.check_single_precision(objs)
    assert {"sinf", "cosf"} <= set(ext)                   # single-precision libm
    assert not {"expf", "expm1f", "logf"} & set(ext)      # the kernels' own (fxtsym.codegen.fmath) instead
    for obj in objs:
        out = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True,
                             check=True).stdout
        for sec in (".data", ".bss"):
            assert sum(int(ln.split()[1]) for ln in out.splitlines() if ln.startswith(sec + " ")) == 0
    # the checker really catches double code: compile a double-using object and expect a refusal
    bad = tmp_path / "bad.c"
    bad.write_text("#include <math.h>\nfloat f(float x) { return (float)tanh((double)x); }\n")
    obj = tmp_path / "bad.o"
    subprocess.run(["arm-none-eabi-gcc", *B.M4F_ARCH, "-O2", "-c", str(bad), "-o", str(obj)], check=True)
    with pytest.raises(RuntimeError, match="not single-precision|double-precision"):
        B.check_single_precision([obj])


def _on_qemu(elf, records, work):
    return B.run_batch(lambda f: B.run_qemu(elf, [str(f)]), records, "float", work)


def test_qemu_scalars_agree_with_host_float(m4f_elf, host_driver, tmp_path):  # noqa: F811
    rng = np.random.default_rng(11)
    xs = [0.0, -0.0, 1.401298464324817e-45, -1e-40, 1.1754943508222875e-38, 1e-8, 0.5, -1.0, 7.745967, 1e3, -1e6]
    xs += [float(np.float32(v)) for v in np.sign(rng.standard_normal(400)) * 10 ** rng.uniform(-45, 6, 400)]
    lams = [0.1, 0.5, 1.5, 3.0, 6.0]
    recs = [(k, [x, lam]) for k in range(3) for x in xs for lam in lams]
    q = _on_qemu(m4f_elf, recs, tmp_path / "q")
    h = B.run_batch(host_driver["float"], recs, "float", tmp_path / "h")
    tau = scalar_function("tau", "double")
    for (op, (x, lam)), (sq, (yq,)), (sh, (yh,)) in zip(recs, q, h):
        assert sq == sh == 0 and math.isfinite(yq)
        scale = abs(float(tau(x, lam)) / x) if (op == 1 and x != 0) else (1.3130352854993315 if op == 1 else 0.0)
        assert float_close(yq, yh, scale), (op, x, lam, yq, yh)


def test_qemu_step_agrees_with_host_float(m4f_elf, host_driver, tmp_path):  # noqa: F811
    rng = np.random.default_rng(12)
    V = random_step_inputs(rng, 150, "float")
    recs = [(6, v) for v in V] + [(7, V[0][:layout_sizes()["params"]]), (8, [])]
    bad = V[1].copy()
    bad[40] = math.nan
    recs.append((6, bad))
    q = _on_qemu(m4f_elf, recs, tmp_path / "q")
    h = B.run_batch(host_driver["float"], recs, "float", tmp_path / "h")
    same = 0
    for i, ((sq, oq), (sh, oh)) in enumerate(zip(q, h)):
        assert sq == sh, (i, sq, sh)
        if recs[i][0] == 6 and sq == 0:
            assert not step_fields_close(np.array(oq), np.array(oh), STEP_FLOAT_RTOL), i
            same += oq == oh
        else:
            assert np.array_equal(oq, oh, equal_nan=True), i   # reset, init, error path: exact
    assert q[-1][0] == 2
    assert same >= 1                     # most steps are even bit-identical (newlib vs glibc libm)


def test_makefile_host_libraries_and_examples(gen_dir, tmp_path):  # noqa: F811
    res = subprocess.run(["make", "-C", str(ROOT / "codegen"), f"GEN={gen_dir}", f"BUILD={tmp_path}", "host", "run"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (tmp_path / "host" / "double" / "libfxt.a").is_file() and (tmp_path / "host" / "float" / "libfxt.a").is_file()
    assert res.stdout.count("final position error") == 2 and "NOT CONVERGED" not in res.stdout


def test_makefile_m4f_library_check_and_example_on_qemu(gen_dir, tmp_path):  # noqa: F811
    require_m4f()
    res = subprocess.run(["make", "-C", str(ROOT / "codegen"), f"GEN={gen_dir}", f"BUILD={tmp_path}", "m4f",
                          "run-qemu"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "check-m4f: OK" in res.stdout
    assert (tmp_path / "m4f" / "libfxt.a").is_file() and list((tmp_path / "m4f").glob("*.su"))
    assert "fxt example (float" in res.stdout and "final position error 0 mm: OK" in res.stdout


@pytest.mark.slow
def test_bench_script_runs(gen_dir, tmp_path):  # noqa: F811
    """Slow (about three minutes): codegen/bench.py builds and runs every variant's step and mixer under QEMU at
    -O2 and at -Os, against a baseline build extracted from git."""
    require_m4f()
    import json
    import sys
    out = tmp_path / "bench.json"
    # the baseline is the checked-in generated/ of HEAD when this is a git checkout (else none)
    git = subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", "HEAD:generated/float/fxt_kernels.c"],
                         capture_output=True)
    base = ["--baseline-rev", "HEAD"] if git.returncode == 0 else ["--no-baseline"]
    res = subprocess.run([sys.executable, str(ROOT / "codegen" / "bench.py"), "--gen", str(gen_dir), "--steps", "3",
                          "--host-steps", "2000", "--host-runs", "2", *base, "--json", str(out)],
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout + res.stderr
    fig = json.loads(out.read_text())
    assert 1000 < fig["m4f_instructions"] < 100000 and 0 < fig["m4f_stack_bytes"] < 8192
    assert fig["host_double_ns"] > 0 and fig["m4f_text_bytes"] > 0
    split = fig["m4f_instructions_split"]
    assert abs(sum(split.values()) - fig["m4f_instructions"]) <= 1
    # (since h14c the finiteness checks and the state store are inlined into fxt_quav_step: no calls left)
    assert split["kernel_and_wrapper"] > 1000 and split["checks_and_copies"] >= 0 and split["libm"] > 0
    # the calls counted in the C source: expf, logf, sinf and cosf are in every version of the step
    assert all(fig["calls"].get(n, 0) >= 1 for n in ("expf", "logf", "sinf", "cosf")), fig["calls"]
    if git.returncode == 0:
        b = fig["baseline"]
        assert b["m4f_instructions"] > 1000 and b["host_float_ns"] > 0 and b["calls"]["expf"] >= 1
    assert "ns" in res.stdout and ("all targets met" in res.stdout or "MISSED" in res.stdout)
    # the practical variant's step + mixer, and the geometric baseline's, measured beside it
    var = fig["variants"]
    for name in ("practical", "geometric"):
        assert var[name]["m4f_instructions"] > 1000 and 0 < var[name]["m4f_stack_bytes"] < 8192, name
        assert var[name]["double_precision"] is None and var[name]["calls"].get("sqrtf", 0) >= 1, name
        assert "fxt_quav_mix" in var[name]["m4f_instructions_by_function"], name
    assert "practical: M4F instructions/step <= 10000" in res.stdout
