"""Load the controller from a generated folder (the output of ``fxtsym generate``).

The simulator never builds the controller itself: it loads the saved CasADi Functions
(``casadi/double/*.casadi``) or compiles the generated C (``double/*.c``), as listed in
``manifest.json``.  Every file is checked against the sha256 the manifest records before it is
used, so a damaged or foreign file is a one-line :class:`~fxtsym.core.errors.InputError`.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..core.errors import InputError
from ..core.files import GENERATOR_ID

__all__ = ["Artifacts", "load_artifacts", "STEP", "RESET", "MIX"]

STEP = "fxt_quav_step_kernel"
RESET = "fxt_quav_reset_kernel"
MIX = "fxt_quav_mix_kernel"


@dataclass(frozen=True)
class Artifacts:
    folder: Path
    manifest: dict

    def casadi_path(self, name: str, precision: str = "double") -> Path:
        return self.folder / "casadi" / precision / f"{name}.casadi"

    def read_bytes(self, path) -> bytes:
        """The content of an artifact, checked against the sha256 in the manifest."""
        path = Path(path)
        try:
            rel = path.relative_to(self.folder).as_posix()
        except ValueError:
            raise InputError(f"{path}: not in the generated folder {self.folder}") from None
        want = self.hashes.get(rel)
        if want is None:
            raise InputError(f"{path}: not listed in {self.folder / 'manifest.json'}; rule: run `fxtsym generate` "
                             f"for this folder")
        if path.is_symlink() or not path.is_file():
            raise InputError(f"{path}: missing or not a regular file; rule: run `fxtsym generate` for this folder")
        data = path.read_bytes()
        if hashlib.sha256(data).hexdigest() != want:
            raise InputError(f"{path}: content differs from the sha256 in manifest.json (damaged or edited); "
                             f"rule: regenerate with `fxtsym generate`")
        return data

    def read_text(self, path) -> str:
        try:
            return self.read_bytes(path).decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{path}: not UTF-8 text") from None

    @property
    def hashes(self) -> dict:
        return {a["path"]: a["sha256"] for a in self.manifest.get("artifacts", ())}

    def function(self, name: str, precision: str = "double") -> ca.Function:
        path = self.casadi_path(name, precision)
        if not path.is_file():
            raise InputError(f"{path}: no such artifact; rule: run `fxtsym generate` for this folder first")
        self.read_bytes(path)                 # the sha256 check
        try:
            return ca.Function.load(str(path))
        except RuntimeError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unreadable"
            raise InputError(f"{path}: not a CasADi Function ({first[:200]}); rule: regenerate with "
                             f"`fxtsym generate`") from None

    def c_sources(self, precision: str = "double"):
        d = self.folder / precision
        srcs = sorted(d.glob("*.c"))
        if not srcs:
            raise InputError(f"{d}: no generated C sources; rule: run `fxtsym generate` first")
        return d, srcs

    @property
    def layout(self) -> dict:
        return self.manifest.get("layout", {})

    def fields(self, kind: str) -> list[tuple[str, int]]:
        """[(name, size)] of a struct of the generated controller ("params", "command", ...)."""
        return [(f["name"], int(f["size"])) for f in self.layout.get(kind, [])]

    def size(self, kind: str) -> int:
        return sum(n for _, n in self.fields(kind))

    def internal_fields(self, kind: str) -> list[tuple[str, int]]:
        """[(name, size)] of the members the C struct has after the layout's (the state's record of checked
        parameters): in the C only, not in pack/unpack or the .casadi Functions."""
        return [(f["name"], int(f["size"])) for f in self.manifest.get("c_internal_members", {}).get(kind, [])]

    @property
    def variant(self) -> str:
        """The controller variant of the generated code ("paper" or "practical")."""
        return self.manifest.get("scenario", {}).get("variant", "paper")

    @property
    def has_mixer(self) -> bool:
        """True when the generated code has the mixer fxt_quav_mix (a scenario with rotors)."""
        return "rotor_command" in self.layout

    @property
    def law(self) -> str:
        """The position law of the C library and of ``fxt_quav_step_kernel``."""
        return self.manifest.get("scenario", {}).get("law", "derived")

    def step_name(self, law: str) -> str:
        """The .casadi step kernel for a position law (the other law is saved for Python only)."""
        return STEP if law == self.law else f"fxt_quav_step_{law}_kernel"


def load_artifacts(folder) -> Artifacts:
    folder = Path(folder)
    mf = folder / "manifest.json"
    if not mf.is_file():
        raise InputError(f"{mf}: missing; rule: the controller comes from a folder written by `fxtsym generate`")
    try:
        with open(mf, "rb") as fh:
            raw = fh.read(1 << 24)
        manifest = json.loads(raw.decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{mf}: not a readable JSON manifest ({exc.__class__.__name__}); rule: regenerate with "
                         f"`fxtsym generate`") from None
    arts = manifest.get("artifacts") if isinstance(manifest, dict) else None
    if (not isinstance(manifest, dict) or manifest.get("generator") != GENERATOR_ID or not isinstance(arts, list)
            or not all(isinstance(a, dict) and isinstance(a.get("path"), str) and isinstance(a.get("sha256"), str)
                       for a in arts)):
        raise InputError(f"{mf}: not a manifest written by `fxtsym generate`; rule: regenerate with `fxtsym generate`")
    return Artifacts(folder, manifest)
