"""Where a sweep's chunks run: in this process, on a local process pool, or on a Dask cluster.

Every executor yields finished chunks (dicts of arrays) in completion order and runs the same
deterministic code, so the dataset is bit for bit the same whichever ran it. Workers never
outlive the sweep: they ignore Ctrl-C (the parent handles it and terminates them), they die
with their parent (``prctl(PR_SET_PDEATHSIG)`` on Linux, a watchdog thread elsewhere), and a
stopped iteration terminates the pool at once.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import os
import signal
import sys
import threading
import time

import numpy as np

from ..errors import InputError
from .point import evaluate_point, run_chunk
from .spec import SweepSpec

log = logging.getLogger(__name__)

#: address schemes of a Dask scheduler
SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")
#: seconds to wait for a Dask scheduler before giving up
CONNECT_TIMEOUT = 10


def chunks_of(todo: np.ndarray, size: int) -> list[np.ndarray]:
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def default_chunk_size(n_todo: int, workers: int) -> int:
    """Large enough to amortise the per-task overhead (~1 ms), small enough to balance
    the load and to checkpoint often: ~8 chunks per worker, 4..256 points each."""
    per = math.ceil(n_todo / max(1, 8 * workers))
    return int(min(256, max(4, per)))


def check_scheduler(scheduler: str | None) -> None:
    if scheduler is None or scheduler == "local" or scheduler.startswith(SCHEMES):
        return
    raise InputError(f"--scheduler must be 'local' or an address like tcp://HOST:PORT, "
                     f"got {scheduler!r}")


def warm_up(spec: SweepSpec) -> None:
    """Load the cached compiled kernels in this process (inherited by forked workers)."""
    evaluate_point(spec.params, 5.0, 20.0, delta0=0.0, time=0.05, engine=spec.engine)


def die_with_parent(parent: int) -> None:
    """Make this process exit when ``parent`` (its parent's pid) dies, even by SIGKILL."""
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before prctl took effect
            os._exit(1)
        return

    def watch() -> None:  # pragma: no cover - non-Linux platforms
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="bipedmj-parent-watch").start()


def _worker_init(spec: SweepSpec, parent: int) -> None:  # pragma: no cover - in workers
    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (inherited)
    warm_up(spec)


def iter_serial(spec: SweepSpec, chunks):
    warm_up(spec)
    for c in chunks:
        yield run_chunk(spec, c)


def iter_pool(spec: SweepSpec, chunks, workers: int):
    """Chunks on a pool of forked worker processes (spawned where fork is unavailable)."""
    import multiprocessing as mp

    warm_up(spec)  # forked workers inherit the loaded kernels
    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    pool = ctx.Pool(processes=workers, initializer=_worker_init, initargs=(spec, os.getpid()))
    try:
        yield from pool.imap_unordered(functools.partial(run_chunk, spec), chunks)
        pool.close()
    finally:
        pool.terminate()  # at once when stopped early (an interrupt, an error): no stragglers
        pool.join()


def _die_with_nanny() -> None:  # pragma: no cover - runs in Dask workers
    """A LocalCluster worker exits with the process that started it (this sweep's)."""
    die_with_parent(os.getppid())


def iter_dask(spec: SweepSpec, chunks, scheduler: str, workers: int | None):
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None, silence_logs=50)
        client = Client(cluster)
        client.run(_die_with_nanny)
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as e:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler} "
                             f"within {CONNECT_TIMEOUT} s ({type(e).__name__})") from None
    try:
        futures = [client.submit(run_chunk, spec, c, pure=False) for c in chunks]
        try:
            for f in as_completed(futures):
                yield f.result()
        finally:
            client.cancel(futures)
    finally:
        client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


def executor(spec: SweepSpec, chunks, *, workers: int, scheduler: str | None):
    """The iterator of finished chunks for this run's executor."""
    if not chunks:
        return iter(())
    if scheduler is not None:
        log.info("running %d chunks on Dask (%s)", len(chunks), scheduler)
        return iter_dask(spec, chunks, scheduler, workers if scheduler == "local" else None)
    if workers == 1 or len(chunks) == 1:
        return iter_serial(spec, chunks)
    log.info("running %d chunks on %d worker processes", len(chunks), min(workers, len(chunks)))
    return iter_pool(spec, chunks, min(workers, len(chunks)))
