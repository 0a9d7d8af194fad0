"""The top-level verify/ scripts re-check generated artifacts without the rest of fxtsym."""
import json
import shutil
import subprocess
import sys

import pytest

from conftest import REPO, require_tool
from fxtsym.verification.certificate import certify_phi

CHECK_CERT = REPO / "verify" / "check_certificate.py"
CHECK_GEN = REPO / "verify" / "check_generated.py"
HEAVY = {"fxtsym", "casadi", "sympy", "numpy", "scipy", "mpmath"}


def _run(script, *args):
    r = subprocess.run([sys.executable, "-X", "importtime", str(script), *map(str, args)], capture_output=True,
                       text=True)
    imported = {line.split("|")[-1].strip().split(".")[0] for line in r.stderr.splitlines() if "|" in line}
    return r, imported


@pytest.fixture(scope="module")
def cert3(tmp_path_factory):
    path = tmp_path_factory.mktemp("cert") / "phi_certificate.json"
    path.write_text(json.dumps(certify_phi(3.0).to_dict()))
    return path


def test_check_certificate_verifies_a_true_certificate_without_fxtsym(cert3):
    r, imported = _run(CHECK_CERT, cert3)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    assert "VERIFIED" in r.stdout and "NOT VERIFIED" not in r.stdout
    assert not imported & HEAVY, f"the standalone checker imported {sorted(imported & HEAVY)}"


def test_check_certificate_rejects_a_false_claim(cert3, tmp_path):
    """The boxes of lambda = 3 claimed for lambda = 9, where phi is negative near |x| = 0.36."""
    d = json.loads(cert3.read_text())
    d["lambda"] = 9.0
    bad = tmp_path / "false.json"
    bad.write_text(json.dumps(d))
    r, _ = _run(CHECK_CERT, bad)
    assert r.returncode == 1 and "NOT VERIFIED" in r.stdout


def test_check_generated_accepts_the_repository_folder():
    r, imported = _run(CHECK_GEN, REPO / "generated", "--sources", REPO)
    assert r.returncode == 0, r.stdout
    assert "FAIL" not in r.stdout
    assert not imported & HEAVY


def test_check_generated_names_a_changed_byte_and_an_unlisted_file(tmp_path):
    gen = tmp_path / "generated"
    shutil.copytree(REPO / "generated", gen)
    k = gen / "float" / "fxt_kernels.c"
    data = bytearray(k.read_bytes())
    i = data.index(b"1.0F")
    data[i] = ord("2")
    k.write_bytes(bytes(data))
    (gen / "double" / "stray.c").write_text("int x;\n")
    r, _ = _run(CHECK_GEN, gen)
    assert r.returncode == 1
    assert "float/fxt_kernels.c" in r.stdout and "double/stray.c" in r.stdout


def test_check_generated_compiles_a_folder_given_by_a_relative_path(tmp_path):
    """--compile with a relative folder (gcc runs in a temporary folder: the paths must not be relative to it);
    a C error planted in a kernel is then reported as a compile failure of that precision only."""
    require_tool("gcc", "gcc")
    gen = tmp_path / "generated"
    shutil.copytree(REPO / "generated", gen)
    r = subprocess.run([sys.executable, str(CHECK_GEN), "generated", "--compile"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
    assert "ok   double: gcc" in r.stdout and "ok   float: gcc" in r.stdout
    with (gen / "float" / "fxt_kernels.c").open("a") as f:
        f.write("\nint fxt__planted(void) { int unused; return 0; }\n")
    r = subprocess.run([sys.executable, str(CHECK_GEN), "generated", "--compile"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert "ok   double: gcc" in r.stdout and "FAIL float: gcc" in r.stdout and "unused" in r.stdout
