"""A scenario as TOML text: :func:`to_toml` (also :meth:`Scenario.to_toml`), the one writer of scenario files.

Every value is formatted by tomli-w (floats as their shortest round-trip repr, strings escaped), arrays
inline, tables in the loader's order; an optional comment per (section, key) is written beside its value.
Time signals are written in the loader's expression language (:mod:`.expressions`: ``e``, ``abs``; numbers
are exact rationals there, so the text reads back as the same expression).  The writer checks what it
wrote: the text parses (tomllib) to the table it was made from, and every expression reads back equal.
``load(text) == scenario`` up to ``source`` (the path a scenario was read from), which is not written.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib

import sympy as sp
import tomli_w
from sympy.printing.str import StrPrinter

from ..core.errors import InputError
from . import expressions as X

__all__ = ["to_toml", "scenario_table", "vehicle_table", "expression_text"]


class _Printer(StrPrinter):
    """SymPy's str printer with the loader's names: ``e`` for E, ``abs`` for Abs."""

    def _print_Exp1(self, expr):
        return "e"

    def _print_Abs(self, expr):
        return f"abs({self._print(expr.args[0])})"


def expression_text(expr) -> str:
    """The expression in the loader's language; InputError if it would not read back as the same expression."""
    text = _Printer().doprint(sp.sympify(expr))
    try:
        back = X.parse(text)
    except X.ExpressionError as exc:
        raise InputError(f"expression {text!r} cannot be written in the scenario language: {exc}") from None
    if back != expr:
        raise InputError(f"expression {expr!r} does not read back from {text!r}")
    return text


def _float(x) -> float:
    v = float(x)
    if not math.isfinite(v):
        raise InputError(f"value {x!r}: rule: a scenario file holds finite numbers only")
    return v


def _section(obj, skip=()) -> dict:
    """The TOML table of a section dataclass: every field not None (nested dataclasses are subtables)."""
    out = {}
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        v = getattr(obj, f.name)
        if v is None:
            continue
        out[f.name] = _value(v)
    return out


def _value(v):
    if dataclasses.is_dataclass(v):
        return _section(v)
    if isinstance(v, bool) or isinstance(v, str) or isinstance(v, int):
        return v
    if isinstance(v, float):
        return _float(v)
    if isinstance(v, (tuple, list)):
        return [_value(x) for x in v]
    if isinstance(v, sp.Basic):
        return expression_text(v)
    raise InputError(f"value {v!r} of type {type(v).__name__}: rule: numbers, strings, lists or expressions")


def vehicle_table(v) -> dict:
    """The ``[vehicle]`` table (with ``rotors``) of a :class:`~fxtsym.scenarios.model.Vehicle`; a diagonal inertia
    as its three moments."""
    J = v.inertia
    diag = all(J[i][j] == 0 for i in range(3) for j in range(3) if i != j)
    vehicle = {"mass": _float(v.mass), "inertia": [_float(J[i][i]) for i in range(3)] if diag else _value(J),
               "gravity": _float(v.gravity)}
    if v.rotors is not None:
        vehicle["rotors"] = _section(v.rotors)
    return vehicle


def scenario_table(scn) -> dict:
    """The TOML table of a scenario (what :func:`fxtsym.scenarios.loader.from_dict` reads back)."""
    vehicle = vehicle_table(scn.vehicle)
    data = {"name": scn.name, "controller": _section(scn.controller)}
    if scn.practical is not None:
        data["practical"] = _section(scn.practical)
    if scn.geometric is not None:
        data["geometric"] = _section(scn.geometric)
    data["vehicle"] = vehicle
    for name in ("position", "attitude", "differentiator", "trajectory", "disturbances", "initial", "simulation"):
        data[name] = _section(getattr(scn, name))
    return data


def _inline(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_inline(x) for x in v) + "]"
    return tomli_w.dumps({"x": v}).strip()[len("x = "):]


def _comment(text) -> str:
    text = " ".join(str(text).split())
    return f"  # {text}" if text else ""


def _write_table(lines, path, table, comments):
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    if path:
        lines += ["", f"[{path}]"]
        if (path, "") in comments:
            lines.append("# " + " ".join(str(comments[(path, "")]).split()))
    width = max((len(k) + 3 + len(_inline(v)) for k, v in scalars.items()), default=0)
    for k, v in scalars.items():
        entry = f"{k} = {_inline(v)}"
        c = comments.get((path, k))
        lines.append(entry + (" " * (width - len(entry)) + _comment(c) if c else ""))
    for k, v in table.items():
        if isinstance(v, dict):
            _write_table(lines, f"{path}.{k}" if path else k, v, comments)


def to_toml(scn, comments: dict | None = None, header: str = "") -> str:
    """The scenario as TOML text, with ``comments[(section, key)]`` beside each value.

    Parameters
    ----------
    scn : fxtsym.scenarios.model.Scenario
    comments : dict, optional
        {(section, key): text}; section as in the file (``"vehicle.rotors"``, ``""`` for the top level);
        the key ``""`` puts the comment under the table's header.
    header : str
        Lines written as comments at the top of the file.

    Returns
    -------
    str
        TOML text that :func:`fxtsym.scenarios.loader.load` reads back as ``scn`` (but ``source``).
    """
    comments = dict(comments or {})
    data = scenario_table(scn)
    lines = ["# " + line if line else "#" for line in header.splitlines()]
    _write_table(lines, "", data, comments)
    text = "\n".join(lines).lstrip("\n") + "\n"
    if tomllib.loads(text) != data:
        raise InputError(f"scenario {scn.name!r}: the TOML written does not read back as its table (a writer bug)")
    return text
