"""The interval analysis of fxtsym.codegen.ranges, which decides the outputs the C does not check for NaN/Inf.

Soundness of every operation against NumPy's arithmetic in the precision (with the C semantics of the
generated code: ``x < y ? x : y`` for fmin, NaN is true in ``c ? x : 0``): for operands drawn from a range
(its ends, zero, infinities, NaN when allowed, values in between), every result lies in the range the
analysis gives, and is NaN only where it says NaN is possible.  Then small Functions with a known answer,
and the generated C: it checks exactly the outputs the analysis could not bound (the fuzz of
test_codegen_fuzz.py checks on the C that the bounded ones stay within their bounds).
"""
from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from test_codegen_common import gen_dir  # noqa: F401

from fxtsym.codegen import ranges as R

INF = math.inf


def _c_op(op, a, b, dtype):
    """The C result of op in precision dtype (NumPy scalars; the semantics of the emitted code)."""
    one, two, zero = dtype(1), dtype(2), dtype(0)
    with np.errstate(all="ignore"):
        f = {
            "ADD": lambda: a + b, "SUB": lambda: a - b, "MUL": lambda: a * b, "DIV": lambda: a / b,
            "INV": lambda: one / a, "SQ": lambda: a * a, "TWICE": lambda: two * a, "NEG": lambda: -a,
            "FABS": lambda: np.abs(a), "SQRT": lambda: np.sqrt(a), "EXP": lambda: np.exp(a),
            "EXPM1": lambda: np.expm1(a), "LOG": lambda: np.log(a), "LOG1P": lambda: np.log1p(a),
            "TANH": lambda: np.tanh(a), "SIN": lambda: np.sin(a), "COS": lambda: np.cos(a),
            "SIGN": lambda: -one if a < 0 else (one if a > 0 else a),
            "FMIN": lambda: a if a < b else b, "FMAX": lambda: a if a > b else b,
            "LT": lambda: dtype(a < b), "LE": lambda: dtype(a <= b), "NOT": lambda: dtype(not a),
            "IF_ELSE_ZERO": lambda: b if a else zero,
        }[op]
        return float(dtype(f()))


BINARY = ("ADD", "SUB", "MUL", "DIV", "FMIN", "FMAX", "LT", "LE", "IF_ELSE_ZERO")
UNARY = ("INV", "SQ", "TWICE", "NEG", "FABS", "SQRT", "EXP", "EXPM1", "LOG", "LOG1P", "TANH", "SIN", "COS", "SIGN",
         "NOT")


def _ranges(prec, rng, n):
    big = R.real_max(prec)
    tiny = R.smallest_subnormal(prec)
    ends = [-INF, -big, -1e30, -88.0, -1.0, -tiny, 0.0, tiny, 1e-20, 0.5, 1.0, 3.0, 88.0, 1e30, big, INF]
    out = []
    for _ in range(n):
        lo, hi = sorted(rng.choice(ends, 2))
        if rng.random() < 0.3:
            lo, hi = sorted([lo, float(rng.uniform(-5, 5))])
        out.append(R.Range(float(lo), float(hi), bool(rng.random() < 0.2)))
    return out


def _samples(r: R.Range, prec, rng):
    dtype = np.float32 if prec == "float" else np.float64
    big = R.real_max(prec)
    lo, hi = max(r.lo, -big), min(r.hi, big)
    vals = [r.lo, r.hi]
    if lo <= hi:
        vals += [lo, hi] + [lo * (1 - u) + hi * u for u in rng.random(6)]
        if lo < 0 < hi or lo == 0 or hi == 0:
            vals += [0.0, -0.0]
        for e in (-40, -10, 0, 10, 30):
            for s in (1, -1):
                if lo <= s * 10.0 ** e <= hi:
                    vals.append(s * 10.0 ** e)
    if r.nan:
        vals.append(math.nan)
    out = []
    for v in vals:
        x = dtype(v)
        if math.isnan(x) or (r.lo <= float(x) <= r.hi):       # rounding to float32 may leave the range
            out.append(x)
    return out


def _inside(x: float, r: R.Range) -> bool:
    return r.nan if math.isnan(x) else r.lo <= x <= r.hi


@pytest.mark.parametrize("prec", ["double", "float"])
def test_every_operation_is_sound(prec):
    rng = np.random.default_rng(7)
    dtype = np.float32 if prec == "float" else np.float64
    bad = []
    checked = 0
    for op in BINARY + UNARY:
        for a in _ranges(prec, rng, 40):
            bs = _ranges(prec, rng, 6) if op in BINARY else [None]
            for b in bs:
                res = R.transfer(op, [a] if b is None else [a, b], prec)
                for x in _samples(a, prec, rng):
                    for y in (_samples(b, prec, rng) if b is not None else [dtype(0)]):
                        v = _c_op(op, x, y, dtype)
                        checked += 1
                        if not _inside(v, res):
                            bad.append((op, str(a), str(b), float(x), float(y), v, str(res)))
    assert checked > 20000
    assert not bad, bad[:10]


def test_results_are_tight_enough_to_be_useful():
    """Not everything is TOP: the clamp, the envelope arithmetic and the libm functions on bounded ranges."""
    a, b = R.Range(-3.0, 2.0), R.Range(1.0, 4.0)
    for prec in ("double", "float"):
        assert R.is_bounded(R.transfer("ADD", [a, b], prec), prec)
        assert R.is_bounded(R.transfer("DIV", [a, b], prec), prec)
        assert R.is_bounded(R.transfer("EXP", [R.Range(-50.0, 50.0)], prec), prec)
        assert R.transfer("FMIN", [R.TOP, R.Range(1.0, 1.0)], prec).hi == 1.0
        assert not R.is_bounded(R.transfer("DIV", [a, R.Range(-1.0, 1.0)], prec), prec)     # 1/0
        assert not R.is_bounded(R.transfer("SQRT", [R.Range(-1.0, 1.0)], prec), prec)      # sqrt(-1)
    big = R.real_max("float")
    assert not R.is_bounded(R.transfer("MUL", [R.Range(-big, big), R.Range(2.0, 2.0)], "float"), "float")


def test_small_functions_with_known_answers():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    outs = [ca.fmin(ca.fmax(x, -1.0), 1.0),             # a clamp: [-1, 1], even for NaN
            x * x,                                      # overflows for large x
            ca.exp(ca.fmin(ca.fmax(x, -50.0), 50.0)) + y,   # a finite input y plus a bounded term: may overflow
            ca.if_else(x > 0, 1 / ca.fmax(x, 1e-9), 0),     # a guarded division: bounded
            ca.if_else(x > 0, 1 / x, 0),                # the guard is not followed: unbounded
            ca.sin(x) * ca.cos(y)]                      # finite inputs: [-1, 1]
    f = ca.Function("f", [x, y], outs)
    for prec in ("double", "float"):
        big = R.real_max(prec)
        res = R.analyse(f, lambda i, j: R.Range(-big, big), prec)
        got = [R.is_bounded(res[(k, 0)], prec) for k in range(len(outs))]
        assert got == [True, False, False, True, False, True], (prec, got)
        assert res[(0, 0)].lo == -1.0 and res[(0, 0)].hi == 1.0
        # an input that may be NaN (an argument not checked by the API) makes the copy unbounded
        nan_in = R.analyse(ca.Function("g", [x], [x + 1]), lambda i, j: R.TOP, prec)
        assert not R.is_bounded(nan_in[(0, 0)], prec)


@pytest.mark.parametrize("prec", ["double", "float"])
def test_the_c_checks_exactly_the_unbounded_outputs(gen_dir, prec):  # noqa: F811
    man = json.loads((gen_dir / "manifest.json").read_text())
    art = next(a for a in man["artifacts"] if a["path"] == f"{prec}/fxt.c")
    checks = art["output_checks"]
    src = (gen_dir / prec / "fxt.c").read_text()
    body = src[src.index("static fxt_real fxt__step_output_nan"):]
    body = body[:body.index("\n}\n")]
    step = checks["step"]
    assert step["checked"] and step["bounded"]
    for label in step["checked"]:
        kind, member = label.split(".", 1)
        name, idx = member[:-1].split("[")
        pre = "next->" if kind == "state" else "command->"
        assert f"{pre}{name}[{idx}] *" in body or f"{pre}{name} *" in body, label
    for label in step["bounded"]:
        kind, member = label.split(".", 1)
        name, idx = member[:-1].split("[")
        pre = "next->" if kind == "state" else "command->"
        assert f"{pre}{name}[{idx}] *" not in body and f"{pre}{name} *" not in body, label
    # the time, the errors and omega_d are clamped in the kernel: bounded; thrust (|e_p|^9) is not
    assert "state.t[0]" in step["bounded"] and "command.e_p[0]" in step["bounded"]
    assert "command.thrust[0]" in step["checked"]
    lo, hi = step["bounded"]["state.t[0]"]
    assert lo <= 0.0 and 1e9 <= hi < 1.01e9
    # every output of the reset is a constant or a copy of a (checked) parameter: no check at all
    assert checks["reset"]["checked"] == [] and "fxt__reset_output_nan" not in src
