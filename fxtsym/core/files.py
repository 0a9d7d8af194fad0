"""Output folders and atomic files: the one rule every command (run, generate, verify, simulate) follows.

Rules (each violation is an :class:`~fxtsym.core.errors.InputError` naming the folder and the
rule, raised before anything is written):

* ``--out`` must be a folder or absent: an existing file, the file-system root, or a folder
  holding the fxtsym sources is refused;
* a folder holding the output of ``fxtsym generate`` (a ``manifest.json`` with ``"generator":
  "fxtsym generate"``, e.g. the repository's ``generated/``) is written by ``generate`` only,
  even with ``--force``;
* any other non-empty folder is accepted only if every file in it was written there by the same
  command before, as listed in its marker :data:`OUTPUT_MARKER` (``.fxtsym-output.json``);
  ``--force`` lifts this rule (files not written by fxtsym are then left alone, unless a file of
  the same name is written);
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
import tempfile
from pathlib import Path

from .errors import InputError

__all__ = ["OutputFolder", "OUTPUT_MARKER", "GENERATE_MANIFEST", "GENERATOR_ID", "TMP_PREFIX", "is_generated",
           "atomic_write", "write_owned_file", "owned_marker"]

#: the marker of a folder written by fxtsym run / verify / simulate
OUTPUT_MARKER = ".fxtsym-output.json"
#: the file that marks a folder as written by fxtsym generate, and the value of its "generator" key
GENERATE_MANIFEST = "manifest.json"
GENERATOR_ID = "fxtsym generate"
#: prefix of the temporary names of files being written
TMP_PREFIX = ".fxtsym-tmp-"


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


def _read_marker(folder: Path):
    p = folder / OUTPUT_MARKER
    if p.is_symlink() or not p.is_file():
        return None
    try:
        with open(p, "rb") as fh:
            data = json.loads(fh.read(1 << 24).decode("utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return None
    return data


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
        if not out.is_dir():
            return []
        if is_generated(out):
            raise InputError(f"--out {str(out)!r} holds the output of `fxtsym generate` ({GENERATE_MANIFEST}); "
                             f"rule: only `fxtsym generate` writes there; choose another folder for {who}")
        marker = _read_marker(out)
        ours = set()
        if marker is not None and marker.get("command") == self.command:
            ours = {f for f in marker["files"] if isinstance(f, str)}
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
        # leftovers of an interrupted write (ours by their prefix)
        for e in entries:
            if e.startswith(TMP_PREFIX):
                with contextlib.suppress(OSError):
                    (out / e).unlink()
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
        if "/" in name or name in ("", ".", "..") or name == OUTPUT_MARKER or name.startswith(TMP_PREFIX):
            raise InputError(f"output file name {name!r}; rule: a plain file name")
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
        """Register a subfolder (written by another command, e.g. a stage of ``fxtsym run``)."""
        return self._claim(name)

    def finish(self):
        """Remove the files a previous run of this command listed and this run did not write."""
        for name in self._previous:
            if name not in self.written:
                p = self.path / name
                if p.is_file() and not p.is_symlink():
                    with contextlib.suppress(OSError):
                        p.unlink()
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
    if is_generated(p.parent):
        raise InputError(f"--out {str(path)!r} is in a folder of `fxtsym generate`; rule: only it writes there")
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
