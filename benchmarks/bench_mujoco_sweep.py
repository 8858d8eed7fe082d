"""MuJoCo-engine sweeps on one worker, this revision against earlier ones imported side by
side (benchmarks/legacy.py), in alternating rounds in one process; printed wall times
(medians), their ratios, strides per second and the load. Not a test.

The grid is the issue's: ``sweep slip --v0 2:10:33 --phi0 10:40:61 --delta0 0 --engine
mujoco --workers 1`` (and the segmented leg's on the same grid); ``--n`` thins both axes.

    python benchmarks/bench_mujoco_sweep.py [--rev 53bc8f8] [--rounds 3] [--every 4]
        [--models slip,segmented]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np


def _grid(every: int):
    return tuple(np.linspace(2, 10, 33)[::every]), tuple(np.linspace(10, 40, 61)[::every])


def _run(pkg, model: str, grid) -> tuple[float, int]:
    from xarray import open_dataset

    spec = pkg.sweep.SweepSpec(params=pkg.params_for(model), v0=grid[0], phi0_deg=grid[1],
                               engine="mujoco", time=100.0)
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "s.nc")
        t = time.perf_counter()
        pkg.sweep.run_sweep(spec, out, workers=1, progress=False)
        dt = time.perf_counter() - t
        with open_dataset(out) as ds:
            strides = int(ds["strides"].values.sum())
    return dt, strides


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="53bc8f8", help="the earlier revision (default 53bc8f8)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--every", type=int, default=4, help="every n-th grid value per axis")
    ap.add_argument("--models", default="slip,segmented")
    args = ap.parse_args()
    import importlib

    from legacy import legacy_package

    import bipedmj
    import bipedmj.sweep

    legacy = legacy_package(args.rev)
    importlib.import_module(legacy.__name__ + ".sweep")
    pkgs = {"now": bipedmj, args.rev: legacy}
    grid = _grid(args.every)
    print(f"load {os.getloadavg()[0]:.2f} before, {os.cpu_count()} cores; grid "
          f"{len(grid[0])} x {len(grid[1])}, {args.rounds} alternating rounds, medians")
    for model in args.models.split(","):
        for pkg in pkgs.values():  # compile or load the kernels outside the clocks
            _run(pkg, model, ((5.0,), (20.0,)))
        times = {k: [] for k in pkgs}
        strides = {}
        for _ in range(args.rounds):
            for k, pkg in pkgs.items():
                dt, strides[k] = _run(pkg, model, grid)
                times[k].append(dt)
        med = {k: statistics.median(v) for k, v in times.items()}
        line = "  ".join(f"{k} {med[k]:6.2f} s ({strides[k]} strides, "
                         f"{1e3 * med[k] / max(strides[k], 1):.2f} ms each)" for k in pkgs)
        ratios = "  ".join(f"now/{k} {med['now'] / med[k]:.2f}" for k in pkgs if k != "now")
        print(f"{model:<10} {line}  {ratios}")
    print(f"load {os.getloadavg()[0]:.2f} after")


if __name__ == "__main__":
    main()
