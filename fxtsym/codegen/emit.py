"""C kernels from CasADi Functions, and their deterministic post-processing.

:func:`emit_kernels` runs :class:`casadi.CodeGenerator` on a list of Functions (one C file and
one header, CasADi's calling convention ``int f(const real** arg, real** res, int* iw,
real* w, int mem)``) and then rewrites the text, always the same way:

common (double and float)
  * the CasADi types ``casadi_real``/``casadi_int`` become the typedefs ``fxt_real``/``fxt_int``
    declared once in the header (no unprefixed macros leak into the user's namespace);
  * the header gets include guards and the source includes the header;
  * parameters a function does not use are marked ``(void)`` (``-Wextra -Werror``);
  * auxiliary helpers are ``static`` (CasADi option ``static_aux``).

float only (``casadi_real=float`` alone still calls double libm and uses double literals)
  * every libm call is rewritten to its single-precision form (``tanh`` -> ``tanhf`` ...);
  * every floating literal becomes a float literal: the double CasADi printed is rounded to
    the nearest float (round-half-even, via NumPy) and printed with the fewest digits that
    read back as exactly that float, with an ``F`` suffix (``1.3130353F``);
  * ``casadi_fmin``/``casadi_fmax`` become comparisons (identical to fmin/fmax whenever the
    second argument is not NaN, which holds for every call CasADi makes here: the second
    argument is a guard constant) so no libm call is needed, and ``casadi_sign`` returns float
    literals.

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

__all__ = ["emit_kernels", "float_literal", "double_literal", "postprocess", "check_kernel_source",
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

_HELPER_FLOAT = {
    "casadi_fmin": "static fxt_real casadi_fmin(fxt_real x, fxt_real y) { return x<y ? x : y; }\n",
    "casadi_fmax": "static fxt_real casadi_fmax(fxt_real x, fxt_real y) { return x>y ? x : y; }\n",
    "casadi_sign": "static fxt_real casadi_sign(fxt_real x) { return x<0.0F ? -1.0F : x>0.0F ? 1.0F : x; }\n",
}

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

    if precision == "float":
        for name, new in _HELPER_FLOAT.items():
            src = _replace_helper(src, name, new)
        src = _rewrite_tokens(src, number=_float_number, ident=_float_ident)
        hdr = _rewrite_tokens(hdr, number=_float_number, ident=_float_ident)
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
    # mutable static data: a file-scope 'static' declaration that is neither const nor a function
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("static ") and not s.startswith("static const ") and "(" not in s.split("=")[0]:
            raise ValueError(f"generated kernel has mutable static data: {s!r}")
