"""C kernels from CasADi Functions, and their deterministic post-processing.

:func:`emit_kernels` runs :class:`casadi.CodeGenerator` on a list of Functions (one C file and
one header, CasADi's calling convention ``int f(const real** arg, real** res, int* iw,
real* w, int mem)``) and then rewrites the text, always the same way:

common (double and float)
  * the CasADi types ``casadi_real``/``casadi_int`` become the typedefs ``fxt_real``/``fxt_int``
    declared once in the header (no unprefixed macros leak into the user's namespace);
  * the header gets include guards and the source includes the header;
  * parameters a function does not use are marked ``(void)`` (``-Wextra -Werror``);
  * auxiliary helpers are ``static`` (CasADi option ``static_aux``);
  * no pointer in ``arg`` or ``res`` may be NULL: CasADi's convention lets a NULL input read as
    zeros and a NULL output be skipped, and its code tests every pointer at every access
    (``arg[1]? arg[1][0] : 0``, ``if (res[0]!=0) res[0][0]=...``); the C API always passes every
    pointer, so the tests are removed (about 6% of the step's instructions and 8% of its code);
  * ``casadi_fmin``/``casadi_fmax`` become comparisons, ``x<y ? x : y`` and ``x>y ? x : y``: these
    equal fmin/fmax whenever neither argument is NaN, which holds for every call in these kernels
    (the C API rejects NaN and infinite inputs, and the kernels keep every intermediate finite), and
    they need no libm call (glibc's fmin/fmax are not inlined: ~140 calls per step in double).

float only (``casadi_real=float`` alone still calls double libm and uses double literals)
  * every libm call is rewritten to its single-precision form (``tanh`` -> ``tanhf`` ...);
  * every floating literal becomes a float literal: the double CasADi printed is rounded to
    the nearest float (round-half-even, via NumPy) and printed with the fewest digits that
    read back as exactly that float, with an ``F`` suffix (``1.3130353F``);
  * ``casadi_sign`` returns float literals; ``casadi_expm1`` is C99's ``expm1f`` alone;
  * ``expf``, ``expm1f`` and ``logf`` become the kernels' own ``fxt__expf``, ``fxt__expm1f`` and
    ``fxt__logf`` (:mod:`.fmath`), defined in the file where they are called (each ``logf`` argument
    must be ``casadi_fmax(v, c)`` with a constant c >= FLT_MIN, their domain: checked).

:func:`emit_static_kernels` gives the same code for kernels that only the C API calls (the
controller's field-wise kernels): CasADi's output after the rewrites above, reduced to the kernel
bodies as ``static`` functions named after the Functions, the helpers they call and their work
sizes as macros; CasADi's exported interface (``_n_in``, ``_name_in``, ``_sparsity_in``, ...,
with their strings and tables) is left out.  Placed in the same file as the wrapper that calls
it once, each kernel is inlined there by the compiler, which then reads the struct members the
wrapper points ``arg`` at directly (no copies, no pointer array on the stack).

Afterwards :func:`check_kernel_source` enforces the embedded rules on the final text and
raises if CasADi's output ever changes in a way the rewrite does not cover: no mutable
``static`` data, no ``malloc``/VLA-prone constructs, and in float no ``double``, no double
literal and no double libm call.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from . import fmath

__all__ = ["emit_kernels", "emit_static_kernels", "float_literal", "double_literal", "postprocess",
           "check_kernel_source",
           "CODEGEN_OPTIONS", "MATH_FUNCTIONS"]

#: libm functions CasADi may call; in float they get the ``f`` suffix
MATH_FUNCTIONS = ("acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "cbrt", "ceil", "copysign",
                  "cos", "cosh", "erf", "erfc", "exp", "exp2", "expm1", "fabs", "floor", "fmax", "fmin",
                  "fmod", "hypot", "log", "log10", "log1p", "log2", "pow", "remainder", "round", "sin",
                  "sinh", "sqrt", "tan", "tanh", "trunc", "lgamma", "tgamma")


def CODEGEN_OPTIONS(precision: str) -> dict:
    """The CasADi CodeGenerator options used for ``precision`` ("double" or "float")."""
    return {
        "with_header": True,
        "casadi_real": precision,
        "casadi_int": "int",
        "with_mem": False,        # no static memory objects
        "with_export": False,     # no dllexport decoration
        "static_aux": True,       # helpers (casadi_fmin, casadi_sq, ...) are static
        "prefix": "fxt_",
        "include_math": True,
        "main": False,
        "mex": False,
        "verbose": False,
        "avoid_stack": False,
        "indent": 2,
    }


def emit_kernels(functions, basename: str, precision: str) -> tuple[str, str]:
    """C source and header text (post-processed) for ``functions``, named ``basename``.c/.h."""
    cg = ca.CodeGenerator(basename, CODEGEN_OPTIONS(precision))
    for f in functions:
        cg.add(f)
    with tempfile.TemporaryDirectory(prefix="fxtsym-cg-") as tmp:
        cg.generate(tmp + "/")
        src = Path(tmp, basename + ".c").read_text(encoding="utf-8")
        hdr = Path(tmp, basename + ".h").read_text(encoding="utf-8")
    return postprocess(src, hdr, basename, precision)


def _top_level_items(src: str):
    """(kind, name, text) of the top-level function definitions and static const arrays of CasADi's C."""
    items = []
    for m in _FUNC_DEF.finditer(src):
        if m.start() > 0 and src[m.start() - 1] != "\n":
            continue
        depth, i = 1, m.end()
        while depth and i < len(src):
            depth += src[i] == "{"
            depth -= src[i] == "}"
            i += 1
        items.append(("function", m.group("name"), src[m.start():i] + "\n"))
    for m in re.finditer(r"^static const \w+ (\w+)\[\d+\] = \{[^;]*\};\n", src, re.M):
        items.append(("data", m.group(1), m.group(0)))
    return items


def emit_static_kernels(functions, precision: str) -> str:
    """C text with ``functions`` as static kernels (see the module docstring), post-processed and checked."""
    cg = ca.CodeGenerator("fxt_static", CODEGEN_OPTIONS(precision))
    for f in functions:
        cg.add(f)
    with tempfile.TemporaryDirectory(prefix="fxtsym-cg-") as tmp:
        cg.generate(tmp + "/")
        src = Path(tmp, "fxt_static.c").read_text(encoding="utf-8")
        hdr = Path(tmp, "fxt_static.h").read_text(encoding="utf-8")
    src, _ = postprocess(src, hdr, "fxt_static", precision)
    items = {name: (kind, text) for kind, name, text in _top_level_items(src)}
    bodies = {}
    for f in functions:
        m = re.search(r"^int " + re.escape(f.name()) + r"\(const fxt_real\*\* arg[^{]*\{\s*return (casadi_f\d+)"
                      r"\(arg, res, iw, w, mem\);\s*\}", src, re.M)
        if not m or m.group(1) not in items:
            raise ValueError(f"CasADi's code for {f.name()!r} does not have the expected wrapper")
        bodies[f.name()] = m.group(1)
    # the helpers and constant data the bodies use, transitively
    keep, todo = set(), list(bodies.values())
    while todo:
        name = todo.pop()
        if name in keep:
            continue
        keep.add(name)
        code = items[name][1]
        for ref in set(re.findall(r"\b(casadi_\w+)\b", code)) - {name}:
            if ref in items:
                todo.append(ref)
            elif not ref.startswith("casadi_f"):
                raise ValueError(f"CasADi's code for the static kernels uses {ref!r}, which is not defined there")
    out = [f"/* Kernels of the C API, generated by CasADi {ca.__version__} (fxtsym.codegen.emit.emit_static_kernels):\n"
           f" * static, called once each (the compiler inlines them), CasADi's calling convention without\n"
           f" * NULL pointers. */"]
    for f in functions:          # the work sizes of the generated code, as CasADi's header gives them
        sizes = []
        for what in ("ARG", "RES", "IW", "W"):
            m = re.search(r"^#define " + re.escape(f.name()) + "_SZ_" + what + r" (\d+)$", hdr, re.M)
            if not m:
                raise ValueError(f"CasADi's header gives no {f.name()}_SZ_{what}")
            sizes.append(f"#define {f.name()}_SZ_{what} {m.group(1)}")
        out.append("\n".join(sizes))
    own = [c for c, f in fmath.FUNCTIONS.items() if any(re.search(r"\b" + f + r"\(", items[k][1]) for k in keep)]
    if own:                      # the kernels' own float math (:mod:`.fmath`), before the helpers that call it
        out.append(fmath.c_source(float_literal, own).rstrip("\n"))
    order = [name for kind, name, _ in _top_level_items(src) if name in keep]
    for name in order:
        kind, text = items[name]
        if name in bodies.values():
            fname = next(k for k, v in bodies.items() if v == name)
            text = text.replace(f"static int {name}(", f"static int {fname}(", 1)
        elif not text.startswith("static "):
            raise ValueError(f"CasADi helper {name!r} is not static")
        out.append(text.rstrip("\n"))
    text = "\n\n".join(out) + "\n"
    text = re.sub(r"\bcasadi_f\d+\b", lambda m: next(k for k, v in bodies.items() if v == m.group(0)), text)
    check_kernel_source(text, precision)
    return text


# ----------------------------------------------------------------------------- literals

def float_literal(value: float) -> str:
    """The C float literal that denotes float32(value) exactly, shortest form, e.g. ``1.5F``."""
    with np.errstate(over="ignore"):
        f = np.float32(value)
    if not np.isfinite(f):
        raise ValueError(f"constant {value!r} is not finite in single precision")
    txt = np.format_float_scientific(f, unique=True, trim="0", exp_digits=2)
    # numpy gives e.g. '1.5e+00', '1.e+00' with trim='0' -> '1.0e+00'
    return txt + "F"


def double_literal(value: float) -> str:
    """The shortest C double literal that reads back as ``value`` exactly."""
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"constant {value!r} is not finite")
    txt = repr(value)
    if not any(c in txt for c in ".eE"):
        txt += ".0"
    return txt


# A C token scanner good enough for CasADi's output: comments, string/char literals, numbers,
# identifiers.  Only numbers and identifiers outside comments/strings are rewritten.
_TOKEN = re.compile(r"""
    (?P<comment>/\*.*?\*/|//[^\n]*)
  | (?P<string>"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*')
  | (?P<number>(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?[fFlL]?|\d+[eE][+-]?\d+[fFlL]?|0[xX][0-9a-fA-F]+[uUlL]*|\d+[uUlL]*)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
""", re.S | re.X)


def _rewrite_tokens(text: str, number=None, ident=None) -> str:
    out, pos = [], 0
    for m in _TOKEN.finditer(text):
        out.append(text[pos:m.start()])
        tok = m.group(0)
        if m.lastgroup == "number" and number is not None:
            tok = number(tok)
        elif m.lastgroup == "ident" and ident is not None:
            tok = ident(tok, text, m.end())
        out.append(tok)
        pos = m.end()
    out.append(text[pos:])
    return "".join(out)


def _is_floating(tok: str) -> bool:
    return not tok.lower().startswith("0x") and any(c in tok for c in ".eE")


def _float_number(tok: str) -> str:
    if not _is_floating(tok):
        return tok
    if tok[-1] in "fF":
        return tok
    if tok[-1] in "lL":
        raise ValueError(f"long double literal {tok!r} in generated code")
    return float_literal(float(tok))


_MATH = frozenset(MATH_FUNCTIONS)


def _float_ident(tok: str, text: str, end: int) -> str:
    if tok == "double":
        return "float"
    if tok in _MATH:
        rest = text[end:end + 8].lstrip()
        if rest.startswith("("):
            return tok + "f"
    return tok


# ----------------------------------------------------------------------------- rewriting

_HELPER_COMMON = {
    "casadi_fmin": "static fxt_real casadi_fmin(fxt_real x, fxt_real y) { return x<y ? x : y; }\n",
    "casadi_fmax": "static fxt_real casadi_fmax(fxt_real x, fxt_real y) { return x>y ? x : y; }\n",
}
_HELPER_FLOAT = {
    "casadi_sign": "static fxt_real casadi_sign(fxt_real x) { return x<0.0F ? -1.0F : x>0.0F ? 1.0F : x; }\n",
    # C99 only (no pre-C99 branch calling exp, which would count as a use of the kernels' own exp)
    "casadi_expm1": "static fxt_real casadi_expm1(fxt_real x) { return expm1(x); }\n",
}

#: CasADi's NULL tests of the argument and result pointers (see the module docstring)
_ARG_TEST = re.compile(r"\barg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0\b")
_RES_TEST = re.compile(r"\bif \(res\[(\d+)\]!=0\) (res\[\1\]\[\d+\]=)")


def _drop_null_tests(src: str) -> str:
    src = _ARG_TEST.sub(r"arg[\1][\2]", src)
    return _RES_TEST.sub(r"\2", src)

_FUNC_DEF = re.compile(r"^(?P<head>(?:static )?[A-Za-z_][\w \*]*?\b(?P<name>\w+)\((?P<params>[^()]*)\)\s*\{)",
                       re.M)


def _replace_helper(src: str, name: str, new: str) -> str:
    one_line = re.compile(r"^static fxt_real " + name + r"\([^)\n]*\)\s*\{[^\n]*\}\n", re.M)
    multi_line = re.compile(r"^static fxt_real " + name + r"\([^)\n]*\)\s*\{\n.*?^\}\n", re.S | re.M)
    src2, n = one_line.subn(lambda _m: new, src, count=1)
    if not n:
        src2, n = multi_line.subn(lambda _m: new, src, count=1)
    return src2


def _mark_unused(src: str) -> str:
    """Insert ``(void)p;`` for each parameter a function body does not mention."""
    out, pos = [], 0
    for m in _FUNC_DEF.finditer(src):
        params = [p.strip() for p in m.group("params").split(",") if p.strip() and p.strip() != "void"]
        names = [re.findall(r"\w+", p)[-1] for p in params]
        # body: up to the matching closing brace
        depth, i = 1, m.end()
        while depth and i < len(src):
            c = src[i]
            depth += c == "{"
            depth -= c == "}"
            i += 1
        body = src[m.end():i - 1]
        unused = [n for n in names if not re.search(r"\b" + re.escape(n) + r"\b", body)]
        out.append(src[pos:m.end()])
        if unused:
            out.append(" " + " ".join(f"(void){n};" for n in unused))
        pos = m.end()
    out.append(src[pos:])
    return "".join(out)


def _strip_type_macros(text: str) -> str:
    for t in ("casadi_real", "casadi_int"):
        text = re.sub(r"#ifndef " + t + r"\n#define " + t + r" [^\n]*\n#endif\n\n?", "", text)
    text = re.sub(r"\bcasadi_real\b", "fxt_real", text)
    text = re.sub(r"\bcasadi_int\b", "fxt_int", text)
    return text


def _own_float_math(src: str, basename: str) -> str:
    """Float only: the C library's expf, expm1f and logf become the kernels' own (:mod:`.fmath`), whose
    definitions are inserted after the header include when the code calls them."""
    used = set()

    def ident(tok, text, end):
        if tok in fmath.FUNCTIONS and text[end:end + 8].lstrip().startswith("("):
            used.add(tok)
            return fmath.FUNCTIONS[tok]
        return tok
    src = _rewrite_tokens(src, ident=ident)
    if not used:
        return src
    _check_log_arguments(src)
    anchor = f'#include "{basename}.h"\n'
    return src.replace(anchor, anchor + "\n" + fmath.c_source(float_literal, used), 1)


_ASSIGN = re.compile(r"^\s*(\w+)=(.*);\s*$")


def _check_log_arguments(src: str) -> None:
    """Raise unless every argument of fxt__logf is ``casadi_fmax(v, c)`` with a constant c >= FLT_MIN, the
    domain of :func:`fmath.logf <fxtsym.codegen.fmath.logf>` (positive normal floats), assigned just before."""
    last = {}
    for line in src.splitlines():
        for arg in re.findall(r"\bfxt__logf\((\w+)\)", line):
            m = re.fullmatch(r"casadi_fmax\((\w+),(\w+)\)", last.get(arg, ""))
            c = last.get(m.group(2), "") if m else ""
            if not (re.fullmatch(r"\d+\.\d*(?:e[+-]?\d+)?F", c) and float(c[:-1]) >= 1.1754943508222875e-38):
                raise ValueError(f"fxt__logf({arg}) in the float kernels: its argument is not fmax(v, FLT_MIN)")
        m = _ASSIGN.match(line)
        if m:
            last[m.group(1)] = m.group(2)


_BANNER = ("/* Generated by `fxtsym generate` ({precision} precision) -- do not edit.\n"
           " * Kernels emitted by CasADi {version} with the options of fxtsym.codegen.emit.CODEGEN_OPTIONS,\n"
           " * then post-processed by fxtsym.codegen.emit (see its docstring). */\n")


def postprocess(src: str, hdr: str, basename: str, precision: str) -> tuple[str, str]:
    """Apply the rewrites of the module docstring to CasADi's source and header text."""
    if precision not in ("double", "float"):
        raise ValueError(f"precision {precision!r}")
    real = precision
    banner = _BANNER.format(precision=precision, version=ca.__version__)
    guard = basename.upper() + "_H"

    src = _strip_type_macros(src)
    hdr = _strip_type_macros(hdr)
    src = src.replace("#include <math.h>\n", f'#include <math.h>\n#include "{basename}.h"\n', 1)
    if f'#include "{basename}.h"' not in src:
        raise ValueError("CasADi source has no '#include <math.h>' to anchor the header include")
    hdr = hdr.replace('#ifdef __cplusplus\nextern "C" {\n#endif\n',
                      f'#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern "C" {{\n#endif\n\n'
                      f'/** Scalar type of every kernel argument ({real}). */\ntypedef {real} fxt_real;\n'
                      f'/** Integer type of the kernels\' integer work and sparsity arrays. */\n'
                      f'typedef int fxt_int;\n', 1)
    if guard not in hdr:
        raise ValueError("CasADi header has no extern \"C\" block to anchor the include guard")
    hdr = hdr.rstrip("\n") + f"\n\n#endif /* {guard} */\n"

    src = _drop_null_tests(src)
    for name, new in _HELPER_COMMON.items():
        src = _replace_helper(src, name, new)
    if precision == "float":
        for name, new in _HELPER_FLOAT.items():
            src = _replace_helper(src, name, new)
        src = _rewrite_tokens(src, number=_float_number, ident=_float_ident)
        hdr = _rewrite_tokens(hdr, number=_float_number, ident=_float_ident)
        src = _own_float_math(src, basename)
    src = _mark_unused(src)
    src = banner + src
    hdr = banner + hdr
    check_kernel_source(src, precision)
    check_kernel_source(hdr, precision)
    return src, hdr


# ----------------------------------------------------------------------------- checks

_FORBIDDEN = ("malloc", "calloc", "realloc", "free", "alloca", "printf", "fprintf", "stdio", "setjmp")


def _code_tokens(text: str):
    for m in _TOKEN.finditer(text):
        if m.lastgroup in ("number", "ident"):
            yield m.lastgroup, m.group(0), m


def check_kernel_source(text: str, precision: str) -> None:
    """Raise ValueError if ``text`` breaks an embedded rule (see the module docstring)."""
    for kind, tok, m in _code_tokens(text):
        if kind == "ident" and tok in _FORBIDDEN:
            raise ValueError(f"generated kernel uses {tok!r}")
        if kind == "ident" and tok in ("casadi_inf", "casadi_nan", "INFINITY", "NAN"):
            raise ValueError(f"generated kernel uses the non-finite constant {tok!r}")
        if precision == "float":
            if kind == "ident" and tok == "double":
                raise ValueError("float kernel mentions 'double'")
            if kind == "number" and _is_floating(tok) and tok[-1] not in "fF":
                raise ValueError(f"float kernel has the double literal {tok!r}")
            if kind == "ident" and tok in _MATH and text[m.end():m.end() + 4].lstrip().startswith("("):
                raise ValueError(f"float kernel calls the double function {tok!r}")
    code = _TOKEN.sub(lambda m: " " if m.lastgroup in ("comment", "string") else m.group(0), text)
    if re.search(r"\b(arg|res)\[\d+\]\s*(\?|!=\s*0)", code):
        raise ValueError("generated kernel tests an argument or result pointer for NULL (the rewrite missed it)")
    if re.search(r"\bf(min|max)f?\(", code):
        raise ValueError("generated kernel calls fmin/fmax (the comparison rewrite missed it)")
    # mutable static data: a file-scope 'static' declaration that is neither const nor a function
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("static ") and not s.startswith("static const ") and "(" not in s.split("=")[0]:
            raise ValueError(f"generated kernel has mutable static data: {s!r}")
