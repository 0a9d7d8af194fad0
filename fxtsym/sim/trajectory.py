"""The trajectory on disk, streamed: trajectory.npz (always) and trajectory.csv (on request).

Rows are appended chunk by chunk to a temporary raw file in the output folder (one row every
``stride`` control periods, counted from t = 0); :meth:`TrajectoryLog.close` writes the NPZ (and
the CSV) from it block by block and removes it, so memory does not grow with the duration.  The
NPZ holds ``data`` (rows x columns, float64), ``columns`` (names), ``x_final`` (the plant state
after the last period) and ``log_stride`` (control periods per row); it is what
``np.savez_compressed`` writes, readable with ``np.load``.  Both files get their final names only
when complete.
"""
from __future__ import annotations

import contextlib
import io
import os
import zipfile

import numpy as np

from ..core.files import OutputFolder
from ..quadrotor.controller import LAYOUT

__all__ = ["trajectory_columns", "TrajectoryLog"]

_BLOCK_ROWS = 4096


def _names(fields, prefix=""):
    out = []
    for name, n in fields:
        out += [prefix + name] if n == 1 else [f"{prefix}{name}_{i}" for i in range(n)]
    return out


def trajectory_columns(layout=None):
    """Column names of trajectory.csv / trajectory.npz, in the order of the rows of a
    :class:`~fxtsym.sim.engine.LogLayout` (the paper's layout without rotors if none is given):
    t, the plant state (plus the actual rotor thrusts with lagged rotors), the command, the
    setpoint, d1, and the mixer's output (``mix_*``) with rotors."""
    cols = ["t"] + [f"x_{n}" for n in ("px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz")]
    if layout is not None and layout.nx > 13:
        cols += [f"x_rotor_thrust_{i}" for i in range(layout.nx - 13)]
    cols += _names(layout.command if layout is not None else LAYOUT["command"])
    cols += _names(LAYOUT["setpoint"]) + ["d1_0", "d1_1", "d1_2"]
    if layout is not None:
        cols += _names(layout.rotor, "mix_")
    return cols


def _npy_bytes(arr) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


class TrajectoryLog:
    """Rows of a :class:`~fxtsym.sim.engine.Flight` streamed to ``folder`` (an :class:`OutputFolder`)."""

    def __init__(self, folder: OutputFolder, stride: int = 1, csv: bool = False, layout=None):
        self.folder, self.stride, self.csv = folder, int(stride), csv
        self.columns = trajectory_columns(layout)
        self.ncol = len(self.columns)
        self.raw_path = folder.temporary(".raw")
        self.raw = open(self.raw_path, "wb")
        self.rows = 0
        self.periods = 0

    def add(self, log):
        """Append the rows of one chunk ((ncol, k), periods in order) whose period index is a multiple of stride."""
        k = log.shape[1]
        first = (-self.periods) % self.stride
        pick = log[:, first::self.stride]
        self.periods += k
        if pick.shape[1]:
            self.raw.write(np.ascontiguousarray(pick.T, dtype="<f8").tobytes())
            self.rows += pick.shape[1]

    def _blocks(self):
        with open(self.raw_path, "rb") as fh:
            while True:
                b = fh.read(_BLOCK_ROWS * self.ncol * 8)
                if not b:
                    return
                yield np.frombuffer(b, dtype="<f8").reshape(-1, self.ncol)

    def close(self, x_final) -> list:
        """Write trajectory.npz (and trajectory.csv); return the file names written."""
        self.raw.close()
        files = []
        try:
            with self.folder.open("trajectory.npz") as fh:
                with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
                    with zf.open("data.npy", "w", force_zip64=True) as out:
                        header = io.BytesIO()
                        np.lib.format.write_array_header_1_0(
                            header, {"descr": "<f8", "fortran_order": False, "shape": (self.rows, self.ncol)})
                        out.write(header.getvalue())
                        for blk in self._blocks():
                            out.write(blk.tobytes())
                    zf.writestr("columns.npy", _npy_bytes(np.array(self.columns)))
                    zf.writestr("x_final.npy", _npy_bytes(np.asarray(x_final, dtype=float)))
                    zf.writestr("log_stride.npy", _npy_bytes(np.array(self.stride)))
            files.append("trajectory.npz")
            if self.csv:
                with self.folder.open("trajectory.csv", "w") as fh:
                    fh.write(",".join(self.columns) + "\n")
                    for blk in self._blocks():
                        np.savetxt(fh, blk, delimiter=",", fmt="%.10g")
                files.append("trajectory.csv")
        finally:
            with contextlib.suppress(OSError):
                os.unlink(self.raw_path)
        return files

    def discard(self):
        with contextlib.suppress(OSError):
            self.raw.close()
        with contextlib.suppress(OSError):
            os.unlink(self.raw_path)
