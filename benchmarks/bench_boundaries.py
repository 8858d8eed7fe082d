"""Stability boundaries over the Fig. 5 window: the two-parameter curves against the
speed-row bands, side by side in one process on the committed Fig. 5 grids of the passive
legs; printed wall times, their ratio and the stable areas each gives, not a test.

* ``curves``: bipedmj.analysis.curves.curves_from_sweep, the flip and fold curves continued
  in (v0, phi0) over the grid's window (one core), and the polygon's area;
* ``rows``: bipedmj.analysis.boundaries.bands_from_sweep, each speed row's band continued in
  phi0 to its edges (the earlier method), and its area (band widths x the row spacing).

    python benchmarks/bench_boundaries.py [--data renders/data]
"""

from __future__ import annotations

import argparse
import os
import time

from bipedmj.analysis.boundaries import band_area, bands_from_sweep
from bipedmj.analysis.curves import curves_from_sweep, stable_area
from bipedmj.sweep.dataset import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "..", "renders",
                                                   "data"))
    args = ap.parse_args()
    print(f"load {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores")
    for leg in ("slip", "segmented"):
        ds = load(os.path.join(args.data, f"fig5-{leg}.nc"))
        window = ((float(ds.v0.min()), float(ds.v0.max())),
                  (float(ds.phi0_deg.min()), float(ds.phi0_deg.max())))
        curves_from_sweep(ds)  # compile the kernels outside the clocks
        t0 = time.perf_counter()
        cs = curves_from_sweep(ds)
        t_curves = time.perf_counter() - t0
        area_curves = stable_area(cs, *window)
        t0 = time.perf_counter()
        bands = bands_from_sweep(ds)
        t_rows = time.perf_counter() - t0
        area_rows = band_area(bands, float(ds.v0[1] - ds.v0[0]))
        print(f"{leg:<10} curves {t_curves:6.1f} s (area {area_curves:.4f} m/s x deg, "
              f"{sum(len(c.points) for c in cs.values())} points)  rows {t_rows:6.1f} s "
              f"(area {area_rows:.4f}, {len(bands)} bands)  ratio rows/curves "
              f"{t_rows / t_curves:.1f}")


if __name__ == "__main__":
    main()
