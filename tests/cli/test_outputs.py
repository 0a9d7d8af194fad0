"""One rule for the output folder of every command.

A folder holding files the command did not write is refused (exit 2, one line, nothing
written) unless --force; a folder holding a generate manifest is written by generate only;
--out naming a file or an unwritable place is a one-line error; generate cleans up what an
interrupted run left and swaps its folder so that a concurrent reader always sees a manifest.
"""
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import REPO, require_tool

from fxtsym.cli import main
from fxtsym.codegen import output
from fxtsym.core.files import OUTPUT_MARKER, TMP_PREFIX

SIM = ["simulate", "--duration", "0.2", "--no-step-check", "--no-figures", "--quiet"]


def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


def _one_line_error(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], err[0]
    return err[0]


def test_simulate_refuses_a_folder_with_a_users_file_and_force_leaves_it_alone(tmp_path, capsys):
    require_tool("gcc", "gcc")
    out = tmp_path / "out"
    out.mkdir()
    mine = out / "trajectory.csv"
    mine.write_text("my data\n")
    assert main(SIM + ["--out", str(out)]) == 2
    _one_line_error(capsys, "trajectory.csv", "did not write", "--force")
    assert _listing(out) == ["trajectory.csv"] and mine.read_text() == "my data\n"       # nothing written
    assert main(SIM + ["--out", str(out), "--force"]) == 0
    assert mine.read_text() == "my data\n"                # not ours, not asked for (--csv): untouched
    assert {"metrics.json", "claims.md", "trajectory.npz", OUTPUT_MARKER} <= set(_listing(out))
    assert not [n for n in _listing(out) if n.startswith(TMP_PREFIX)]


def test_rerun_into_its_own_folder_and_stale_files_go(tmp_path, capsys):
    require_tool("gcc", "gcc")
    out = tmp_path / "out"
    assert main(SIM + ["--out", str(out), "--csv"]) == 0
    assert (out / "trajectory.csv").is_file()
    marker = json.loads((out / OUTPUT_MARKER).read_text())
    assert marker["command"] == "simulate" and "trajectory.csv" in marker["files"]
    assert main(SIM + ["--out", str(out)]) == 0           # same command, same folder: accepted
    assert not (out / "trajectory.csv").exists()          # written by the previous run, not asked for now
    # another command does not take over simulate's folder
    assert main(["verify", "--out", str(out)]) == 2
    _one_line_error(capsys, "fxtsym verify did not write")


@pytest.mark.parametrize("cmd", [SIM, ["verify"], ["run"]])
def test_nothing_but_generate_writes_into_generated(tmp_path, capsys, cmd):
    gen = REPO / "generated"
    before = {p: p.stat().st_mtime_ns for p in gen.rglob("*")}
    assert main(cmd + ["--out", str(gen), "--force"]) == 2
    _one_line_error(capsys, "only `fxtsym generate` writes there")
    assert {p: p.stat().st_mtime_ns for p in gen.rglob("*")} == before


@pytest.mark.parametrize("cmd", [SIM, ["verify"], ["run"], ["generate"]])
def test_out_naming_an_existing_file_is_a_one_line_error(tmp_path, capsys, cmd):
    f = tmp_path / "afile"
    f.write_text("keep me")
    assert main(cmd + ["--out", str(f)]) == 2
    _one_line_error(capsys, "exists and is not a folder")
    assert f.read_text() == "keep me" and _listing(tmp_path) == ["afile"]


@pytest.mark.parametrize("cmd", [SIM, ["verify"], ["run"], ["generate"]])
def test_an_unwritable_out_is_a_one_line_error(tmp_path, capsys, cmd):
    if os.geteuid() == 0:          # root writes through permissions: use a file system that refuses
        target = "/proc/fxtsym-test-out"
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        os.chmod(ro, 0o555)
        target = str(ro / "out")
    assert main(cmd + ["--out", target]) == 2
    _one_line_error(capsys, "writ")
    assert not os.path.exists(target)


def test_generate_removes_leftovers_of_an_interrupted_run(tmp_path):
    out = tmp_path / "gen"
    files = {"manifest.json": json.dumps({"generator": "fxtsym generate"}).encode(), "a.txt": b"1"}
    output.write_tree(out, files)
    (tmp_path / ".gen.old-abc").mkdir()
    (tmp_path / ".gen.old-abc" / "gen").mkdir()
    (tmp_path / ".gen.new-xyz").mkdir()
    output.write_tree(out, files)
    assert _listing(tmp_path) == ["gen"]


READER = r"""
import os, sys, time
p = sys.argv[1]
end = time.monotonic() + float(sys.argv[2])
miss = n = 0
while time.monotonic() < end:
    n += 1
    if not os.path.exists(p):
        miss += 1
print(miss, n)
"""


def test_a_concurrent_reader_always_sees_the_manifest(tmp_path):
    out = tmp_path / "gen"
    files = {"manifest.json": json.dumps({"generator": "fxtsym generate"}).encode(),
             **{f"d/f{i}.txt": b"x" * 100 for i in range(20)}}
    output.write_tree(out, files)
    reader = subprocess.Popen([sys.executable, "-c", READER, str(out / "manifest.json"), "3"],
                              stdout=subprocess.PIPE, text=True)
    time.sleep(0.3)
    t_end = time.monotonic() + 2.0
    swaps = 0
    while time.monotonic() < t_end:
        output.write_tree(out, files)
        swaps += 1
    miss, n = map(int, reader.communicate(timeout=30)[0].split())
    assert swaps > 20 and n > 1000
    assert miss == 0, f"manifest.json missing in {miss} of {n} looks during {swaps} swaps"


def test_generate_force_replaces_a_foreign_folder(tmp_path):
    out = tmp_path / "g"
    out.mkdir()
    (out / "notes.txt").write_text("x")
    files = {"manifest.json": json.dumps({"generator": "fxtsym generate"}).encode()}
    with pytest.raises(Exception, match="holds no manifest.json"):
        output.write_tree(out, files)
    output.write_tree(out, files, force=True)
    assert _listing(out) == ["manifest.json"]


def test_written_trajectory_is_complete_and_decimated(tmp_path):
    require_tool("gcc", "gcc")
    out = tmp_path / "o"
    assert main(SIM + ["--out", str(out), "--log-rate", "50", "--csv"]) == 0
    z = np.load(out / "trajectory.npz")
    d = z["data"]
    assert d.shape == (10, len(z["columns"])) and int(z["log_stride"]) == 20
    assert np.allclose(np.diff(d[:, 0]), 0.02, rtol=0, atol=1e-12) and d[0, 0] == 0.0
    csv = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.allclose(csv, d, rtol=1e-9, atol=1e-12)
    m = json.loads((out / "metrics.json").read_text())
    assert m["log_rate_hz"] == 50.0 and "partial" not in m


def _garbage_copy(tmp_path, fix_manifest):
    import hashlib
    import shutil
    g = tmp_path / "gen"
    shutil.copytree(REPO / "generated", g)
    bad = g / "casadi" / "double" / "fxt_quav_step_kernel.casadi"
    bad.write_bytes(b"not a casadi function")
    if fix_manifest:            # a consistent manifest around a garbage file: the loader itself must refuse
        mf = json.loads((g / "manifest.json").read_text())
        for a in mf["artifacts"]:
            if a["path"] == "casadi/double/fxt_quav_step_kernel.casadi":
                a["sha256"] = hashlib.sha256(bad.read_bytes()).hexdigest()
        (g / "manifest.json").write_text(json.dumps(mf))
    return g


@pytest.mark.parametrize("fix_manifest", [False, True])
def test_garbage_in_the_generated_folder_is_a_one_line_error(tmp_path, capsys, fix_manifest):
    g = _garbage_copy(tmp_path, fix_manifest)
    out = tmp_path / "o"
    assert main(SIM + ["--backend", "casadi", "--generated", str(g), "--out", str(out)]) == 2
    line = _one_line_error(capsys, "fxt_quav_step_kernel.casadi")
    assert ("sha256" in line) != fix_manifest and ("not a CasADi Function" in line) == fix_manifest
    assert not out.exists()
    (g / "manifest.json").write_text("{ not json")
    assert main(SIM + ["--generated", str(g), "--out", str(out)]) == 2
    _one_line_error(capsys, "manifest.json", "regenerate")
