"""The muscle stride: the current reference kernel against the previous one, side by side in
one process (printed medians, not a test).

The previous kernel (DOP853 on the CE length, the natural piecewise CE velocity, a cubic
Hermite delay line, steps capped at 1 ms, rtol 1e-10) is taken from the git history
(revision LEGACY) as the package ``bipedmj_legacy``. Both are looped inside numba (no Python
dispatch). Errors are one-stride errors against the current kernel at rtol 1e-13 with steps
bounded at a sixteenth of the delay (it agrees with an independent scipy solution to 1e-11:
tests/test_reference.py): |dv|/v, |d delta| (rad), |d t_stance| (s).

    python benchmarks/bench_muscle.py [--repeat 9] [--legacy REV]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numba as nb
import numpy as np
from legacy import legacy_package

from bipedmj import MuscleParams
from bipedmj.legs import muscle as P
from bipedmj.reference import layout as L
from bipedmj.reference.buffer import new_buffer
from bipedmj.reference.kernels import kernels

#: the last revision with the previous muscle kernel
LEGACY = "baab6c7"
DEG = math.pi / 180
PRE = dict(stim0=0.3, feedback_gain=1.0, knee_ref_angle=math.radians(163.78),
           activation_time=0.01, delay=0.015)
#: name: (parameters, phi0, v, delta) -- touchdown states on (or next to) periodic orbits
CASES = {
    "default muscle, its orbit at 7.5 deg": (dict(), 7.5 * DEG, 6.045, 5.24 * DEG),
    "hop, Geyer 2003": (dict(knee_ref_angle=math.radians(110.0), stim0=0.01,
                             feedback_gain=2.64, activation_time=0.01, delay=0.015),
                        0.0, 1.7828, 90 * DEG),
    "run 7.5 deg, pre-activated": (PRE, 7.5 * DEG, 6.304, 6.97 * DEG),
}
#: the fields the previous parameter set had (its psi_ref given, not derived)
OLD_FIELDS = ("stim0", "feedback_gain", "activation_time", "delay")


def positional(kernel):
    """The current return map's entry with the previous kernel's positional signature, so
    both run through the same loop: ``work`` is the current entry's buffer
    (``buffer.new_buffer``, which holds vs, phi0 and the tolerances), ``p`` and ``out`` are
    views of it, and (vx, vy) is a unit vector (v = vs)."""
    @nb.njit
    def stride(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
        return kernel(work, vs, math.atan2(-vy, vx))[0]
    return stride


def _current(p, v, phi0, rtol):
    """(work, p, out) for the current kernel: its buffer and the views of it."""
    b = new_buffer(P.LEG.reference.memory.work_rows, p, (v, phi0, rtol, rtol))
    return b.buf, b.p, b.out


@nb.njit
def _loop(kernel, work, p, out, vs, vx, vy, phi0, rtol, n):
    traj = np.zeros((0, 7))
    acc = 0.0
    for _ in range(n):
        kernel(p, vs, vx, vy, phi0, rtol, rtol, out, traj, work)
        acc += out[0]
    return acc


def _stride(kernel, work, p, out, v, delta, phi0, rtol):
    code = kernel(p, v, math.cos(delta), -math.sin(delta), phi0, rtol, rtol, out,
                  np.zeros((0, 7)), work)
    vx, vy = out[L.O_VX] * v, out[L.O_VY] * v
    return code, math.hypot(vx, vy), math.atan2(-vy, vx), out[L.O_T_STANCE] * p[0] / v, \
        out[L.O_STEPS]


def _median(fn, n, repeat):
    fn(1)
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn(n)
        ts.append((time.perf_counter() - t) / n)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--legacy", default=LEGACY, help=f"revision of the old kernel ({LEGACY})")
    a = ap.parse_args()
    old = legacy_package(a.legacy)
    import bipedmj_legacy.laws.packed as OP
    import bipedmj_legacy.params as OPAR
    from bipedmj_legacy.reference.dop853 import new_work as old_work
    from bipedmj_legacy.reference.iterate import STRIDE as OLD_STRIDE

    new_k = positional(kernels(P.LEG.name, P.LEG.reference).map)
    old_k = OLD_STRIDE[OP.MUSCLE]
    rt = P.LEG.reference_rtol
    print(f"bipedmj_legacy {a.legacy} ({old.__file__}); load {os.getloadavg()[0]:.2f}; "
          f"medians of {a.repeat}")
    print(f"{'case':<30} {'kernel':<18} {'us/stride':>9} {'steps':>6} {'|dv|/v':>8} "
          f"{'|d delta|':>9} {'|d t_st|':>8}")
    for name, (kw, phi0, v, d) in CASES.items():
        params = MuscleParams(**kw)
        p = P.pack(params)
        _, po = OP.pack_params(OPAR.MuscleParams(
            knee_ref_angle=params.reference_knee_angle,
            **{k: getattr(params, k) for k in OLD_FIELDS}))
        fine = p.copy()
        fine[P.P_MAXSTEP] = p[P.P_DELAY] / 16
        ref = _stride(new_k, *_current(fine, v, phi0, 1e-13), v, d, phi0, 1e-13)
        vx, vy = math.cos(d), -math.sin(d)
        rows = [("previous, 1e-10", old_k, (old_work(), po, np.zeros(32)), 1e-10),
                (f"current, {rt:g}", new_k, _current(p, v, phi0, rt), rt),
                ("current, 1e-10", new_k, _current(p, v, phi0, 1e-10), 1e-10)]
        times = {}
        for label, k, arrays, rtol in rows:
            times[label] = _median(lambda n: _loop(k, *arrays, v, vx, vy, phi0, rtol, n), 20,
                                   a.repeat)
            r = _stride(k, *arrays, v, d, phi0, rtol)
            print(f"{name:<30} {label:<18} {times[label] * 1e6:9.1f} {r[4]:6.0f} "
                  f"{abs(r[1] - ref[1]) / ref[1]:8.1e} {abs(r[2] - ref[2]):9.1e} "
                  f"{abs(r[3] - ref[3]):8.1e}")
        print(f"{'':<30} previous / current at its default: "
              f"{times['previous, 1e-10'] / times[f'current, {rt:g}']:.2f}x")


if __name__ == "__main__":
    main()
