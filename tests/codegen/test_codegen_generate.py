"""fxtsym generate: determinism, the repository's generated/ is current, manifest, .casadi files, C rules."""
from __future__ import annotations

import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from test_codegen_common import ROOT, controller_fns, gen_dir  # noqa: F401  (fixtures)

from fxtsym.codegen import emit, generate, plan, render
from fxtsym.codegen.output import MARKER


def tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_generating_twice_in_one_process_is_byte_identical(tmp_path):
    a = render(plan())
    b = render(plan())
    assert a.keys() == b.keys()
    assert [k for k in a if a[k] != b[k]] == []
    generate(tmp_path / "g1")
    generate(tmp_path / "g1")          # replacing a previous generation
    generate(tmp_path / "g2")
    assert tree(tmp_path / "g1") == tree(tmp_path / "g2") == a


def test_generating_in_two_processes_is_byte_identical(tmp_path, gen_dir):  # noqa: F811
    # a separate interpreter (fresh CasADi state, other hash seed) through the command line
    env_cmd = [sys.executable, "-c", "import sys; from fxtsym.cli import main; sys.exit(main(sys.argv[1:]))",
               "generate", "--out", str(tmp_path / "cli")]
    res = subprocess.run(env_cmd, capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONHASHSEED": "12345", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, res.stderr
    assert "wrote" in res.stdout
    assert tree(tmp_path / "cli") == tree(gen_dir)


def test_repository_generated_folder_is_a_fresh_generation(gen_dir):  # noqa: F811
    repo = ROOT / "generated"
    fresh = tree(gen_dir)
    have = tree(repo) if repo.is_dir() else {}
    stale = sorted(k for k in fresh if have.get(k) != fresh[k])
    extra = sorted(set(have) - set(fresh))
    assert not stale and not extra, (
        f"generated/ is not what `fxtsym generate` writes now (differs: {stale[:5]}, extra: {extra[:5]}); "
        f"run `fxtsym generate` and commit generated/")


def test_manifest_lists_every_artifact_with_io_and_hashes(gen_dir):  # noqa: F811
    m = json.loads((gen_dir / MARKER).read_text())
    files = tree(gen_dir)
    listed = {a["path"] for a in m["artifacts"]}
    assert listed == set(files) - {MARKER}
    for a in m["artifacts"]:
        assert a["sha256"] == hashlib.sha256(files[a["path"]]).hexdigest()
    assert re.fullmatch(r"[0-9a-f]{64}", m["source_sha256"])
    paths = [s["path"] for s in m["sources"]]
    assert paths == sorted(paths)
    for needed in ("fxtsym/core/scalar.py", "fxtsym/core/numeric.py", "fxtsym/quadrotor/controller.py",
                   "fxtsym/codegen/emit.py", "fxtsym/codegen/templates/fxt.c.in"):
        assert needed in paths
    for s in m["sources"]:
        assert s["sha256"] == hashlib.sha256((ROOT / s["path"]).read_bytes()).hexdigest()
    assert m["scenario"]["name"] == "paper_section4"
    assert m["scenario"]["file"] == "fxtsym/scenarios/paper_section4.toml"
    step = next(a for a in m["artifacts"] if a["path"] == "casadi/double/fxt_quav_step_kernel.casadi")
    assert [i["name"] for i in step["inputs"]] == ["params", "state", "setpoint", "meas", "dt"]
    assert [o["name"] for o in step["outputs"]] == ["state_next", "command"]
    from fxtsym.quadrotor import controller as C
    assert [i["size"] for i in step["inputs"]] == [C.size("params"), C.size("state"), C.size("setpoint"),
                                                   C.size("meas"), 1]
    tau = next(a for a in m["artifacts"] if a["path"] == "casadi/float/fxt_tau.casadi")
    assert tau["inputs"] == [{"name": "x", "shape": [1, 1], "size": 1}, {"name": "lam", "shape": [1, 1], "size": 1}]
    # no absolute paths or timestamps leak into the output
    text = b"".join(v for k, v in files.items() if not k.endswith(".casadi"))
    assert str(ROOT).encode() not in text and str(gen_dir).encode() not in text


def test_casadi_files_load_and_equal_the_source_functions(gen_dir, controller_fns):  # noqa: F811
    from fxtsym.core.numeric import scalar_function
    from test_codegen_common import random_step_inputs, split_step
    rng = np.random.default_rng(0)
    for prec in ("double", "float"):
        for name in ("tau", "phi", "h"):
            f = ca.Function.load(str(gen_dir / "casadi" / prec / f"fxt_{name}.casadi"))
            g = scalar_function(name, prec)
            xs = np.array([[0.0, -1e-300, 0.3, -2.0, 1e5]])
            assert np.array_equal(np.array(f(xs, 1.5)), np.array(g(xs, 1.5)))
        step = ca.Function.load(str(gen_dir / "casadi" / prec / "fxt_quav_step_kernel.casadi"))
        ins = split_step(random_step_inputs(rng, 20))
        for a, b in zip(step(*ins), controller_fns[prec][0](*ins)):
            assert np.array_equal(np.array(a), np.array(b))
        reset = ca.Function.load(str(gen_dir / "casadi" / prec / "fxt_quav_reset_kernel.casadi"))
        assert np.array_equal(np.array(reset(ins[0])), np.array(controller_fns[prec][1](ins[0])))


def test_generated_c_follows_the_embedded_rules(gen_dir):  # noqa: F811
    for prec in ("double", "float"):
        for name in ("fxt.c", "fxt.h", "fxt_kernels.c", "fxt_kernels.h"):
            text = (gen_dir / prec / name).read_text()
            for bad in (r"\bmalloc\b", r"\bcalloc\b", r"\bfree\(", r"\balloca\b", r"\bcasadi_real\b",
                        r"\bcasadi_int\b"):
                assert not re.search(bad, text), (prec, name, bad)
            emit.check_kernel_source(text, prec)
            # file-scope statics are const data or functions only
            for line in text.splitlines():
                if line.startswith("static ") and "(" not in line.split("=")[0]:
                    assert line.startswith("static const"), line
        src = (gen_dir / prec / "fxt_kernels.c").read_text()
        # every non-static function defined at file scope is exported with the fxt_ prefix
        for m in re.finditer(r"^(?!static)[A-Za-z_][\w \*]*?\b(\w+)\([^;{]*\)\s*\{", src, re.M):
            assert m.group(1).startswith("fxt_"), m.group(0)
        assert "#ifndef FXT_KERNELS_H" in (gen_dir / prec / "fxt_kernels.h").read_text()


def test_float_rewrite_literals_and_math():
    assert emit.float_literal(1.5) == "1.5e+00F"
    assert emit.float_literal(0.1) == "1.0e-01F"
    for v in (1.3130352854993315, 1.1754943508222875e-38, 3.4028234663852886e38, 1e-45, 0.7615941559557649):
        lit = emit.float_literal(v)
        assert np.float32(lit[:-1]) == np.float32(v), (v, lit)   # reads back as float32(v) exactly
    with pytest.raises(ValueError):
        emit.float_literal(1e300)
    src = ("/* CasADi 3.8.2, 1.5 in a comment */\nstatic fxt_real f(fxt_real x) {\n"
           "  return tanh(x)*2.+exp(1.0000000000000000e-04)+casadi_tanh_like(x)+sqrt (x); }\n")
    out = emit._rewrite_tokens(src, number=emit._float_number, ident=emit._float_ident)
    assert "tanhf(x)*2.0e+00F" in out and "expf(1.0e-04F)" in out and "sqrtf (x)" in out
    assert "casadi_tanh_like(x)" in out and "3.8.2, 1.5 in a comment" in out
    with pytest.raises(ValueError):
        emit.check_kernel_source("x = 2.5 * y;", "float")
    with pytest.raises(ValueError):
        emit.check_kernel_source("x = tanh(y);", "float")
    with pytest.raises(ValueError):
        emit.check_kernel_source("static fxt_real cache[3];", "double")


def test_cli_reports_bad_output_as_one_line(tmp_path):
    (tmp_path / "stuff").mkdir()
    (tmp_path / "stuff" / "keep.txt").write_text("mine")
    res = subprocess.run([sys.executable, "-m", "fxtsym.cli", "generate", "--out", str(tmp_path / "stuff")],
                         capture_output=True, text=True, cwd=ROOT, env={"PATH": "/usr/bin:/bin",
                                                                          "PYTHONPATH": str(ROOT)})
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert "not empty" in res.stderr and "rule" in res.stderr
    assert (tmp_path / "stuff" / "keep.txt").read_text() == "mine"


def test_static_kernels_are_the_bodies_only_and_compile(tmp_path):
    """emit_static_kernels: the kernel bodies as static functions, the helpers they use, their work sizes;
    none of CasADi's interface; no NULL tests; the same values as CasADi."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y", 2)
    f = ca.Function("fxt_k1", [x, y], [ca.fmax(x, y[0]) * ca.sin(y[1]), ca.fabs(x) * ca.sign(x)], ["x", "y"], ["a", "b"])
    g = ca.Function("fxt_k2", [x], [ca.expm1(x)], ["x"], ["z"])
    for prec in ("double", "float"):
        text = emit.emit_static_kernels([f, g], prec)
        assert "static int fxt_k1(" in text and "static int fxt_k2(" in text and "#define fxt_k1_SZ_ARG 2" in text
        for gone in ("_name_in", "_sparsity_in", "_checkout", "casadi_s0", "casadi_version", "arg[0]?", "res[0]!=0",
                     "CASADI_PREFIX"):
            assert gone not in text, (prec, gone)
        assert not re.search(r"\bfmaxf?\(", text)          # a comparison, not libm
        real = "float" if prec == "float" else "double"
        src = tmp_path / f"k_{prec}.c"
        src.write_text(f"#include <math.h>\n#include <stdio.h>\ntypedef {real} fxt_real;\ntypedef int fxt_int;\n{text}"
                       "int main(void) {\n  fxt_real x = -0.5, y[2] = {0.25, 1.0}, a, b, z;\n"
                       "  const fxt_real *arg[2]; fxt_real *res[2];\n"
                       "  arg[0] = &x; arg[1] = y; res[0] = &a; res[1] = &b;\n"
                       "  if (fxt_k1(arg, res, 0, 0, 0)) return 1;\n  arg[0] = &x; res[0] = &z;\n"
                       "  if (fxt_k2(arg, res, 0, 0, 0)) return 1;\n"
                       "  printf(\"%.9g %.9g %.9g\\n\", (double)a, (double)b, (double)z);\n  return 0;\n}\n")
        exe = tmp_path / f"k_{prec}"
        subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", str(src), "-lm",
                        "-o", str(exe)], check=True)
        a, b, z = map(float, subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split())
        ref_a, ref_b = (float(v) for v in f(-0.5, [0.25, 1.0]))
        assert a == pytest.approx(ref_a, rel=1e-6) and b == pytest.approx(ref_b, rel=1e-6)
        assert z == pytest.approx(float(g(-0.5)), rel=1e-6)
    with pytest.raises(ValueError, match="NULL"):
        emit.check_kernel_source("a0=arg[1]? arg[1][0] : 0;", "double")
