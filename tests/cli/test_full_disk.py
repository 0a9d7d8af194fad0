"""The whole command line on a full disk: every command's --out on a small tmpfs.

Each command runs (as a user would, in its own process) into a tmpfs with no free space, or a few KB, or
somewhat more: it either finishes (exit 0) or stops with one line on stderr (exit 1 or 2, no traceback),
and what it leaves is never damaged: no temporary file (``.fxtsym-tmp-*``, ``.part-tmp-*``, generate's
``.<name>.new-*``), and every JSON file under a final name parses.  The reference is the file system after
the run.

Mounting a tmpfs needs root: the test runs under CI (``CI=true``; ``.ci/run`` runs as root) or with
``FXTSYM_FULL_DISK=1``, and skips otherwise, saying so; where the kernel refuses the mount (a container
without CAP_SYS_ADMIN) it skips, quoting the refusal, also under CI.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import require_campaign_extra, require_tool

CLI = [sys.executable, "-m", "fxtsym.cli"]
SIZE = 1 << 20                                   # the tmpfs: 1 MiB (generated/ alone is about 850 KB)
SPEC = '''name = "tiny"
scenario = "paper_section4"
variants = ["paper"]
seed = 3
duration = 0.1

[[group]]
name = "g"
position_error = { values = [0.1, 0.2] }
'''
COMMANDS = {
    "generate": ["generate"],
    "simulate": ["simulate", "--duration", "0.3", "--no-figures", "--quiet", "--csv"],
    "verify": ["verify"],
    "run": ["run", "--no-figures"],
    "campaign": ["campaign", "--workers", "1", "--quiet"],
}
LEFTOVERS = (".fxtsym-tmp-", ".part-tmp-", ".fxtsym-probe-")


@pytest.fixture
def disk(tmp_path):
    """A 1 MiB tmpfs mounted at tmp_path/disk (unmounted at the end)."""
    if not (os.environ.get("CI") or os.environ.get("FXTSYM_FULL_DISK")):
        pytest.skip("the full-disk test mounts a tmpfs (root): it runs under CI (CI=true) or with FXTSYM_FULL_DISK=1")
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={SIZE},mode=0755", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"the kernel refused to mount a tmpfs here ({(r.stderr or r.stdout).strip()[:200]}); the "
                    f"full-disk test cannot run on this machine")
    try:
        yield mnt
    finally:
        if subprocess.run(["umount", str(mnt)], capture_output=True).returncode != 0:
            subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def _fill(mnt: Path, free: int):
    """Leave about ``free`` bytes free on the tmpfs."""
    st = os.statvfs(mnt)
    avail = st.f_bavail * st.f_frsize
    with open(mnt / "filler", "wb") as fh:
        try:
            fh.write(b"\0" * max(0, avail - free))
        except OSError:
            pass


def _check_tree(root: Path):
    for dirpath, dirs, files in os.walk(root):
        for n in dirs + files:
            assert not n.startswith(LEFTOVERS) and ".new-" not in n and ".old-" not in n, os.path.join(dirpath, n)
        for n in files:
            if n.endswith(".json"):
                p = Path(dirpath) / n
                json.loads(p.read_text())              # complete under its final name


#: (command, free bytes): no space, a few KB (the marker and small files fit), and for the commands that write
#: more than 400 KB (generate's tree, simulate's trajectory) a level where part of it fits
CASES = [pytest.param(c, f, marks=[pytest.mark.dask] if c == "campaign" else [])
         for c in COMMANDS for f in (0, 48 << 10)] + [("generate", 400 << 10), ("simulate", 400 << 10)]


@pytest.mark.slow
@pytest.mark.parametrize("command, free", CASES)
def test_every_command_on_a_full_disk_stops_in_one_line_and_leaves_nothing_damaged(disk, tmp_path, command, free):
    """Slow (about 2 minutes: verify, run and campaign take 10-40 s each): the whole command line on a full disk."""
    require_tool("gcc", "gcc")
    if command == "campaign":
        require_campaign_extra()
    argv = CLI + COMMANDS[command]
    if command == "campaign":
        spec = tmp_path / "tiny.toml"
        spec.write_text(SPEC)
        argv += ["--spec", str(spec)]
    _fill(disk, free)
    out = disk / "out"
    r = subprocess.run(argv + ["--out", str(out)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    err = [ln for ln in r.stderr.strip().splitlines() if ln and ": warning: " not in ln]
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    assert r.returncode in (0, 1, 2), (r.returncode, r.stderr[-2000:])
    if r.returncode:
        assert len(err) == 1 and err[0].startswith(f"fxtsym {command}: "), r.stderr[-2000:]
    _check_tree(disk)
