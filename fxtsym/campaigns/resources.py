"""What a campaign may ask of the machine and of a scheduler, checked before anything is written.

* :func:`default_workers`: the cores this process may run on;
* :func:`max_workers`: the bound on ``--workers`` for the LocalCluster: :data:`WORKERS_PER_CORE` per core
  and one per :data:`WORKER_MEMORY_BYTES` of the memory available now (a worker imports NumPy, CasADi
  and the generated library: about 200 MB), whichever is smaller, at least 1;
* :func:`check_workers`: ``workers`` against that bound, an InputError naming the limit;
* :func:`check_scheduler_address`: ``tcp://HOST:PORT`` (or ``tls://``, or ``HOST:PORT``), an
  InputError naming the rule for anything else (``tcp://``, ``inproc://...``, a port out of range).
"""
from __future__ import annotations

import os
import re

from ..core.errors import InputError, excerpt

__all__ = ["default_workers", "max_workers", "check_workers", "check_scheduler_address", "WORKERS_PER_CORE",
           "WORKER_MEMORY_BYTES", "CONNECT_TIMEOUT_S"]

#: worker processes per core (one thread each; the flights are CPU-bound)
WORKERS_PER_CORE = 2
#: memory one worker needs
WORKER_MEMORY_BYTES = 256 << 20
#: seconds to wait for an existing scheduler to answer
CONNECT_TIMEOUT_S = 5

_HOST = r"(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.-]{0,251}[A-Za-z0-9])?)"
_ADDRESS = re.compile(rf"((?P<scheme>tcp|tls)://)?(?P<host>{_HOST}):(?P<port>[0-9]{{1,5}})")


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _available_memory() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def max_workers() -> tuple[int, str]:
    """(the bound on ``--workers``, what sets it, for the message)."""
    cores = default_workers()
    by_cores = WORKERS_PER_CORE * cores
    mem = _available_memory()
    if mem is None:
        return by_cores, f"{WORKERS_PER_CORE} per core on {cores} cores"
    by_mem = max(1, mem // WORKER_MEMORY_BYTES)
    if by_mem < by_cores:
        return by_mem, (f"one per {WORKER_MEMORY_BYTES >> 20} MB of the {mem / 2 ** 30:.1f} GB of memory available "
                        f"now")
    return by_cores, f"{WORKERS_PER_CORE} per core on {cores} cores"


def check_workers(workers) -> int | None:
    """``workers`` (None: the default) if it is a positive integer within :func:`max_workers`; else an InputError."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers={excerpt(workers)} breaks the rule: a positive integer")
    limit, why = max_workers()
    if workers > limit:
        raise InputError(f"--workers={workers} breaks the rule: at most {limit} worker processes on this machine "
                         f"({why})")
    return workers


def check_scheduler_address(address) -> str:
    """``address`` if it is the address of a Dask scheduler on a network (``tcp://HOST:PORT``, ``tls://HOST:PORT``
    or ``HOST:PORT``, port 1-65535); else an InputError naming the rule."""
    rule = "rule: the address of a running Dask scheduler, tcp://HOST:PORT (or tls://HOST:PORT), port 1-65535"
    if not isinstance(address, str) or not address:
        raise InputError(f"--scheduler {excerpt(address)} is empty or not text; {rule}")
    m = _ADDRESS.fullmatch(address)
    if m is None:
        raise InputError(f"--scheduler {excerpt(address)} does not parse; {rule}")
    if not 1 <= int(m.group("port")) <= 65535:
        raise InputError(f"--scheduler {excerpt(address)}: port {int(m.group('port'))} is out of range; {rule}")
    return address
