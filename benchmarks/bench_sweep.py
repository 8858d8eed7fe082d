"""Sweep throughput (grid points/s, reference engine) per model, and parallel efficiency.

Prints numbers; not a timed test. Run: python benchmarks/bench_sweep.py [--n 61] [--time 100]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

from bipedmj import params_for
from bipedmj.sweep import SweepSpec, run_sweep


def _run(spec: SweepSpec, workers: int) -> float:
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        run_sweep(spec, os.path.join(d, "b.nc"), workers=workers, progress=False)
        return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=61, help="grid points per axis (default 61)")
    ap.add_argument("--time", type=float, default=100.0, help="time span per point (s)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    v = tuple(np.linspace(1.0, 12.0, a.n))
    p = tuple(np.linspace(0.0, 45.0, a.n))
    # load the compiled kernels once, outside the timings
    for m in ("slip", "segmented", "muscle"):
        _run(SweepSpec(params=params_for(m), v0=(5.0,), phi0_deg=(20.0,), time=1.0), 1)
    print(f"grid {a.n} x {a.n} = {a.n * a.n} points, v0 1-12 m/s, phi0 0-45 deg, "
          f"{a.time:g} s per point, {os.cpu_count()} cores")
    print(f"{'model':<10} {'1 worker (s)':>13} {'pts/s':>9} {f'{a.workers} workers (s)':>14} "
          f"{'pts/s':>9} {'speed-up':>9} {'efficiency':>10}")
    total = 0.0
    for m in ("slip", "segmented", "muscle"):
        spec = SweepSpec(params=params_for(m), v0=v, phi0_deg=p, time=a.time)
        t1 = _run(spec, 1)
        tn = _run(spec, a.workers)
        total += tn
        s = t1 / tn
        print(f"{m:<10} {t1:13.2f} {spec.size / t1:9.0f} {tn:14.2f} {spec.size / tn:9.0f} "
              f"{s:9.2f} {s / a.workers:10.2f}")
    print(f"all three models on {a.workers} workers: {total:.1f} s at 61 x 61")
    # a CPU-bound sweep (fixed points, ~10-20 ms per point) where the fixed costs of a sweep
    # (pool start, netCDF write; ~0.3 s) do not hide the parallel efficiency
    n = 21
    spec = SweepSpec(params=params_for("segmented"), v0=tuple(np.linspace(2, 8, n)),
                     phi0_deg=tuple(np.linspace(5, 35, n)), time=a.time, fixed_points=True)
    t1, tn = _run(spec, 1), _run(spec, a.workers)
    print(f"segmented --fixed-points {n} x {n}: 1 worker {t1:.2f} s ({spec.size / t1:.0f} pts/s), "
          f"{a.workers} workers {tn:.2f} s, efficiency {t1 / tn / a.workers:.2f}")
    print(f"load average after the runs: {os.getloadavg()[0]:.2f} "
          "(other processes on the machine lower the measured efficiency)")


if __name__ == "__main__":
    main()
