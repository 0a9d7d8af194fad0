"""The package layout is the pipeline: data flows one way, and the imports show it.

Layers, lowest first (a module may import from its own subpackage and from lower layers only;
two subpackages on the same layer do not import each other)::

    core, vehicles  <-  quadrotor  <-  baselines  <-  scenarios  <-  verify, codegen  <-  sim, design
          <-  campaign, integrations  <-  api  <-  cli

The import graph is read from the source with :mod:`ast` (every ``import``, including those
inside functions), independently of fxtsym's own import scanner in ``fxtsym.codegen.sources``.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "fxtsym"

LAYERS = [("core", "vehicles"), ("quadrotor",), ("baselines",), ("scenarios",), ("verification", "codegen"), ("sim", "gain_design"),
          ("campaigns", "integrations"), ("api",), ("cli",)]
LEVEL = {name: i for i, names in enumerate(LAYERS) for name in names}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _imports(mod: str, path: Path, known) -> set[str]:
    """fxtsym modules imported by ``mod`` (resolved to the longest known module name)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = pkg.split(".")[:len(pkg.split(".")) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            # ``from pkg import mod`` imports the module; ``from pkg import name`` needs pkg itself
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        for n in names:
            while n and n not in known:
                n = n.rpartition(".")[0]
            if n and n != mod and n.startswith("fxtsym"):
                out.add(n)
    return out


def _subpackage(mod: str) -> str | None:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else None


def _graph():
    mods = _modules()
    return mods, {m: _imports(m, p, mods) for m, p in mods.items()}


def test_every_subpackage_has_a_layer():
    mods = _modules()
    subs = {_subpackage(m) for m in mods} - {None, "__main__"}
    assert subs <= set(LEVEL), f"subpackages without a layer in this test: {sorted(subs - set(LEVEL))}"
    top_modules = sorted(m for m in mods if m.count(".") == 1 and (PKG / (m.split('.')[1] + ".py")).is_file())
    assert top_modules == ["fxtsym.__main__"], f"modules beside the subpackages: {top_modules}"


def test_imports_flow_one_way():
    mods, g = _graph()
    bad = []
    for m, deps in g.items():
        sub = _subpackage(m)
        if sub == "__main__":
            sub = "cli"
        for d in deps:
            dsub = _subpackage(d)
            if m == "fxtsym":          # the package root: the bottom layer and the public calls (api) only
                if dsub not in ("core", "api"):
                    bad.append(f"{m} -> {d}")
                continue
            if dsub is None or dsub == sub:
                continue
            if LEVEL[dsub] >= LEVEL[sub]:
                bad.append(f"{m} ({sub}, layer {LEVEL[sub]}) -> {d} ({dsub}, layer {LEVEL[dsub]})")
    assert not bad, "imports against the flow:\n" + "\n".join(sorted(bad))


def test_no_import_cycles():
    mods, g = _graph()
    # depth-first search for a back edge (imports inside functions count: a lazy import that
    # closes a circle is still a circle of the design)
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(g.get(m, ())):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_the_layout_check_sees_a_backward_import(tmp_path, monkeypatch):
    """The check above is not vacuous: an import from core up to sim is reported."""
    fake = tmp_path / "fxtsym"
    (fake / "core").mkdir(parents=True)
    (fake / "sim").mkdir()
    for f in ("__init__.py", "core/__init__.py", "sim/__init__.py", "sim/engine.py"):
        (fake / f).write_text("")
    (fake / "core" / "scalar.py").write_text("from ..sim import engine\n")
    monkeypatch.setattr(sys.modules[__name__], "PKG", fake)
    with pytest.raises(AssertionError, match=r"fxtsym.core.scalar \(core, layer 0\) -> fxtsym.sim"):
        test_imports_flow_one_way()


def test_the_cycle_check_sees_the_old_audit_circle(tmp_path, monkeypatch):
    """The circle of the old flat layout (audit.py gathers audit_scalar's CHECKS inside a function,
    audit_scalar imports ``zero`` from audit) is reported."""
    fake = tmp_path / "fxtsym"
    (fake / "verify" / "audit").mkdir(parents=True)
    for f in ("__init__.py", "verify/__init__.py"):
        (fake / f).write_text("")
    (fake / "verify" / "audit" / "__init__.py").write_text(
        "def zero(e):\n    return e == 0\n\ndef checks():\n    from . import section2a\n    return section2a.CHECKS\n")
    (fake / "verify" / "audit" / "section2a.py").write_text("from . import zero\nCHECKS = []\n")
    monkeypatch.setattr(sys.modules[__name__], "PKG", fake)
    with pytest.raises(AssertionError, match="fxtsym.verify.audit -> fxtsym.verify.audit.section2a -> fxtsym.verify.audit"):
        test_no_import_cycles()


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["simulate", "--help"], ["campaign", "--help"]])
def test_cli_help_imports_no_heavy_library(argv):
    """``fxtsym --help`` / ``--version`` parse before importing what the subcommands need (issue: start fast).

    Checked by an import trace (-X importtime), not by a time: the command must not import CasADi,
    SymPy, NumPy, SciPy or matplotlib."""
    code = "import sys; from fxtsym.cli import main; sys.exit(main(sys.argv[1:]))"
    r = subprocess.run([sys.executable, "-X", "importtime", "-c", code, *argv], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    imported = {line.split("|")[-1].strip().split(".")[0] for line in r.stderr.splitlines() if "|" in line}
    heavy = imported & {"casadi", "sympy", "numpy", "scipy", "matplotlib", "mpmath", "flint", "control"}
    assert not heavy, f"fxtsym {' '.join(argv)} imported {sorted(heavy)}"
