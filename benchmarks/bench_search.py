"""The fixed-point search's default calls on the Fig. 5 fixed-point grids (the reproduction's
fp-slip, fp-segmented: v0 2-12 m/s x phi0 2-40 deg; fp-muscle: v0 2-10 x phi0 10-30 deg),
this revision against an earlier one imported side by side (benchmarks/legacy.py), in
alternating rounds in one process. Prints wall times (medians over the rounds), their
ratio, the fixed points each finds and the load; not a test.

    python benchmarks/bench_search.py [--rev c609ebb] [--rounds 3] [--every 8]
        [--models slip,segmented,muscle]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

GRIDS = {"slip": (np.linspace(2, 12, 41), np.linspace(2, 40, 41)),
         "segmented": (np.linspace(2, 12, 41), np.linspace(2, 40, 41)),
         "muscle": (np.linspace(2, 10, 5), np.linspace(10, 30, 5))}


def _points(model: str, every: int) -> list[tuple[float, float]]:
    v, p = GRIDS[model]
    step = 1 if model == "muscle" else every
    return [(float(a), float(b)) for a in v[::step] for b in p[::step]]


def _run(pkg, model: str, points) -> tuple[float, int]:
    params = pkg.params_for(model)
    t = time.perf_counter()
    n = sum(len(pkg.fixed_points(params, v0, math.radians(phi))) for v0, phi in points)
    return time.perf_counter() - t, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="c609ebb", help="the earlier revision (default c609ebb)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--every", type=int, default=8,
                    help="the passive legs' grids sampled at every n-th value per axis")
    ap.add_argument("--models", default=",".join(GRIDS), help="comma-separated (default all)")
    args = ap.parse_args()
    from legacy import legacy_package

    import bipedmj

    old = legacy_package(args.rev)
    print(f"load {os.getloadavg()[0]:.2f} before, {os.cpu_count()} cores; this revision vs "
          f"{args.rev}, {args.rounds} alternating rounds, medians")
    for model in args.models.split(","):
        points = _points(model, args.every)
        for pkg in (bipedmj, old):  # compile or load the kernels outside the clocks
            pkg.fixed_points(pkg.params_for(model), 5.0, math.radians(20.0))
        new_t, old_t = [], []
        for _ in range(args.rounds):
            t, n_new = _run(bipedmj, model, points)
            new_t.append(t)
            t, n_old = _run(old, model, points)
            old_t.append(t)
        a, b = statistics.median(new_t), statistics.median(old_t)
        print(f"{model:<10} {len(points):4d} calls  now {a:7.2f} s ({n_new} fixed points)  "
              f"{args.rev} {b:7.2f} s ({n_old})  ratio now/{args.rev} {a / b:.2f}")
    print(f"load {os.getloadavg()[0]:.2f} after")


if __name__ == "__main__":
    main()
