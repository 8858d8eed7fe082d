"""A process pool that notices a dead worker at once: tasks on forked workers, retried.

``multiprocessing.Pool`` waits forever for the result of a worker that died (the OOM killer,
a crash inside a native library): its task is never finished and never failed. Here every
worker runs one task at a time on its own pipe, and the parent waits on the pipes *and* on
the workers' process sentinels, so a death is seen as soon as it happens and the parent knows
which task it took with it. That task is given to a fresh worker up to ``retries`` times;
then it is given up, the other tasks run on (their results are yielded as usual), and the
generator ends with a :class:`~bipedmj.errors.RunError` naming the task. An exception
raised by a task (a bug) is re-raised in the parent. Ctrl-C, SIGTERM or any error in the
parent ends every worker before the generator returns.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from multiprocessing.connection import wait
from typing import Any

from ..errors import RunError

log = logging.getLogger(__name__)

#: how often a task whose worker died is given to a new worker before the run stops
RETRIES = 2
#: seconds without any news from the workers after which they are checked for being stopped
STOPPED_CHECK = 10.0


def _describe_exit(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with status {code}"


#: the signals that stop a run (Ctrl-C, SIGTERM)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def deferred_stops():
    """Hold Ctrl-C and SIGTERM until the block is done, then deliver the first that came.

    For steps that must not be cut in two: forking a worker (a KeyboardInterrupt raised
    inside the fork's bookkeeping is swallowed there, and the run would go on), writing the
    output and removing its checkpoint. Python-level (a blocked signal mask would not do:
    another thread can take the signal). Outside the main thread, a no-op.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    old = {s: signal.signal(s, lambda signum, frame: pending.append(signum))
           for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if pending:
            signal.raise_signal(pending[0])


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


def _serve(conn, fn, initializer, initargs, parent) -> None:  # pragma: no cover - in workers
    # dies with the parent, SIGKILL included: a worker busy with a task when the parent was
    # killed would finish it and then wait for its next forever (its pipe's other end is
    # also held by the workers forked after it)
    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (inherited)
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
        self.proc = ctx.Process(target=_serve, args=(child, fn, initializer, initargs,
                                                     os.getpid()),
                                daemon=True, name="bipedmj-worker")
        try:
            with deferred_stops():
                self.proc.start()
        except OSError as e:  # no memory, no process slots, no file descriptors
            self.conn.close()
            raise RunError(f"cannot start a worker process: {e.strerror or e}") from None
        finally:
            child.close()
        self.job: tuple[int, Any] | None = None

    def give(self, key: int, task: Any) -> bool:
        """Hand over a task; False if the worker is gone (its pipe closed)."""
        self.job = (key, task)
        try:
            self.conn.send(self.job)
        except OSError:  # died after its last result: seen as a death with this job
            return False
        return True

    def kill(self) -> None:
        """End the worker at once: it holds nothing to save (the parent writes every
        result), and SIGKILL also ends a stopped (SIGSTOP) worker."""
        if self.proc.is_alive():
            self.proc.kill()

    def reap(self) -> None:
        self.proc.join()
        self.conn.close()


def _stopped(pid: int) -> bool:
    """Whether the process is stopped (SIGSTOP, a debugger): Linux only, else False."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] in ("T", "t")
    except (OSError, IndexError):
        return False


def _warn_stopped(pool: list[_Worker], warned: set[int]) -> None:
    """Say once of each worker that is stopped: the run is waiting for it, not hung."""
    for w in pool:
        if w.proc.pid not in warned and _stopped(w.proc.pid):
            warned.add(w.proc.pid)
            log.warning("worker process %d is stopped (SIGSTOP?); the run waits for it: "
                        "SIGCONT resumes it, Ctrl-C ends the run", w.proc.pid)


def _after_death(w: _Worker, deaths: collections.Counter, retries: int, describe,
                 queue: collections.deque, failed: list[str]) -> None:
    """The task of a worker that died: back to the front of the queue, or given up after
    ``retries`` retries (noted in ``failed``; the other tasks go on)."""
    key, task = w.job
    deaths[key] += 1
    why = _describe_exit(w.proc.exitcode)
    if deaths[key] > retries:
        failed.append(f"a worker process died ({why}) on each of {deaths[key]} tries at "
                      f"{describe(task)}")
        log.error("%s; the other tasks go on", failed[-1])
        return
    log.warning("a worker process died (%s) at %s; retrying it (%d of %d)", why,
                describe(task), deaths[key], retries)
    queue.appendleft((key, task))


class Pool:
    """``fn(task)`` for every task on up to ``workers`` forked processes, driven by its owner:
    each :meth:`step` hands the queued tasks to idle workers, waits up to ``timeout`` for
    news, and returns the (task index, result) pairs that came in; a worker that died gives
    its task to a new one up to ``retries`` times (then it is given up and named by
    :meth:`check`, the other tasks going on). An exception raised by a task is raised by
    :meth:`step`. Workers are forked only inside :meth:`step`, so from the owner's thread;
    :meth:`close` ends them all."""

    def __init__(self, fn: Callable[[Any], Any], tasks: Sequence[Any], *, workers: int,
                 initializer: Callable | None = None, initargs: tuple = (),
                 retries: int = RETRIES, describe: Callable[[Any], str] = repr) -> None:
        self._ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        self._fn, self._init, self._initargs = fn, initializer, initargs
        self.workers, self.retries, self.describe = workers, retries, describe
        self.queue = collections.deque(enumerate(tasks))
        self.deaths: collections.Counter[int] = collections.Counter()
        self.pool: list[_Worker] = []
        self.failed: list[str] = []
        self._warned: set[int] = set()

    @property
    def done(self) -> bool:
        """No task queued or running."""
        return not self.queue and all(w.job is None for w in self.pool)

    def step(self, timeout: float = STOPPED_CHECK) -> list[tuple[int, Any]]:
        busy = sum(w.job is not None for w in self.pool)
        while len(self.pool) < min(self.workers, busy + len(self.queue)):
            self.pool.append(_Worker(self._ctx, self._fn, self._init, self._initargs))
        for w in self.pool:
            if w.job is None and self.queue:
                w.give(*self.queue.popleft())  # a failed hand-over shows as the death below
        ready = set(wait([w.conn for w in self.pool] + [w.proc.sentinel for w in self.pool],
                         timeout=timeout))
        if not ready:
            if timeout >= STOPPED_CHECK:
                _warn_stopped(self.pool, self._warned)
            return []
        results = []
        for w in list(self.pool):
            if w.conn in ready or (w.proc.sentinel in ready and w.conn.poll()):
                try:
                    status, key, value = w.conn.recv()
                except (EOFError, OSError):  # died while sending: counted as a death
                    pass
                else:
                    w.job = None
                    if status == "error":
                        raise value
                    results.append((key, value))
                    continue
            if w.proc.sentinel in ready or not w.proc.is_alive():
                self.pool.remove(w)
                w.kill()
                w.reap()
                if w.job is not None:
                    _after_death(w, self.deaths, self.retries, self.describe, self.queue,
                                 self.failed)
        return results

    def check(self) -> None:
        """RunError naming the first task given up (its worker died on every try)."""
        if self.failed:
            more = f" (and {len(self.failed) - 1} more task(s))" if len(self.failed) > 1 else ""
            raise RunError(self.failed[0] + more)

    def close(self) -> None:
        for w in self.pool:  # every one first: a second Ctrl-C can't leave some running
            w.kill()
        for w in self.pool:
            w.reap()
        self.pool = []


def imap_unordered(fn: Callable[[Any], Any], tasks: Sequence[Any], *, workers: int,
                   initializer: Callable | None = None, initargs: tuple = (),
                   retries: int = RETRIES,
                   describe: Callable[[Any], str] = repr) -> Iterator[Any]:
    """``fn(task)`` for every task on ``workers`` forked processes, results as they finish
    (a :class:`Pool` driven to its end).

    ``describe(task)`` names a task in the error raised when its worker died more than
    ``retries`` times.
    """
    pool = Pool(fn, tasks, workers=workers, initializer=initializer, initargs=initargs,
                retries=retries, describe=describe)
    try:
        while not pool.done:
            for _, value in pool.step():
                yield value
        pool.check()
    finally:
        pool.close()


def call_all(calls: Sequence[tuple[Callable, tuple, dict, str]], *, workers: int) -> list:
    """``fn(*args, **kw)`` for each call ``(fn, args, kw, what)`` on the pool, the results in
    the calls' order. A call's exception is raised here with a note naming ``what``; a call
    whose worker died more than ``RETRIES`` times, a :class:`RunError` naming it."""
    out: list[Any] = [None] * len(calls)
    for i, result in imap_unordered(_call, list(enumerate(calls)), workers=workers,
                                    describe=lambda job: job[1][3]):
        out[i] = result
    return out


def _call(job):
    i, (fn, args, kw, what) = job
    try:
        return i, fn(*args, **kw)
    except Exception as e:
        e.add_note(f"(at {what})")
        raise
