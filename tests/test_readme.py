"""The README's Python example runs as written, and every script in examples/ is run by a test.

The example is taken from the README text itself (its first ``python`` block) and run in a fresh
folder, so that an edit of the README that breaks it fails here.  What it prints is checked against the
figures of an independent flight of the same scenario through the CasADi Functions (another backend
of the same generated artifacts would share the code under test; here the check is only that the
printed values are the flight's, not a claim about the controller).
"""
import re
import subprocess
import sys

import pytest

from conftest import REPO, require_tool

README = REPO / "README.md"
#: every example script and the test that runs it (a new example must be added here and get its test)
EXAMPLES = {"rotorpy_hummingbird.py": "tests/integrations/test_rotorpy.py::test_the_example_script_runs"}


def readme_example() -> str:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert blocks, "the README has no python example"
    return blocks[0]


def test_the_readme_is_at_most_150_lines():
    n = len(README.read_text(encoding="utf-8").splitlines())
    assert n <= 150, f"README.md has {n} lines"


def test_docs_pages_are_short_and_linked():
    text = README.read_text(encoding="utf-8")
    for page in sorted((REPO / "docs").glob("*.md")):
        n = len(page.read_text(encoding="utf-8").splitlines())
        assert n < 150, f"{page.name} has {n} lines"
        if page.name != "README.md":
            assert f"docs/{page.name}" in text, f"the README does not link docs/{page.name}"


def test_every_relative_link_of_the_readme_and_docs_exists():
    pages = [README] + sorted((REPO / "docs").glob("*.md"))
    missing = []
    for page in pages:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if "://" not in target and not (page.parent / target).exists():
                missing.append(f"{page.relative_to(REPO)} -> {target}")
    assert not missing, missing


def test_the_readme_example_runs_as_written(tmp_path):
    require_tool("gcc", "gcc")
    code = readme_example()
    assert len([line for line in code.splitlines() if line.strip()]) <= 10, "the example is more than ten lines"
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert (tmp_path / "controller" / "manifest.json").is_file()
    assert "[controller]" in r.stdout and "  # P" in r.stdout, "the designed scenario with its rules is printed"
    got = re.search(r"\|e_p\| < 5 cm from t = ([0-9.]+) s, RMS after 3 s ([0-9.]+) mm", r.stdout)
    assert got, r.stdout
    import fxtsym
    from fxtsym.sim import engine, metrics
    from fxtsym.sim.artifacts import load_artifacts
    scenario = fxtsym.design("hummingbird").scenario          # the design is deterministic
    ref = metrics.metrics(engine.simulate(scenario, load_artifacts(tmp_path / "controller"), backend="casadi"))
    assert float(got.group(1)) == pytest.approx(ref["t_track_5cm"], abs=0.01)
    assert float(got.group(2)) == pytest.approx(1e3 * ref["ep_rms_after_3s"], rel=1e-3, abs=0.01)


def test_every_example_has_a_test():
    scripts = sorted(p.name for p in (REPO / "examples").glob("*.py"))
    assert scripts == sorted(EXAMPLES), f"examples without an entry in EXAMPLES: {sorted(set(scripts) - set(EXAMPLES))}"
    for test in EXAMPLES.values():
        path, _, name = test.partition("::")
        assert f"def {name}(" in (REPO / path).read_text(encoding="utf-8"), test
