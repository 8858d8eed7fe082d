"""Cost of one return-map evaluation of the reference engine, against scipy.solve_ivp.

Prints medians over repeated runs, measured side by side in this process:
  * the compiled stride called from Python (ReferenceMap.__call__: what sweeps pay),
  * the same kernel looped inside numba (no Python dispatch),
  * a plain solve_ivp implementation of the same SLIP map (bipedmj.baseline, DOP853 and RK45,
    events, rtol 1e-10), and the speed ratio,
and the accuracy of both: |delta error| against a solve_ivp solution at rtol 1e-13.

    python benchmarks/bench_reference.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numba as nb
import numpy as np

from bipedmj import SegmentedParams, SlipParams
from bipedmj.baseline import baseline_stride
from bipedmj.legs import params_for
from bipedmj.reference import layout as L
from bipedmj.reference.buffer import new_buffer
from bipedmj.reference.map import ReferenceMap


@nb.njit
def _loop(kernel, buf, v, delta, n):
    """The map's compiled entry called n times from inside numba (on a buffer of its own)."""
    acc = 0.0
    for _ in range(n):
        acc += kernel(buf, v, delta)[1]
    return acc


def _median_time(fn, n, repeat):
    fn()  # warm up / compile
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t) / n)
    return statistics.median(ts)


CASES = {
    "slip": (SlipParams(), 5.0, 22.0, 6.686809),         # the stable SLIP orbit
    "segmented": (SegmentedParams(), 5.0, 22.0, 16.818594),
    "muscle": (params_for("muscle", "geyer2003"), 1.7828, 0.0, 90.0),  # the periodic hop
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    print(f"{'model':<10} {'python call':>12} {'numba loop':>12} {'steps':>6}")
    per = {}
    for name, (params, v0, phi_deg, d_deg) in CASES.items():
        phi0, d = math.radians(phi_deg), math.radians(d_deg)
        rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-10)
        n = 200 if name == "muscle" else 5000
        t_py = _median_time(lambda: [rmap(v0, d) for _ in range(n)], n, args.repeat)
        b = new_buffer(rmap.leg.reference.memory.work_rows, rmap.p, (v0, phi0, 1e-10, 1e-10))
        t_nb = _median_time(lambda: _loop(rmap._kernels.map, b.buf, v0, d, n), n, args.repeat)
        per[name] = t_py
        print(f"{name:<10} {t_py * 1e6:10.2f}us {t_nb * 1e6:10.2f}us {int(b.out[L.O_STEPS]):6d}")

    # side by side with solve_ivp at the same requested tolerance, SLIP
    params, v0, phi_deg, d_deg = CASES["slip"]
    phi0 = math.radians(phi_deg)
    deltas = np.radians([0.0, 6.686809, 15.0])
    exact = [baseline_stride(params, phi0, v0, d, rtol=1e-13, atol=1e-15).delta for d in deltas]
    rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-10)
    ours_err = max(abs(rmap(v0, d)[2] - e) for d, e in zip(deltas, exact))
    print("\nSLIP return map, rtol 1e-10, median per stride (3 touchdown states):")
    t_ours = _median_time(lambda: [rmap(v0, d) for d in deltas for _ in range(300)], 900, args.repeat)
    print(f"  bipedmj reference       {t_ours * 1e6:10.2f} us   max |delta err| {ours_err:.1e} rad")
    for method in ("DOP853", "RK45"):
        err = max(abs(baseline_stride(params, phi0, v0, d, rtol=1e-10, atol=1e-12,
                                      method=method).delta - e) for d, e in zip(deltas, exact))
        t_b = _median_time(lambda m=method: [baseline_stride(params, phi0, v0, d, rtol=1e-10,
                                                             atol=1e-12, method=m) for d in deltas],
                           3, args.repeat)
        print(f"  solve_ivp {method:<7}       {t_b * 1e6:10.2f} us   max |delta err| {err:.1e} rad"
              f"   ratio {t_b / t_ours:7.0f}x")


if __name__ == "__main__":
    main()
