"""Cost per stride of the MuJoCo engine, side by side in one process with the reference and
with the first-generation engine (printed medians, not a test).

The first-generation engine (semi-implicit Euler at 1e-5 s, a Python step loop) is taken
from the git history (revision LEGACY, the last one that had it), copied to a temporary
package ``bipedmj_legacy`` and imported next to the current one.

Usage: python benchmarks/bench_engine.py [--repeat 7] [--legacy REV | --no-legacy]
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import math
import os
import statistics
import time

from legacy import legacy_package

from bipedmj import ReferenceMap
from bipedmj.engine import MujocoMap
from bipedmj.legs import params_for
from bipedmj.legs.muscle import MuscleParams
from bipedmj.legs.segmented import SegmentedParams
from bipedmj.legs.slip import SlipParams

DEG = math.pi / 180
#: the last revision with the first-generation engine
LEGACY = "c00fa94"
CASES = {
    "slip": (SlipParams(), 22 * DEG, 5.0, 6.687 * DEG),
    "segmented": (SegmentedParams(), 22 * DEG, 5.0, 16.82 * DEG),
    "muscle hop (Geyer 2003)": (params_for("muscle", "geyer2003"), 0.0, 1.78, 90 * DEG),
    "muscle run (default, 7.5 deg)": (MuscleParams(), 7.5 * DEG, 6.045209, 5.244289 * DEG),
}


def median_time(fn, n: int, repeat: int) -> float:
    fn()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        ts.append((time.perf_counter() - t) / n)
    return statistics.median(ts)


def legacy_engine(rev: str):
    """The first-generation engine of revision ``rev`` (bipedmj_legacy.engine, .params)."""
    legacy_package(rev)
    return importlib.import_module("bipedmj_legacy.engine"), \
        importlib.import_module("bipedmj_legacy.params")


def legacy_params(par, params):
    """The old revision's parameter set equal to ``params``: its own fields only, the
    muscle's derived psi_ref given explicitly (the old one had no touchdown operating point)."""
    names = {f.name for f in dataclasses.fields(getattr(par, type(params).__name__))}
    values = {k: v for k, v in params.as_dict().items() if k in names}
    if "knee_ref_angle" in values:
        values["knee_ref_angle"] = params.reference_knee_angle
    return getattr(par, type(params).__name__)(**values)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--legacy", default=LEGACY, help=f"revision of the old engine ({LEGACY})")
    ap.add_argument("--no-legacy", action="store_true", help="skip the old engine (~2 min)")
    a = ap.parse_args()
    old = None if a.no_legacy else legacy_engine(a.legacy)
    print(f"load average {os.getloadavg()[0]:.2f}; medians of {a.repeat} runs per stride")
    print(f"{'case':<28} {'engine':>10} {'steps':>6} {'reference':>10} {'engine/ref':>10} "
          f"{'old engine':>11} {'old/new':>8}")
    for name, (params, phi0, v, d) in CASES.items():
        mm = MujocoMap(params, phi0, v_scale=v)
        rm = ReferenceMap(params, phi0, v_scale=v)
        t_new = median_time(lambda: mm(v, d), 20, a.repeat)
        steps = int(mm.out[12] + mm.out[13])  # stance + flight steps (layout O_NSTEP_*)
        t_ref = median_time(lambda: rm(v, d), 200, a.repeat)
        line = (f"{name:<28} {t_new * 1e3:8.2f}ms {steps:6d} {t_ref * 1e6:8.1f}us "
                f"{t_new / t_ref:9.0f}x")
        if old is not None:
            eng, par = old
            op = legacy_params(par, params)
            om = eng.MujocoMap(op, phi0, v_scale=v)
            t_old = median_time(lambda: om.step(v, d), 1, max(3, a.repeat // 2))
            line += f" {t_old * 1e3:9.1f}ms {t_old / t_new:7.0f}x"
        print(line)


if __name__ == "__main__":
    main()
