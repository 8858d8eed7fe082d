"""Engine cost per stride and control-callback overhead (printed medians, not a test).

Usage: python benchmarks/bench_engine.py
"""

from __future__ import annotations

import math
import statistics
import time

import mujoco

from bipedmj import engine
from bipedmj.engine.callback import S_PHASE, STANCE, control_callback, point_context, python_callback
from bipedmj.params import MuscleParams, SegmentedParams, SlipParams

DEG = math.pi / 180
GAITS = {"slip": (SlipParams(), 22 * DEG, 5.0, 6.687 * DEG),
         "segmented": (SegmentedParams(), 22 * DEG, 5.0, 16.82 * DEG),
         "muscle": (MuscleParams(), 0.0, 1.78, 90 * DEG)}


def median_time(fn, repeat=7):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    print(f"timestep {engine.DEFAULT_TIMESTEP:g} s (meets the tolerances of tests/test_engine.py)")
    print(f"{'model':10s} {'s/stride':>9s} {'steps':>7s} {'us/step':>8s}")
    for name, (params, phi0, v, d) in GAITS.items():
        mm = engine.MujocoMap(params, phi0)
        mm.step(v, d)  # compile
        s = mm.step(v, d)
        steps = round((s.t_stance + s.t_flight) / mm.timestep)
        t = median_time(lambda: mm.step(v, d), repeat=5)
        print(f"{name:10s} {t:9.3f} {steps:7d} {1e6 * t / steps:8.2f}")

    print("\ncallback overhead: n mj_step in stance, median of 7 (ratio to bare mj_step)")
    n = 20000
    for name, (params, phi0, v, d) in GAITS.items():
        mm = engine.MujocoMap(params, phi0)
        m, dd = mm.model, mm.data

        def run(cb):
            mujoco.mj_resetData(m, dd)
            dd.qpos[1] = 10.0  # high above the ground: no contact, the leg force law runs
            dd.qpos[3] = 0.95 * params.touchdown_length if name == "slip" else 2.8
            mm.st[S_PHASE] = STANCE
            point_context(dd.qpos, dd.ctrl, mm.p, mm.st)
            if cb is None:
                mujoco.mj_step(m, dd, nstep=n)
            else:
                with control_callback(cb):
                    mujoco.mj_step(m, dd, nstep=n)

        py = python_callback(mm.p, mm.st, dd.qpos, dd.ctrl)
        run(mm._callback), run(py)
        bare = median_time(lambda: run(None))
        cf = median_time(lambda: run(mm._callback))
        pc = median_time(lambda: run(py))
        print(f"{name:10s} bare {1e6 * bare / n:6.2f} us  cfunc {1e6 * cf / n:6.2f} us "
              f"({cf / bare:4.2f}x)  python {1e6 * pc / n:6.2f} us ({pc / bare:4.2f}x)")
    mujoco.set_mjcb_control(None)


if __name__ == "__main__":
    main()
