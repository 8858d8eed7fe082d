"""One stride per leg, the kernels specialised per leg against the leg-generic kernels that
branched on a model code (revision LEGACY, imported next to the current package as
``bipedmj_legacy``), side by side in one process: printed medians and ratios, not a test.

For each leg and engine: the Python call of the return map (``rmap(v, delta)``: what root
searches and sweeps pay), its result's difference between the two (0: bit-identical), and
the machine's load.

    python benchmarks/bench_legs.py [--repeat 9] [--legacy REV] [--engine E] [--case C] [--step]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

from legacy import legacy_package

DEG = math.pi / 180
ENGINES = ("reference", "mujoco")
#: the last revision whose kernels branched on a model code
LEGACY = "53bc8f8"
#: name: (model, preset, phi0, v, delta): touchdown states on (or next to) periodic orbits
CASES = {
    "slip": ("slip", None, 22 * DEG, 5.0, 6.686809 * DEG),
    "segmented": ("segmented", None, 22 * DEG, 5.0, 16.818594 * DEG),
    "muscle run": ("muscle", None, 7.5 * DEG, 6.045209, 5.244289 * DEG),
    "muscle hop": ("muscle", "geyer2003", 0.0, 1.7828, 90 * DEG),
}


def _medians(fns, n: int, repeat: int) -> list[float]:
    """Median time per call of each function, the functions timed in turn within every
    repeat (so a change of the machine's load reaches both alike)."""
    for fn in fns:
        fn()
    ts = [[] for _ in fns]
    for _ in range(repeat):
        for fn, t_fn in zip(fns, ts):
            t = time.perf_counter()
            for _ in range(n):
                fn()
            t_fn.append((time.perf_counter() - t) / n)
    return [statistics.median(t) for t in ts]


def _maps(pkg, model, preset, phi0, v, engine):
    params = pkg.params_for(model, preset) if preset else pkg.params_for(model)
    return pkg.make_map(params, phi0, engine=engine, v_scale=v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--legacy", default=LEGACY, help=f"revision of the old kernels ({LEGACY})")
    ap.add_argument("--engine", choices=ENGINES, action="append",
                    help="only this engine (repeatable; default both)")
    ap.add_argument("--case", choices=tuple(CASES), action="append",
                    help="only this case (repeatable; default all)")
    ap.add_argument("--step", action="store_true",
                    help="time the map's step(v, delta) (a Stride, its start validated) "
                         "instead of the call rmap(v, delta)")
    a = ap.parse_args()
    engines = tuple(a.engine or ENGINES)
    import bipedmj

    old = legacy_package(a.legacy)
    print(f"bipedmj_legacy {a.legacy}; load {os.getloadavg()[0]:.2f}; medians of {a.repeat}; "
          f"2 cores")
    print(f"{'leg':<12} {'engine':<10} {'legacy us':>10} {'now us':>9} {'legacy/now':>10} "
          f"{'|d delta| rad':>13}")
    for name, (model, preset, phi0, v, d) in CASES.items():
        if a.case and name not in a.case:
            continue
        for engine in engines:
            new_map = _maps(bipedmj, model, preset, phi0, v, engine)
            old_map = _maps(old, model, preset, phi0, v, engine)
            n = 2000 if engine == "reference" and model != "muscle" else 20
            if a.step:
                fns = (lambda m=old_map: m.step(v, d), lambda m=new_map: m.step(v, d))
            else:
                fns = (lambda m=old_map: m(v, d), lambda m=new_map: m(v, d))
            t_old, t_new = _medians(fns, n, a.repeat)
            diff = abs(new_map(v, d)[2] - old_map(v, d)[2])
            print(f"{name:<12} {engine:<10} {t_old * 1e6:10.2f} {t_new * 1e6:9.2f} "
                  f"{t_old / t_new:10.2f} {diff:13.1e}")
    print(f"load at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
