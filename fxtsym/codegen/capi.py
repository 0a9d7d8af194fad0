"""The small C API around the kernels, rendered from the templates in ``templates/``.

The templates are plain :class:`string.Template` files (``${name}`` placeholders, ``$$`` for a
literal dollar).  Everything that depends on the controller -- the structs, their sizes, the
pack/unpack functions, the default parameters, the safe command -- is produced here from
``LAYOUT`` and ``default_params``, so the C API follows the layout when fields change.
"""
from __future__ import annotations

import string
from dataclasses import dataclass
from importlib import resources

from ..core.errors import InputError
from .emit import double_literal, float_literal
from .names import check_c_identifier

__all__ = ["KINDS", "CStruct", "render_api", "render_template", "template_text", "TEMPLATE_NAMES",
           "check_layout", "template_files", "kernel_args", "RECORD", "RECORD_VALID", "internal_members"]

#: LAYOUT key -> (C struct tag suffix, macro stem, description)
KINDS = {
    "params": ("params", "PARAMS", "Controller parameters (gains and vehicle constants)."),
    "state": ("state", "STATE", "Controller state, owned by the caller, advanced by fxt_quav_step."),
    "setpoint": ("setpoint", "SETPOINT", "Reference (desired trajectory) at the current step, inertial frame."),
    "meas": ("measurement", "MEASUREMENT", "Measured vehicle state at the current step."),
    "command": ("command", "COMMAND", "Output: actuator command and diagnostics."),
    "rotor_command": ("rotor_command", "ROTOR_COMMAND", "Output of fxt_quav_mix: rotor thrusts and speeds, "
                      "the wrench they give, what was clipped."),
}
#: kinds a layout may omit (the mixer's output exists only for a scenario with rotors)
OPTIONAL_KINDS = ("rotor_command",)

#: members of fxt_quav_state after the layout's, in the C struct only (not in pack/unpack, not in the .casadi
#: Functions): the record of the last parameters that passed fxt_quav_params_check, bit for bit, and its flag
RECORD, RECORD_VALID = "checked_params", "checked_params_valid"

#: template files shipped in fxtsym/codegen/templates
TEMPLATE_NAMES = ("fxt.h.in", "fxt.c.in", "fxt_fmath.c.in", "README.md.in", "mixer.h.in", "mixer.c.in")


def template_files() -> list:
    """Paths of the template files (hashed into the manifest's source_sha256)."""
    from pathlib import Path
    return [Path(str(resources.files("fxtsym.codegen") / "templates" / n)) for n in TEMPLATE_NAMES]


def template_text(name: str) -> str:
    return (resources.files("fxtsym.codegen") / "templates" / name).read_text(encoding="utf-8")


def render_template(name: str, **values) -> str:
    """Substitute ``values`` into template ``name``; every placeholder must be given."""
    return string.Template(template_text(name)).substitute(values)


@dataclass(frozen=True)
class CStruct:
    kind: str        # LAYOUT key
    fields: tuple    # ((name, size), ...)

    @property
    def tag(self):
        return "fxt_quav_" + KINDS[self.kind][0]

    @property
    def macro(self):
        return "FXT_QUAV_" + KINDS[self.kind][1] + "_N"

    @property
    def size(self):
        return sum(n for _, n in self.fields)


def check_layout(layout) -> dict:
    """Validate LAYOUT (kinds, field names as C identifiers, sizes); return {kind: CStruct}."""
    missing = [k for k in KINDS if k not in layout and k not in OPTIONAL_KINDS]
    if missing:
        raise InputError(f"controller LAYOUT lacks {missing[0]!r}; rule: it must define "
                         f"{', '.join(k for k in KINDS if k not in OPTIONAL_KINDS)}")
    out = {}
    for kind in KINDS:
        if kind not in layout:
            continue
        seen = set()
        fields = []
        for entry in layout[kind]:
            name, n = entry
            check_c_identifier(name, f"field name of LAYOUT[{kind!r}]")
            if name in seen:
                raise InputError(f"field name {name!r} repeats in LAYOUT[{kind!r}]; rule: names are unique")
            if not isinstance(n, int) or isinstance(n, bool) or n < 1 or n > 4096:
                raise InputError(f"size {n!r} of field {name!r} in LAYOUT[{kind!r}]; rule: an integer 1..4096")
            seen.add(name)
            fields.append((name, n))
        if not fields:
            raise InputError(f"LAYOUT[{kind!r}] is empty; rule: at least one field")
        out[kind] = CStruct(kind, tuple(fields))
    return out


def _comment(text: str) -> str:
    return text.replace("*/", "* /").replace("/*", "/ *")


def internal_members(structs: dict) -> dict:
    """{kind: ((name, size), ...)} of the members the C structs have after the layout's (:data:`RECORD`)."""
    return {"state": ((RECORD, structs["params"].size), (RECORD_VALID, 1))}


def _struct_decl(s: CStruct, units: dict, internal=()) -> str:
    lines = [f"/** {KINDS[s.kind][2]} ({s.size} values{' in the vector layout' if internal else ''}) */",
             "typedef struct {"]
    for name, n in s.fields:
        decl = f"    fxt_real {name};" if n == 1 else f"    fxt_real {name}[{n}];"
        unit = units.get(name)
        lines.append(f"{decl:<34}/* {_comment(unit)} */" if unit else decl)
    if internal:
        (rec, n), (valid, _) = internal
        lines.append(f"    /* Not part of the vector layout (not in pack/unpack or the .casadi Functions): the parameters of\n"
                     f"     * the last call that checked them (fxt_quav_reset, fxt_quav_step), bit for bit, in\n"
                     f"     * fxt_quav_params_pack order, valid when {valid} is 1.  fxt_quav_step checks params in full\n"
                     f"     * only when they differ from this record.  Written by reset and step, cleared by\n"
                     f"     * fxt_quav_state_unpack; do not write into them. */")
        lines.append(f"    fxt_real {rec}[FXT_QUAV_PARAMS_N];")
        lines.append(f"    fxt_real {valid};")
    lines.append(f"}} {s.tag};")
    return "\n".join(lines)


def _pack_functions(s: CStruct, internal=()) -> str:
    pk = [f"void {s.tag}_pack(const {s.tag} *s, fxt_real v[{s.macro}])", "{"]
    uk = [f"void {s.tag}_unpack(const fxt_real v[{s.macro}], {s.tag} *s)", "{"]
    if any(n > 1 for _, n in s.fields):
        pk.append("    int i;")
    if any(n > 1 for _, n in s.fields) or internal:
        uk.append("    int i;")
    k = 0
    for name, n in s.fields:
        if n == 1:
            pk.append(f"    v[{k}] = s->{name};")
            uk.append(f"    s->{name} = v[{k}];")
        else:
            pk.append(f"    for (i = 0; i < {n}; ++i) {{\n        v[{k} + i] = s->{name}[i];\n    }}")
            uk.append(f"    for (i = 0; i < {n}; ++i) {{\n        s->{name}[i] = v[{k} + i];\n    }}")
        k += n
    if internal:
        (rec, n), (valid, _) = internal
        uk.append(f"    /* a state from a vector has no record of checked parameters: the next step checks them */\n"
                  f"    for (i = 0; i < {n}; ++i) {{\n        s->{rec}[i] = FXT__ZERO;\n    }}\n"
                  f"    s->{valid} = FXT__ZERO;")
    pk.append("}")
    uk.append("}")
    return "\n".join(pk) + "\n\n" + "\n".join(uk)


def _nan_sum(signature: str, terms: list, comment: str) -> str:
    """A static function ``signature`` returning 0 when every term is finite, NaN otherwise.

    x * 0 is +-0 for finite x and NaN for NaN and +-Inf (IEEE 754; hence no -ffast-math), and a sum
    of such terms is 0 exactly when all are finite.  Straight-line code, four partial sums."""
    acc = ["a", "b", "c", "d"][:min(4, len(terms))]
    lines = [f"/* {comment} */", f"static fxt_real {signature}", "{",
             f"    fxt_real {', '.join(f'{a} = {t} * FXT__ZERO' for a, t in zip(acc, terms))};"]
    for i, t in enumerate(terms[len(acc):]):
        lines.append(f"    {acc[i % len(acc)]} += {t} * FXT__ZERO;")
    total = {1: "a", 2: "a + b", 3: "(a + b) + c", 4: "(a + b) + (c + d)"}[len(acc)]
    lines += [f"    return {total};", "}"]
    return "\n".join(lines)


def _nan_function(s: CStruct) -> str:
    """``fxt__<kind>_nan(s)``: 0 when every member of *s in the layout is finite, NaN otherwise."""
    terms = []
    for name, n in s.fields:
        terms += [f"s->{name}"] if n == 1 else [f"s->{name}[{i}]" for i in range(n)]
    return _nan_sum(f"fxt__{KINDS[s.kind][0]}_nan(const {s.tag} *s)", terms,
                    f"0 when every member of *s (the layout's) is finite, NaN otherwise")


def _output_check(role: str, where: dict, structs: dict, unbounded) -> tuple[str, str]:
    """(definition, call) of the check of a kernel's outputs that :mod:`.ranges` could not bound
    (``unbounded``: [(kind, field, element)]); ("", "") when every output is bounded (no check needed).
    ``where`` maps an output kind to (C parameter name, the wrapper's pointer to that struct, its C type)."""
    if not unbounded:
        return "", ""
    terms, kinds = [], []
    for kind, field, j in unbounded:
        n = dict(structs[kind].fields)[field]
        terms.append(_member_value(where[kind][0] + "->", field, n, j))
        if kind not in kinds:
            kinds.append(kind)
    kinds = [k for k in where if k in kinds]
    params = ", ".join(f"const {where[k][2]} *{where[k][0]}" for k in kinds)
    call = f"fxt__{role}_output_nan({', '.join(where[k][1] for k in kinds)})"
    comment = (f"0 when the outputs of the {role} kernel that can overflow are finite, NaN otherwise; the others\n"
               f" * are finite for every finite input (fxtsym.codegen.ranges: interval analysis of the kernel)")
    return _nan_sum(f"fxt__{role}_output_nan({params})", terms, comment), call


def _member(prefix: str, field: str, n: int) -> str:
    """The pointer to member ``field`` (size n) through ``prefix`` ("params->", "next.")."""
    return f"&{prefix}{field}" if n == 1 else f"{prefix}{field}"


def _member_value(prefix: str, field: str, n: int, i: int) -> str:
    return f"{prefix}{field}" if n == 1 else f"{prefix}{field}[{i}]"


def kernel_args(kernel, structs: dict, inputs: dict, outputs: dict, indent: str = "    ",
                arg: str = "arg", res: str = "res") -> str:
    """C statements ``arg[i] = ...; res[j] = ...;`` for a field-wise kernel (:mod:`.fields`).

    ``inputs``/``outputs`` map a struct kind to its access prefix ("params->", "next.") and a vector
    argument's name to its C pointer expression ("&dt")."""
    lines = []
    for target, what, sources in ((arg, inputs, kernel.inputs), (res, outputs, kernel.outputs)):
        for i, (kind, field) in enumerate(sources):
            if field is None:
                expr = what[kind]
            else:
                expr = _member(what[kind], field, dict(structs[kind].fields)[field])
            lines.append(f"{indent}{target}[{i}] = {expr};")
    return "\n".join(lines)


def _step_constants(structs: dict, kernels: dict, cache, precision: str) -> tuple[str, str]:
    """Declarations and code of the step's cached constants (empty without a constants kernel)."""
    ck = kernels.get("constants")
    if ck is None:
        return "", ""
    key, key_field, val_field, (lo, hi) = cache
    S, P = dict(structs["state"].fields), dict(structs["params"].fields)
    n_key, n_val = S[key_field], S[val_field]
    name = ck.name
    decl = (f"\n    const fxt_real *constants; /* the step's constants of params and dt (state->{val_field} or c) */"
            f"\n    fxt_real c[FXT__ATLEAST1({n_val})];"
            f"\n    const fxt_real *carg[FXT__ATLEAST1({name}_SZ_ARG)];"
            f"\n    fxt_real *cres[FXT__ATLEAST1({name}_SZ_RES)];"
            f"\n    fxt_int ciw[FXT__ATLEAST1({name}_SZ_IW)];"
            f"\n    fxt_real cw[FXT__ATLEAST1({name}_SZ_W)];")
    conds = []
    for i, k in enumerate(key):
        value = "dt" if k == "dt" else _member_value("params->", k, P[k], 0)
        conds.append(f"state->{_member_value('', key_field, n_key, i)} == {value}")
    for i in range(n_val):
        v = f"state->{_member_value('', val_field, n_val, i)}"
        conds.append(f"{v} >= {_literal(lo, precision)} && {v} <= {_literal(hi, precision)}")
    cond = " &&\n            ".join(conds)
    args = kernel_args(ck, structs, {"params": "params->", "dt": "&dt"}, {"constants": "c"}, " " * 12, "carg", "cres")
    code = f"""
        /* cached constants: valid when state->{key_field} holds this dt and these parameters exactly,
         * and the values are in their range (else, e.g. with a negative gain, computed every step) */
        if ({cond}) {{
            constants = {_member('state->', val_field, n_val)};
        }} else {{
{args}
            if ({name}(carg, cres, ciw, cw, 0) != 0) {{
                fxt_quav_safe_command(params, command);
                return FXT_ERR_KERNEL;
            }}
            constants = c;
        }}"""
    return decl, code


def time_and_cache_docs(structs: dict, cache) -> tuple[str, str]:
    """(fxt.h comment, README bullets) on the state's time and cached constants, for the layouts that have them."""
    st = dict(structs["state"].fields)
    h, md = [], []
    if "t" in st and "t_lo" in st:
        h.append(""" *
 * Time: state->t is the time since reset, accumulated with compensated summation (state->t_lo
 * carries the rounding error of each addition), so it does not drift: after n steps of dt it is
 * within one unit in the last place of n dt, in float as in double (plain float summation read
 * 991.14 s after 1e6 steps of 1 ms).  t + t_lo is the time to about twice the precision.""")
        md.append("""* Time since the last reset is `state.t`.  It is summed with compensation (`state.t_lo` carries
  the rounding error of each addition), so it does not drift: after n steps of dt it is within one
  unit in the last place of n dt, in float as in double (tested over one hour at 1 kHz; plain float
  summation read 991.14 s after 10^6 steps of 1 ms), and `t + t_lo` is the time to about twice
  the precision of `fxt_real`.  beta(t) of (15) uses `t`.
""")
    if cache:
        key, key_field, val_field, (lo, hi) = cache
        h.append(f""" *
 * Constants of the parameters and dt (1 - exp(-omega_d_dot_cutoff dt), exp(-gamma dt)) are kept in
 * state->{val_field}, computed for the values in state->{key_field} ({", ".join(key)}):
 * fxt_quav_step recomputes them only when one of these differs from the key (after a reset, or
 * when dt or a gain changes at run time) or a cached value is outside [{lo:g}, {hi:g}], so the result
 * is always that of computing them every step.  Do not write into {key_field} or {val_field} (a matching
 * key with other cached values in [{lo:g}, {hi:g}] would be used).""")
        md.append(f"""* Cached constants: `1 - exp(-omega_d_dot_cutoff dt)` (the omega_d' filter) and `exp(-gamma dt)`
  (the exact discretisation of (40)) depend only on parameters and dt.  `state.{val_field}` holds them
  and `state.{key_field}` the ({", ".join(key)}) they were computed for; `fxt_quav_step`
  computes them (two exponentials) only when a value differs from the key: after a reset, or when
  dt or one of these gains changes (and when a cached value is outside [{lo:g}, {hi:g}], their range for
  gains >= 0).  The result is the same as computing them every step (the `.casadi` step makes the
  same choice).  Do not write into these two members: a matching key with other cached values in
  [{lo:g}, {hi:g}] would be used.
""")
    return "\n".join(h), "".join(md)


def _record_functions(structs: dict, precision: str) -> str:
    """The record of checked parameters in the state (:data:`RECORD`): the bitwise comparison the step
    makes on every call, and the store after a check the parameters passed."""
    P = structs["params"]
    bits = "uint32_t" if precision == "float" else "uint64_t"
    cmp, k = [], 0
    for name, n in P.fields:
        for i in range(n):
            op = "d =" if k == 0 else "d |="
            cmp.append(f"    {op} fxt__bits_of(&{_member_value('params->', name, n, i)}) ^ "
                       f"fxt__bits_of(&state->{RECORD}[{k}]);")
            k += 1
    body = "\n".join(cmp)
    return f"""/* ------------------------------------------------------------------ record of checked parameters
 * fxt_quav_step checks params in full (fxt_quav_params_check) only when they differ from the record in
 * the state (state->{RECORD}, the parameters of the last call that checked them, with
 * state->{RECORD_VALID} = 1): compared bit for bit, so that any edit, even of the last bit, is
 * checked before the kernel runs, and equal bits are parameters that passed the check. */
typedef {bits} fxt__bits; /* the bits of one fxt_real */
typedef char fxt__check_record_layout[(sizeof(fxt__bits) == sizeof(fxt_real) &&
                                       sizeof(((fxt_quav_state *)0)->{RECORD}) == sizeof(fxt_quav_params)) ? 1 : -1];

static fxt__bits fxt__bits_of(const fxt_real *x)
{{
    fxt__bits b;
    memcpy(&b, x, sizeof b);
    return b;
}}

/* 1 when state records exactly these parameters, every bit of every member, else 0 */
static int fxt__params_recorded(const fxt_quav_params *params, const fxt_quav_state *state)
{{
    fxt__bits d;
    if (!(state->{RECORD_VALID} == (fxt_real)1)) {{
        return 0;
    }}
{body}
    return d == 0;
}}

/* record params, which have just passed fxt_quav_params_check, in state (fxt_quav_params has no padding,
 * fxt__check_params_layout: member k of params, in fxt_quav_params_pack order, is {RECORD}[k]) */
static void fxt__params_record(const fxt_quav_params *params, fxt_quav_state *state)
{{
    memcpy(state->{RECORD}, params, sizeof state->{RECORD});
    state->{RECORD_VALID} = (fxt_real)1;
}}"""


def _next_state_type(structs: dict) -> str:
    """The type of the kernels' output state ``next``: the layout's members of fxt_quav_state (no record)."""
    lines = ["/* the state the step and reset kernels write (the members of fxt_quav_state in the layout, without the\n"
             " * record of checked parameters), copied into *state member by member when every output is finite */",
             "typedef struct {"]
    for name, n in structs["state"].fields:
        lines.append(f"    fxt_real {name};" if n == 1 else f"    fxt_real {name}[{n}];")
    lines.append("} fxt__next_state;")
    return "\n".join(lines)


def _state_store(structs: dict, indent: str = "    ") -> str:
    """``state->m = next.m;`` for every member of the layout (the record is not in next)."""
    lines = []
    for name, n in structs["state"].fields:
        if n == 1:
            lines.append(f"{indent}state->{name} = next.{name};")
        else:
            lines += [f"{indent}state->{name}[{i}] = next.{name}[{i}];" for i in range(n)]
    return "\n".join(lines)


def _pack_prototypes(s: CStruct) -> str:
    return (f"void {s.tag}_pack(const {s.tag} *s, fxt_real v[{s.macro}]);\n"
            f"void {s.tag}_unpack(const fxt_real v[{s.macro}], {s.tag} *s);")


def _literal(value, precision):
    return float_literal(value) if precision == "float" else double_literal(value)


def _field_index(s: CStruct, name):
    k = 0
    for f, n in s.fields:
        if f == name:
            return k, n
        k += n
    return None, None


def render_api(structs: dict, defaults: dict, *, precision: str, scenario: str, law: str,
               source_sha256: str, kernels: dict, kernels_c: str, cache=None, units: dict | None = None,
               control_rate: float = 0.0, variant: str = "paper", rules=(), unbounded=None) -> tuple[str, str]:
    """Text of fxt.h and fxt.c.

    ``kernels``: the field-wise kernels (:class:`.fields.FieldKernel`) ``"step"``, ``"reset"``, and
    ``"constants"`` (the step's cached constants) and ``"mix"`` (scenarios with rotors) when present;
    ``kernels_c`` is their C text (static functions, :func:`fxtsym.codegen.emit.emit_static_kernels`);
    ``cache`` = (key, key field, value field) of the cached constants (with ``"constants"``); ``rules`` the
    parameter rules (:mod:`fxtsym.quadrotor.rules`) of ``fxt_quav_params_check``; ``unbounded`` ({role:
    [(kind, field, element)]}, :func:`fxtsym.codegen.ranges.unbounded_outputs`) the outputs of each kernel
    that the wrapper checks for NaN/Inf (None: all of them)."""
    units = units or {}
    internal = internal_members(structs)
    if unbounded is None:
        unbounded = {role: [(kind, f, j) for kind, f in k.outputs if f is not None
                            for j in range(dict(structs[kind].fields)[f])] for role, k in kernels.items()}
    P, C = structs["params"], structs["command"]
    for name, n in P.fields:
        vals = defaults.get(name)
        if vals is None or len(vals) != n:
            raise InputError(f"default_params gives {vals!r} for {name!r}; rule: {n} finite numbers (LAYOUT)")
    lines = []
    for name, n in P.fields:
        vals = [_literal(v, precision) for v in defaults[name]]
        if n == 1:
            lines.append(f"    params->{name} = {vals[0]};")
        else:
            lines.extend(f"    params->{name}[{i}] = {v};" for i, v in enumerate(vals))
    params_default = "\n".join(lines)

    t_idx, t_n = _field_index(C, "thrust")
    m_idx, m_n = _field_index(P, "mass")
    g_idx, g_n = _field_index(P, "gravity")
    if t_n == 1 and m_n == 1 and g_n == 1:
        safe_thrust = (
            "    if (params != NULL) {\n"
            "        fxt_real hover = params->mass * params->gravity;\n"
            "        if (params->mass > FXT__ZERO && params->gravity > FXT__ZERO && FXT__FABS(hover) <= FXT__REAL_MAX) {\n"
            f"            v[{t_idx}] = hover; /* thrust */\n"
            "        }\n"
            "    }")
        safe_doc = ("    thrust = mass * gravity (hover thrust) if params is not NULL and mass, gravity\n"
                    " *    are finite and > 0, else 0; every other member (torque and all diagnostics) = 0.")
    else:
        safe_thrust = "    (void)params; /* the layout has no thrust/mass/gravity fields: all zero */"
        safe_doc = "    every member = 0."
    sizes = "\n".join(f"#define {s.macro} {s.size}" for s in structs.values())
    mix = kernels.get("mix")
    mixer_decl, mixer_impl = (_mixer_api(structs, precision, mix, kernels["mix_direct"], unbounded.get("mix", ()))
                              if mix else ("", ""))
    where = {"state": ("next", "&next", "fxt__next_state"), "command": ("command", "command", C.tag)}
    step_check, step_call = _output_check("step", where, structs, unbounded.get("step", ()))
    reset_check, reset_call = _output_check("reset", where, structs, unbounded.get("reset", ()))
    step_output_check = (f" else if (!({step_call} == FXT__ZERO)) {{\n"
                         f"            status = FXT_ERR_NONFINITE_OUTPUT;\n        }}" if step_check else "")
    reset_output_check = (f"\n    if (!({reset_call} == FXT__ZERO)) {{\n"
                          f"        return FXT_ERR_NONFINITE_OUTPUT;\n    }}" if reset_check else "")
    # the finiteness checks of whole structs: the step's inputs (and the parameters, for the mixer)
    nan_kinds = ["state", "setpoint", "meas"] + (["params"] if mix else [])
    constants_decl, step_constants = _step_constants(structs, kernels, cache, precision)
    step_in = {"params": "params->", "state": "state->", "setpoint": "setpoint->", "meas": "meas->", "dt": "&dt",
               "constants": "constants"}
    step_args = kernel_args(kernels["step"], structs, step_in, {"state": "next.", "command": "command->"}, " " * 8)
    reset_args = kernel_args(kernels["reset"], structs, {"params": "params->"}, {"state": "next."})
    check_decl, check_impl = params_check_api(structs, rules, precision)
    common = dict(precision=precision, scenario=scenario, law=law, source_sha256=source_sha256,
                  is_float=1 if precision == "float" else 0,
                  real_max_macro="FLT_MAX" if precision == "float" else "DBL_MAX",
                  control_rate=_literal(control_rate, precision))
    h = render_template(
        "fxt.h.in", **common, time_doc=time_and_cache_docs(structs, cache)[0],
        size_macros=sizes,
        structs="\n\n".join(_struct_decl(s, units, internal.get(s.kind, ())) for s in structs.values()),
        safe_doc=safe_doc,
        pack_prototypes="\n".join(_pack_prototypes(s) for s in structs.values()),
        growth_doc=GROWTH_DOC[variant], mixer_decl=mixer_decl, params_check_decl=check_decl,
        variant_macro=("" if variant == "paper" else
                       f'\n#define FXT_VARIANT "{variant}"              /**< controller variant (the paper\'s law: "paper") */'),
    )
    c = render_template(
        "fxt.c.in", **common,
        fabs="fabsf" if precision == "float" else "fabs",
        zero="0.0F" if precision == "float" else "0.0",
        pack_functions="\n\n".join(_pack_functions(s, internal.get(s.kind, ())) for s in structs.values()),
        nan_functions="\n\n".join([_nan_function(structs[k]) for k in nan_kinds] +
                                    [c for c in (step_check, reset_check) if c]),
        record_functions=_record_functions(structs, precision),
        state_store=_state_store(structs), step_output_check=step_output_check,
        reset_output_check=reset_output_check, next_state_type=_next_state_type(structs),
        params_default=params_default,
        safe_thrust=safe_thrust,
        step=kernels["step"].name, reset=kernels["reset"].name, mixer_impl=mixer_impl,
        constants_decl=constants_decl, step_constants=step_constants, step_args=step_args, reset_args=reset_args,
        controller_kernels=kernels_c, params_check_impl=check_impl,
    )
    return h, c


#: what fxt.h says about the growth of the law, per variant
GROWTH_DOC = {
    "paper": ("  The law grows\n *  like |e_p|^9 (a 10 m position error asks for ~1e9 N): saturate thrust and torque to the\n"
              " *  actuators' limits."),
    "practical": ("  This is the practical\n *  variant: its thrust and torque stay within the rotors' limits (README.md, "
                  "\"Variant\")."),
    "fixed_time": ("  This is the fixed-time\n *  variant (F1 of fxtsym.quadrotor.fixed_time): the paper's law with sign(e_p)|e_p|^a added to\n"
                   " *  the surface; it grows like the paper's law: saturate thrust and torque to the actuators' limits."),
    "geometric": ("  This is the geometric\n *  baseline (Lee, Leok, McClamroch), not the paper's law: thrust and torque grow "
                  "linearly with the\n *  errors; saturate them to the actuators' limits (README.md, \"Variant\")."),
}


def _mixer_api(structs: dict, precision: str, mix, direct, unbounded=()) -> tuple[str, str]:
    """Declaration and definition of fxt_quav_mix / fxt_quav_mix_safe (templates ``mixer.h.in``, ``mixer.c.in``)
    around the field-wise mixer kernels: ``direct`` (step 0: a command that fits as it is, with its flag) and
    ``mix`` (the whole mixer, run only when the flag is 0)."""
    R = structs["rotor_command"]
    f_idx, _ = _field_index(R, "rotor_thrust")
    s_idx, _ = _field_index(R, "rotor_speed")
    w_idx, _ = _field_index(R, "wrench")
    sat_idx, _ = _field_index(R, "saturated")
    n_rotors = dict(R.fields)["rotor_thrust"]
    cmd = dict(structs["command"].fields)
    # the command members the kernels read are the ones checked
    read = [f for k, f in mix.inputs if k == "command"]
    read += [f for k, f in direct.inputs if k == "command" and f not in read]
    cmd_check = " + ".join(f"{_member_value('command->', f, cmd[f], i)} * FXT__ZERO"
                           for f in read for i in range(cmd[f])) or "FXT__ZERO"
    where = {"params": "params->", "command": "command->"}
    args = kernel_args(mix, structs, where, {"rotor_command": "out->"}, indent=" " * 8)
    direct_args = kernel_args(direct, structs, where, {"rotor_command": "out->", "feasible": "&feasible"})
    reads = ", ".join(read) or "nothing"
    out_check, out_call = _output_check("mix", {"rotor_command": ("out", "out", R.tag)}, structs, unbounded)
    out_test = (f"""
    if (!({out_call} == FXT__ZERO)) {{
        fxt_quav_mix_safe(params, out);
        return FXT_ERR_NONFINITE_OUTPUT;
    }}""" if out_check else "")
    decl = render_template("mixer.h.in", n_rotors=n_rotors, reads=reads, reads_or=reads.replace(", ", " or "))
    impl = render_template("mixer.c.in", out_check=out_check + "\n\n" if out_check else "", sat_idx=sat_idx,
                           f_idx=f_idx, s_idx=s_idx, w_idx=w_idx, sqrt="sqrtf" if precision == "float" else "sqrt",
                           full=mix.name, direct=direct.name, cmd_check=cmd_check, args=args,
                           direct_args=direct_args, out_test=out_test)
    return decl, impl


def params_check_api(structs: dict, rules, precision: str) -> tuple[str, str]:
    """Declaration and definition of ``fxt_quav_params_check`` and of the internal ``fxt__params_rule``
    (the first rule of ``rules`` the packed parameters break), rendered from the rule data."""
    from ..quadrotor.rules import offsets
    P = structs["params"]
    offs = offsets(P.fields)
    sizes = dict(P.fields)
    for r in rules:
        missing = sorted(m for m in r.members if m not in sizes)
        if missing or r.member not in sizes or not 0 <= r.entry < sizes[r.member]:
            raise InputError(f"parameter rule {r.id!r} names {missing or [r.member]}, not members of the params layout")
    fabs_name = "FXT__FABS"
    lit = (lambda v: _literal(v, precision))
    body = []

    def member(name, i):          # the struct member itself: no packing on the step's path
        return f"params->{name}" if sizes[name] == 1 else f"params->{name}[{i}]"

    for k, r in enumerate(rules):
        body.append(f"    /* {k}: {_comment(r.text)} [{_comment(r.source)}] */\n"
                    f"    if (!({r.c_condition(member, lit, fabs_name)})) {{\n        return {k};\n    }}")
    members = ", ".join(str(offs[r.member] + r.entry) for r in rules) or "-1"
    n = len(rules)
    callers = "fxt_quav_reset, fxt_quav_step and fxt_quav_mix" if "rotor_command" in structs else \
        "fxt_quav_reset and fxt_quav_step"
    decl = f"""

/* ------------------------------------------------------------------ parameter rules */
#define FXT_QUAV_PARAM_RULES_N {n} /**< number of rules of fxt_quav_params_check (README.md, "Parameter rules") */

/** Check params against the parameter rules (README.md, "Parameter rules": mass, inertia, the paper's
 *  gain conditions that do not depend on the disturbance, the rotor limits).  {callers} run the
 *  same check and refuse such params with FXT_ERR_PARAMS.
 *  Returns FXT_OK; FXT_ERR_NULL; FXT_ERR_NONFINITE (a member is NaN/Inf); FXT_ERR_PARAMS (a rule is
 *  broken).  *member (if not NULL) receives the index of the first bad member in the packed parameter
 *  vector (fxt_quav_params_pack order), *rule (if not NULL) the number of the broken rule; both -1 on
 *  FXT_OK. */
int fxt_quav_params_check(const fxt_quav_params *params, int *member, int *rule);"""
    impl = f"""/* The parameter rules (README.md, "Parameter rules"; from fxtsym.quadrotor.rules): the number of
 * the first rule the parameters break, or -1.  NaN breaks every rule it enters. */
static int fxt__params_rule(const fxt_quav_params *params)
{{
{chr(10).join(body) if body else "    (void)params;"}
    return -1;
}}

/* the index (in the packed parameter vector) of the member each rule names */
static const int fxt__params_rule_member[FXT__ATLEAST1({n})] = {{{members}}};

/* fxt_quav_params has no padding: member k (fxt_quav_params_pack order) is the k-th fxt_real of its bytes */
typedef char fxt__check_params_layout[sizeof(fxt_quav_params) == FXT_QUAV_PARAMS_N * sizeof(fxt_real) ? 1 : -1];

int fxt_quav_params_check(const fxt_quav_params *params, int *member, int *rule)
{{
    fxt_real v;
    int i, r;
    if (member != NULL) {{
        *member = -1;
    }}
    if (rule != NULL) {{
        *rule = -1;
    }}
    if (params == NULL) {{
        return FXT_ERR_NULL;
    }}
    for (i = 0; i < FXT_QUAV_PARAMS_N; ++i) {{
        /* member i, read from the struct's bytes (no copy of the struct, no pointer cast) */
        memcpy(&v, (const unsigned char *)params + (size_t)i * sizeof v, sizeof v);
        if (!fxt__all_finite(&v, 1)) {{
            if (member != NULL) {{
                *member = i;
            }}
            return FXT_ERR_NONFINITE;
        }}
    }}
    r = fxt__params_rule(params);
    if (r < 0) {{
        return FXT_OK;
    }}
    if (member != NULL) {{
        *member = fxt__params_rule_member[r];
    }}
    if (rule != NULL) {{
        *rule = r;
    }}
    return FXT_ERR_PARAMS;
}}"""
    return decl, impl
