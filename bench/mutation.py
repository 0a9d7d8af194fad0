"""Mutation score of fxtsym's core modules: mutmut's mutants, run against the tests that reach them.

    nice -n 19 .venv/bin/python bench/mutation.py [--modules scalar,checker,...] [--sample N] [--seed S]
                                                  [--jobs J] [--work DIR] [--retest] [--fresh] [--report]

Needs the optional extra ``mutation`` (``pip install -e '.[mutation]'``: mutmut 3.8.1).  Prints, per
module, the mutants tried, killed (a test failed, or the mutant hung: timeout), survived, equivalent
(listed below with the reason) and out of scope, the score killed / (tried - equivalent - out of scope),
and every survivor with its diff.  Results are kept in ``<work>/results.json`` (default work: ./mutants/)
as they come (Ctrl-C keeps them); a rerun skips what is done (``--retest`` runs the survivors again, after
tests were added; ``--fresh`` forgets everything).  The result of a mutant whose diff changed is dropped.

How it works, and why not ``mutmut run``:

* **Mutants**: mutmut's operators and trampolines (``mutmut.mutation.file_mutation.mutate_file_contents``)
  on the modules of ``[tool.mutmut] only_mutate`` in pyproject.toml, written into a copy of the
  repository (``<work>/w0``, ``w1``, ...; the source tree is never touched).  The mutant under test is
  chosen at run time by the environment variable MUTANT_UNDER_TEST, as mutmut does.
* **Which tests**: each test *file* is run once in its own process with the trampolines in mutmut's
  "stats" mode, recording every mutated function it reaches -- at import, in fixtures and in tests.
  A mutant is run against the files that reach its function, fastest first, stopping at the first
  failure (``-x``).  (``mutmut run`` attributes calls made while a test module is imported or a
  session fixture is built to whichever test runs next, and forks its workers from a process in which
  the test modules were already imported, so module-level objects such as a CasADi Function built
  from the controller at import keep the unmutated code: mutants would survive for the wrong reason.)
  Here every mutant runs in a process forked *before* fxtsym and the tests are imported (third-party
  libraries are preloaded), so everything is built from the mutant.
* **generated/**: the simulator runs the controller from ``generated/``.  For a mutant of a function
  that ``fxtsym generate`` reaches (recorded like a test file), generated/ is regenerated from the
  mutant before the first test file that reads it, and those files (tests/sim, the generated/ checks)
  are added to its tests; for other mutants generated/ is the unmutated generation of the copy.  So the test that compares
  generated/ with a fresh generation (test_repository_generated_folder_is_a_fresh_generation) passes
  for every mutant and kills nothing: it checks that the checked-in folder is up to date, which says
  nothing about behaviour (in the copy the sources are rewritten by mutmut, so without regenerating it
  would "kill" every mutant by the source hash alone).  test_generating_in_two_processes_is_byte_identical
  is deselected: its subprocess runs with a clean environment, i.e. the unmutated code, so it would
  kill every mutant that changes the generated code by comparing it with the original, not by behaviour.
* **Equivalent and out-of-scope mutants** are listed in :data:`EQUIVALENT` and :data:`OUT_OF_SCOPE`,
  keyed by the function and the changed line, each with its reason.
"""
from __future__ import annotations

import argparse
import fnmatch
import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: deselected in every run (see the docstring): the two-process generation runs with a clean environment (the
#: unmutated code); the benchmark script's run asks git for its baseline, and the copy is not a checkout
DESELECT = ["tests/codegen/test_codegen_generate.py::test_generating_in_two_processes_is_byte_identical",
            "tests/codegen/test_codegen_m4f.py::test_bench_script_runs"]
#: test folders not run against mutants: the campaign tests fly through `fxtsym campaign` in subprocesses
#: started in a temporary working folder (and Dask workers), where mutmut's trampolines cannot find the
#: [tool.mutmut] configuration; the flights they check are the simulator's, which tests/sim covers in-process
EXCLUDED_TESTS = ("tests/campaigns/",)
#: the pseudo test file of the stats: what `fxtsym generate` reaches
GENERATE = "<fxtsym generate>"
#: modules whose mutants change what `fxtsym generate` writes (its import closure in these folders)
GENERATION_DIRS = ("fxtsym/core/", "fxtsym/quadrotor/")
#: test files that read generated/ (run for every mutant of a module in GENERATION_DIRS)
GENERATED_READERS = ("tests/sim/", "tests/codegen/test_codegen_generate.py", "tests/verification/test_standalone_harness.py")
PRELOAD = ("numpy", "scipy", "scipy.integrate", "scipy.optimize", "scipy.linalg", "scipy.spatial.transform",
           "sympy", "casadi", "mpmath", "flint", "control", "matplotlib", "matplotlib.pyplot", "pytest",
           "hypothesis", "libcst", "mutmut.mutation.trampoline")

#: (module, function, removed line, added line) -> why the mutant cannot change behaviour
EQUIVALENT: dict[tuple[str, str, str, str], str] = {
    ("fxtsym/core/scalar.py", "CasadiBackend.tanhc_pow",
     "return ca.if_else(r < self.r_small, ca.exp(e), ca.tanh(r) * ca.exp(e - 0.5 * L))",
     "return ca.if_else(r <= self.r_small, ca.exp(e), ca.tanh(r) * ca.exp(e - 0.5 * L))"):
        "only r = r_small exactly changes branch, where the two branches differ by the factor tanh(r)/r = 1 - r^2/3 "
        "= 1 - 3e-17 (double) / 1 - 3e-9 (float), below half an ulp",
    ("fxtsym/core/intervals.py", "compile_arb", "if x.is_Rational and x.q <= 64:", "if x.is_Rational and x.q <= 65:"):
        "a rational exponent with denominator 65 then uses arb's 65th root instead of exp(x log b): both are "
        "rigorous enclosures of b^(p/65) for b > 0 and NaN for b < 0",
    ("fxtsym/verification/conditions.py", "lemma22", "T1 + g_inf / (2 * k * m) if ok else math.inf,",
     "T1 + g_inf / (3 * k * m) if ok else math.inf,"):
        "g_inf = +inf (the series of (10) diverges), so the bound (9) is +inf whatever positive factor divides it",
    ("fxtsym/core/so3.py", "quat_normalize", "return ca.if_else(ok, qs / ca.if_else(ok, n, 1.0), ca.vertcat(1, 0, 0, 0))",
     "return ca.if_else(ok, qs / ca.if_else(ok, n, 2.0), ca.vertcat(1, 0, 0, 0))"):
        "the inner guard's value is used only when q = 0, where the outer if_else returns the identity instead",
    ("fxtsym/verification/positivity_brackets.py", "_bracket_end", "cin = certify_phi(lin, with_min=False)", "cin = certify_phi(lin, )"):
        "with_min only adds the (non-rigorous, unused here) mpmath min/argmin to the certificate; the bracket is the same",
    ("fxtsym/verification/bounds.py", "sup_abs", "if v > best:", "if v >= best:"):
        "differs only on an exact tie: the proved lower bound is the same value; argmax then names another point "
        "where |f| takes that same value",
    ("fxtsym/verification/phi_minimum.py", "phi_min", "m2, x2 = phi_min_of_c(c, 45)", "m2, x2 = phi_min_of_c(c, 46)"):
        "the cross-check runs at 46 instead of 45 digits: both agree with the 30-digit run to 1e-25, and the "
        "returned floats are the same",
    ("fxtsym/verification/checker.py", "_chk_dpsi", "t = arb_series([A, 1], prec=2)", "t = arb_series([A, 1], prec=None)"):
        "prec is the series length: with the default length more Taylor terms are carried, the coefficient of order "
        "1 (the enclosure of psi') is the same",
    ("fxtsym/verification/phi_minimum.py", "_grid",
     "small = [mp.power(10, -mp.mpf(j) / 25) for j in range(300, 58, -1)]   # [1e-12, 0.0048]",
     "small = [mp.power(10, -mp.mpf(j) / 25) for j in range(300, 58, -2)]   # [1e-12, 0.0048]"):
        "the grid only brackets the local minima, which are then the roots of phi' found in the bracket: with every "
        "second point of [1e-12, 0.0048] the same roots are found (phi_min equal to the last bit for lambda = 1.9, "
        "2, 3, 5, 8, 1e3, 1e6, 1e9, 1e12, where the dip moves through that part of the grid)",
    ("fxtsym/verification/phi_minimum.py", "phi_min_of_c", "for i in range(1, len(xs) - 1):", "for i in range(2, len(xs) - 1):"):
        "grid index 1 (x = 1.096e-12) would be a local minimum only if phi's dip (near 0.3 c^(-1/2)) were there, "
        "i.e. c ~ 1e23; phi_min refuses c > 1e22 (PHI_MIN_C_MAX), where the dip is at 2.4e-12 or above (index >= 9)",
    ("fxtsym/verification/phi_minimum.py", "phi_min_of_c",
     "cands.append((1 / mp.tanh(1), mp.mpf(0)))     # x = 0 (a local maximum, never the minimum)",
     "cands.append((2 / mp.tanh(1), mp.mpf(0)))     # x = 0 (a local maximum, never the minimum)"):
        "phi(x) = (1 - 2|x|/3)/tanh(1) + o(x), so phi(0) = 1/tanh(1) is a local maximum and a dip below it is on the "
        "grid for every c <= 1e22 (c > 1/2: phi -> oo; c = 1/2: phi -> 1/tanh 1 from below); the candidate x = 0 "
        "never wins, and the limit test lim < best does not reach it: any value >= 1/tanh(1) gives the same result",
    ("fxtsym/verification/checker.py", "_chk_box", "if arb(_chk_p(X, c).lower()) * L / arb(1).tanh() >= arb(phi_lb):",
     "if arb(_chk_p(X, c).lower()) * L / arb(1).tanh() > arb(phi_lb):"):
        "differs only when the lower end of the enclosure equals the stated float bound exactly; the box is then "
        "subdivided and each half (a tighter enclosure) compared again, so the verdict changes only if exact ties "
        "recur down to the depth limit",
    ("fxtsym/verification/checker.py", "_chk_tail",
     "k = 2 * Ra ** 2 - 2 * Ra.sqrt() - arb(2).log() - arb(1.5) * Ra.log() - Ra.log().log()",
     "k = 2 * Ra ** 2 - 2 * Ra.sqrt() - arb(2).log() - arb(1.5) * Ra.log() + Ra.log().log()"):
        "the check k(R) > 0 runs only for R >= 2 (checked first), where k and the mutant's k + 2 ln ln R are both "
        "positive and increasing (k(2) = 3.80, mutant 3.07; d/dR >= 8 - 0.71 - 0.75 - 0.73 > 0): the same verdict",
    ("fxtsym/quadrotor/controller.py", "variant_of",
     'return getattr(ctl, "variant", "paper") if ctl is not None else "paper"',
     'return getattr(ctl, "variant", "PAPER") if ctl is not None else "paper"'):
        "a scenario's [controller] section is a fxtsym.scenarios.model.Controller, a frozen dataclass whose field "
        "variant always exists (default 'paper'): getattr's default is never used",
}
#: (module, function) -> why no mutant of it can change fxtsym's behaviour
EQUIVALENT_FUNCTIONS: dict[tuple[str, str], str] = {
    ("fxtsym/core/scalar.py", "SympyBackend.sym"): "never called (the SymPy backend's primitives used by tau, phi, h are "
                                                  "tanhc_pow, pow_sech2, ysech2, powt, log0); dead code",
    ("fxtsym/core/scalar.py", "SympyBackend.tanhc"): "never called (tau/x uses tanhc_pow); dead code",
    ("fxtsym/core/scalar.py", "SympyBackend.sech2"): "never called (the SymPy ysech2 writes y/cosh(y)^2 itself); dead code",
}
_LEAD = ("the flight-ready variant and the airframe with rotors (a named deviation from the paper): not among "
         "the paper's laws this sample scores; tested in tests/quadrotor/test_practical.py, test_mixer.py, "
         "tests/codegen/test_codegen_practical.py and bench/bench_practical.py")
#: (module, where, regex, reason): mutants not scored here.  where = "line": the removed line matches (a line
#: only the practical variant or an airframe with rotors executes); "change": the changed text (widened to
#: whole words) matches, so that a mutant of the paper's part of a shared line stays in scope.
OUT_OF_SCOPE: list[tuple[str, str, str, str]] = [
    ("fxtsym/sim/model.py", "line", r"f_cmd|\bW\b = |Z\[NX:NX \+ 4\]|\bro\.|allocation|rotor_positions|NX \+ \(4", _LEAD),
    ("fxtsym/sim/model.py", "change", r"time_constant|rotors|\bro\b|_lagged|mass \* scn\.vehicle\.gravity / 4", _LEAD),
    ("fxtsym/sim/metrics.py", "change", r"rotor|_limited|demand|authority|saturat|variant", _LEAD),
    ("fxtsym/sim/metrics.py", "line", r"rotor_cmd\(|r\.rotor is not None", _LEAD),
    ("fxtsym/quadrotor/controller.py", "line", r"rotors = True|practical\.|out\[\"params\"\] \+=|out\[\"command\"\] \+=|"
     r"rotor_positions|\brx, ry\b|\br = v\.rotors|extra\[|vals\.update|pr = scenario\.practical|\bpr\.|"
     r"\br\.(k_f|thrust_min|thrust_max|spin|c_tau_f|layout|arm)\b|^\"(position_boundary|"
     r"error_margin|max_tilt|use_eq39|attitude_rate_margin)", _LEAD),
    ("fxtsym/quadrotor/controller.py", "change", r"practical|rotor|ROTOR|mixer|\bmix\b|demand|use_eq39|thrust_norm|"
     r"position_boundary|error_linear|error_margin|s_cap|thrust_headroom|max_tilt|attitude_rate|feasible_wrench|"
     r"limit_acceleration|thrust_command|attitude_surface|position_shaping|_has_rotors|variant|quav_step_practical|"
     r"VARIANTS|rotor_command|prioritized_mix|k_f|spin|c_tau_f", _LEAD),
    ("fxtsym/core/general.py", "change", r"shaping|Shaping|sigma|dsigma|h_arg|switch", _LEAD),
    ("fxtsym/core/general.py", "line", r"sigma, dsigma = |s = x1_dot \+ b \* sigma|sg = shaping|bracket = \(f_val \+ gains\.k_s \* sg \* S\.h\(shaping|"
     r"\+ b \* dsigma", _LEAD),
    ("fxtsym/quadrotor/position.py", "change", r"shaping", _LEAD),
    ("fxtsym/quadrotor/attitude.py", "change", r"surface|_jvp|jtimes|eps_dot", _LEAD),
    ("fxtsym/quadrotor/attitude.py", "line", r"eps_dot = |inner = R_e\.T @ omega_d_dot - skew\(omega_b\) @ \(R_e\.T @ omega_d\) - K0tau0 - _jvp|"
     r"xs, vs = |jv = ca\.jtimes|return ca\.substitute", _LEAD),
]
#: (module, function) -> functions only the practical variant or rotors use
OUT_OF_SCOPE_FUNCTIONS: dict[tuple[str, str], str] = {
    ("fxtsym/sim/metrics.py", "_limited"): _LEAD,
    ("fxtsym/sim/model.py", "_lagged"): _LEAD,
    ("fxtsym/quadrotor/attitude.py", "_jvp"): _LEAD,
    ("fxtsym/quadrotor/controller.py", "build_mix"): _LEAD,
    ("fxtsym/quadrotor/controller.py", "_has_rotors"): _LEAD,
}


def _changed_text(minus: str, plus: str) -> str:
    """The part of the removed line the mutant changed, widened to whole words."""
    p = 0
    while p < min(len(minus), len(plus)) and minus[p] == plus[p]:
        p += 1
    q = 0
    while q < min(len(minus), len(plus)) - p and minus[len(minus) - 1 - q] == plus[len(plus) - 1 - q]:
        q += 1
    a, b = p, len(minus) - q
    while a > 0 and (minus[a - 1].isalnum() or minus[a - 1] in "_."):
        a -= 1
    while b < len(minus) and (minus[b].isalnum() or minus[b] == "_"):
        b += 1
    return minus[a:b]


# ------------------------------------------------------------------------------------------------ setup

def _config_modules() -> list[str]:
    import tomllib
    return tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["mutmut"]["only_mutate"]


def _tracked_files() -> list[str]:
    out = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout
    return [p for p in out.splitlines() if p and not p.startswith(("mutants/", "report/"))]


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def _changed_lines(diff: str):
    minus = [ln[1:].strip() for ln in diff.splitlines() if ln.startswith("-") and not ln.startswith("---")]
    plus = [ln[1:].strip() for ln in diff.splitlines() if ln.startswith("+") and not ln.startswith("+++")]
    return " / ".join(minus), " / ".join(plus)


def sync_copy(dest: Path, plan: dict) -> bool:
    """Bring the copy up to date: every tracked file, with the target modules replaced by their mutmut
    trampoline files.  Returns True if a file outside tests/ changed (generated.clean is then stale)."""
    changed = False
    for p in _tracked_files():
        src = REPO / p
        if not src.is_file():
            continue
        data = plan[p]["code"].encode() if p in plan else src.read_bytes()
        out = dest / p
        if out.is_file() and out.read_bytes() == data:
            continue
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(data)
        changed = changed or not p.startswith("tests/")
    return changed


def make_plan(modules) -> dict:
    """{module path: {"source": sha, "code": trampolined source, "mutants": {name: {function, diff, minus, plus}}}}."""
    old = os.getcwd()
    os.chdir(REPO)                       # mutmut reads [tool.mutmut] from ./pyproject.toml
    try:
        from difflib import unified_diff

        import libcst as cst
        from mutmut.mutation.diff_apply import read_mutant_function, read_original_function
        from mutmut.mutation.file_mutation import mutate_file_contents
        from mutmut.utils.format_utils import get_mutant_name, orig_function_and_class_names_from_key
        plan = {}
        for mod in modules:
            src = (REPO / mod).read_text()
            mf = mutate_file_contents(mod, src)
            parsed = cst.parse_module(mf.code)            # once per module (mutmut's show parses per mutant)
            muts = {}
            for name in mf.mutant_names:
                key = get_mutant_name(Path(mod), name)
                a_, b_ = (cst.Module([f]).code.strip() for f in (read_original_function(parsed, key),
                                                                   read_mutant_function(parsed, key)))
                diff = "\n".join(unified_diff(a_.split("\n"), b_.split("\n"), fromfile=mod, tofile=mod, lineterm=""))
                fn, cls = orig_function_and_class_names_from_key(key)
                minus, plus = _changed_lines(diff)
                muts[key] = {"function": f"{cls}.{fn}" if cls else fn, "diff": diff, "minus": minus, "plus": plus,
                             "mangled": key.partition("__mutmut_")[0]}
            plan[mod] = {"source": _sha(src.encode()), "code": mf.code, "mutants": muts}
        return plan
    finally:
        os.chdir(old)


GEN_STATS = '''
import json, os, sys
from pathlib import Path
from fxtsym.codegen import generate
from mutmut.state import state
generate(Path(sys.argv[1]))
with open(os.environ["FXT_MUTATION_STATS"], "w") as f:
    json.dump({"hits": sorted(state()._stats), "exit": 0}, f)
'''

STATS_PLUGIN = '''
import json, os
def pytest_sessionfinish(session, exitstatus):
    from mutmut.state import state
    with open(os.environ["FXT_MUTATION_STATS"], "w") as f:
        json.dump({"hits": sorted(state()._stats), "exit": int(exitstatus)}, f)
'''


def _child_env(work: Path, mutant: str) -> dict:
    env = dict(os.environ)
    env.pop("CI", None)
    env["PYTHONPATH"] = str(work) + os.pathsep + env.get("PYTHONPATH", "")
    env["MUTANT_UNDER_TEST"] = mutant
    env["PY_IGNORE_IMPORTMISMATCH"] = "1"
    env["MUTMUT_DEPENDENCY_DEPTH"] = "-1"
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[k] = "1"
    return env


def _stats_key(work: Path, f: str) -> str:
    """A test file's stats are valid while it and the package (the copy's fxtsym/) are unchanged."""
    pkg = sorted((work / "fxtsym").rglob("*.py"))
    return _sha((work / f).read_bytes() + b"".join(p.read_bytes() for p in pkg))


def collect_stats(work: Path, out: Path) -> dict:
    """Per test file: the mutated functions it reaches (trampolines in 'stats' mode), its duration, its outcome.
    Only files whose key (:func:`_stats_key`) changed are run again."""
    (work / "_fxt_mutation_stats.py").write_text(STATS_PLUGIN)
    files = sorted(f for f in (str(p.relative_to(work)) for p in (work / "tests").rglob("test_*.py"))
                   if not f.startswith(EXCLUDED_TESTS))
    stats = json.loads(out.read_text()) if out.is_file() else {}
    stats = {f: v for f, v in stats.items() if f in files}
    (work / "_fxt_mutation_gen.py").write_text(GEN_STATS)
    for f in files + [GENERATE]:
        key = _stats_key(work, "_fxt_mutation_gen.py" if f == GENERATE else f)
        if stats.get(f, {}).get("key") == key:
            continue
        tmp = Path(tempfile.mkstemp(suffix=".json")[1])
        env = _child_env(work, "stats")
        env["FXT_MUTATION_STATS"] = str(tmp)
        t0 = time.perf_counter()
        if f == GENERATE:           # what `fxtsym generate` reaches (the tests of generated/ depend on it)
            cmd = [sys.executable, "_fxt_mutation_gen.py", tempfile.mkdtemp(prefix="fxt-mut-gen-")]
        else:
            cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "-p", "_fxt_mutation_stats",
                   f] + [f"--deselect={d}" for d in DESELECT]
        r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True)
        dur = time.perf_counter() - t0
        data = json.loads(tmp.read_text()) if tmp.stat().st_size else {"hits": [], "exit": r.returncode}
        tmp.unlink()
        print(f"  stats {f}: {len(data['hits'])} functions, {dur:.1f} s, exit {data['exit']}", flush=True)
        if data["exit"] not in (0, 5):
            print(r.stdout[-3000:], r.stderr[-2000:])
            raise SystemExit(f"the unmutated tests of {f} fail in the copy (exit {data['exit']}); fix that first")
        stats[f] = {"hits": data["hits"], "seconds": dur, "exit": data["exit"], "key": key}
        out.write_text(json.dumps(stats, indent=1))
    return stats


# ------------------------------------------------------------------------------------------------ running

def _preload():
    import importlib
    for m in PRELOAD:
        try:
            importlib.import_module(m)
        except Exception:       # a library that does not import is simply not preloaded
            pass


def _run_child(work: Path, mutant: str, files: list[str], regenerate: bool, restore_clean: bool) -> int:
    """In a forked process: select the mutant, prepare generated/, run pytest; returns its exit code."""
    os.chdir(work)
    sys.path.insert(0, str(work))
    env = _child_env(work, mutant)
    os.environ.clear()
    os.environ.update(env)
    os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = tempfile.mkdtemp(prefix="fxt-hyp-")
    from mutmut.mutation.trampoline import set_mutant_under_test
    set_mutant_under_test(mutant)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    gen = work / "generated"
    if restore_clean:
        shutil.rmtree(gen, ignore_errors=True)
        shutil.copytree(work / "generated.clean", gen)
    import fxtsym
    if not Path(fxtsym.__file__).resolve().is_relative_to(work.resolve()):
        return 97                  # the copy is not the code under test: never count this as a kill
    import pytest
    args = ["-x", "-q", "-p", "no:cacheprovider", "-p", "no:randomly", "--hypothesis-seed=0"]
    args += [f"--deselect={d}" for d in DESELECT]
    # one file at a time, fastest first: the first failing file ends the run without collecting the others
    # (collection imports a test module, which may build the controller); generated/ is regenerated from
    # the mutant just before the first file that reads it
    base = Path(tempfile.mkdtemp(prefix="fxt-mut-"))       # private pytest temp dirs (other runs share /tmp)
    try:
        for i, f in enumerate(files):
            if regenerate and f.startswith(GENERATED_READERS):
                regenerate = False
                shutil.rmtree(gen, ignore_errors=True)
                try:
                    from fxtsym.codegen import generate
                    generate(gen)
                except BaseException:  # the mutant breaks `fxtsym generate`: that is a behaviour change
                    return 1
            rc = int(pytest.main(args + [f"--basetemp={base / str(i)}", f]))
            if rc not in (0, 5):
                return rc
        return 0
    finally:
        shutil.rmtree(base, ignore_errors=True)
        shutil.rmtree(os.environ["HYPOTHESIS_STORAGE_DIRECTORY"], ignore_errors=True)


class Slot:
    def __init__(self, path: Path):
        self.path = path
        self.dirty = False          # generated/ holds a mutant's generation
        self.pid = None
        self.job = None
        self.t0 = 0.0
        self.limit = 0.0


def status_of(code) -> str:
    # pytest: 1 = a test failed, 2 = errors during collection (the mutant raises when a test module is
    # imported, e.g. while it builds the controller), 3 = internal error, 5 = no tests collected
    return {0: "survived", 1: "killed", 2: "killed", 3: "killed", 5: "no tests", 97: "error (copy not imported)",
            "timeout": "timeout"}.get(code, f"error (exit {code})")


def run_all(jobs_list, slots, results, res_file):
    """jobs_list: [(mutant, files, regenerate, limit, diff hash)]; results updated and saved after each mutant."""
    _preload()
    todo = list(jobs_list)
    n_total = len(todo)
    done = 0
    t_start = time.perf_counter()

    def save():
        tmp = res_file.with_suffix(".tmp")
        tmp.write_text(json.dumps(results, indent=1))
        tmp.replace(res_file)

    try:
        while todo or any(s.pid for s in slots):
            for s in slots:
                if s.pid is None and todo:
                    mutant, files, regen, limit, dh = todo.pop(0)
                    restore = (not regen) and s.dirty
                    pid = os.fork()
                    if pid == 0:
                        code = 98
                        try:
                            code = _run_child(s.path, mutant, files, regen, restore)
                        finally:
                            os._exit(code)
                    s.pid, s.job, s.t0, s.limit = pid, (mutant, files, regen, dh), time.perf_counter(), limit
                    s.dirty = regen
            time.sleep(0.05)
            for s in slots:
                if s.pid is None:
                    continue
                pid, st = os.waitpid(s.pid, os.WNOHANG)
                elapsed = time.perf_counter() - s.t0
                if pid == 0 and elapsed < s.limit:
                    continue
                if pid == 0:
                    os.kill(s.pid, signal.SIGKILL)
                    os.waitpid(s.pid, 0)
                    code = "timeout"
                    s.dirty = True          # generated/ may be half written
                else:
                    code = os.waitstatus_to_exitcode(st)
                mutant = s.job[0]
                results[mutant] = {"status": status_of(code), "seconds": round(elapsed, 2), "files": len(s.job[1]),
                                   "diff": s.job[3]}
                s.pid = None
                done += 1
                rate = (time.perf_counter() - t_start) / done
                print(f"[{done}/{n_total}] {results[mutant]['status']:9s} {elapsed:6.1f} s  {mutant}"
                      f"   (eta {rate * (n_total - done) / 60:.0f} min)", flush=True)
                save()
    except KeyboardInterrupt:
        for s in slots:
            if s.pid:
                os.kill(s.pid, signal.SIGKILL)
                os.waitpid(s.pid, 0)
        save()
        print("interrupted: finished results are kept", flush=True)
        raise SystemExit(130)


# ------------------------------------------------------------------------------------------------ report

_SYM = re.compile(r'(\.sym\()"[^"]*"')


def _only_a_symbol_name(minus: str, plus: str) -> bool:
    """The mutant only renames a CasADi symbol (ca.SX.sym("name", ...)): a label, no value depends on it."""
    return minus != plus and _SYM.search(minus) is not None and _SYM.sub(r'\1"?"', minus) == _SYM.sub(r'\1"?"', plus)


def _drops_the_layout(minus: str, plus: str) -> bool:
    """The mutant drops the layout argument ``lay`` (or passes None): then the paper's LAYOUT is used, which is
    what layout_for() gives for the paper scenario; only the practical/rotor layouts differ."""
    for mt in re.finditer(r"\blay\b", minus):
        a, b = mt.start(), mt.end()
        if plus in (minus[:a] + "None" + minus[b:], minus[:a] + minus[b:]):
            return True
    return False


def _only_the_cse_option(minus: str, plus: str) -> bool:
    """The mutant turns off CasADi's common-subexpression elimination, which only merges identical subexpressions."""
    opt = '{"cse": True}'
    return opt in minus and plus in (minus.replace(", " + opt, ", "), minus.replace(opt, '{"cse": False}'),
                                     minus.replace(opt, "None"))


def classify(mod: str, m: dict) -> tuple[str | None, str]:
    if _only_the_cse_option(m["minus"], m["plus"]):
        return "equivalent", "cse (common-subexpression elimination) only merges identical subexpressions: same values"
    if mod == "fxtsym/quadrotor/controller.py" and _drops_the_layout(m["minus"], m["plus"]):
        return "out of scope", "layout of the practical variant or of an airframe with rotors: " + _LEAD
    if _only_a_symbol_name(m["minus"], m["plus"]):
        return "equivalent", ("renames a CasADi symbol (ca.SX.sym/MX.sym): the name is a label for printing, no "
                              "computed value, Function input/output name or generated C depends on it")
    key = (mod, m["function"], m["minus"], m["plus"])
    if key in EQUIVALENT:
        return "equivalent", EQUIVALENT[key]
    if (mod, m["function"]) in EQUIVALENT_FUNCTIONS:
        return "equivalent", EQUIVALENT_FUNCTIONS[(mod, m["function"])]
    if (mod, m["function"]) in OUT_OF_SCOPE_FUNCTIONS:
        return "out of scope", OUT_OF_SCOPE_FUNCTIONS[(mod, m["function"])]
    for mpath, where, rx, why in OUT_OF_SCOPE:
        text = m["minus"] if where == "line" else _changed_text(m["minus"], m["plus"])
        if mpath == mod and re.search(rx, text):
            return "out of scope", why
    return None, ""


def report(plan, results, modules, out=sys.stdout):
    rows, survivors, other = [], [], []
    totals = dict(tried=0, killed=0, timeout=0, survived=0, equivalent=0, scope=0, nocover=0)
    for mod in modules:
        c = dict(tried=0, killed=0, timeout=0, survived=0, equivalent=0, scope=0, nocover=0)
        for name, m in plan[mod]["mutants"].items():
            r = results.get(name)
            if r is None:
                continue
            c["tried"] += 1
            kind, why = classify(mod, m)
            st = r["status"]
            if st in ("killed", "timeout"):
                c["killed" if st == "killed" else "timeout"] += 1
            elif kind == "equivalent":
                c["equivalent"] += 1
                other.append((mod, name, "equivalent", why, m["diff"]))
            elif kind == "out of scope":
                c["scope"] += 1
            elif st == "survived" or st == "no tests":
                c["survived"] += 1
                c["nocover"] += st == "no tests"
                survivors.append((mod, name, st, m["diff"]))
            else:
                c["survived"] += 1
                survivors.append((mod, name, st, m["diff"]))
        for k in totals:
            totals[k] += c[k]
        rows.append((mod, c))
    w = max(len(m) for m in modules) + 2

    def line(label, c):
        scored = c["tried"] - c["equivalent"] - c["scope"]
        score = 100.0 * (c["killed"] + c["timeout"]) / scored if scored else float("nan")
        return (f"{label:<{w}} {c['tried']:6d} {c['killed']:7d} {c['timeout']:7d} {c['survived']:8d} "
                f"{c['equivalent']:10d} {c['scope']:12d}  {score:6.1f}%")

    print(f"{'module':<{w}} {'tried':>6} {'killed':>7} {'timeout':>7} {'survived':>8} {'equivalent':>10} "
          f"{'out of scope':>12}  {'score':>7}", file=out)
    for mod, c in rows:
        if c["tried"]:
            print(line(mod, c), file=out)
    print(line("all", totals), file=out)
    print("\nscore = (killed + timeout) / (tried - equivalent - out of scope)", file=out)
    if survivors:
        print(f"\n{len(survivors)} survivors:", file=out)
        for mod, name, st, diff in survivors:
            print(f"\n# {name} ({st})\n{diff}", file=out)
    if other:
        print(f"\n{len(other)} equivalent mutants (not scored):", file=out)
        for mod, name, _, why, diff in other:
            print(f"\n# {name}: {why}\n{diff}", file=out)
    return totals


# ------------------------------------------------------------------------------------------------ main

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--modules", help="comma-separated module names or globs (default: all of [tool.mutmut] only_mutate)")
    ap.add_argument("--sample", type=int, default=0, help="at most N random mutants per module (0: all)")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--mutants", nargs="*", help="only these mutant names (globs)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--work", type=Path, default=REPO / "mutants")
    ap.add_argument("--fresh", action="store_true", help="forget earlier results")
    ap.add_argument("--retest", action="store_true", help="run the survivors again (after adding tests)")
    ap.add_argument("--report", action="store_true", help="only print the report of the results so far")
    ap.add_argument("--timeout-factor", type=float, default=4.0)
    a = ap.parse_args(argv)

    allmods = _config_modules()
    modules = allmods
    if a.modules:
        pats = [p.strip() for p in a.modules.split(",") if p.strip()]
        modules = [m for m in allmods if any(fnmatch.fnmatch(m, p) or Path(m).stem == p or m == p for p in pats)]
        if not modules:
            ap.error(f"--modules {a.modules!r} matches none of {allmods}")
    work = a.work
    work.mkdir(parents=True, exist_ok=True)
    plan_file, res_file = work / "plan.json", work / "results.json"
    plan = json.loads(plan_file.read_text()) if plan_file.is_file() and not a.fresh else {}
    stale = [m for m in allmods if plan.get(m, {}).get("source") != _sha((REPO / m).read_bytes())]
    if stale:
        print(f"making the mutants of {len(stale)} module(s) ...", flush=True)
        plan.update(make_plan(stale))
        plan = {m: plan[m] for m in allmods}
        plan_file.write_text(json.dumps(plan))
    results = json.loads(res_file.read_text()) if res_file.is_file() and not a.fresh else {}
    diffs = {n: _sha(m["diff"].encode()) for mod in plan for n, m in plan[mod]["mutants"].items()}
    results = {n: r for n, r in results.items() if diffs.get(n) == r.get("diff")}     # drop results of changed mutants
    for r in results.values():
        if r["status"] == "error (exit 2)":          # recorded before exit 2 (collection error) counted as killed
            r["status"] = "killed"
    if a.report:
        report(plan, results, modules)
        return 0

    slots = [Slot(work / f"w{i}") for i in range(max(a.jobs, 1))]
    for s in slots:
        changed = sync_copy(s.path, plan)
        clean = s.path / "generated.clean"
        if changed or not clean.is_dir():
            print(f"generating the unmutated generated/ of {s.path.name} ...", flush=True)
            env = _child_env(s.path, "")
            for d in (s.path / "generated", clean):
                shutil.rmtree(d, ignore_errors=True)
            subprocess.run([sys.executable, "-m", "fxtsym.cli", "generate", "--out", "generated"], cwd=s.path, env=env,
                           check=True, capture_output=True)
            shutil.copytree(s.path / "generated", clean)
    print("which test files reach which functions (a clean run of each new or changed file) ...", flush=True)
    stats = collect_stats(slots[0].path, work / "stats.json")
    gen_hits = set(stats.pop(GENERATE)["hits"])
    readers = sorted(f for f in stats if f.startswith(GENERATED_READERS))

    jobs = []
    for mod in modules:
        names = sorted(plan[mod]["mutants"])
        if a.sample and len(names) > a.sample:
            names = sorted(random.Random(f"{a.seed}:{mod}").sample(names, a.sample))
        if a.mutants:
            names = [n for n in names if any(fnmatch.fnmatch(n, p) for p in a.mutants)]
        regen = mod.startswith(GENERATION_DIRS)
        for name in names:
            old = results.get(name, {}).get("status")
            m = plan[mod]["mutants"][name]
            if old is not None and not a.mutants and not (a.retest and old in ("survived", "no tests")
                                                          and classify(mod, m)[0] is None):
                continue
            files = [f for f, s in stats.items() if m["mangled"] in s["hits"]]
            mregen = regen and m["mangled"] in gen_hits      # the mutant can change what generate writes
            if mregen:
                files = sorted(set(files) | set(readers))
            if not files:
                results[name] = {"status": "no tests", "seconds": 0.0, "files": 0, "diff": diffs[name]}
                continue
            files.sort(key=lambda f: (f.startswith(GENERATED_READERS), stats[f]["seconds"]))
            limit = a.timeout_factor * sum(stats[f]["seconds"] for f in files) + 60.0
            jobs.append((name, files, mregen, limit, diffs[name]))
    print(f"{len(jobs)} mutants to run ({sum(len(plan[m]['mutants']) for m in modules)} in the selected modules), "
          f"{len(slots)} job(s)", flush=True)
    if jobs:
        run_all(jobs, slots, results, res_file)
    res_file.write_text(json.dumps(results, indent=1))
    print()
    report(plan, results, modules)
    return 0


if __name__ == "__main__":
    sys.exit(main())
