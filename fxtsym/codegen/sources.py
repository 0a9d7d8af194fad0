"""The fxtsym sources a generation comes from, and their sha256.

The set is the static import closure (within the ``fxtsym`` package) of the generation
entry points, found by parsing ``import`` statements with :mod:`ast` -- so it does not depend
on what else happens to be imported in the running process -- plus the C/Markdown templates.
Paths are relative to the folder that holds the ``fxtsym`` package, ``/``-separated, so the
hash does not depend on where the repository lives.
"""
from __future__ import annotations

import ast
import hashlib
from pathlib import Path

__all__ = ["package_root", "module_file", "import_closure", "source_files", "hash_files"]

PACKAGE = "fxtsym"
#: the layers above the generator that the package root re-exports (the public calls and the command line):
#: they call the generator and never shape what it writes, so their files are not among its sources
ABOVE_GENERATOR = ("fxtsym.api", "fxtsym.cli")


def package_root() -> Path:
    """The folder that contains the fxtsym package (the repository root in a checkout)."""
    return Path(__file__).resolve().parents[2]


def module_file(mod: str) -> Path | None:
    """File of module ``mod`` (``fxtsym.x.y``) if it exists in the package, else None."""
    base = package_root().joinpath(*mod.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _is_package(mod: str) -> bool:
    return (package_root().joinpath(*mod.split(".")) / "__init__.py").is_file()


def _imports(mod: str, path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    pkg = mod if _is_package(mod) else mod.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = pkg.split(".")
                base_parts = parts[:len(parts) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            yield base
            for alias in node.names:
                yield f"{base}.{alias.name}"


def import_closure(entries) -> list[str]:
    """Modules of the fxtsym package reachable from ``entries`` (module names), sorted; the modules of
    :data:`ABOVE_GENERATOR` are not followed."""
    seen, todo = set(), list(entries)
    while todo:
        mod = todo.pop()
        if mod in seen or not (mod == PACKAGE or mod.startswith(PACKAGE + ".")):
            continue
        if any(mod == top or mod.startswith(top + ".") for top in ABOVE_GENERATOR):
            continue
        path = module_file(mod)
        if path is None:
            continue
        seen.add(mod)
        parts = mod.split(".")
        todo.extend(".".join(parts[:i]) for i in range(1, len(parts)))  # parent packages run first
        todo.extend(_imports(mod, path))
    return sorted(seen)


def source_files(entries, extra=()) -> list[Path]:
    """Files of the import closure of ``entries`` plus ``extra`` files, sorted by relative path."""
    files = {module_file(m) for m in import_closure(entries)}
    files.update(Path(p).resolve() for p in extra)
    root = package_root()
    return sorted(files, key=lambda p: p.relative_to(root).as_posix())


def hash_files(files) -> tuple[str, list[dict]]:
    """(combined sha256, [{path, sha256}]) of ``files``; the combination hashes 'path\\0sha\\n' lines."""
    root = package_root()
    rows = []
    total = hashlib.sha256()
    for f in files:
        rel = Path(f).relative_to(root).as_posix()
        digest = hashlib.sha256(Path(f).read_bytes()).hexdigest()
        rows.append({"path": rel, "sha256": digest})
        total.update(f"{rel}\0{digest}\n".encode())
    return total.hexdigest(), rows
