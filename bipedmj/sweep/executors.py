"""Where a sweep's chunks run: in this process, on a local process pool, or on a Dask cluster.

Every executor is a generator of finished chunks (dicts of arrays) in completion order and runs the same
deterministic code, so the dataset is bit for bit the same whichever ran it. Workers never
outlive the sweep: they ignore Ctrl-C (the parent handles it and terminates them), they die
with their parent (``prctl(PR_SET_PDEATHSIG)`` on Linux, a watchdog thread elsewhere), a
stopped iteration terminates the pool at once, and a worker that dies is seen at once and its
chunk retried (:mod:`.pool`; on Dask, by the scheduler) before the sweep stops with a
:class:`~bipedmj.errors.RunError` naming the chunk's grid points.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
import math
import os

import numpy as np

from ..errors import InputError, RunError
from .point import evaluate_point, run_chunk
from .pool import die_with_parent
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
    """Refuse a ``--scheduler`` that is neither 'local' nor a Dask address (no connection)."""
    if scheduler is None or scheduler == "local":
        return
    if not scheduler.startswith(SCHEMES):
        raise InputError(f"--scheduler must be 'local' or an address like tcp://HOST:PORT, "
                         f"got {scheduler!r}")
    check_scheduler_address(scheduler)


def warm_up(spec: SweepSpec) -> None:
    """Load the cached compiled kernels in this process (inherited by forked workers)."""
    evaluate_point(spec.params, 5.0, 20.0, delta0=0.0, time=0.05, engine=spec.engine)


def _worker_init(spec: SweepSpec) -> None:  # pragma: no cover - in workers
    warm_up(spec)  # (the pool makes the worker die with this process, sets its signals)


def iter_serial(spec: SweepSpec, chunks):
    warm_up(spec)
    for c in chunks:
        yield run_chunk(spec, c)


def describe_chunk(spec: SweepSpec, indices) -> str:
    """A chunk's grid points as a user would find them again."""
    first, last = int(indices[0]), int(indices[-1])
    where = spec.describe_point(first)
    if len(indices) > 1:
        where += f" ... {spec.describe_point(last)}"
    return f"the chunk of {len(indices)} grid point(s) {where}"


def iter_pool(spec: SweepSpec, chunks, workers: int):
    """Chunks on forked worker processes (spawned where fork is unavailable); a worker that
    dies is noticed at once and its chunk retried (:mod:`.pool`)."""
    from .pool import imap_unordered

    warm_up(spec)  # forked workers inherit the loaded kernels
    yield from imap_unordered(functools.partial(_run_chunk, spec), chunks, workers=workers,
                              initializer=_worker_init, initargs=(spec,),
                              describe=functools.partial(describe_chunk, spec))


def _run_chunk(spec: SweepSpec, indices):  # pragma: no cover - in workers
    return run_chunk(spec, indices)  # looked up at call time (tests replace it)


def _die_with_nanny() -> None:  # pragma: no cover - runs in Dask workers
    """A LocalCluster worker exits with the process that started it (this sweep's)."""
    die_with_parent(os.getppid())


def check_scheduler_address(scheduler: str) -> None:
    """Refuse an address that can't name a Dask scheduler (InputError, one line)."""
    from distributed.comm import parse_address, parse_host_port

    try:
        scheme, loc = parse_address(scheduler)
        if scheme in ("tcp", "tls", "ws", "wss", "ucx"):
            host, port = parse_host_port(loc)
            if not host:
                raise ValueError("no host")
    except (ValueError, TypeError) as e:
        raise InputError(f"--scheduler {scheduler!r} is not a Dask scheduler address like "
                         f"tcp://HOST:PORT ({e})") from None


def _probe_scheduler(scheduler: str, timeout: float) -> str | None:
    """Ask ``scheduler`` who it is, within ``timeout`` seconds in all: its type ("Scheduler"),
    or None when nothing answers like a Dask server. ``Client(timeout=...)`` bounds only the
    connect: a server that accepts the connection but speaks another protocol (an HTTP
    server) keeps it waiting for ever."""
    import asyncio

    from distributed.comm import connect

    async def ask():
        comm = await connect(scheduler, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()

    try:
        answer = asyncio.run(asyncio.wait_for(ask(), timeout))
    except Exception:  # noqa: BLE001 - refused, closed, timed out, garbled: not a scheduler
        return None
    return answer.get("type") if isinstance(answer, dict) else None


def connect_client(scheduler: str):
    """A Dask client of the scheduler at ``scheduler``; InputError within about
    ``CONNECT_TIMEOUT`` seconds if no Dask scheduler answers there."""
    from dask.distributed import Client

    check_scheduler_address(scheduler)
    kind = _probe_scheduler(scheduler, CONNECT_TIMEOUT)
    if kind != "Scheduler":
        what = "nothing that speaks Dask" if kind is None else f"a Dask {kind}, not a scheduler"
        raise InputError(f"no Dask scheduler at {scheduler} ({what} answered within "
                         f"{CONNECT_TIMEOUT} s)")
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as e:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler} "
                         f"within {CONNECT_TIMEOUT} s ({type(e).__name__})") from None


def iter_dask(spec: SweepSpec, chunks, scheduler: str, workers: int | None):
    from dask.distributed import Client, LocalCluster, as_completed
    from distributed import KilledWorker

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None, silence_logs=50)
        client = Client(cluster)
        client.run(_die_with_nanny)
    else:
        client = connect_client(scheduler)
        with contextlib.suppress(Exception):
            if not client.scheduler_info().get("workers"):
                log.warning("the Dask scheduler at %s has no workers yet; the sweep waits for "
                            "them (Ctrl-C stops it, its checkpoints kept)", scheduler)
    try:
        futures = {client.submit(run_chunk, spec, c, pure=False): c for c in chunks}
        try:
            for f in as_completed(futures):
                try:
                    yield f.result()
                except KilledWorker as e:  # Dask retried the task on new workers already
                    raise RunError(f"Dask workers died on every try at "
                                   f"{describe_chunk(spec, futures[f])} ({e})") from None
                except (OSError, TimeoutError, asyncio.CancelledError) as e:  # not Ctrl-C
                    raise RunError(f"lost the Dask scheduler at {scheduler} while waiting for "
                                   f"{describe_chunk(spec, futures[f])} "
                                   f"({type(e).__name__})") from None
        finally:
            with contextlib.suppress(Exception):
                client.cancel(list(futures))
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


def executor(spec: SweepSpec, chunks, *, workers: int, scheduler: str | None):
    """The iterator of finished chunks for this run's executor."""
    if not chunks:  # a generator, as every other executor returns (it has .close())
        return (c for c in ())
    if scheduler is not None:
        log.info("running %d chunks on Dask (%s)", len(chunks), scheduler)
        return iter_dask(spec, chunks, scheduler, workers if scheduler == "local" else None)
    if workers == 1:  # in this process: a crash in native code ends the sweep
        return iter_serial(spec, chunks)
    log.info("running %d chunks on %d worker processes", len(chunks), min(workers, len(chunks)))
    return iter_pool(spec, chunks, min(workers, len(chunks)))
