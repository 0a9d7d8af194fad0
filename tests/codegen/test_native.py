"""The native-library cache never loads a file another user could have written.

An attacker's library is planted the way an attacker would: in the predictable /tmp folder the
c backend used before, as a tampered file in the cache, behind a folder of the wrong mode or
owner, or as a symbolic link.  Its constructor writes a marker file when it is loaded; the
tests assert the marker never appears, and that the legitimate build is used or a clear error
(NativeLibraryError, naming the file and the rule) is raised.
"""
import ctypes
import hashlib
import json
import os
import shutil
import stat
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, require_tool

from fxtsym import scenarios
from fxtsym.codegen import native
from fxtsym.codegen.native import NativeLibraryError, build_library, load_library

EVIL_C = r"""
#include <stdio.h>
#include <stdlib.h>
__attribute__((constructor)) static void planted(void) {
  const char *p = getenv("FXT_TEST_MARKER");
  if (p) { FILE *f = fopen(p, "w"); if (f) { fputs("loaded", f); fclose(f); } }
}
int f(void) { return 666; }
"""
GOOD = {"t.c": "int f(void) { return 42; }\n"}


@pytest.fixture
def env(tmp_path, monkeypatch):
    require_tool("gcc", "gcc")
    cache = tmp_path / "cache"
    cache.mkdir()
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmpdir))
    marker = tmp_path / "MARKER"
    monkeypatch.setenv("FXT_TEST_MARKER", str(marker))
    evil = tmp_path / "evil.so"
    (tmp_path / "evil.c").write_text(EVIL_C)
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(evil), str(tmp_path / "evil.c")], check=True)
    return {"cache": cache, "tmp": tmpdir, "marker": marker, "evil": evil}


def _lib(lib):
    lib.f.restype = ctypes.c_int
    return lib.f()


def test_the_cache_is_private_and_a_build_is_reused(env):
    p = build_library("tiny", GOOD, ["-O1"])
    root = native.cache_root()
    assert root.is_relative_to(env["cache"]) and p.parent.parent == root
    for d in (root, root.parent, p.parent):
        assert stat.S_IMODE(os.lstat(d).st_mode) == 0o700
    assert _lib(load_library(p)) == 42
    mtime = p.stat().st_mtime_ns
    assert build_library("tiny", GOOD, ["-O1"]) == p and p.stat().st_mtime_ns == mtime     # cached
    assert build_library("tiny", GOOD, ["-O2"]) != p                                        # flags are in the key
    rec = json.loads((p.parent / "record.json").read_text())
    assert rec["sha256"] == hashlib.sha256(p.read_bytes()).hexdigest()


def test_a_tampered_library_is_rebuilt_not_loaded(env):
    p = build_library("tiny", GOOD, [])
    shutil.copyfile(env["evil"], p)                      # same owner and mode, other content
    with pytest.raises(NativeLibraryError, match="does not match its record"):
        load_library(p)
    q = build_library("tiny", GOOD, [])
    assert q == p and _lib(load_library(q)) == 42
    assert not env["marker"].exists()


def test_a_forged_record_in_a_world_writable_folder_is_refused(env):
    p = build_library("tiny", GOOD, [])
    shutil.copyfile(env["evil"], p)
    rec = json.loads((p.parent / "record.json").read_text())
    rec["sha256"] = hashlib.sha256(p.read_bytes()).hexdigest()       # the attacker fixes the record too
    (p.parent / "record.json").write_text(json.dumps(rec))
    os.chmod(p.parent, 0o777)
    with pytest.raises(NativeLibraryError, match="writable by group or others"):
        build_library("tiny", GOOD, [])
    with pytest.raises(NativeLibraryError, match="writable by group or others"):
        load_library(p)
    assert not env["marker"].exists()


def test_a_world_writable_cache_root_is_an_error(env):
    p = build_library("tiny", GOOD, [])
    os.chmod(p.parent.parent, 0o777)
    with pytest.raises(NativeLibraryError, match=r"writable by group or others \(mode 0777\)"):
        build_library("tiny", GOOD, [])
    assert not env["marker"].exists()


def test_a_planted_symlink_or_foreign_owner_is_refused(env):
    p = build_library("tiny", GOOD, [])
    entry = p.parent
    shutil.rmtree(entry)
    planted = env["tmp"] / "planted"
    planted.mkdir()
    shutil.copyfile(env["evil"], planted / p.name)
    os.symlink(planted, entry)
    with pytest.raises(NativeLibraryError, match="not a folder"):
        build_library("tiny", GOOD, [])
    os.unlink(entry)
    if os.geteuid() == 0:                     # root can give the entry to another user
        q = build_library("tiny", GOOD, [])
        os.chown(q, 65534, 65534)
        with pytest.raises(NativeLibraryError, match="owned by uid 65534"):
            load_library(q)
    assert not env["marker"].exists()


def test_a_library_outside_the_cache_is_not_loaded(env):
    with pytest.raises(NativeLibraryError, match="not in the fxtsym library cache"):
        load_library(env["evil"])
    assert not env["marker"].exists()


def _old_predictable_path(files) -> Path:
    """Where the c backend of fxtsym 0.1.0 looked for its library (the attack surface of the issue)."""
    key = hashlib.sha256()
    for name in sorted(files):
        key.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    return Path(tempfile.gettempdir()) / f"fxtsym-sim-{key.hexdigest()[:16]}" / "libfxtsim.so"


def test_the_c_backend_ignores_a_library_planted_in_tmp(env):
    from fxtsym.sim import artifacts, cbackend, engine
    scn = scenarios.load()
    art = artifacts.load_artifacts(REPO / "generated")
    planted = _old_predictable_path(cbackend.rollout_sources(scn, art, engine.LogLayout.of(scn, art)))
    assert planted.is_relative_to(env["tmp"])
    planted.parent.mkdir(parents=True)
    shutil.copyfile(env["evil"], planted)
    os.chmod(planted.parent, 0o777)
    rc = engine.simulate(scn, art, backend="c", duration=0.05)
    assert not env["marker"].exists(), "the planted library was loaded"
    rp = engine.simulate(scn, art, backend="casadi", duration=0.05)
    assert np.abs(rc.x - rp.x).max() <= 1e-9               # the legitimate build ran the loop
