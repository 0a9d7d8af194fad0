"""Output folders and atomic files: the one rule every command (run, generate, verify, simulate) follows.

Rules (each violation is an :class:`~fxtsym.core.errors.InputError` naming the folder and the
rule, raised before anything is written):

* ``--out`` must be a folder or absent: an existing file, the file-system root, or a folder
  holding the fxtsym sources is refused;
* a folder holding the output of ``fxtsym generate`` (a ``manifest.json`` with ``"generator":
  "fxtsym generate"``, e.g. the repository's ``generated/``), or any folder below one, by any path
  (the given one or the one a symbolic link leads to), is written by ``generate`` only, even with
  ``--force``;
* any other non-empty folder is accepted only if every file in it was written there by the same
  command before, as listed in its marker :data:`OUTPUT_MARKER` (``.fxtsym-output.json``);
  ``--force`` lifts this rule (files not written by fxtsym are then left alone, unless a file of
  the same name is written);
* the marker is data, not authority: it is honoured only if it is a regular file of JSON whose
  ``files`` are plain names of files the command itself writes (:data:`OUTPUT_NAMES`); a marker
  that lists anything else (a path, ``..``, an absolute path, a name the command never writes,
  e.g. a user's file) is refused in one line, even with ``--force``, and nothing is deleted.  The
  cleanup removes only regular files (never a symbolic link, never a folder) of those names;
* the folder must be writable (checked by creating and removing a probe file).

Every file is written to a temporary name (``.fxtsym-tmp-*`` in the same folder) and renamed
into place, so a file with its final name is always complete.  The marker is updated after
every file, so that it lists every file the command may have left, even after a crash; files
listed by a previous run and not written again are removed by :meth:`OutputFolder.finish`.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import stat
import tempfile
from pathlib import Path

from .errors import InputError

__all__ = ["OutputFolder", "OUTPUT_MARKER", "GENERATE_MANIFEST", "GENERATOR_ID", "TMP_PREFIX", "is_generated",
           "atomic_write", "OUTPUT_NAMES", "generated_ancestor", "MAX_MARKER_BYTES", "write_owned_file", "owned_marker"]

#: the marker of a folder written by fxtsym run / verify / simulate
OUTPUT_MARKER = ".fxtsym-output.json"
#: the file that marks a folder as written by fxtsym generate, and the value of its "generator" key
GENERATE_MANIFEST = "manifest.json"
GENERATOR_ID = "fxtsym generate"
#: prefix of the temporary names of files being written
TMP_PREFIX = ".fxtsym-tmp-"
#: the largest marker read
MAX_MARKER_BYTES = 1 << 20
#: the names each command writes into its folder (one regular expression per command, matched in full): the
#: only names its marker may list, and the only names it may write
OUTPUT_NAMES = {
    "simulate": r"(metrics\.json|claims\.md|trajectory\.(npz|csv)|sweeps\.(md|json)|[a-z0-9_]+\.png)",
    "verify": r"(report\.(json|md)|phi_certificate\.json|settling_certificate\.json)",
    "run": r"(summary\.(json|md)|generate|verify|simulate)",
    "campaign": r"(campaign\.json|spec\.toml|scenarios|generated|parts|trajectories|flights\.(parquet|csv)|"
                r"report\.md|fig_[A-Za-z0-9_]+\.png)",
}
#: the names of a command not in OUTPUT_NAMES (plain names)
_PLAIN = r"[A-Za-z0-9_][A-Za-z0-9_.-]*"


def is_generated(folder) -> bool:
    """True if ``folder`` holds a manifest written by ``fxtsym generate``."""
    marker = Path(folder) / GENERATE_MANIFEST
    if marker.is_symlink() or not marker.is_file():
        return False
    try:
        with open(marker, "rb") as fh:
            data = json.loads(fh.read(1 << 24).decode("utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and data.get("generator") == GENERATOR_ID


def generated_ancestor(path) -> Path | None:
    """The folder written by ``fxtsym generate`` that ``path`` is or lies below, or None.

    Both the path as given (made absolute) and the path its symbolic links lead to are walked up to the root,
    so a link into ``generated/`` or a link inside it does not hide it."""
    given = Path(os.path.abspath(os.fspath(path)))
    for start in (given, given.resolve()):
        for folder in (start, *start.parents):
            if is_generated(folder):
                return folder
    return None


def _package_dir() -> Path:
    return Path(__file__).resolve().parents[1]


def atomic_write(path, data: bytes, prefix: str = TMP_PREFIX) -> Path:
    """Write ``data`` to ``path`` through a temporary file (named ``prefix``...) in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=prefix, dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def _excerpt(value, n: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= n else text[:n] + f"... ({len(text)} characters)"


def _read_marker(folder: Path):
    """The marker's data, None if there is no marker; a marker that is no regular file of JSON with a ``command``
    and a list of ``files`` is an InputError (it is not ours, or it was damaged or forged)."""
    p = folder / OUTPUT_MARKER
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise InputError(f"--out {str(folder)!r}: its marker {OUTPUT_MARKER} cannot be read "
                         f"({exc.strerror or exc}); rule: a marker written by fxtsym") from None
    rule = f"rule: a marker written by fxtsym (delete {OUTPUT_MARKER} if the folder is yours)"
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"--out {str(folder)!r}: its marker {OUTPUT_MARKER} is not a regular file; {rule}")
    if st.st_size > MAX_MARKER_BYTES:
        raise InputError(f"--out {str(folder)!r}: its marker {OUTPUT_MARKER} is {st.st_size} bytes, more than "
                         f"{MAX_MARKER_BYTES}; {rule}")
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            data = json.loads(fh.read(MAX_MARKER_BYTES + 1).decode("utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise InputError(f"--out {str(folder)!r}: its marker {OUTPUT_MARKER} is not valid JSON "
                         f"({type(exc).__name__}); {rule}") from None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list) or not isinstance(data.get("command"),
                                                                                                 str):
        raise InputError(f"--out {str(folder)!r}: its marker {OUTPUT_MARKER} is not an object with a command and a "
                         f"list of files ({_excerpt(data)}); {rule}")
    return data


def _name_rule(command: str) -> re.Pattern:
    return re.compile(OUTPUT_NAMES.get(command, _PLAIN))


def _check_marker_files(folder: Path, marker: dict, command: str) -> list:
    """The marker's files, each a plain name ``command`` writes; else an InputError (nothing is deleted)."""
    names = marker["files"]
    pattern = _name_rule(command)
    for f in names:
        ok = (isinstance(f, str) and f not in ("", ".", "..", OUTPUT_MARKER) and "/" not in f and "\\" not in f
              and "\0" not in f and not f.startswith(TMP_PREFIX) and pattern.fullmatch(f) is not None)
        if not ok:
            raise InputError(f"--out {str(folder)!r}: its marker {OUTPUT_MARKER} lists {_excerpt(f)}, which is not "
                             f"the plain name of a file fxtsym {command} writes; rule: a marker lists only the "
                             f"command's own files (delete the marker if the folder is yours); nothing was deleted")
    return sorted(set(names))


class OutputFolder:
    """The output folder of one command: validated on construction, then written file by file.

    ``command`` is the name of the fxtsym command ("simulate", "verify", "run"); ``force`` lifts
    the rule about files the command did not write (never the rule about generate's folders).
    """

    def __init__(self, path, command: str, *, force: bool = False):
        self.command = command
        self.path = Path(os.path.abspath(os.fspath(path)))
        self.written: list[str] = []
        self._previous = self._check(force)
        self._create()
        self._update_marker()

    # -- validation ---------------------------------------------------------------------------
    def _check(self, force) -> list:
        out = self.path
        who = f"fxtsym {self.command}"
        if out.exists() and not out.is_dir():
            raise InputError(f"--out {str(out)!r} exists and is not a folder; rule: --out must be a folder or absent")
        if out.parent == out:
            raise InputError(f"--out {str(out)!r} is the file system root; rule: must be a dedicated folder")
        pkg = _package_dir()
        real = out.resolve()
        if pkg.is_relative_to(real) or real.is_relative_to(pkg):
            raise InputError(f"--out {str(out)!r} holds or is inside the fxtsym sources; rule: must be a dedicated "
                             f"folder")
        gen = generated_ancestor(out)
        if gen is not None:
            where = "holds" if gen in (out, real) else f"is inside {str(gen)!r}, which holds"
            raise InputError(f"--out {str(out)!r} {where} the output of `fxtsym generate` ({GENERATE_MANIFEST}); "
                             f"rule: only `fxtsym generate` writes there or below; choose another folder for {who}")
        if not out.is_dir():
            return []
        marker = _read_marker(out)
        ours = set()
        if marker is not None and marker.get("command") == self.command:
            ours = set(_check_marker_files(out, marker, self.command))
        try:
            entries = sorted(os.listdir(out))
        except OSError as exc:
            raise InputError(f"--out {str(out)!r} cannot be read: {exc.strerror or exc}") from None
        foreign = [e for e in entries if e != OUTPUT_MARKER and e not in ours and not e.startswith(TMP_PREFIX)]
        if OUTPUT_MARKER in entries and marker is not None and marker.get("command") != self.command:
            foreign.insert(0, OUTPUT_MARKER)
        if foreign and not force:
            other = (f" (it was written by fxtsym {marker.get('command')})"
                     if marker is not None and marker.get("command") != self.command else "")
            raise InputError(f"--out {str(out)!r} holds {foreign[0]!r}, which {who} did not write{other}; rule: use "
                             f"an empty or new folder, a folder {who} wrote before, or --force")
        # leftovers of an interrupted write (ours by their prefix; regular files only)
        for e in entries:
            if e.startswith(TMP_PREFIX):
                with contextlib.suppress(OSError):
                    if stat.S_ISREG(os.lstat(out / e).st_mode):
                        os.unlink(out / e)
        return sorted(ours)

    def _create(self):
        out = self.path
        try:
            out.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(prefix=TMP_PREFIX, dir=out)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise InputError(f"--out {str(out)!r} is not writable ({exc.strerror or exc}); rule: --out must be a "
                             f"folder you can write") from None

    # -- writing ------------------------------------------------------------------------------
    def _update_marker(self):
        files = sorted(set(self.written) | set(self._previous))
        data = {"command": self.command, "writer": "fxtsym", "files": files}
        atomic_write(self.path / OUTPUT_MARKER, (json.dumps(data, indent=1, sort_keys=True) + "\n").encode())

    def _claim(self, name: str) -> Path:
        if ("/" in name or name in ("", ".", "..") or name == OUTPUT_MARKER or name.startswith(TMP_PREFIX)
                or _name_rule(self.command).fullmatch(name) is None):
            raise InputError(f"output file name {name!r}; rule: a plain name of a file fxtsym {self.command} writes "
                             f"(fxtsym.core.files.OUTPUT_NAMES)")
        if name not in self.written:
            self.written.append(name)
            self._update_marker()
        return self.path / name

    def file(self, name: str) -> Path:
        """The final path of ``name`` (registered in the marker); write it with :meth:`open`."""
        return self._claim(name)

    def write_bytes(self, name: str, data: bytes) -> Path:
        return atomic_write(self._claim(name), data)

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode("utf-8"))

    @contextlib.contextmanager
    def open(self, name: str, mode: str = "wb"):
        """A file object on a temporary name, renamed to ``name`` when the block ends without error."""
        final = self._claim(name)
        fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX, dir=self.path)
        try:
            with os.fdopen(fd, mode) as fh:
                yield fh
            os.chmod(tmp, 0o644)
            os.replace(tmp, final)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise

    def temporary(self, suffix: str = "") -> Path:
        """A fresh temporary file in the folder (removed by the next run if left behind)."""
        fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX, suffix=suffix, dir=self.path)
        os.close(fd)
        return Path(tmp)

    def subfolder(self, name: str) -> Path:
        """Register a subfolder (written by another command, e.g. a stage of ``fxtsym run``).  An existing entry of
        that name must be a real folder: a symbolic link could lead the writes out of the folder."""
        p = self._claim(name)
        if p.is_symlink() or (p.exists() and not p.is_dir()):
            raise InputError(f"--out {str(self.path)!r} holds {name!r}, which is a symbolic link or not a folder; "
                             f"rule: the subfolders fxtsym {self.command} writes are real folders inside --out")
        return p

    def finish(self):
        """Remove the files a previous run of this command listed and this run did not write."""
        for name in self._previous:
            if name not in self.written:
                p = self.path / name                 # a plain name of ours (_check_marker_files)
                with contextlib.suppress(OSError):
                    if stat.S_ISREG(os.lstat(p).st_mode):     # a regular file: never a link, never a folder
                        os.unlink(p)
        self._previous = []
        self._update_marker()


def owned_marker(command: str) -> str:
    """The first line of a single file written by ``fxtsym <command>`` (what lets a later run replace it)."""
    return f"# written by fxtsym {command}"


def write_owned_file(path, text: str, command: str, *, force: bool = False) -> Path:
    """Write one text file ``path`` (``fxtsym design --out FILE``), atomically, by the rules of the folders above.

    ``text`` must begin with :func:`owned_marker`.  Refused (InputError naming the path and the rule): a folder,
    a symbolic link, a path inside the fxtsym sources, a missing parent folder (nothing but the file is
    created), and an existing file whose first line is not the marker (a file fxtsym did not write), unless
    ``force``."""
    marker = owned_marker(command)
    if not text.startswith(marker):
        raise InputError(f"the text for {str(path)!r} does not start with {marker!r} (a writer bug)")
    p = Path(os.path.abspath(os.fspath(path)))
    if p.is_symlink():
        raise InputError(f"--out {str(path)!r} is a symbolic link; rule: a regular file or a new name")
    if p.is_dir():
        raise InputError(f"--out {str(path)!r} is a folder; rule: --out names the file to write")
    if not p.parent.is_dir():
        raise InputError(f"--out {str(path)!r}: the folder {str(p.parent)!r} does not exist; rule: an existing folder")
    pkg = _package_dir()
    if p.parent.resolve().is_relative_to(pkg):
        raise InputError(f"--out {str(path)!r} is inside the fxtsym sources; rule: write elsewhere")
    if generated_ancestor(p.parent) is not None:
        raise InputError(f"--out {str(path)!r} is in or below a folder of `fxtsym generate`; rule: only it writes "
                         f"there")
    if p.exists():
        if not p.is_file():
            raise InputError(f"--out {str(path)!r} is not a regular file; rule: a regular file or a new name")
        try:
            with open(p, "rb") as fh:
                first = fh.read(len(marker.encode()) + 1)
        except OSError as exc:
            raise InputError(f"--out {str(path)!r} cannot be read: {exc.strerror or exc}") from None
        if not first.startswith(marker.encode()) and not force:
            raise InputError(f"--out {str(path)!r} exists and fxtsym {command} did not write it (its first line is "
                             f"not {marker!r}); rule: a new file, one fxtsym {command} wrote, or --force")
    return atomic_write(p, text.encode("utf-8"))
