"""The ``c`` backend: the generated C controller compiled for the host, with a C loop around it.

What is compiled into one shared library (gcc -O2, loaded with ctypes):

* ``generated/double/*.c``: the controller exactly as a firmware integrator gets it; the loop
  calls its public API ``fxt_quav_step`` with the structs;
* the simulator's plant kernels ``fxtsim_rk4`` and ``fxtsim_reference`` (CasADi code generation
  of :mod:`fxtsym.sim.model`, scenario-specific);
* ``rollout.c`` (below): the loop over control periods, with nsub RK4 steps per period.

Python calls the loop once per chunk of control periods, never per step.  The library is
built, cached and loaded by :mod:`fxtsym.codegen.native` (a per-user cache folder of mode 0700,
keyed by the sha256 of the sources, flags and compiler; owner, mode and content checked before
every load).  Within a process a loaded library is reused by :func:`plant_key`, a sha256 of the
scenario's values the sources depend on, so that flights which differ only in their initial
state, noise, timing, controller parameters or disturbance scale (a campaign) generate and load
it once.
"""
from __future__ import annotations

import ctypes
import hashlib
import json
import os
import tempfile
from collections import OrderedDict
from pathlib import Path

import casadi as ca
import numpy as np

from ..codegen.native import build_library, load_library
from ..core.errors import InputError
from .artifacts import Artifacts
from .model import ND, NNOISE, act_size, disturbance_function, measure_function, reference_function, rk4_step_function

__all__ = ["CRollout", "rollout_sources", "plant_key", "plant_key_of_values", "clear_library_cache", "CFLAGS"]

#: compiler flags of the simulator library
CFLAGS = ("-std=c99", "-O3", "-fno-math-errno")

_ROLLOUT_C = r"""
/* rollout.c -- closed-loop loop of the fxtsym simulator (host only; not flight code). */
#include <math.h>
#include <string.h>
#include "fxt.h"
#include "fxtsim.h"

#define NX %(nx)d
#define ND %(nd)d
#define NNZ %(nnz)d
#define NR %(nr)d
#define NACT %(nact)d
#define NLOG %(nlog)d
#define W_RK4 %(w_rk4)d
#define W_REF %(w_ref)d
#define W_DIST %(w_dist)d
#define W_MEAS %(w_meas)d
#define IW_RK4 %(iw_rk4)d
#define IW_REF %(iw_ref)d
#define IW_DIST %(iw_dist)d
#define IW_MEAS %(iw_meas)d

static int all_finite(const double *v, int n) {
  int i;
  for (i = 0; i < n; ++i) if (!(v[i] - v[i] == 0.0)) return 0;
  return 1;
}

int fxtsim_reset(const double *pvec, double *xc) {
  fxt_quav_params P; fxt_quav_state S; int st;
  fxt_quav_params_unpack(pvec, &P);
  st = fxt_quav_reset(&P, &S);
  fxt_quav_state_pack(&S, xc);
  return st;
}

static void scale_disturbance(double *d, double dscale) {
  int i;
  for (i = 0; i < 9; ++i) d[i] *= dscale;      /* d1, d2, d3; not the wind */
}

/* Run n control periods from period k0 (t_k = dt (k0 + k), the same times however a run is cut into
 * calls).  xc (controller state) and xp (plant state, NX) are updated in place; noise is NULL or
 * n x NNZ measurement-noise samples; d1, d2 and d3 are multiplied by dscale; log receives NLOG doubles
 * per period: t, xp, command, setpoint, d1[, rotor command].  status[k] is the controller's return
 * code.  Returns the number of periods run (< n if the plant state became non-finite, in which case
 * the last row logged is the last finite state).  (t0 >= 0 with k0 < 0: the times t0 + dt k of
 * fxtsim_rollout.) */
static int rollout(const double *pvec, double *xc, double *xp, double t0, long k0, double dt, double h, int nsub,
                   int n, const double *noise, double *log, int *status, double dscale) {
  fxt_quav_params P; fxt_quav_state S; fxt_quav_setpoint R; fxt_quav_measurement Y; fxt_quav_command U;
  double spv[FXT_QUAV_SETPOINT_N], cmdv[FXT_QUAV_COMMAND_N], d1[3], xn[NX], act[NACT], yv[FXT_QUAV_MEASUREMENT_N];
  double da[ND], dm[ND], db[ND], nz0[NNZ];
#if NR > 0
  fxt_quav_rotor_command RC; double rcv[NR + 1];
#endif
  double w_rk4[W_RK4 + 1], w_ref[W_REF + 1], w_dist[W_DIST + 1], w_meas[W_MEAS + 1];
  casadi_int iw_rk4[IW_RK4 + 1], iw_ref[IW_REF + 1], iw_dist[IW_DIST + 1], iw_meas[IW_MEAS + 1];
  const double *arg[8]; double *res[8];
  int k, i;
  memset(nz0, 0, sizeof nz0);
  fxt_quav_params_unpack(pvec, &P);
  fxt_quav_state_unpack(xc, &S);
  for (k = 0; k < n; ++k) {
    double t = k0 >= 0 ? dt * (double)(k0 + k) : t0 + dt * k, ti, tm, tb, hh = h;
    double *row = log + (long)k * NLOG;
    arg[0] = &t; res[0] = spv; res[1] = d1;
    fxtsim_reference(arg, res, iw_ref, w_ref, 0);
    fxt_quav_setpoint_unpack(spv, &R);
    arg[0] = xp; arg[1] = noise ? noise + (long)k * NNZ : nz0; res[0] = yv;
    fxtsim_measure(arg, res, iw_meas, w_meas, 0);
    fxt_quav_measurement_unpack(yv, &Y);
    status[k] = fxt_quav_step(&P, &S, &R, &Y, dt, &U);
    fxt_quav_command_pack(&U, cmdv);
    row[0] = t;
    memcpy(row + 1, xp, NX * sizeof(double));
    memcpy(row + 1 + NX, cmdv, FXT_QUAV_COMMAND_N * sizeof(double));
    memcpy(row + 1 + NX + FXT_QUAV_COMMAND_N, spv, FXT_QUAV_SETPOINT_N * sizeof(double));
    for (i = 0; i < 3; ++i) d1[i] *= dscale;
    memcpy(row + 1 + NX + FXT_QUAV_COMMAND_N + FXT_QUAV_SETPOINT_N, d1, 3 * sizeof(double));
#if NR > 0
    fxt_quav_mix(&P, &U, &RC);
    fxt_quav_rotor_command_pack(&RC, rcv);
    memcpy(row + 4 + NX + FXT_QUAV_COMMAND_N + FXT_QUAV_SETPOINT_N, rcv, NR * sizeof(double));
    memcpy(act, rcv, NACT * sizeof(double));
#else
    act[0] = U.thrust; act[1] = U.torque[0]; act[2] = U.torque[1]; act[3] = U.torque[2];
#endif
    arg[0] = &t; res[0] = da;
    fxtsim_disturbance(arg, res, iw_dist, w_dist, 0);
    scale_disturbance(da, dscale);
    for (i = 0; i < nsub; ++i) {
      ti = t + i * h;
      tm = ti + 0.5 * h;
      tb = t + (i + 1) * h;
      arg[0] = &tm; res[0] = dm;
      fxtsim_disturbance(arg, res, iw_dist, w_dist, 0);
      scale_disturbance(dm, dscale);
      arg[0] = &tb; res[0] = db;
      fxtsim_disturbance(arg, res, iw_dist, w_dist, 0);
      scale_disturbance(db, dscale);
      arg[0] = xp; arg[1] = act; arg[2] = da; arg[3] = dm; arg[4] = db; arg[5] = &hh;
      res[0] = xn;
      fxtsim_rk4(arg, res, iw_rk4, w_rk4, 0);
      memcpy(xp, xn, NX * sizeof(double));
      memcpy(da, db, ND * sizeof(double));
    }
    if (!all_finite(xp, NX)) { fxt_quav_state_pack(&S, xc); return k + 1; }
  }
  fxt_quav_state_pack(&S, xc);
  return n;
}

/* n periods from period k0 (t_k = dt (k0 + k)), d1, d2, d3 scaled by dscale: what the simulator calls. */
int fxtsim_rollout_scaled(const double *pvec, double *xc, double *xp, long k0, double dt, double h, int nsub,
                          int n, const double *noise, double *log, int *status, double dscale) {
  return rollout(pvec, xc, xp, 0.0, k0 < 0 ? 0 : k0, dt, h, nsub, n, noise, log, status, dscale);
}

/* n periods from t0 (t_k = t0 + dt k), the scenario's disturbances as they are. */
int fxtsim_rollout(const double *pvec, double *xc, double *xp, double t0, double dt, double h, int nsub,
                   int n, const double *noise, double *log, int *status) {
  return rollout(pvec, xc, xp, t0, -1, dt, h, nsub, n, noise, log, status, 1.0);
}
"""

_HEADER = """/* fxtsim.h -- plant kernels of the fxtsym simulator (CasADi code generation). */
#ifndef FXTSIM_H
#define FXTSIM_H
#include "fxtsim_kernels.h"
int fxtsim_reset(const double *pvec, double *xc);
int fxtsim_rollout(const double *pvec, double *xc, double *xp, double t0, double dt, double h, int nsub,
                   int n, const double *noise, double *log, int *status);
int fxtsim_rollout_scaled(const double *pvec, double *xc, double *xp, long k0, double dt, double h, int nsub,
                          int n, const double *noise, double *log, int *status, double dscale);
#endif
"""


def _kernels_source(scn, tmp: Path):
    def renamed(f, name):
        return ca.Function(name, f.sx_in(), f.call(f.sx_in()), f.name_in(), f.name_out(), {"cse": True})

    rk4 = renamed(rk4_step_function(scn), "fxtsim_rk4")
    ref = renamed(reference_function(scn), "fxtsim_reference")
    dist = renamed(disturbance_function(scn), "fxtsim_disturbance")
    meas = renamed(measure_function(scn), "fxtsim_measure")
    cg = ca.CodeGenerator("fxtsim_kernels.c", {"with_header": True, "casadi_int": "long long int"})
    for f in (rk4, ref, dist, meas):
        cg.add(f)
    cg.generate(str(tmp) + os.sep)
    sizes = {"w_rk4": rk4.sz_w(), "w_ref": ref.sz_w(), "iw_rk4": rk4.sz_iw(), "iw_ref": ref.sz_iw(),
             "w_dist": dist.sz_w(), "iw_dist": dist.sz_iw(), "w_meas": meas.sz_w(), "iw_meas": meas.sz_iw()}
    return {"fxtsim_kernels.c": (tmp / "fxtsim_kernels.c").read_text(),
            "fxtsim_kernels.h": (tmp / "fxtsim_kernels.h").read_text()}, sizes


def rollout_sources(scn, art: Artifacts, lay) -> dict:
    """{file name: C text} of the simulator library: the generated double C, the plant kernels, the loop
    (``lay``: the :class:`fxtsym.sim.engine.LogLayout` of the run)."""
    cdir, _ = art.c_sources("double")
    with tempfile.TemporaryDirectory() as td:
        kernels, sizes = _kernels_source(scn, Path(td))
    files = dict(kernels)
    files["fxtsim.h"] = _HEADER
    files["rollout.c"] = _ROLLOUT_C % dict(nx=lay.nx, nd=ND, nnz=NNOISE, nr=lay.nr, nact=act_size(scn), nlog=lay.width,
                                           **sizes)
    for src in sorted(cdir.glob("*.[ch]")):
        files[src.name] = art.read_text(src)
    return files


#: plant_key by the identity of the objects it reads (kept alive here, so their ids stay theirs)
_KEYS: "OrderedDict[tuple, tuple]" = OrderedDict()


def plant_key(scn, art: Artifacts, lay) -> str:
    """:func:`plant_key_of_values`, remembered for the same objects: a campaign's flights are made by
    ``scenarios.replace`` of one scenario, which keeps its vehicle, trajectory, disturbances and wind objects,
    so the SymPy printing of the key is done once, not per flight."""
    objs = (scn.vehicle, scn.trajectory, scn.disturbances, scn.simulation.wind, art)
    ident = tuple(id(o) for o in objs) + (lay,)          # the layout by value (a new one per Flight)
    hit = _KEYS.get(ident)
    if hit is not None and all(a is b for a, b in zip(hit[0], objs)):
        _KEYS.move_to_end(ident)
        return hit[1]
    key = plant_key_of_values(scn, art, lay)
    _KEYS[ident] = (objs, key)
    while len(_KEYS) > 256:
        _KEYS.popitem(last=False)
    return key


def plant_key_of_values(scn, art: Artifacts, lay) -> str:
    """The sha256 of every value :func:`rollout_sources` depends on, computed without generating code.

    The plant kernels depend on the vehicle (mass, inertia, gravity, rotors), the trajectory, the
    disturbances (with their units) and the wind; the loop on the log layout; the controller on the
    generated double C, named by the sha256 its manifest records (checked when it is read, so a
    library built from it matches those sums).  Not in the key, because the loop takes them at run
    time: the initial state, the noise, the duration, the control rate and integration step, the
    controller's parameters and the disturbance scale.  SymPy expressions enter as ``srepr`` (exact)."""
    import sympy as sp

    def exprs(xs):
        return [sp.srepr(x) for x in xs]

    v = scn.vehicle
    t, d, w = scn.trajectory, scn.disturbances, scn.simulation.wind
    doc = {
        "vehicle": [repr(v.mass), repr(v.gravity), repr(v.inertia), repr(v.rotors)],
        "trajectory": exprs(t.p_d) + exprs((t.psi_d,)),
        "disturbances": [exprs(d.d1), exprs(d.d2), d.d2_units, exprs(d.d3), d.d3_units],
        "wind": [exprs(w.velocity), repr(w.drag)],
        "layout": [lay.nx, list(lay.command), lay.nsp, list(lay.rotor)],
        "controller": sorted((k, h) for k, h in art.hashes.items() if k.startswith("double/")),
        "casadi": ca.__version__, "cflags": list(CFLAGS),
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode("utf-8")).hexdigest()


#: loaded simulator libraries of this process, by :func:`plant_key` (most recently used last)
_LIBRARIES: "OrderedDict[str, ctypes.CDLL]" = OrderedDict()
#: how many loaded libraries are remembered
LIBRARY_CACHE_SIZE = 32


def clear_library_cache():
    """Forget the loaded libraries (the next CRollout generates its sources again; for benchmarks)."""
    _LIBRARIES.clear()
    _KEYS.clear()


def _library(scn, art: Artifacts, lay):
    """The simulator library of a scenario and controller: generated, built and loaded once per process.

    The plant's C (CasADi code generation, 0.1-0.2 s) is made only when :func:`plant_key` is new to
    this process; the build itself is cached on disk by :func:`fxtsym.codegen.native.build_library`."""
    key = plant_key(scn, art, lay)
    lib = _LIBRARIES.get(key)
    if lib is None:
        lib = load_library(build_library("fxtsim", rollout_sources(scn, art, lay), CFLAGS))
        dp = ctypes.POINTER(ctypes.c_double)
        args = [dp, dp, dp, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_int, dp, dp,
                ctypes.POINTER(ctypes.c_int)]
        lib.fxtsim_rollout.argtypes = args
        lib.fxtsim_rollout.restype = ctypes.c_int
        lib.fxtsim_rollout_scaled.argtypes = [dp, dp, dp, ctypes.c_long] + args[4:] + [ctypes.c_double]
        lib.fxtsim_rollout_scaled.restype = ctypes.c_int
        lib.fxtsim_reset.argtypes = [dp, dp]
        _LIBRARIES[key] = lib
        while len(_LIBRARIES) > LIBRARY_CACHE_SIZE:
            _LIBRARIES.popitem(last=False)
    else:
        _LIBRARIES.move_to_end(key)
    return lib


class CRollout:
    def __init__(self, scn, art: Artifacts, dt, h, nsub, law, lay, chunk=2000):
        if law != art.law:
            raise InputError(f"law={law!r}: the C backend runs the generated C, which was built with law "
                             f"{art.law!r}; rule: regenerate with that law, or use --backend casadi")
        self.lib = _library(scn, art, lay)
        self.h, self.nsub = h, nsub
        self.chunk = int(chunk)
        self.nxc = art.size("state")
        self.lay = lay

    @staticmethod
    def _p(a):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def reset(self, P):
        P = np.ascontiguousarray(P, dtype=float)
        xc = np.zeros(self.nxc)
        self.lib.fxtsim_reset(self._p(P), self._p(xc))
        return xc

    def run(self, P, xc, xp, k0, dt, n, noise=None, dscale=1.0):
        """n periods from period index k0 (times dt (k0 + k): a run cut into calls is the run in one call)."""
        P = np.ascontiguousarray(P, dtype=float)
        xc = np.ascontiguousarray(xc, dtype=float).copy()
        xp = np.ascontiguousarray(xp, dtype=float).copy()
        log = np.empty((n, self.lay.width))
        status = np.zeros(n, dtype=np.intc)
        nz = None if noise is None else np.ascontiguousarray(noise[:n], dtype=float)
        done = self.lib.fxtsim_rollout_scaled(self._p(P), self._p(xc), self._p(xp), int(k0), dt, self.h, self.nsub, n,
                                              None if nz is None else self._p(nz), self._p(log),
                                              status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)), float(dscale))
        log = log[:done].T
        carries = np.zeros((self.lay.nx + self.nxc, done))
        if done:
            carries[:, -1] = np.concatenate([xp, xc])
        return carries, log, status[:done].astype(int)
