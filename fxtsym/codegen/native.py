"""Build, cache and load host shared libraries, safely: never load a file another user could have written.

:func:`build_library` compiles C sources given as text into ``lib<name>.so`` and caches it;
:func:`load_library` verifies a cached library and loads it with ctypes.  Used by the ``c``
backend of the simulator (:mod:`fxtsym.sim.cbackend`); a Python binding of the generated C uses
the same two functions.

The cache (``platformdirs.user_cache_dir("fxtsym")/native``, i.e. ``$XDG_CACHE_HOME/fxtsym/native``
or ``~/.cache/fxtsym/native`` on Linux) is created with mode 0700.  Each library lives in its own
folder named by the sha256 of its name, sources, compiler flags and compiler identity (path and
``--version``), next to ``record.json`` holding the sha256 of the library file written at build
time.  Before a library is loaded:

* the cache root, the library's folder, the library and its record must be real files and
  folders (no symbolic links), owned by the current user and not writable by group or others;
* the library's sha256 must equal the record's.

A tampered library (content changed) is rebuilt; a folder or file with the wrong owner or mode
is an error naming it and the fix, never loaded.  Libraries are built in a private temporary
folder inside the cache and renamed into place atomically, so that a half-written library never
has its final name and two processes building the same library do not conflict.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import hashlib
import json
import os
import shutil
import stat
import subprocess
import tempfile
from pathlib import Path

from ..core.errors import FxtError

__all__ = ["build_library", "load_library", "cache_root", "compiler_identity", "NativeLibraryError"]

RECORD = "record.json"
_RECORD_VERSION = 1


class NativeLibraryError(FxtError):
    """A cached library or its folder fails the ownership, mode or content check, or a build failed."""


def cache_root() -> Path:
    """The per-user folder of the cached libraries (not created)."""
    import platformdirs
    return Path(platformdirs.user_cache_dir("fxtsym")) / "native"


@functools.lru_cache(maxsize=None)
def _identity(cc_path: str) -> str:
    try:
        r = subprocess.run([cc_path, "--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        raise NativeLibraryError(f"the C compiler {cc_path} does not run: {exc}") from None
    return f"{cc_path}\n{r.stdout.strip()}"


def compiler_identity(cc=None) -> tuple[str, str]:
    """(resolved path of the C compiler, its identity string); ``cc`` defaults to $CC or gcc."""
    name = cc or os.environ.get("CC", "gcc")
    path = shutil.which(name)
    if path is None:
        raise NativeLibraryError(f"no C compiler {name!r} found: install the Debian package gcc (or set CC)")
    path = os.path.realpath(path)
    return path, _identity(path)


def _check_private(p: Path, kind: str):
    """``p`` must be a real ``kind`` ("dir" or "file") owned by us and not writable by group or others."""
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise NativeLibraryError(f"{p}: cannot be checked ({exc.strerror or exc})") from None
    want = stat.S_ISDIR if kind == "dir" else stat.S_ISREG
    if not want(st.st_mode):
        raise NativeLibraryError(f"{p} is not a {'folder' if kind == 'dir' else 'regular file'} (a link or a "
                                 f"special file); rule: the library cache holds only fxtsym's own files; remove it")
    if st.st_uid != os.geteuid():
        raise NativeLibraryError(f"{p} is owned by uid {st.st_uid}, not by you (uid {os.geteuid()}); rule: only "
                                 f"libraries you built are loaded; remove it")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise NativeLibraryError(f"{p} is writable by group or others (mode {stat.S_IMODE(st.st_mode):04o}); rule: "
                                 f"another user could have replaced the library; remove it (or chmod go-w) and rerun")


def _ensure_root() -> Path:
    root = cache_root()
    if not root.exists():
        # parents as the platform wants them, the fxtsym folders private
        root.parent.parent.mkdir(parents=True, exist_ok=True)
        for d in (root.parent, root):
            with contextlib.suppress(FileExistsError):
                os.mkdir(d, 0o700)
    for d in (root.parent, root):
        _check_private(d, "dir")
    return root


def _sha256_file(p: Path) -> str:
    h = hashlib.sha256()
    with open(p, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _key(name, sources, cflags, libs, identity) -> str:
    doc = {"name": name, "sources": {k: sources[k] for k in sorted(sources)}, "cflags": list(cflags),
           "libs": list(libs), "compiler": identity, "record_version": _RECORD_VERSION}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode("utf-8")).hexdigest()


def _verify_entry(folder: Path, libname: str) -> Path:
    """Check the folder, library and record of a cache entry; return the library path.

    Raises FileNotFoundError if part of the entry is missing, NativeLibraryError on a wrong owner
    or mode, and ValueError if the content does not match the record (tampered or half-written)."""
    _check_private(folder, "dir")
    lib, rec = folder / libname, folder / RECORD
    _check_private(lib, "file")
    _check_private(rec, "file")
    try:
        record = json.loads(rec.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise ValueError(f"{rec}: unreadable record") from None
    if not isinstance(record, dict) or record.get("library") != libname or record.get("sha256") != _sha256_file(lib):
        raise ValueError(f"{lib}: content does not match its record")
    return lib


def _check_name(name):
    if not isinstance(name, str) or not name.isidentifier() or not name.isascii():
        raise NativeLibraryError(f"library name {name!r}; rule: an ASCII identifier")


def build_library(name: str, sources: dict, cflags, *, libs=("-lm",), cc=None) -> Path:
    """Compile ``sources`` ({file name: C text}; the .c files are compiled) into ``lib<name>.so``.

    ``cflags`` are the compiler flags (``-shared -fPIC`` are added); ``libs`` go after the sources.
    Returns the path of the cached library, checked as described in the module docstring; load
    it with :func:`load_library`.  A build is reused when name, sources, flags and compiler match.
    """
    _check_name(name)
    for fname, text in sources.items():
        if not isinstance(fname, str) or "/" in fname or fname.startswith(".") or not isinstance(text, str):
            raise NativeLibraryError(f"source file name {fname!r}; rule: plain names with text content")
    cflags, libs = [str(f) for f in cflags], [str(f) for f in libs]
    cc_path, ident = compiler_identity(cc)
    root = _ensure_root()
    key = _key(name, sources, cflags, libs, ident)
    folder = root / f"{name}-{key[:40]}"
    libname = f"lib{name}.so"
    try:
        return _verify_entry(folder, libname)
    except (FileNotFoundError, ValueError):
        pass                   # missing, half-written or tampered: build (again)
    stage = Path(tempfile.mkdtemp(prefix=f".build-{name}-", dir=root))     # mode 0700
    try:
        for fname, text in sources.items():
            (stage / fname).write_text(text, encoding="utf-8")
        srcs = sorted(f for f in sources if f.endswith(".c"))
        cmd = [cc_path, *cflags, "-shared", "-fPIC", "-o", libname, *srcs, *libs]
        r = subprocess.run(cmd, cwd=stage, capture_output=True, text=True)
        if r.returncode != 0:
            raise NativeLibraryError(f"compiling lib{name}.so failed: {(r.stderr or r.stdout).strip()[:2000]}")
        os.chmod(stage / libname, 0o644)
        record = {"library": libname, "sha256": _sha256_file(stage / libname), "key": key, "compiler": ident,
                  "cflags": cflags, "libs": libs, "record_version": _RECORD_VERSION}
        (stage / RECORD).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        os.chmod(stage / RECORD, 0o644)
        os.chmod(stage, 0o700)
        _install(stage, folder, libname)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return _verify_entry(folder, libname)


def _install(stage: Path, folder: Path, libname: str):
    """Rename the built folder into place; a bad existing entry is moved aside first."""
    try:
        os.rename(stage, folder)
        return
    except OSError:
        pass
    try:
        _verify_entry(folder, libname)        # another process installed a good one meanwhile
        return
    except (FileNotFoundError, ValueError):
        pass
    trash = Path(tempfile.mkdtemp(prefix=".trash-", dir=folder.parent))
    with contextlib.suppress(FileNotFoundError):
        os.rename(folder, trash / "old")
    try:
        os.rename(stage, folder)
    except OSError:
        pass                                  # a concurrent build won; it is verified by the caller
    shutil.rmtree(trash, ignore_errors=True)


def load_library(path) -> ctypes.CDLL:
    """Verify a library returned by :func:`build_library` (owner, mode, content hash) and load it."""
    path = Path(path)
    root = _ensure_root()
    folder = path.parent
    if folder.parent != root:
        raise NativeLibraryError(f"{path} is not in the fxtsym library cache {root}; rule: only libraries built by "
                                 f"build_library are loaded")
    try:
        lib = _verify_entry(folder, path.name)
    except FileNotFoundError:
        raise NativeLibraryError(f"{path}: missing; rule: build it with build_library first") from None
    except ValueError as exc:
        raise NativeLibraryError(f"{exc}; rule: a library is loaded only if its sha256 matches the one recorded "
                                 f"when it was built (rebuild it with build_library)") from None
    return ctypes.CDLL(str(lib))
