"""A Python binding of the generated C library, for the code that sits in someone else's loop.

    from fxtsym.integrations import load
    ctl = load("generated")                 # compiles (or finds) the C of generated/double, loads it
    ctl.params.mass                         # 4.34: named members, the scenario's defaults, editable
    ctl.reset()                             # time since reset t = 0 (beta(t) starts here)
    ctl.setpoint.p_d = [0.0, 0.0, 1.0]      # the binding's own structs (NumPy views of the C memory) ...
    cmd = ctl.step(ctl.setpoint, ctl.meas, 1e-3)
    cmd.thrust, cmd.torque                  # float, NumPy view (N, N m in the body frame)
    ctl.step({"p_d": ..., "v_d": ...}, y_vector, dt)   # ... or mappings of members, or flat vectors

The library is built from the generated sources (each checked against the manifest's sha256) by
:mod:`fxtsym.codegen.native`, the one builder, cache and loader of host libraries (a per-user
cache, owner, mode and content verified before every load), with the flags of the C tests
(``gcc -std=c99 -Wall -Wextra -Werror -pedantic -O2``).  Nothing about the structs is hard-coded:
their members, sizes and default parameters come from ``manifest.json``, and a probe compiled with
the library (``offsetof`` and ``sizeof`` of every member, the status macros of ``fxt.h``) is
compared with them before the first call, so a layout that disagrees with the C is an error, not
corrupted memory.

Calls: :meth:`Controller.step` returns the controller's own ``command`` struct (overwritten by the
next step; :meth:`Struct.copy` keeps one).  A nonzero status raises :class:`ControllerError` with
the :class:`Status`, the rule broken for ``Status.PARAMS``, and the safe command the C wrote
(also left in ``ctl.command``); :meth:`Controller.step_status` returns the status instead of
raising.  The first time a folder is used the C is compiled (about a second); later loads find it
in the cache.
"""
from __future__ import annotations

import ctypes
import enum
import math
import re

import numpy as np

from ..codegen.build import HOST_CFLAGS
from ..codegen.capi import KINDS
from ..codegen.native import build_library, load_library
from ..core.errors import FxtError, InputError, excerpt, is_real_number
from ..sim.artifacts import Artifacts, load_artifacts

__all__ = ["load", "Controller", "Struct", "Status", "ControllerError", "DtError", "PRECISIONS", "real_array",
           "real_dt"]

PRECISIONS = ("double", "float")


class Status(enum.IntEnum):
    """The status codes of ``fxt.h`` (checked against the generated header when a library is loaded)."""

    OK = 0                  #: FXT_OK
    NULL = 1                #: FXT_ERR_NULL: a pointer argument is NULL
    NONFINITE = 2           #: FXT_ERR_NONFINITE: an input is NaN or infinite
    DT = 3                  #: FXT_ERR_DT: dt <= 0
    DOMAIN = 4              #: FXT_ERR_DOMAIN: a scalar function's lam <= 0
    KERNEL = 5              #: FXT_ERR_KERNEL: safety net (does not happen)
    NONFINITE_OUTPUT = 6    #: FXT_ERR_NONFINITE_OUTPUT: safety net, unphysical parameters
    PARAMS = 7              #: FXT_ERR_PARAMS: the parameters break a rule of fxt_quav_params_check


_MACROS = {"OK": "FXT_OK", **{s.name: f"FXT_ERR_{s.name}" for s in Status if s.name != "OK"}}


class ControllerError(FxtError):
    """A call of the C controller returned a nonzero status.

    ``status`` (:class:`Status`), ``command`` (a copy of the safe command the C wrote, or None),
    ``rule`` (for ``Status.PARAMS``: the manifest's entry of the broken rule) and ``member``
    (the name of the bad parameter member, e.g. ``"inertia[8]"``, or None)."""

    def __init__(self, message, status, command=None, rule=None, member=None):
        super().__init__(message)
        self.status, self.command, self.rule, self.member = Status(status), command, rule, member


class DtError(ControllerError, InputError):
    """``dt`` is a real number but not a finite positive one in the controller's precision: the C refused it
    (``status`` DT or NONFINITE, the safe command in ``command``); an :class:`InputError` naming ``dt`` too."""


#: the NumPy kinds of values the C structs take: signed and unsigned integers, floating point
_REAL_KINDS = "iuf"


def real_array(value, what: str) -> np.ndarray:
    """``value`` as a float64 array, if it holds real numbers only; else an InputError naming ``what`` and the rule.

    Complex, bool, object (e.g. None or an integer beyond float), string and date values are refused: NumPy would
    drop an imaginary part with a warning, read True as 1.0, or fail later with a message that names nothing."""
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise InputError(f"{what}={excerpt(value)} is not an array of numbers ({exc}); rule: real numbers (int or "
                         f"float)") from None
    if arr.dtype.kind not in _REAL_KINDS:
        raise InputError(f"{what}={excerpt(value)} holds {arr.dtype.name} values; rule: real numbers (int or float), "
                         f"not complex, bool, object or text")
    return arr.astype(np.float64)


def real_dt(dt) -> float:
    """``dt`` as a float, if it is a real number (int or float; not bool, complex, text, None, an array or an
    integer beyond float); else an InputError naming ``dt`` and the rule.  Finite and > 0 is checked by the C."""
    if not is_real_number(dt):
        raise InputError(f"dt={excerpt(dt)} ({type(dt).__name__}) breaks the rule: a finite positive real number of "
                         f"seconds (int or float)")
    try:
        v = float(dt)
    except (OverflowError, TypeError, ValueError):
        raise InputError(f"dt={excerpt(dt)} breaks the rule: a finite positive real number of seconds (it does not "
                         f"fit a double)") from None
    return v


def _positive_finite(value) -> bool:
    """True for a real number (not bool, text, None) that is finite and > 0."""
    if not is_real_number(value):
        return False
    try:
        v = float(value)
    except (OverflowError, TypeError, ValueError):
        return False
    return math.isfinite(v) and v > 0


def _dt_ok(v: float, ctype) -> bool:
    with np.errstate(over="ignore", under="ignore"):
        w = float(np.float32(v)) if ctype is ctypes.c_float else v
    return math.isfinite(w) and w > 0


# ----------------------------------------------------------------------------- structs
class _Layout:
    """Members of one struct kind: name -> (offset in fxt_real units, size); ``internal``: the members the C
    struct has after them (the state's record of checked parameters), name -> (offset, size), not exposed."""

    def __init__(self, kind, fields, internal=()):
        self.kind = kind
        self.fields = tuple(fields)
        self.members, off = {}, 0
        for name, n in self.fields:
            self.members[name] = (off, n)
            off += n
        self.size = off
        self.internal = {}
        for name, n in internal:
            self.internal[name] = (off, n)
            off += n
        self.c_size = off     # sizeof the C struct, in fxt_real units


class Struct:
    """One C struct of the controller: named members over its memory.

    A member of size 1 reads as a float, a longer one as a writable NumPy view; assigning to a
    member writes the C memory.  ``array`` is the struct's members as one flat view (in the member
    order of the manifest's layout, the order of ``fxt_quav_<kind>_pack``); the state's record of
    checked parameters, which the C keeps after them, is not part of it (a new or copied state has
    no record: its next step checks the parameters in full)."""

    __slots__ = ("_layout", "_buf", "array", "_ptr")

    def __init__(self, layout: _Layout, ctype, dtype):
        buf = (ctype * max(layout.c_size, 1))()
        object.__setattr__(self, "_layout", layout)
        object.__setattr__(self, "_buf", buf)
        object.__setattr__(self, "array", np.frombuffer(buf, dtype=dtype, count=layout.size))
        object.__setattr__(self, "_ptr", ctypes.addressof(buf))

    @property
    def kind(self) -> str:
        return self._layout.kind

    @property
    def names(self) -> tuple:
        return tuple(n for n, _ in self._layout.fields)

    def __getattr__(self, name):
        try:
            off, n = self._layout.members[name]
        except KeyError:
            raise AttributeError(f"{self._layout.kind} has no member {name!r} (members: "
                                 f"{', '.join(self.names)})") from None
        return float(self.array[off]) if n == 1 else self.array[off:off + n]

    def __setattr__(self, name, value):
        try:
            off, n = self._layout.members[name]
        except KeyError:
            raise AttributeError(f"{self._layout.kind} has no member {name!r} (members: "
                                 f"{', '.join(self.names)})") from None
        v = real_array(value, f"{self._layout.kind}.{name}")
        if v.size != n:
            raise InputError(f"{self._layout.kind}.{name}: {v.size} values given; rule: {n} (the manifest's layout)")
        self.array[off:off + n] = v.ravel()

    def __dir__(self):
        return list(self.names) + ["array", "kind", "names", "copy", "update", "as_dict"]

    def update(self, values=None, **members):
        """Set members from a mapping and/or keywords (others keep their values)."""
        for k, v in dict(values or {}, **members).items():
            setattr(self, k, v)
        return self

    def as_dict(self) -> dict:
        """{member: float or array copy}."""
        return {n: (getattr(self, n) if k == 1 else getattr(self, n).copy()) for n, k in self._layout.fields}

    def copy(self) -> "Struct":
        out = Struct(self._layout, type(self._buf)._type_, self.array.dtype)
        out.array[:] = self.array
        return out

    def __repr__(self):
        inner = ", ".join(f"{n}={getattr(self, n)!r}" if k == 1 else f"{n}={getattr(self, n).tolist()!r}"
                          for n, k in self._layout.fields)
        return f"{self._layout.kind}({inner})"


# ----------------------------------------------------------------------------- build
def _c_name(name: str, what: str) -> str:
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()):
        raise InputError(f"{what} {name!r} in manifest.json is not a C identifier; rule: regenerate with fxtsym generate")
    return name


def _probe_source(layouts: dict) -> str:
    """C text of the layout probe: sizeof/offsetof of every member, sizeof(fxt_real), the status macros."""
    rows = ["sizeof(fxt_real)"]
    for kind, lay in layouts.items():
        tag = "fxt_quav_" + KINDS[kind][0]
        rows.append(f"sizeof({tag})")
        rows += [f"offsetof({tag}, {_c_name(n, 'member')})" for n in list(lay.members) + list(lay.internal)]
    status = ", ".join(_MACROS[s.name] for s in Status)
    return ("/* fxtbind.c -- layout probe of the fxtsym Python binding (host only) */\n"
            "#include <stddef.h>\n#include \"fxt.h\"\n"
            f"static const long fxtbind_table[] = {{\n    {', '.join('(long)' + r for r in rows)}\n}};\n"
            f"static const int fxtbind_status_table[] = {{{status}}};\n"
            "long fxtbind_layout(int i);\nint fxtbind_status(int i);\n"
            "long fxtbind_layout(int i) { return fxtbind_table[i]; }\n"
            "int fxtbind_status(int i) { return fxtbind_status_table[i]; }\n")


def _sources(art: Artifacts, precision: str) -> dict:
    """{file name: text} of the generated C of ``precision``, each checked against the manifest."""
    files = {}
    for rel in sorted(art.hashes):
        parts = rel.split("/")
        if len(parts) == 2 and parts[0] == precision and re.fullmatch(r"[A-Za-z0-9_]+\.[ch]", parts[1]):
            files[parts[1]] = art.read_text(art.folder / rel)
    if "fxt.c" not in files or "fxt.h" not in files:
        raise InputError(f"{art.folder / precision}: no generated C (fxt.c, fxt.h) in the manifest; rule: run "
                         f"fxtsym generate for this folder")
    return files


def _check_probe(lib, layouts: dict, itemsize: int, folder):
    got = lib.fxtbind_layout
    got.restype, got.argtypes = ctypes.c_long, [ctypes.c_int]
    i = 0

    def nxt():
        nonlocal i
        v = got(i)
        i += 1
        return v

    real = nxt()
    if real != itemsize:
        raise InputError(f"{folder}: sizeof(fxt_real) = {real}, expected {itemsize}; rule: the precision folder matches")
    for kind, lay in layouts.items():
        size = nxt()
        if size != lay.c_size * itemsize:
            raise InputError(f"{folder}: sizeof({KINDS[kind][0]}) = {size} bytes, the manifest's layout gives "
                             f"{lay.c_size * itemsize}; rule: the manifest describes the generated C (regenerate)")
        for name, (at, _) in list(lay.members.items()) + list(lay.internal.items()):
            off = nxt()
            want = at * itemsize
            if off != want:
                raise InputError(f"{folder}: offsetof({KINDS[kind][0]}, {name}) = {off}, the manifest's layout gives "
                                 f"{want}; rule: the manifest describes the generated C (regenerate)")
    st = lib.fxtbind_status
    st.restype, st.argtypes = ctypes.c_int, [ctypes.c_int]
    for k, s in enumerate(Status):
        if st(k) != int(s):
            raise InputError(f"{folder}: {_MACROS[s.name]} = {st(k)} in fxt.h, the binding expects {int(s)}")


def load(generated_dir, precision: str = "double", *, cc=None) -> "Controller":
    """The controller of a folder written by ``fxtsym generate``, compiled for the host (``precision``
    "double" or "float": the C of that subfolder) and loaded through :mod:`fxtsym.codegen.native`."""
    if precision not in PRECISIONS:
        raise InputError(f"precision={precision!r} breaks the rule: one of {', '.join(PRECISIONS)}")
    art = load_artifacts(generated_dir)
    return Controller(art, precision, cc=cc)


class Controller:
    """The generated controller of one folder and precision (see the module docstring).

    Attributes: ``params``, ``state``, ``setpoint``, ``meas``, ``command`` (and ``rotor_command`` with
    rotors) are :class:`Struct`; ``status`` is the :class:`Status` of the last call; ``rules`` the
    manifest's parameter rules; ``manifest`` the manifest; ``has_mixer``; ``precision``; ``dt`` the
    scenario's control period (1 / control rate)."""

    def __init__(self, art: Artifacts, precision: str = "double", *, cc=None):
        self.manifest, self.precision, self.folder = art.manifest, precision, art.folder
        kinds = [k for k in KINDS if art.fields(k)]
        for k in ("params", "state", "setpoint", "meas", "command"):
            if k not in kinds:
                raise InputError(f"{art.folder / 'manifest.json'}: no layout of {k!r}; rule: regenerate with fxtsym generate")
        self._layouts = {k: _Layout(k, art.fields(k), art.internal_fields(k)) for k in kinds}
        self.has_mixer = "rotor_command" in self._layouts
        ctype, dtype = (ctypes.c_double, np.float64) if precision == "double" else (ctypes.c_float, np.float32)
        self._ctype, self._dtype = ctype, dtype
        sources = _sources(art, precision)
        sources["fxtbind.c"] = _probe_source(self._layouts)
        self.library_path = build_library(f"fxtbind_{precision}", sources, HOST_CFLAGS, cc=cc)
        lib = load_library(self.library_path)
        _check_probe(lib, self._layouts, ctypes.sizeof(ctype), art.folder / precision)
        self._lib = lib
        vp, ip = ctypes.c_void_p, ctypes.POINTER(ctypes.c_int)
        self._step = _fn(lib, "fxt_quav_step", ctypes.c_int, [vp, vp, vp, vp, ctype, vp])
        self._reset = _fn(lib, "fxt_quav_reset", ctypes.c_int, [vp, vp])
        self._default = _fn(lib, "fxt_quav_params_default", None, [vp])
        self._safe = _fn(lib, "fxt_quav_safe_command", None, [vp, vp])
        self._check = _fn(lib, "fxt_quav_params_check", ctypes.c_int, [vp, ip, ip])
        if self.has_mixer:
            self._mix = _fn(lib, "fxt_quav_mix", ctypes.c_int, [vp, vp, vp])
        self._structs = {k: Struct(self._layouts[k], ctype, dtype) for k in kinds}
        # the structs' addresses, for the calls (the structs are read-only attributes: they cannot be replaced)
        self._pp, self._ps = self._structs["params"]._ptr, self._structs["state"]._ptr
        self._psp, self._pm = self._structs["setpoint"]._ptr, self._structs["meas"]._ptr
        self._pc = self._structs["command"]._ptr
        self.status = Status.OK
        self.rules = list(self.manifest.get("param_rules", []))
        rate = self.manifest.get("control_rate_hz")
        if rate is not None and not _positive_finite(rate):
            raise InputError(f"{art.folder / 'manifest.json'}: control_rate_hz = {excerpt(rate)}; rule: a finite "
                             f"positive number of Hz (regenerate with fxtsym generate)")
        self.dt = 1.0 / float(rate) if rate else None
        # the defaults: the manifest's, which must be those the C was generated with
        for name, vals in self.manifest.get("default_params", {}).items():
            setattr(self.params, name, vals)
        c_default = Struct(self._layouts["params"], ctype, dtype)
        self._default(c_default._ptr)
        if not np.array_equal(c_default.array, self.params.array):
            raise InputError(f"{art.folder / 'manifest.json'}: default_params differ from fxt_quav_params_default of "
                             f"the generated C; rule: regenerate with fxtsym generate")
        self._int_member, self._int_rule = ctypes.c_int(-1), ctypes.c_int(-1)
        self.reset()

    # -- the structs ------------------------------------------------------------------------------
    params = property(lambda self: self._structs["params"], doc="the parameters (Struct; the scenario's defaults)")
    state = property(lambda self: self._structs["state"], doc="the controller state (Struct), advanced by step")
    setpoint = property(lambda self: self._structs["setpoint"], doc="a setpoint struct to fill and pass to step")
    meas = property(lambda self: self._structs["meas"], doc="a measurement struct to fill and pass to step")
    command = property(lambda self: self._structs["command"], doc="the last command (Struct), written by step")
    rotor_command = property(lambda self: self._structs.get("rotor_command"),
                             doc="the last rotor command (Struct) written by mix, None without rotors")

    # -- calls ----------------------------------------------------------------------------------
    def reset(self) -> None:
        """``fxt_quav_reset``: the state at t = 0 (the filter at hover, the differentiator restarted)."""
        st = self._reset(self._pp, self._ps)
        self.status = Status(st)
        if st:
            raise self._error("fxt_quav_reset", st, with_command=False)

    def step(self, setpoint, meas, dt) -> Struct:
        """``fxt_quav_step``: one control period of ``dt`` seconds; returns the command (the controller's own
        ``command`` struct, overwritten by the next step).  ``setpoint`` and ``meas`` are this controller's
        structs, mappings {member: value} or flat vectors in the manifest's member order.  A nonzero status
        raises :class:`ControllerError` (the safe command is in its ``command`` and in ``self.command``).

        Values that are not real numbers (complex, bool, None, text, an integer beyond float) in ``setpoint``,
        ``meas`` or ``dt`` raise :class:`InputError` naming the argument, before the C is called; a real ``dt``
        that is not finite and positive in the controller's precision raises :class:`DtError` (both an
        InputError and a ControllerError, with the safe command)."""
        v = real_dt(dt)
        st = self._step(self._pp, self._ps, self._psp if setpoint is self._structs["setpoint"] else
                        self._ptr_of(setpoint, "setpoint"), self._pm if meas is self._structs["meas"] else
                        self._ptr_of(meas, "meas"), v, self._pc)
        if st:
            self.status = Status(st)
            if not _dt_ok(v, self._ctype):
                e = self._error("fxt_quav_step", st)
                raise DtError(f"dt={v!r} breaks the rule: a finite positive real number of seconds in "
                              f"{self.precision}; {e}", e.status, e.command, e.rule, e.member)
            raise self._error("fxt_quav_step", st)
        self.status = Status.OK
        return self._structs["command"]

    def step_status(self, setpoint, meas, dt) -> Status:
        """As :meth:`step`, returning the :class:`Status` instead of raising (the command is ``self.command``:
        the law's output on OK, the safe command otherwise; a real ``dt`` <= 0 gives ``Status.DT``).  Values that
        are not real numbers raise :class:`InputError`, as in :meth:`step`."""
        v = real_dt(dt)
        st = self._step(self._pp, self._ps, self._psp if setpoint is self._structs["setpoint"] else
                        self._ptr_of(setpoint, "setpoint"), self._pm if meas is self._structs["meas"] else
                        self._ptr_of(meas, "meas"), v, self._pc)
        self.status = Status(st)
        return self.status

    def mix(self, command=None) -> Struct:
        """``fxt_quav_mix``: the command's thrust and torque (default: ``self.command``) to the rotors; returns
        ``rotor_command`` (raises :class:`ControllerError` on a nonzero status, with the safe rotor command)."""
        if not self.has_mixer:
            raise InputError(f"{self.folder}: the scenario has no [vehicle.rotors] section, so the generated C has no "
                             f"mixer (fxt_quav_mix)")
        st = self._mix(self.params._ptr, self._ptr_of(self.command if command is None else command, "command"),
                       self.rotor_command._ptr)
        self.status = Status(st)
        if st:
            raise self._error("fxt_quav_mix", st, with_command=False)
        return self.rotor_command

    def check_params(self) -> None:
        """``fxt_quav_params_check``: raise :class:`ControllerError` naming the first broken rule and member."""
        st = self._check(self.params._ptr, ctypes.byref(self._int_member), ctypes.byref(self._int_rule))
        if st:
            raise self._error("fxt_quav_params_check", st, with_command=False, checked=True)

    def broken_rule(self):
        """(manifest rule entry or None, member name or None) of the current params (fxt_quav_params_check)."""
        self._check(self.params._ptr, ctypes.byref(self._int_member), ctypes.byref(self._int_rule))
        r, m = self._int_rule.value, self._int_member.value
        rule = self.rules[r] if 0 <= r < len(self.rules) else None
        return rule, (self._member_name(m) if m >= 0 else None)

    def safe_command(self) -> Struct:
        """A copy of the safe command (``fxt_quav_safe_command``) for the current params."""
        out = Struct(self._layouts["command"], self._ctype, self._dtype)
        self._safe(self.params._ptr, out._ptr)
        return out

    def default_params(self) -> None:
        """Put the scenario's parameters back (``fxt_quav_params_default``)."""
        self._default(self.params._ptr)

    def new(self, kind: str) -> Struct:
        """A new zeroed struct of ``kind`` ("setpoint", "meas", ...) of this controller."""
        return Struct(self._layouts[kind], self._ctype, self._dtype)

    @property
    def time(self) -> float | None:
        """The controller's time since reset (``state.t``; None for a variant without a clock)."""
        return self.state.t if "t" in self._layouts["state"].members else None

    # -- helpers --------------------------------------------------------------------------------
    def _ptr_of(self, value, kind):
        if type(value) is Struct:
            if value._layout is not self._layouts[kind]:
                raise InputError(f"a {value._layout.kind} struct was given as the {kind}; rule: a {kind} struct of this "
                                 f"controller ({self.precision}), a mapping or a flat vector")
            return value._ptr
        scratch = getattr(self, "_scratch_" + kind, None)
        if scratch is None:
            scratch = self.new(kind)
            setattr(self, "_scratch_" + kind, scratch)
        lay = self._layouts[kind]
        if isinstance(value, dict):
            unknown = sorted(set(value) - set(lay.members))
            missing = [n for n, _ in lay.fields if n not in value]
            if unknown or missing:
                raise InputError(f"{kind} {'has unknown members ' + str(unknown) if unknown else 'lacks ' + str(missing)}; "
                                 f"rule: exactly the members {', '.join(n for n, _ in lay.fields)}")
            scratch.update(value)
        else:
            v = real_array(value, kind).ravel()
            if v.size != lay.size:
                raise InputError(f"{kind}: {v.size} values given; rule: {lay.size} (members "
                                 f"{', '.join(n for n, _ in lay.fields)})")
            scratch.array[:] = v
        return scratch._ptr

    def _member_name(self, index: int) -> str:
        for name, n in self._layouts["params"].fields:
            off = self._layouts["params"].members[name][0]
            if off <= index < off + n:
                return name if n == 1 else f"{name}[{index - off}]"
        return f"params[{index}]"

    def _error(self, fn, st, with_command=True, checked=False):
        status = Status(st)
        rule = member = None
        if status in (Status.PARAMS, Status.NONFINITE):
            rule, member = self.broken_rule()
        msg = f"{fn} returned {status.name} ({int(status)})"
        if status == Status.PARAMS and rule is not None:
            msg += f": {member} breaks rule {rule['rule']}, {rule['text']} [{rule['source']}]"
        elif status == Status.NONFINITE and member is not None:
            msg += f": params.{member} is not finite"
        if with_command:
            msg += "; the command is the safe command"
        return ControllerError(msg, status, self.command.copy() if with_command else None, rule, member)


def _fn(lib, name, restype, argtypes):
    f = getattr(lib, name)
    f.restype, f.argtypes = restype, argtypes
    return f
