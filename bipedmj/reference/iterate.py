"""Forward iteration of the reference map, compiled, with the rules of :mod:`bipedmj.convergence`.

The entry points are specialised per model at compile time (:data:`STRIDE`,
:data:`SIMULATE`): with ``model`` a constant, LLVM inlines the stance and removes the other
legs' branches from the right-hand side; a SLIP stride costs half as much as through the
generic kernel with a run-time model code.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..convergence import CONVERGED, CYCLE, is_zero_stride, speed_direction, verdict
from ..laws.packed import MUSCLE, SEGMENTED, SLIP
from ..section import (
    OK,
    PERIODIC,
    R_CONVERGED,
    R_CYCLE,
    R_STRIDE_COUNT,
    R_TIME_SPAN,
    R_ZERO_STRIDE,
    RUNNING,
    STUMBLED,
)
from .dop853 import new_work
from .layout import N_OUT, O_LIFTED, O_REASON, O_T_FLIGHT, O_T_STANCE, O_VX, O_VY
from .stride import stride


@nb.njit(cache=True)
def simulate(model, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol,
             td):
    """Iterate the return map from (vx0, vy0) (units of v_s, time unit r0/v_s).

    Stops at a converged period-1 orbit (PERIODIC), a period-k cycle with 2 <= k <= max_period
    (RUNNING, period k), a failure, or when the dimensionless time t_max or max_strides is
    reached (RUNNING, period 0). ``td`` (max_strides+1 x 5) receives (t, v, delta) of every
    touchdown (v in units of v_s) and the stance and flight times of the stride that ended
    there. Returns (outcome, reason, strides, period, the failing stride's stance time,
    whether it lifted off).
    """
    out = np.zeros(N_OUT)
    traj = np.zeros((0, 7))
    work = new_work()
    td[0, 0] = 0.0
    td[0, 1], td[0, 2] = speed_direction(vx0, vy0)
    t = 0.0
    vx, vy = vx0, vy0
    prev_step = -1.0
    for k in range(max_strides):
        code = stride(model, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)
        if code != OK:
            return code, int(out[O_REASON]), k, 0, out[O_T_STANCE], out[O_LIFTED]
        duration = out[O_T_STANCE] + out[O_T_FLIGHT]
        if is_zero_stride(duration, 1.0):
            return STUMBLED, R_ZERO_STRIDE, k, 0, out[O_T_STANCE], out[O_LIFTED]
        t += duration
        vx, vy = out[O_VX], out[O_VY]
        td[k + 1, 0] = t
        td[k + 1, 1], td[k + 1, 2] = speed_direction(vx, vy)
        td[k + 1, 3], td[k + 1, 4] = out[O_T_STANCE], out[O_T_FLIGHT]
        v, period, prev_step = verdict(td, k + 1, tol, max_period, prev_step)
        if v == CONVERGED:
            return PERIODIC, R_CONVERGED, k + 1, 1, 0.0, 0.0
        if v == CYCLE:
            return RUNNING, R_CYCLE, k + 1, period, 0.0, 0.0
        if t >= t_max:
            return RUNNING, R_TIME_SPAN, k + 1, 0, 0.0, 0.0
    return RUNNING, R_STRIDE_COUNT, max_strides, 0, 0.0, 0.0


@nb.njit(cache=True)
def _stride_slip(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    return stride(SLIP, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)


@nb.njit(cache=True)
def _stride_segmented(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    return stride(SEGMENTED, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)


@nb.njit(cache=True)
def _stride_muscle(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    return stride(MUSCLE, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)


@nb.njit(cache=True)
def _simulate_slip(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol, td):
    return simulate(SLIP, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol,
                    atol, td)


@nb.njit(cache=True)
def _simulate_segmented(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol,
                        td):
    return simulate(SEGMENTED, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol,
                    atol, td)


@nb.njit(cache=True)
def _simulate_muscle(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol,
                     td):
    return simulate(MUSCLE, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol,
                    atol, td)


#: stride(p, vs, vx, vy, phi0, rtol, atol, out, traj, work) by model code
STRIDE = (_stride_slip, _stride_segmented, _stride_muscle)
#: simulate(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol, td)
SIMULATE = (_simulate_slip, _simulate_segmented, _simulate_muscle)
