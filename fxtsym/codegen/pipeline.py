"""``fxtsym generate``: everything in the output folder, from the symbolic core only.

:func:`plan` builds the CasADi Functions (scalar functions of :mod:`fxtsym.core.numeric`, the
controller step and reset of :mod:`fxtsym.quadrotor.controller`) in both precisions and checks
every name and the controller's I/O contract; :func:`render` turns a plan into the complete
set of files ({relative path: bytes}); :func:`generate` does both and writes the files with
:func:`fxtsym.codegen.output.write_tree` (validate everything, write to a temporary folder,
swap it in).  Output layout (relative to the output folder)::

    README.md                      integration guide (from templates/README.md.in)
    manifest.json                  artifacts, their inputs/outputs and sizes, source sha256
    double/ fxt.h fxt.c            C API (structs, fxt_quav_init/reset/step, scalar wrappers) and, static in
                                   fxt.c, the field-wise controller kernels it calls
            fxt_kernels.h fxt_kernels.c   CasADi kernels of the scalar functions (fxt_tau, fxt_phi, fxt_h)
    float/  (the same in single precision)
    casadi/double/<function>.casadi   Function.save of the scalar functions and of the controller's
    casadi/float/<function>.casadi    vector Functions (fxt_quav_step_kernel, ...), for Python

The C library's controller kernels are field-wise (:mod:`.fields`): one argument per struct member,
so the C API passes its structs' members without copying them.  They are static functions of
fxt.c (:func:`fxtsym.codegen.emit.emit_static_kernels`), each called once by its wrapper, which the
compiler inlines into it.  The ``.casadi`` files hold the vector Functions of the controller (one
argument per struct), which the simulator calls.  Both are built from the same expressions.  A controller that has ``build_step_parts`` (the paper's and the
practical variant) runs in C as two kernels: the constants of the parameters and dt
(``fxt_quav_step_constants_kernel``, only when they are not cached in the state) and the rest of the
step (``fxt_quav_step_core_kernel``); ``fxt_quav_step_kernel.casadi`` is the whole step.

Generation is deterministic: no timestamps or absolute paths, sorted JSON keys, CasADi's
code generator and serializer are deterministic for a given CasADi version (checked by the
tests: two generations, in one process and in two, are byte-identical).
"""
from __future__ import annotations

import hashlib
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca

from ..core.version import __version__
from ..core.errors import InputError
from ..quadrotor import controller as quadrotor_controller
from ..quadrotor import conventions
from . import capi, emit, ranges
from .fields import field_kernel
from .names import check_c_identifier, check_exported_symbol, check_path_component
from .output import GENERATOR_ID, MARKER, write_tree
from .sources import hash_files, package_root, source_files

__all__ = ["PRECISIONS", "Plan", "plan", "render", "generate", "default_out_dir", "KERNEL_BASENAME"]

PRECISIONS = ("double", "float")
KERNEL_BASENAME = "fxt_kernels"
SCALARS = ("tau", "phi", "h")
STEP_NAME = "fxt_quav_step_kernel"
RESET_NAME = "fxt_quav_reset_kernel"
MIX_NAME = "fxt_quav_mix_kernel"
#: the field-wise C kernels
STEP_CORE_NAME = "fxt_quav_step_core_kernel"
CONSTANTS_NAME = "fxt_quav_step_constants_kernel"
RESET_CORE_NAME = "fxt_quav_reset_core_kernel"
MIX_CORE_NAME = "fxt_quav_mix_core_kernel"
MIX_DIRECT_NAME = "fxt_quav_mix_direct_kernel"
STEP_IO = (("params", "state", "setpoint", "meas", "dt"), ("state_next", "command"))
CORE_IO = (("params", "state", "setpoint", "meas", "dt", "constants"), ("state_next", "command"))
CONSTANTS_IO = (("params", "dt"), ("constants",))
RESET_IO = (("params",), ("state",))
MIX_IO = (("params", "command"), ("rotor_command",))
#: the state's fields holding the cached constants and their key
CACHE_KEY, CACHE = "cache_key", "cache"

#: modules whose import closure (within fxtsym) the outputs depend on (plus the scenario's controller module)
ENTRY_MODULES = ("fxtsym.codegen.pipeline", "fxtsym.quadrotor.controller", "fxtsym.core.numeric", "fxtsym.scenarios")


def default_out_dir() -> Path:
    """The repository's generated/ folder in a checkout, else ./generated."""
    root = package_root()
    if (root / "pyproject.toml").is_file():
        return root / "generated"
    return Path.cwd() / "generated"


@dataclass
class Plan:
    scenario_name: str
    scenario_file: str          # label: path relative to the package root, or the file's name
    scenario_sha256: str
    law: str
    structs: dict               # kind -> capi.CStruct
    defaults: dict              # params field -> [floats]
    units: dict
    control_rate: float
    variant: str = "paper"
    functions: dict = field(default_factory=dict)   # precision -> [casadi.Function], the C kernels
    python_functions: dict = field(default_factory=dict)   # precision -> [casadi.Function], .casadi only
    kernels: dict = field(default_factory=dict)     # precision -> {role: FieldKernel} behind the C API
    cache: tuple | None = None  # (key, key field, value field, (lo, hi)) of the step's cached constants
    envelope: dict = field(default_factory=dict)    # input conditioning of the step: name -> (lo, hi)
    controller_module: str = ""  # the controller's module (fxtsym.*), hashed with the sources
    rules: list = field(default_factory=list)       # the parameter rules (fxtsym.quadrotor.rules) of the C check
    # precision -> {role: [((kind, field), element, ranges.Range)]}: the proven range of every kernel output
    output_ranges: dict = field(default_factory=dict)


def _renamed(f: ca.Function, name: str) -> ca.Function:
    if f.name() == name:
        return f
    if not f.is_a("SXFunction"):
        raise InputError(f"controller function {f.name()!r} is a {f.class_name()}; rule: an SX Function")
    ins = f.sx_in()
    return ca.Function(name, ins, f.call(ins), f.name_in(), f.name_out())


def _check_io(f: ca.Function, io, sizes, what):
    names_in, names_out = io
    if tuple(f.name_in()) != names_in or tuple(f.name_out()) != names_out:
        raise InputError(f"{what} has inputs {f.name_in()} and outputs {f.name_out()}; rule: inputs "
                         f"{list(names_in)}, outputs {list(names_out)}")
    for i, name in enumerate(names_in):
        sp = f.sparsity_in(i)
        if not sp.is_dense() or sp.size2() != 1 or sp.size1() != sizes[name]:
            raise InputError(f"{what} input {name!r} is {sp.dim()}; rule: a dense {sizes[name]}x1 vector")
    for i, name in enumerate(names_out):
        sp = f.sparsity_out(i)
        if not sp.is_dense() or sp.size2() != 1 or sp.size1() != sizes[name]:
            raise InputError(f"{what} output {name!r} is {sp.dim()}; rule: a dense {sizes[name]}x1 vector")


def _check_functions(functions):
    seen = set()
    for f in functions:
        check_exported_symbol(f.name(), "function name")
        if f.name() in seen:
            raise InputError(f"function name {f.name()!r} appears twice; rule: names are unique")
        seen.add(f.name())
        for n in list(f.name_in()) + list(f.name_out()):
            check_c_identifier(n, f"input/output name of {f.name()!r}")


def plan(scenario_path=None, *, controller=None, extra_functions=None) -> Plan:
    """Build and validate everything needed for a generation (nothing is written).

    ``controller`` defaults to the scenario's controller module (:func:`fxtsym.baselines.controller_for`;
    tests pass stand-ins);
    ``extra_functions`` ({precision: [Function]}) adds kernels, for tests.
    """
    from .. import scenarios as scenario_mod
    from ..baselines import controller_for, param_rules
    from ..core import numeric
    if scenario_path is None:
        path = Path(scenario_mod.default_path())
    else:
        path = Path(scenario_path)
    sc = scenario_mod.load(path)
    if controller is None:
        controller = controller_for(sc)
    check_c_identifier(sc.name, "scenario name")
    law = getattr(getattr(sc, "position", None), "law", "derived")
    check_c_identifier(law, "position law")
    try:
        label = path.resolve().relative_to(package_root()).as_posix()
    except ValueError:
        label = path.name
    lay = controller.layout_for(sc) if hasattr(controller, "layout_for") else controller.LAYOUT
    variant = controller.variant_of(sc) if hasattr(controller, "variant_of") else "paper"
    structs = capi.check_layout(lay)
    defaults = controller.default_params(sc)
    units = dict(getattr(controller, "UNITS", {}))
    sizes = {k: s.size for k, s in structs.items()}
    sizes.update(dt=1, state_next=sizes["state"], meas=sizes["meas"])
    p = Plan(scenario_name=sc.name, scenario_file=label, scenario_sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
             law=law, structs=structs, defaults=defaults, units=units,
             control_rate=float(getattr(getattr(sc, "simulation", None), "control_rate", 0.0)),
             variant=variant, envelope=dict(getattr(controller, "ENVELOPE", {})),
             controller_module=_fxtsym_module(controller), rules=param_rules(controller, sc))
    parts_of = getattr(controller, "build_step_parts", None)
    for prec in PRECISIONS:
        scalars = [numeric.scalar_function(n, prec) for n in SCALARS]
        step = controller.build_step(sc, prec)
        reset = controller.build_reset(sc, prec)
        _check_io(step, STEP_IO, sizes, "controller step function")
        _check_io(reset, RESET_IO, sizes, "controller reset function")
        vector = [_renamed(step, STEP_NAME), _renamed(reset, RESET_NAME)]
        kernels = {}
        if parts_of is not None:
            constants, core, key, valid_range = parts_of(sc, prec)
            p.cache = _check_cache(constants, core, key, valid_range, structs, sizes)
            kernels["constants"] = field_kernel(constants, CONSTANTS_NAME, ("params", None), (None,), structs)
            kernels["step"] = field_kernel(core, STEP_CORE_NAME, ("params", "state", "setpoint", "meas", None, None),
                                           ("state", "command"), structs)
        else:
            kernels["step"] = field_kernel(step, STEP_CORE_NAME, ("params", "state", "setpoint", "meas", None),
                                           ("state", "command"), structs)
        kernels["reset"] = field_kernel(reset, RESET_CORE_NAME, ("params",), ("state",), structs)
        mix = controller.build_mix(sc, prec) if "rotor_command" in structs else None
        if mix is not None:
            _check_io(mix, MIX_IO, sizes, "mixer function")
            vector.append(_renamed(mix, MIX_NAME))
            kernels["mix"] = field_kernel(mix, MIX_CORE_NAME, ("params", "command"), ("rotor_command",), structs)
            direct = (controller.build_mix_direct(sc, prec) if hasattr(controller, "build_mix_direct") else
                      quadrotor_controller.build_mix_direct(sc, prec, lay=lay))
            _check_io(direct, (MIX_IO[0], MIX_IO[1] + ("feasible",)), dict(sizes, feasible=1), "mixer's direct function")
            kernels["mix_direct"] = field_kernel(direct, MIX_DIRECT_NAME, ("params", "command"), ("rotor_command", None),
                                                 structs)
        extra = list((extra_functions or {}).get(prec, ()))
        fs = scalars + extra
        # the other position law, for comparisons on the Python side only
        if prec == "double" and variant == "paper":
            other = "paper44" if law == "derived" else "derived"
            try:
                alt = controller.build_step(sc, prec, law=other)
            except TypeError:
                alt = None
            if alt is not None:
                _check_io(alt, STEP_IO, sizes, "controller step function")
                vector.append(_renamed(alt, f"fxt_quav_step_{other}_kernel"))
        _check_functions(fs + vector + [k.function for k in kernels.values()])
        p.functions[prec] = fs
        p.python_functions[prec] = scalars + extra + vector
        p.kernels[prec] = kernels
        p.output_ranges[prec] = kernel_output_ranges(kernels, prec, p.cache)
    return p


def kernel_output_ranges(kernels: dict, precision: str, cache) -> dict:
    """{role: [((kind, field), element, Range)]} of the step, reset and mixer kernels
    (:func:`fxtsym.codegen.ranges.output_ranges`) with what their wrappers guarantee about the inputs:
    every struct member finite, dt in (0, MAX], and the step's constants either the cached ones (in the
    cache's range, which the step checks) or the constants kernel's outputs."""
    big = ranges.real_max(precision)
    known = {"dt": [ranges.Range(ranges.smallest_subnormal(precision), big)]}
    if "constants" in kernels:
        lo, hi = cache[3]
        computed = ranges.output_ranges(kernels["constants"], precision, known)
        known["constants"] = [ranges.Range(min(r.lo, lo), max(r.hi, hi), r.nan) for _, _, r in computed]
    return {role: ranges.output_ranges(kernels[role], precision, known)
            for role in ("step", "reset", "mix") if role in kernels}


def _unbounded(p: Plan, precision: str) -> dict:
    """{role: [(kind, field, element)]} of the outputs the C checks: those the analysis could not bound."""
    return {role: [(kind, f, j) for (kind, f), j, r in rows if not ranges.is_bounded(r, precision)]
            for role, rows in p.output_ranges[precision].items()}


def _output_checks_manifest(p: Plan, precision: str) -> dict:
    """{kernel role: {"checked": [member[element]], "bounded": {member[element]: [lo, hi]}}} for the manifest."""
    out = {}
    for role, rows in p.output_ranges[precision].items():
        checked, bounded = [], {}
        for (kind, f), j, r in rows:
            label = f"{kind}.{f}[{j}]"
            if ranges.is_bounded(r, precision):
                bounded[label] = [r.lo, r.hi]
            else:
                checked.append(label)
        out[role] = {"checked": checked, "bounded": bounded}
    return out


def _check_cache(constants: ca.Function, core: ca.Function, key, valid_range, structs, sizes) -> tuple:
    """Check the step's parts against the layout; return (key, key field, value field, valid range).

    The state must hold ``cache_key`` (one value per key entry) and ``cache`` (the constants); every
    key entry is "dt" or a scalar parameter, and the constants may depend on nothing else (else a
    cached value could be stale)."""
    st, pa = dict(structs["state"].fields), dict(structs["params"].fields)
    n_const = constants.size1_out(0)
    if st.get(CACHE_KEY) != len(key) or st.get(CACHE) != n_const:
        raise InputError(f"the state has {CACHE_KEY}={st.get(CACHE_KEY)} and {CACHE}={st.get(CACHE)} values; rule: "
                         f"{len(key)} (the key {list(key)}) and {n_const} (the constants)")
    for k in key:
        if k != "dt" and pa.get(k) != 1:
            raise InputError(f"constants key entry {k!r}; rule: 'dt' or a scalar parameter field")
    _check_io(constants, CONSTANTS_IO, dict(sizes, constants=n_const), "controller constants function")
    _check_io(core, CORE_IO, dict(sizes, constants=n_const), "controller core step function")
    p, dt = ca.SX.sym("p", sizes["params"]), ca.SX.sym("dt")
    out = constants(p, dt)
    offsets, k0 = {}, 0
    for name, n in structs["params"].fields:
        offsets[name] = k0
        k0 += n
    allowed = {offsets[k] for k in key if k != "dt"}
    for i in range(sizes["params"]):
        if i not in allowed and ca.depends_on(out, p[i]):
            name = next(n for n, o in offsets.items() if o <= i < o + pa[n])
            raise InputError(f"the step's constants depend on the parameter {name!r}; rule: only on the key {list(key)}")
    if "dt" not in key and ca.depends_on(out, dt):
        raise InputError(f"the step's constants depend on dt; rule: only on the key {list(key)}")
    lo, hi = (float(v) for v in valid_range)
    if not lo <= hi:
        raise InputError(f"the cached constants' range {valid_range!r}; rule: (lo, hi) with lo <= hi")
    return tuple(key), CACHE_KEY, CACHE, (lo, hi)


def _fxtsym_module(controller) -> str:
    """The module name of a controller module inside fxtsym ("" for a stand-in from elsewhere, e.g. a test)."""
    name = getattr(controller, "__name__", "")
    return name if isinstance(name, str) and name.startswith("fxtsym.") else ""


def _io(f: ca.Function):
    def rows(n, name, sp):
        return [{"name": name(i), "size": sp(i).numel(), "shape": [sp(i).size1(), sp(i).size2()]} for i in range(n)]
    return {"inputs": rows(f.n_in(), f.name_in, f.sparsity_in),
            "outputs": rows(f.n_out(), f.name_out, f.sparsity_out)}


def _saved(f: ca.Function) -> bytes:
    with tempfile.TemporaryDirectory(prefix="fxtsym-save-") as tmp:
        fn = Path(tmp) / "f.casadi"
        f.save(str(fn))
        return fn.read_bytes()


def _text(s: str) -> bytes:
    return s.encode("utf-8")


def render(p: Plan) -> dict:
    """All output files of plan ``p``: {relative path: bytes}."""
    entries = ENTRY_MODULES + tuple(m for m in (p.controller_module,) if m and m not in ENTRY_MODULES)
    src_sha, src_rows = hash_files(source_files(entries, extra=capi.template_files()))
    files: dict = {}
    artifacts = []

    def add(rel, data, **meta):
        files[rel] = data
        artifacts.append({"path": rel, "sha256": hashlib.sha256(data).hexdigest(), **meta})

    for prec in PRECISIONS:
        check_path_component(prec, "precision folder")
        fs = p.functions[prec]
        ksrc, khdr = emit.emit_kernels(fs, KERNEL_BASENAME, prec)
        funcs = [{"name": f.name(), **_io(f)} for f in fs]
        add(f"{prec}/{KERNEL_BASENAME}.c", _text(ksrc), kind="c-source", precision=prec, functions=funcs)
        add(f"{prec}/{KERNEL_BASENAME}.h", _text(khdr), kind="c-header", precision=prec, functions=funcs)
        has_mix = "rotor_command" in p.structs
        kernels = p.kernels[prec]
        static = emit.emit_static_kernels([k.function for k in kernels.values()], prec)
        h, c = capi.render_api(p.structs, p.defaults, precision=prec, scenario=p.scenario_name, law=p.law,
                               source_sha256=src_sha, kernels=kernels, kernels_c=static, cache=p.cache,
                               units=p.units, control_rate=p.control_rate, variant=p.variant, rules=p.rules,
                               unbounded=_unbounded(p, prec))
        api = {"structs": {s.tag: {"size": s.size, "fields": [{"name": n, "size": k} for n, k in s.fields]}
                           for s in p.structs.values()},
               "functions": ["fxt_quav_params_default", "fxt_quav_init", "fxt_quav_reset", "fxt_quav_step",
                             "fxt_quav_safe_command", "fxt_quav_params_check"] + (["fxt_quav_mix", "fxt_quav_mix_safe"] if has_mix else [])
               + ["fxt_tau_eval", "fxt_phi_eval", "fxt_h_eval"]}
        static_io = [{"name": k.name, **_io(k.function)} for k in kernels.values()]
        add(f"{prec}/fxt.h", _text(h), kind="c-header", precision=prec, api=api)
        add(f"{prec}/fxt.c", _text(c), kind="c-source", precision=prec, api=api, static_kernels=static_io,
            output_checks=_output_checks_manifest(p, prec))
        for f in p.python_functions.get(prec, []):
            check_path_component(f.name() + ".casadi", "casadi file name")
            add(f"casadi/{prec}/{f.name()}.casadi", _saved(f), kind="casadi-function", precision=prec,
                function=f.name(), **_io(f))

    readme = capi.render_template(
        "README.md.in", scenario=p.scenario_name, law=p.law, scenario_file=p.scenario_file,
        source_sha256=src_sha, casadi_version=ca.__version__, version=__version__,
        structs_md=_structs_markdown(p), defaults_md=_defaults_markdown(p), envelope_md=_envelope_markdown(p),
        control_rate=emit.double_literal(p.control_rate), growth_md=GROWTH_MD[p.variant], variant_md=_variant_markdown(p),
        time_md=capi.time_and_cache_docs(p.structs, p.cache)[1],
        rules_md=_rules_markdown(p), conventions_md=conventions.markdown(p.variant))
    add("README.md", _text(readme), kind="documentation")

    manifest = {
        "generator": GENERATOR_ID,
        "fxtsym_version": __version__,
        "casadi_version": ca.__version__,
        "scenario": {"name": p.scenario_name, "file": p.scenario_file, "sha256": p.scenario_sha256, "law": p.law,
                     **({"variant": p.variant} if p.variant != "paper" else {})},
        "source_sha256": src_sha,
        "sources": src_rows,
        "layout": {k: [{"name": n, "size": m} for n, m in s.fields] for k, s in p.structs.items()},
        "c_internal_members": {k: [{"name": n, "size": m} for n, m in v]
                               for k, v in capi.internal_members(p.structs).items()},
        "default_params": {k: list(map(float, v)) for k, v in p.defaults.items()},
        "control_rate_hz": p.control_rate,
        "param_rules": _rules_manifest(p),
        "codegen_options": {prec: emit.CODEGEN_OPTIONS(prec) for prec in PRECISIONS},
        "artifacts": sorted(artifacts, key=lambda a: a["path"]),
    }
    files[MARKER] = _text(json.dumps(manifest, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return dict(sorted(files.items()))


#: README text on how fast the law grows, per variant
GROWTH_MD = {
    "paper": ("The paper's law grows very fast with the error (about `|e_p|^9`: a 10 m position error asks\n"
              "for ~1e9 N), so **saturate thrust and torque to your actuators' limits** and limit the setpoint\n"
              "steps you feed it."),
    "practical": ("This is the practical variant: its demand is bounded for any error, and its thrust and\n"
                  "torque are the wrench the rotors can give (section \"Variant\" below)."),
    "fixed_time": ("This is the fixed-time variant (F1, `fxtsym.quadrotor.fixed_time`): it grows like the paper's law\n"
                   "unless the flight-ready limits are on (`[fixed_time] limits`), so **saturate thrust and torque to\n"
                   "your actuators' limits** (section \"Variant\" below)."),
    "geometric": ("This is the geometric baseline, not the paper's law: its thrust and torque grow linearly with\n"
                  "the errors, so **saturate them to your actuators' limits** (section \"Variant\" below)."),
}


def _variant_markdown(p: Plan) -> str:
    parts = []
    if p.variant == "practical":
        parts.append(
            "\n\n## Variant: practical (flight-ready, not the paper's law)\n\n"
            "`fxt_quav_step` runs the paper's laws with the named deviations P1-P9 of "
            "`fxtsym.quadrotor.practical`: a boundary layer on sign(s) in (20) (P1), a smooth saturation of the "
            "position error in (14)/(20) (P2), h(s) capped (P3), the commanded acceleration limited to the rotors' "
            "collective range and a tilt limit (P4), u = u0 instead of (39) (P5), the thrust projected on the body "
            "axis (P6), a smooth saturation of k_eps eps in (50) with its exact derivative in (51) (P7), the "
            "wrench limited to what the rotors can give, by the mixer's priority (P8), and a smooth saturation of "
            "s_omega in tau0 of (52) (P9).  Each is the identity where "
            "its limit is not active; the parameters `position_boundary` ... `attitude_s_margin` set them.  The command's "
            "`demand` is the wrench asked for before P8.")
    if p.variant == "fixed_time":
        parts.append(
            "\n\n## Variant: fixed_time (F1: the paper's law with a fixed-time sliding surface)\n\n"
            "`fxt_quav_step` runs (20) with tau(e_p,i) in (14), (20) replaced by sigma(e_p,i) = tau(e_p,i) + "
            "`kappa_x1` sign(e_p,i)|e_p,i|^`a_x1` and phi by sigma' (its exact derivative; |e_p,i|^(a-1) evaluated at "
            "max(|e_p,i|, `x1_floor`)), phi kept as the factor of k_s1 sign(s) (`fxtsym.quadrotor.fixed_time`).  "
            "On the sliding surface e_p reaches 0 in a time bounded independently of the initial error "
            "(`fxtsym verify`'s settling certificate).  With `position_boundary` ... `attitude_s_margin` in the "
            "parameters, the flight-ready limits P1-P9 apply on top.")
    if p.variant == "geometric":
        parts.append(
            "\n\n## Variant: geometric (Lee, Leok, McClamroch's SE(3) tracking controller, not the paper's law)\n\n"
            "`fxt_quav_step` runs the geometric tracking controller of the paper's reference [25] "
            "(`fxtsym.baselines.geometric`), in fxtsym's frame (z up, thrust along +z_b): the force "
            "A = -k_x e_p - k_v e_v + m g e3 + m a_d with k_x = `k_x_per_mass` * `mass` and k_v = `k_v_per_mass` * `mass`, "
            "thrust f = A . R e3, the desired attitude R_c from A/|A| and `psi_d`, and the moment "
            "M = -k_R e_R - k_Omega e_Omega + Omega x J Omega - J (hat(Omega) R' R_c Omega_c - R' R_c Omega_c').  "
            "Omega_c (`omega_d`) and Omega_c' (`omega_d_dot`) are computed along the nominal model from the measured "
            "state, with the reference's jerk and snap estimated in the state (filtered backward differences of "
            "`a_d`, cut-off `reference_derivative_cutoff`); `desired_rates_model` = 0 sets both to 0.  The "
            "paper's position law (`FXT_LAW`) does not apply.  It has no disturbance estimate: a constant "
            "force disturbance d leaves a steady position error of about d/k_x.")
    if "rotor_command" in p.structs:
        parts.append(
            "\n\n## Mixer\n\n"
            "`fxt_quav_mix(&params, &command, &rotor_command)` maps the command's thrust and torque to the four "
            "rotor thrusts (and speeds when `rotor_k_f` > 0) with the rotor geometry in `params` (`rotor_x`, "
            "`rotor_y`, `rotor_yaw` = spin * c_tau_f, `rotor_thrust_min/max`).  Priority: the collective thrust is "
            "clipped to the rotors' range; the roll/pitch torque is kept (the collective thrust is shifted if "
            "needed, the torque scaled down only if even that cannot fit); the yaw torque is scaled down last.  "
            "`thrust_clip`, `roll_pitch_scale`, `yaw_scale` and `saturated` say what was changed; when nothing "
            "saturates the wrench of the rotor thrusts equals the command.  A NaN/Inf thrust, torque or parameter "
            "gives the safe rotor command (hover thrust on every rotor) and `FXT_ERR_NONFINITE`.")
    return "".join(parts)


def _rules_manifest(p: Plan) -> list:
    """The parameter rules of the C check, in order: what fxt_quav_params_check's *rule and *member mean."""
    from ..quadrotor.rules import offsets
    offs = offsets(p.structs["params"].fields)
    return [{"rule": k, "id": r.id, "member": r.member, "entry": r.entry, "index": offs[r.member] + r.entry,
             "text": r.text, "source": r.source} for k, r in enumerate(p.rules)]


def _rules_markdown(p: Plan) -> str:
    from ..quadrotor.rules import INERTIA_TRIANGLE_TOLERANCE, offsets
    offs = offsets(p.structs["params"].fields)
    sizes = dict(p.structs["params"].fields)
    rows = ["| rule | member (index) | rule | from |", "|---|---|---|---|"]
    for k, r in enumerate(p.rules):
        mem = r.member if sizes[r.member] == 1 else f"{r.member}[{r.entry}]"
        rows.append(f"| {k} | `{mem}` ({offs[r.member] + r.entry}) | {r.text.replace('|', chr(92) + '|')} | "
                    f"{r.source} |")
    tol = 100 * INERTIA_TRIANGLE_TOLERANCE
    mix = " and `fxt_quav_mix`" if "rotor_command" in p.structs else ""
    return ("`fxt_quav_params_check(&params, &member, &rule)` checks the rules below in this order and reports the "
            "first one broken (its number `rule`, and `member`, the index of the member it names in the packed "
            "parameter vector).  `fxt_quav_reset`, `fxt_quav_step` (every call, so that parameters edited at run "
            "time are checked too: in full when they differ, in any bit, from the state's record of the last "
            f"parameters that passed){mix} run the same check and return `FXT_ERR_PARAMS` with the "
            "safe command.  `fxtsym generate` and the scenario loader refuse a scenario breaking any of them: the "
            "rules are one definition (`fxtsym.quadrotor.rules`) rendered here and applied there.  The loader "
            f"also warns when the principal moments break the triangle inequality by less than {tol:g}% (measured "
            "values rounded, e.g. RotorPy's Crazyflie); the C accepts that silently.  Not checked: the "
            "conditions that depend on the disturbance bounds ((23) k_s > delta_s/mu_s, (8) on (53)); "
            "`fxtsym verify` reports them.\n\n" + "\n".join(rows))


def _structs_markdown(p: Plan) -> str:
    out = []
    internal = capi.internal_members(p.structs)
    for s in p.structs.values():
        out.append(f"### `{s.tag}` ({s.size} values, macro `{s.macro}`)\n")
        out.append("| member | size | unit / meaning |\n|---|---|---|")
        for name, n in s.fields:
            unit = p.units.get(name, "").replace("|", "\\|")
            out.append(f"| `{name}` | {n} | {unit} |")
        for name, n in internal.get(s.kind, ()):
            out.append(f"| `{name}` | {n} | C struct only (not in the {s.size} values of pack/unpack and the `.casadi` "
                       f"Functions): the record of checked parameters (section \"Calling the controller\") |")
        out.append("")
    return "\n".join(out)


def _envelope_markdown(p: Plan) -> str:
    rows = ["| signal | clamped to |", "|---|---|"]
    for name, (lo, hi) in p.envelope.items():
        unit = p.units.get(name, "")
        rows.append(f"| `{name}` | [{emit.double_literal(lo)}, {emit.double_literal(hi)}]{' ' + unit if unit else ''} |")
    return "\n".join(rows) if p.envelope else "(no envelope)"


def _defaults_markdown(p: Plan) -> str:
    rows = ["| parameter | default |", "|---|---|"]
    for name, _ in p.structs["params"].fields:
        rows.append(f"| `{name}` | {', '.join(emit.double_literal(v) for v in p.defaults[name])} |")
    return "\n".join(rows)


def generate(out=None, scenario_path=None, *, controller=None, extra_functions=None, force: bool = False) -> dict:
    """Generate everything into ``out`` (default :func:`default_out_dir`); return the manifest.

    ``force`` replaces a non-empty folder that holds no previous generation (its content is lost)."""
    out = default_out_dir() if out is None else Path(out)
    from .output import check_target
    check_target(out, force)                # fail fast, before the (slow) build
    files = render(plan(scenario_path, controller=controller, extra_functions=extra_functions))
    write_tree(out, files, force)
    return json.loads(files[MARKER])
