"""One scenario file and one generated controller per variant of a campaign, made once per run.

The scenario of variant V is the base scenario's TOML with ``[controller] variant = V``, the
campaign's duration, and -- when the base lacks the section V reads its own values from
(``[practical]``, ``[geometric]``) -- that section taken from the file the spec's
``[variant_sections]`` names.  It is written into the campaign's folder
(``scenarios/<V>.toml``, a plain TOML file a user can pass to ``fxtsym generate``/``simulate``) and
generated with :func:`fxtsym.codegen.generate` into ``generated/<V>/``.

The files a worker needs to fly a variant (its scenario, the generated folder's manifest and double
C sources) are its *bundle*, shipped to the workers once (:mod:`.flight`).
"""
from __future__ import annotations

import hashlib
import json
import math
import tomllib
from pathlib import Path

from .spec import VARIANT_SECTION, Spec, SpecError

__all__ = ["variant_toml", "dump_toml", "bundle_files"]


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{v!r} has no TOML form in a scenario")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=True)          # a valid TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dump_toml(data: dict, comment: str = "") -> str:
    """TOML text of a scenario's data (strings, numbers, booleans, lists and nested tables)."""
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    top = [(k, v) for k, v in data.items() if not isinstance(v, dict)]
    for k, v in top:
        lines.append(f"{k} = {_value(v)}")

    def table(prefix, d):
        plain = [(k, v) for k, v in d.items() if not isinstance(v, dict)]
        lines.append("")
        lines.append(f"[{prefix}]")
        for k, v in plain:
            lines.append(f"{k} = {_value(v)}")
        for k, v in d.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}", v)

    for k, v in data.items():
        if isinstance(v, dict):
            table(k, v)
    return "\n".join(lines) + "\n"


def _data(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def variant_toml(spec: Spec, variant: str) -> str:
    """The TOML text of the scenario variant ``variant`` flies in the campaign (module docstring)."""
    from ..scenarios.loader import from_dict
    data = _data(spec.scenario)
    base_name = data.get("name", spec.scenario.stem)
    data["name"] = f"{spec.name}_{variant}"
    real = spec.variant(variant)
    data["controller"] = {"variant": real}
    if spec.duration is not None:
        data.setdefault("simulation", {})["duration"] = spec.duration
    sec = VARIANT_SECTION.get(real)
    source = None
    if sec is not None and (sec not in data or real != variant):
        src = spec.variant_sections.get(variant)
        if src is None:
            raise SpecError(spec.file, f"variant_sections.{variant}",
                            f"the base scenario {spec.scenario_label!r} has no [{sec}] section, which variant "
                            f"{variant!r} reads; rule: name a scenario file that has it")
        other = _data(src)
        if sec not in other:
            raise SpecError(spec.file, f"variant_sections.{variant}", f"{src} has no [{sec}] section")
        data[sec] = other[sec]
        source = src
    order = ["name", "controller"] + [k for k in data if k not in ("name", "controller")]
    data = {k: data[k] for k in order}
    note = (f"Campaign {spec.name!r}: the scenario variant {variant!r} flies, made by fxtsym campaign from\n"
            f"the base scenario {spec.scenario_label!r} ({base_name}) with [controller] variant = {real!r}"
            + (f"\nand [{sec}] from {source.name}" if source is not None else "")
            + (f", duration {spec.duration:g} s" if spec.duration is not None else "") + ".")
    text = dump_toml(data, note)
    from_dict(tomllib.loads(text), f"<campaign {spec.name}: variant {variant}>")   # validated as a scenario
    return text


def bundle_files(gen_dir: Path, scenario_text: str) -> dict:
    """{relative path: bytes} a worker needs to fly a variant: the scenario, the generated manifest and
    the double C sources (the c backend compiles them; each is checked against the manifest there)."""
    files = {"scenario.toml": scenario_text.encode("utf-8"),
             "generated/manifest.json": (gen_dir / "manifest.json").read_bytes()}
    for p in sorted((gen_dir / "double").glob("*.[ch]")):
        files[f"generated/double/{p.name}"] = p.read_bytes()
    return files


def bundle_key(files: dict) -> str:
    h = hashlib.sha256()
    for k in sorted(files):
        h.update(k.encode() + b"\0" + hashlib.sha256(files[k]).hexdigest().encode() + b"\n")
    return h.hexdigest()
