"""Imported by each worker of the campaign's LocalCluster when it starts (Dask ``preload``): the modules a
flight needs (CasADi, SymPy, NumPy, the simulator) load while the client is still generating code, not
at the first flight."""
from ..scenarios import loader as _loader          # noqa: F401
from ..sim import cbackend as _cbackend, engine as _engine, metrics as _metrics   # noqa: F401
from . import flight as _flight                     # noqa: F401
