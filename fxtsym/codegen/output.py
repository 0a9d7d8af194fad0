"""Safe writing of a generated file tree.

:func:`write_tree` validates *everything* first (the target folder and every relative path),
then writes the files into a fresh temporary folder next to the target and finally swaps it
into place with ``os.rename``.  Either the whole new tree is there, or (on any error) the
target is left as it was and nothing else is written.

Rules (each violation raises :class:`fxtsym.core.errors.InputError` naming the value and the rule):

* a relative path is a ``/``-separated sequence of plain names (see
  :func:`fxtsym.codegen.names.check_path_component`): no absolute paths, no ``..`` or ``.``,
  no empty components, no backslashes, and it must resolve inside the target folder;
* the target folder must not be a symbolic link (a link could redirect the writes elsewhere),
  must not be a file, and, if it exists and is not empty, must hold a previous generation
  (a ``manifest.json`` written by ``fxtsym generate``): the generator owns the folder and
  replaces it as a whole, so it refuses to clobber anything else (``force=True``, the CLI's
  ``--force``, replaces such a folder anyway);
* the target folder must not be the file system root, contain the fxtsym package or be inside it,
  and its parent must be writable (checked before the slow build).

Writers hold an exclusive ``flock`` on the parent folder; the swap is an atomic exchange of the
old and new folders (``renameat2(RENAME_EXCHANGE)``, with the two-rename fallback where the
kernel lacks it), and the ``.<name>.new-*`` / ``.<name>.old-*`` folders an interrupted run left
behind are removed by the next run.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import os
import shutil
import tempfile
from pathlib import Path, PurePosixPath

from ..core.errors import InputError
from ..core.files import GENERATE_MANIFEST, GENERATOR_ID, is_generated
from .names import check_path_component

__all__ = ["check_relpath", "check_target", "write_tree", "MARKER", "GENERATOR_ID", "cleanup_leftovers"]

#: the file that marks a folder as written by fxtsym generate
MARKER = GENERATE_MANIFEST


def check_relpath(rel) -> PurePosixPath:
    """Validate one relative output path; return it as a PurePosixPath."""
    if not isinstance(rel, str) or not rel:
        raise InputError(f"output path {rel!r} is empty or not a string; rule: a relative path of plain names")
    if "\\" in rel or "\0" in rel:
        raise InputError(f"output path {rel!r} contains a backslash or NUL; rule: '/'-separated plain names only")
    if rel.startswith("/") or (len(rel) > 1 and rel[1] == ":"):
        raise InputError(f"output path {rel!r} is absolute; rule: paths must stay inside the output folder")
    parts = rel.split("/")
    for part in parts:
        if part in ("", ".", ".."):
            raise InputError(f"output path {rel!r} has the component {part!r}; rule: no '..', '.' or empty "
                             f"components (the path must stay inside the output folder)")
        check_path_component(part, f"component of output path {rel!r}:")
    return PurePosixPath(*parts)


def _writable_parent(out: Path):
    """The nearest existing ancestor of ``out`` must let us create files (probe, removed at once)."""
    p = out.parent
    while not p.exists():
        p = p.parent
    try:
        fd, probe = tempfile.mkstemp(prefix=".fxtsym-probe-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"output folder {str(out)!r} cannot be written ({exc.strerror or exc} in {str(p)!r}); "
                         f"rule: --out must be a folder you can write") from None


def check_target(out, force: bool = False) -> Path:
    """Validate the output folder; return it as an absolute path (not resolved through links).

    ``force`` allows replacing a non-empty folder that holds no previous generation."""
    out = Path(os.path.abspath(os.fspath(out)))
    if out.is_symlink():
        raise InputError(f"output folder {str(out)!r} is a symbolic link; rule: it must be a real folder "
                         f"(a link could redirect the generated files outside it)")
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {str(out)!r} exists and is not a folder; rule: must be a folder or absent")
    if out.parent == out:
        raise InputError(f"output folder {str(out)!r} is the file system root; rule: must be a dedicated folder")
    pkg = Path(__file__).resolve().parents[1]
    real = out.resolve()
    if pkg.is_relative_to(real) or real.is_relative_to(pkg):
        raise InputError(f"output folder {str(out)!r} holds or is inside the fxtsym sources; rule: must be a "
                         f"dedicated folder (it is replaced as a whole)")
    if out.is_dir() and any(out.iterdir()) and not is_generated(out) and not force:
        raise InputError(f"output folder {str(out)!r} is not empty and holds no {MARKER} from {GENERATOR_ID!r}; "
                         f"rule: the generator only replaces an empty folder or a previous generation "
                         f"(or --force, which replaces the folder and its content)")
    _writable_parent(out)
    return out


@contextlib.contextmanager
def _locked(parent: Path):
    """An exclusive lock on the parent folder: one generation into a folder at a time."""
    fd = os.open(parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def cleanup_leftovers(out: Path) -> list:
    """Remove ``.<name>.new-*`` and ``.<name>.old-*`` folders an interrupted generation left next to ``out``.

    Call it holding the lock of the parent folder (as :func:`write_tree` does)."""
    removed = []
    for pat in (f".{out.name}.new-*", f".{out.name}.old-*"):
        for p in out.parent.glob(pat):
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
    return removed


_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two folders (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    AT_FDCWD = -100
    if fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP if hasattr(errno, "ENOTSUP") else errno.EINVAL):
        return False
    raise OSError(err, os.strerror(err), str(a))


def write_tree(out, files: dict, force: bool = False) -> Path:
    """Write ``files`` ({relative posix path: bytes}) as the complete content of folder ``out``.

    Validates everything before writing; see the module docstring for the rules.  The new tree
    replaces the old one by an atomic exchange of the two folders (Linux ``renameat2``), so a
    concurrent reader sees the old or the new folder, never none; writers hold a lock on the
    parent folder, and leftovers of an interrupted generation are removed first.
    """
    rels = {}
    for rel, data in files.items():
        p = check_relpath(rel)
        if not isinstance(data, (bytes, bytearray)):
            raise InputError(f"content of {rel!r} is {type(data).__name__}; rule: generated files are bytes")
        rels[p] = bytes(data)
    # a path must not be both a file and a folder of another path
    dirs = {q for p in rels for q in p.parents if q != PurePosixPath(".")}
    clash = sorted(str(p) for p in rels if p in dirs)
    if clash:
        raise InputError(f"output path {clash[0]!r} is both a file and a folder; rule: paths must not overlap")
    out = check_target(out, force)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"output folder {str(out)!r} cannot be created ({exc.strerror or exc})") from None
    with _locked(out.parent):
        cleanup_leftovers(out)
        check_target(out, force)             # again, under the lock
        _write_locked(out, rels)
    return out


def _write_locked(out: Path, rels: dict):
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
    try:
        root = tmp.resolve()
        for p in sorted(rels):
            dest = tmp.joinpath(*p.parts)
            dest.parent.mkdir(parents=True, exist_ok=True)
            if not dest.resolve().is_relative_to(root):  # pragma: no cover - excluded by check_relpath
                raise InputError(f"output path {str(p)!r} resolves outside the output folder; rule: must stay inside")
            with open(dest, "xb") as fh:
                fh.write(rels[p])
        for d in [tmp, *(q for q in tmp.rglob("*") if q.is_dir())]:
            os.chmod(d, 0o755)
        for f in tmp.rglob("*"):
            if f.is_file():
                os.chmod(f, 0o644)
        if out.exists():
            if _exchange(tmp, out):          # out now holds the new tree, tmp the old one
                shutil.rmtree(tmp, ignore_errors=True)
                return
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.rename(out, old / out.name)
            try:
                os.rename(tmp, out)
            except BaseException:
                os.rename(old / out.name, out)
                raise
            shutil.rmtree(old)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
