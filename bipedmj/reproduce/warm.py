"""Compile the kernels a reproduction uses before its studies, as many at once as it has
workers.

A fresh install compiles each leg's kernels in each engine once (the stderr notices, 20-30 s
each). The studies would meet them one at a time, each compiled on one core in the parent
process before its sweep's workers start, so a first reproduction spent most of its time
compiling on one core. Here every (leg, engine) whose kernels are not on disk yet is
compiled in a process of its own, into numba's on-disk cache, from which the studies then
load them in seconds. A warm install starts no process.
"""

from __future__ import annotations

import math

from .. import legs
from ..engines import REFERENCE
from ..sweep.pool import imap_unordered


def _is_cached(model: str, engine: str) -> bool:
    leg = legs.get(model)
    if engine == REFERENCE:
        from ..reference.kernels import kernels

        return kernels(leg.name, leg.reference).is_cached()
    from ..engine.kernels import is_cached

    return is_cached(leg.name, leg.engine)


def pending(models, engines) -> list[tuple[str, str]]:
    """The (leg, engine) pairs whose kernels a run would compile: the legs with a delay line
    (the slowest to compile) first."""
    jobs = [(m, e) for m in models for e in engines if not _is_cached(m, e)]
    return sorted(jobs, key=lambda j: not legs.get(j[0]).reference.memory.dense)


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


def prewarm(models, engines, workers: int) -> list[tuple[str, str]]:
    """Compile the pending kernels of ``models`` x ``engines`` in up to ``workers`` processes
    at once; returns the pairs compiled (none on a warm install or with one worker: the
    studies then compile as they go)."""
    jobs = pending(models, engines)
    if len(jobs) < 2 or workers < 2:
        return []
    # the sweeps' pool: a stopped or failed run kills its workers, a dead one is named
    for _ in imap_unordered(compile_kernels, jobs, workers=min(workers, len(jobs)),
                            describe=lambda j: f"compiling the {j[0]} {j[1]} kernels"):
        pass
    return jobs
