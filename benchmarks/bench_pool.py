"""What the sweep's fault handling costs: the supervised pool beside multiprocessing.Pool, and a
checksummed, fsync'ed checkpoint chunk beside a plain np.savez, side by side in one process.

The supervised pool (bipedmj.sweep.pool) hands one chunk at a time to each worker over its
own pipe and waits on the workers' process handles too, so that a dead worker is seen at
once; multiprocessing.Pool (the executor it replaced) waits for ever on a dead worker's
result. Both run the same chunks of the same sweep (the Fig. 5 grid of the SLIP and the
segmented leg, 100 s per point: cheap points, so per-chunk overheads show). Prints numbers
and ratios; not a timed test. Run: python benchmarks/bench_pool.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import functools
import multiprocessing as mp
import os
import statistics
import tempfile
import time

import numpy as np

from bipedmj import params_for
from bipedmj.sweep import SweepSpec
from bipedmj.sweep.checkpoint import Checkpoint
from bipedmj.sweep.executors import _worker_init, chunks_of, default_chunk_size, warm_up
from bipedmj.sweep.point import run_chunk
from bipedmj.sweep.pool import imap_unordered


def _supervised(spec, chunks, workers):
    return list(imap_unordered(functools.partial(run_chunk, spec), chunks, workers=workers,
                               initializer=_worker_init, initargs=(spec, os.getpid())))


def _mp_pool(spec, chunks, workers):
    ctx = mp.get_context("fork")
    with ctx.Pool(workers, initializer=_worker_init, initargs=(spec, os.getpid())) as pool:
        return list(pool.imap_unordered(functools.partial(run_chunk, spec), chunks))


def _median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}; {os.cpu_count()} cores, "
          f"{a.workers} workers, medians of {a.repeat}")
    v, p = tuple(np.linspace(1.0, 12.0, 61)), tuple(np.linspace(0.0, 45.0, 61))
    print(f"{'sweep (61 x 61, 100 s)':<26} {'chunks':>6} {'mp.Pool (s)':>12} "
          f"{'supervised (s)':>15} {'ratio':>6}")
    for model in ("slip", "segmented"):
        spec = SweepSpec(params=params_for(model), v0=v, phi0_deg=p)
        warm_up(spec)
        for size in (default_chunk_size(spec.size, a.workers), 4):
            chunks = chunks_of(np.arange(spec.size), size)
            t_old = _median_time(lambda: _mp_pool(spec, chunks, a.workers), a.repeat)
            t_new = _median_time(lambda: _supervised(spec, chunks, a.workers), a.repeat)
            print(f"{model + f', chunk {size}':<26} {len(chunks):>6} {t_old:12.3f} "
                  f"{t_new:15.3f} {t_new / t_old:6.2f}")
    spec = SweepSpec(params=params_for("slip"), v0=v, phi0_deg=p)
    chunk = run_chunk(spec, np.arange(default_chunk_size(spec.size, a.workers)))
    with tempfile.TemporaryDirectory() as d:
        ck = Checkpoint(os.path.join(d, "s.nc"), spec)
        ck.create()
        plain = os.path.join(d, "plain.npz")
        t_plain = _median_time(lambda: np.savez(plain, **chunk), 20 * a.repeat)
        t_ck = _median_time(lambda: ck.save(chunk), 20 * a.repeat)
        t_load = _median_time(ck.load, 20 * a.repeat)
    print(f"one chunk of {len(chunk['index'])} points: np.savez {1e3 * t_plain:.2f} ms, "
          f"checksummed + fsync'ed save {1e3 * t_ck:.2f} ms ({t_ck / t_plain:.1f}x), "
          f"verified load {1e3 * t_load:.2f} ms")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
