"""The flights of a campaign on Dask: a LocalCluster started and closed here, or an existing scheduler.

* **LocalCluster** (the default): ``workers`` processes of one thread each on this machine, bound to
  127.0.0.1, no dashboard (the scheduler's HTTP server on a random loopback port), logs silenced,
  every scratch file in a private temporary folder removed at the end (nothing in the working
  folder).  The scheduler gives a task to a worker only when it is free
  (``worker-saturation`` = 1), so a worker that dies holds one flight, which is tried again on
  another worker up to :data:`ALLOWED_FAILURES` more times, then recorded as failed
  ("worker died ...").  The workers ignore SIGINT: Ctrl-C in a terminal reaches the client only.
* **an existing scheduler** (``tcp://HOST:8786``): the same tasks; the task function is
  :func:`fxtsym.campaigns.flight.fly` of the installed package, so the scheduler and the workers
  need fxtsym (with its ``campaign`` extra) and gcc installed.  Its own settings (retries) apply.

The variants' files reach every worker, also one that replaces a dead one, through the worker
plugin :class:`CampaignSetup`.  Results are fetched as they finish and handed to ``on_row`` in
the client (one writer), so a finished flight is on disk before the next one is awaited.
"""
from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import hashlib
import logging
import os
import shutil
import signal
import sys
import tempfile

from distributed import Client, KilledWorker, LocalCluster, WorkerPlugin, as_completed

from ..core import interrupt
from . import flight as F
from .resources import CONNECT_TIMEOUT_S, default_workers

__all__ = ["CampaignSetup", "Cluster", "cluster", "run_flights", "ALLOWED_FAILURES", "default_workers",
           "probe_scheduler"]

#: extra attempts of a flight whose worker died (LocalCluster)
ALLOWED_FAILURES = 2


class CampaignSetup(WorkerPlugin):
    """Installs the campaign's bundles on each worker (and on a worker started later); optionally makes
    the worker ignore SIGINT (a LocalCluster's workers share the terminal's process group)."""

    def __init__(self, bundles: dict, ignore_sigint: bool):
        self.bundles = bundles
        self.ignore_sigint = ignore_sigint
        h = hashlib.sha256("".join(sorted(bundles)).encode()).hexdigest()[:16]
        self.name = f"fxtsym-campaign-{h}"

    def setup(self, worker):
        if self.ignore_sigint:
            with contextlib.suppress(ValueError):          # not the main thread: nothing to do
                signal.signal(signal.SIGINT, signal.SIG_IGN)
        root = os.path.join(worker.local_directory, "fxtsym-campaign")
        for key, files in self.bundles.items():
            F.install_bundle(key, files, root)

    def teardown(self, worker):
        for key in self.bundles:
            F.remove_bundle(key)


async def _close_workers(cluster, timeout):
    await asyncio.gather(*(w.close(timeout=timeout) for w in list(cluster.workers.values())),
                         return_exceptions=True)


class Cluster:
    """A Client on an existing scheduler, or on a LocalCluster started here in a background thread (so that it
    starts, and its workers import what a flight needs (:mod:`.warm`), while the caller generates code).
    :meth:`client` waits for it; :meth:`close` (or the ``with`` block's end) closes what was started here."""

    def __init__(self, scheduler: str | None, workers: int | None):
        self.scheduler, self.workers = scheduler, workers
        self.local = None
        self._client = None
        self._scratch = None
        self._pool = None
        self._future = None
        if not scheduler:
            from concurrent.futures import ThreadPoolExecutor
            self._scratch = tempfile.mkdtemp(prefix="fxtsym-dask-")
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="fxtsym-cluster")
            self._future = self._pool.submit(self._start_local)

    def _start_local(self):
        import dask
        cfg = {"temporary-directory": self._scratch,
               "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
               "distributed.scheduler.worker-saturation": 1.0,
               "distributed.admin.system-monitor.gil.enabled": False}
        with dask.config.set(cfg):
            cl = LocalCluster(n_workers=self.workers or default_workers(), threads_per_worker=1, processes=True,
                              host="127.0.0.1", dashboard_address=None, worker_dashboard_address=None,
                              scheduler_kwargs={"dashboard_address": "127.0.0.1:0", "local_directory": self._scratch},
                              local_directory=self._scratch, silence_logs=logging.CRITICAL, memory_limit=0,
                              preload=["fxtsym.campaigns.warm"])
        self.local = cl
        client = Client(cl, set_as_default=False)
        client._fxtsym_local = cl                       # noqa: SLF001 (for a fast close after Ctrl-C)
        return client

    def client(self) -> Client:
        if self._client is None:
            if self._future is not None:
                try:
                    self._client = self._future.result()
                except Exception as exc:
                    from ..core.errors import FxtError
                    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:300]
                    raise FxtError(f"the Dask LocalCluster did not start ({type(exc).__name__}: {first}); a script "
                                   f"that calls run_campaign must do it under `if __name__ == \"__main__\":` (the "
                                   f"workers are spawned processes that import the script)") from None
            else:
                from ..core.errors import InputError, excerpt
                why = probe_scheduler(self.scheduler, CONNECT_TIMEOUT_S)
                if why is None:
                    try:
                        self._client = Client(self.scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
                    except Exception as exc:            # noqa: BLE001 (OSError, TimeoutError, ValueError, ...)
                        why = f"{type(exc).__name__}: {(str(exc).strip().splitlines() or [''])[0]}"
                if why is not None:
                    why = " ".join(why.split())[:200]
                    raise InputError(f"--scheduler {excerpt(self.scheduler)}: no Dask scheduler answers there ({why}; "
                                     f"waited at most {CONNECT_TIMEOUT_S} s); rule: the address of a running Dask "
                                     f"scheduler, e.g. tcp://HOST:8786") from None
        return self._client

    def close(self):
        with interrupt.deferred():
            client = self._client
            if client is None and self._future is not None:
                with contextlib.suppress(BaseException):
                    client = self._future.result()
            if client is not None:
                with contextlib.suppress(Exception):
                    client.close()
            if self.local is not None:
                with contextlib.suppress(Exception):
                    self.local.close()
            if self._pool is not None:
                self._pool.shutdown(wait=True)
            if self._scratch is not None:
                shutil.rmtree(self._scratch, ignore_errors=True)
            self._client = self._future = self._pool = self.local = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def probe_scheduler(address: str, timeout: float) -> str | None:
    """None if a Dask scheduler answers at ``address`` within ``timeout`` seconds (connection, handshake and its
    identity); else why not, in a few words.  A fresh event loop, closed at the end: nothing is left behind (a
    Client that fails to connect would try to close itself later, for seconds, with a traceback)."""
    import asyncio
    import socket

    from distributed.comm import connect
    from distributed.comm.addressing import get_address_host_port

    try:                                             # a refused connection is known at once (Dask would retry)
        host, port = get_address_host_port(address)
        socket.create_connection((host, port), timeout=timeout).close()
    except (OSError, ValueError) as exc:
        return f"{type(exc).__name__}: {exc.strerror if isinstance(exc, OSError) and exc.strerror else exc}"

    async def ask():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()

    async def within():
        return await asyncio.wait_for(ask(), timeout)

    try:
        ident = asyncio.run(within())
    except BaseException as exc:                     # noqa: BLE001 (anything a wrong peer makes the reader raise)
        if isinstance(exc, KeyboardInterrupt):
            raise
        if isinstance(exc, (asyncio.TimeoutError, TimeoutError)):
            return "timed out"
        return f"{type(exc).__name__}: {(str(exc).strip().splitlines() or [''])[0]}"
    if not isinstance(ident, dict) or ident.get("type") != "Scheduler":
        return "the peer is not a Dask scheduler"
    return None


def cluster(scheduler: str | None, workers: int | None) -> Cluster:
    """A :class:`Cluster` (a LocalCluster starts at once, in the background)."""
    return Cluster(scheduler, workers)


def _failed(reason: str) -> dict:
    return {"status": "failed", "failure_reason": reason[:1000]}


def run_flights(client, bundles: dict, tasks: list, on_row, *, progress=None, total=None, initial=0, fly=None,
                on_progress=None) -> dict:
    """Fly ``tasks`` ([(name, bundle key, task dict)]) on ``client``; ``on_row(name, outcome)`` for each
    as it finishes.  ``progress``: None = a bar when stderr is a terminal, True/False = on/off.
    ``fly`` replaces the task function (tests); ``on_progress(done, client)`` is called after each row.
    Returns {"flown", "failed"}.  KeyboardInterrupt (Ctrl-C) cancels what is not finished and re-raises."""
    from tqdm import tqdm
    fn = fly or F.fly
    local = getattr(client, "_fxtsym_local", None)
    plugin = CampaignSetup(bundles, ignore_sigint=local is not None)
    client.register_plugin(plugin)
    nonce = os.urandom(4).hex()
    futs, name_of = [], {}
    for name, key, task in tasks:
        fut = client.submit(fn, key, task, key=f"fxtsym-flight-{nonce}-{name}", pure=False)
        futs.append(fut)
        name_of[fut.key] = name
    bar = tqdm(total=total if total is not None else len(tasks), initial=initial, unit="flight", file=sys.stderr,
               dynamic_ncols=True, smoothing=0.1, disable=None if progress is None else not progress,
               desc="fxtsym campaign")
    stats = {"flown": 0, "failed": 0}
    try:
        for fut in as_completed(futs, loop=client.loop):
            name = name_of[fut.key]
            try:
                row = fut.result()
            except KilledWorker as exc:
                row = _failed(f"worker died while flying it ({type(exc).__name__}: {exc})")
            except (asyncio.CancelledError, concurrent.futures.CancelledError):
                row = _failed("cancelled by the scheduler")
            except Exception as exc:
                row = _failed(f"{type(exc).__name__}: {exc}")
            fut.release()
            with interrupt.deferred():              # a part is written whole, then Ctrl-C is honoured
                on_row(name, row)
            stats["flown"] += 1
            if row.get("status") != "ok":
                stats["failed"] += 1
                bar.write(f"fxtsym campaign: flight {name} failed: {row.get('failure_reason', '')[:300]}",
                          file=sys.stderr)
            bar.update(1)
            if stats["failed"]:
                bar.set_postfix(failed=stats["failed"], refresh=False)
            if on_progress is not None:
                on_progress(stats["flown"], client)
            if interrupt.requested():
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        with interrupt.deferred():
            with contextlib.suppress(Exception):
                client.cancel(futs, force=True)
            if local is not None:
                with contextlib.suppress(Exception):
                    local.sync(_close_workers, local, 0.5)
        raise
    finally:
        bar.close()
        with contextlib.suppress(Exception):
            if local is None:
                client.unregister_worker_plugin(plugin.name)
    return stats
