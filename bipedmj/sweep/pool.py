"""A process pool that notices a dead worker at once: tasks on forked workers, retried.

``multiprocessing.Pool`` waits forever for the result of a worker that died (the OOM killer,
a crash inside a native library): its task is never finished and never failed. Here every
worker runs one task at a time on its own pipe, and the parent waits on the pipes *and* on
the workers' process sentinels, so a death is seen as soon as it happens and the parent knows
which task it took with it. That task is given to a fresh worker up to ``retries`` times;
then the run stops with a :class:`~bipedmj.errors.RunError` naming the task. An exception
raised by a task (a bug) is re-raised in the parent. Ctrl-C, SIGTERM or any error in the
parent ends every worker before the generator returns.
"""

from __future__ import annotations

import collections
import logging
import multiprocessing as mp
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from multiprocessing.connection import wait
from typing import Any

from ..errors import RunError

log = logging.getLogger(__name__)

#: how often a task whose worker died is given to a new worker before the run stops
RETRIES = 2
#: seconds a worker has to exit after SIGTERM before it is killed
TERMINATE_GRACE = 2.0


def _describe_exit(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with status {code}"


def _serve(conn, fn, initializer, initargs) -> None:  # pragma: no cover - in workers
    if initializer is not None:
        initializer(*initargs)
    while True:
        try:
            job = conn.recv()
        except EOFError:  # the parent is gone
            return
        if job is None:
            return
        key, task = job
        try:
            result = fn(task)
        except Exception as e:  # noqa: BLE001 - handed to the parent, which raises it
            conn.send(("error", key, e))
        else:
            conn.send(("ok", key, result))


class _Worker:
    def __init__(self, ctx, fn, initializer, initargs) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(child, fn, initializer, initargs),
                                daemon=True, name="bipedmj-worker")
        self.proc.start()
        child.close()
        self.job: tuple[int, Any] | None = None

    def give(self, key: int, task: Any) -> None:
        self.job = (key, task)
        self.conn.send(self.job)

    def stop(self) -> None:
        if self.proc.is_alive():
            self.proc.terminate()
        self.proc.join(TERMINATE_GRACE)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def imap_unordered(fn: Callable[[Any], Any], tasks: Sequence[Any], *, workers: int,
                   initializer: Callable | None = None, initargs: tuple = (),
                   retries: int = RETRIES,
                   describe: Callable[[Any], str] = repr) -> Iterator[Any]:
    """``fn(task)`` for every task on ``workers`` forked processes, results as they finish.

    ``describe(task)`` names a task in the error raised when its worker died more than
    ``retries`` times.
    """
    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    queue = collections.deque(enumerate(tasks))
    deaths: collections.Counter[int] = collections.Counter()
    pool: list[_Worker] = []
    try:
        while queue or any(w.job is not None for w in pool):
            busy = sum(w.job is not None for w in pool)
            while len(pool) < min(workers, busy + len(queue)):
                pool.append(_Worker(ctx, fn, initializer, initargs))
            for w in pool:
                if w.job is None and queue:
                    w.give(*queue.popleft())
            ready = set(wait([w.conn for w in pool] + [w.proc.sentinel for w in pool]))
            for w in list(pool):
                if w.conn in ready or (w.proc.sentinel in ready and w.conn.poll()):
                    try:
                        status, key, value = w.conn.recv()
                    except (EOFError, OSError):  # died while sending: counted as a death
                        pass
                    else:
                        w.job = None
                        if status == "error":
                            raise value
                        yield value
                        continue
                if w.proc.sentinel in ready or not w.proc.is_alive():
                    pool.remove(w)
                    w.proc.join()
                    if w.job is not None:
                        key, task = w.job
                        deaths[key] += 1
                        why = _describe_exit(w.proc.exitcode)
                        if deaths[key] > retries:
                            raise RunError(f"a worker process died ({why}) on each of "
                                           f"{deaths[key]} tries at {describe(task)}")
                        log.warning("a worker process died (%s) at %s; retrying it (%d of %d)",
                                    why, describe(task), deaths[key], retries)
                        queue.appendleft((key, task))
                    w.conn.close()
        for w in pool:
            w.conn.send(None)
    finally:
        for w in pool:
            w.stop()
