"""Compile the kernels a reproduction uses beside its studies, as many at once as it has
workers.

A fresh install compiles each leg's kernels in each engine once (the stderr notices, 10-20 s
each). The studies would meet them one at a time, each compiled on one core in the parent
process before its sweep's workers start, so a first reproduction spent most of its time
compiling on one core. Here every (leg, engine) whose kernels are not on disk yet is
compiled in a process of its own, into numba's on-disk cache, in the order the studies first
use them; a study runs as soon as its kernels are there (loaded in a fraction of a second),
while the others still compile, so the two cores are kept busy. A warm install starts no
process.
"""

from __future__ import annotations

import math
import sys
import time

from .. import legs
from ..engines import REFERENCE
from ..sweep.pool import STOPPED_CHECK, Pool


def _is_cached(model: str, engine: str) -> bool:
    leg = legs.get(model)
    if engine == REFERENCE:
        from ..reference.kernels import kernels

        return kernels(leg.name, leg.reference).is_cached()
    from ..engine.kernels import is_cached

    return is_cached(leg.name, leg.engine)


def pending(pairs) -> list[tuple[str, str]]:
    """The (leg, engine) pairs of ``pairs`` whose kernels a run would compile, in their
    order."""
    return [(m, e) for m, e in pairs if not _is_cached(m, e)]


def schedule(pairs) -> list[tuple[str, str]]:
    """The (leg, engine) pairs in the order the studies first use them, but with the other
    engine's slowest to compile (a leg with a delay line) second: the first two compile side
    by side, and two kernels of one engine would both compile that engine's shared helpers
    (the six of a quick run from an empty cache on 2 workers: 72.3 s of CPU, 41.2 s, against
    78.8 s of CPU, 44.7 s, with the second reference kernels second)."""
    pairs = list(pairs)
    others = [p for p in pairs[1:] if p[1] != pairs[0][1]]
    if not others:
        return pairs
    second = max(others, key=lambda p: legs.get(p[0]).reference.memory.dense)
    return [pairs[0], second] + [p for p in pairs[1:] if p != second]


def compile_kernels(job: tuple[str, str]) -> str:
    """Make (load or compile) every entry point of a leg in an engine, by using them once on
    the leg's stable gait: a return map call, a stride, a short forward iteration where the
    engine compiles one."""
    from ..maps import make_map

    model, engine = job
    leg = legs.get(model)
    v, phi0, delta = leg.gait
    m = make_map(leg.params(), math.radians(phi0), engine=engine, v_scale=v)
    m(v, math.radians(delta))
    m.step(v, math.radians(delta))
    if hasattr(m, "iterate"):  # an engine with a compiled loop of its own
        m.iterate(v, math.radians(delta), time=0.5, strides=3, tol=1e-9, max_period=2)
    return f"{model} {engine}"


def _worker_init() -> None:  # pragma: no cover - in workers
    """A compile worker prints no notice of its own (the run has announced them all at once,
    before any progress bar); like every pool worker it dies with the run."""
    from .._numba_cache import NOTICES

    NOTICES["quiet"] = True


def _compile(job: tuple[str, str]) -> str:
    """compile_kernels on a worker; an error names the kernels."""
    try:
        return compile_kernels(job)
    except Exception as e:
        e.add_note(f"(compiling the {job[0]} {job[1]} kernels)")
        raise


class Warming:
    """The pending kernels of a run compiling on background workers while the run goes on:
    :meth:`ready` says (without waiting) whether a (leg, engine) pair may be used, :meth:`wait`
    waits for it. Its workers are those of the sweeps' pool (a dead one is retried, then
    named; they die with this process) and are forked here, in the caller's thread; a pair
    this run does not compile is always ready. :meth:`close` ends them (a stopped run)."""

    def __init__(self, jobs: list[tuple[str, str]], workers: int) -> None:
        self.jobs = list(jobs)
        self._pending = set(self.jobs)
        self._t0 = time.perf_counter()
        self.seconds = math.nan  #: from the start until the last kernels were on disk
        self._pool = Pool(_compile, self.jobs, workers=max(1, min(workers, len(jobs))),
                          initializer=_worker_init,
                          describe=lambda j: f"compiling the {j[0]} {j[1]} kernels")
        sys.stderr.write(f"bipedmj: compiling the {', '.join(f'{m} {e}' for m, e in jobs)} "
                         "kernels beside the studies, once per install\n")
        sys.stderr.flush()
        self._collect(0.0)  # the workers start now

    def _collect(self, timeout: float) -> None:
        if self._pending:
            for key, _ in self._pool.step(timeout):
                self._pending.discard(self.jobs[key])
            self._pool.check()
        if not self._pending and not math.isfinite(self.seconds):
            self.seconds = time.perf_counter() - self._t0
            self._pool.close()

    def ready(self, model: str, engine: str) -> bool:
        self._collect(0.0)
        return (model, engine) not in self._pending

    def wait(self, model: str | None = None, engine: str | None = None) -> None:
        """Until the pair's kernels are on disk (no pair: all of them)."""
        def waiting() -> bool:
            return bool(self._pending) if model is None else (model, engine) in self._pending

        while waiting():
            self._collect(STOPPED_CHECK)

    def close(self) -> None:
        self._pool.close()


def prewarm(pairs, workers: int) -> Warming | None:
    """Start compiling the pending kernels of the (leg, engine) ``pairs`` (in the order the
    studies use them) on up to ``workers`` background processes (:func:`schedule`); None on
    a warm install or with one worker (the studies then compile as they go)."""
    jobs = schedule(pending(pairs))
    if len(jobs) < 2 or workers < 2:
        return None
    return Warming(jobs, workers)
