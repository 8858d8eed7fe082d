"""Forward iteration of the reference map, compiled, with the rules of :mod:`bipedmj.convergence`.

:func:`simulate` takes the leg's compiled functions; its entry point per leg, compiled only
for the legs used, is made by :mod:`.kernels`.
"""

from __future__ import annotations

from .._inner import inner
from ..convergence import CONVERGED, CYCLE, is_zero_stride, speed_direction, verdict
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
from .layout import O_LIFTED, O_REASON, O_T_FLIGHT, O_T_STANCE, O_VX, O_VY
from .stride import stride


@inner
def simulate(leg, p, vs, gait, stop, tol, td, scratch):
    """Iterate the return map of the leg ``leg`` from ``gait = (vx0, vy0, phi0)`` (units of
    v_s, time unit r0/v_s); ``stop = (t_max, max_strides, tol, max_period)``; ``tol =
    (rtol, atol)`` of the integrator.

    Stops at a converged period-1 orbit (PERIODIC), a period-k cycle with 2 <= k <= max_period
    (RUNNING, period k), a failure, or when the dimensionless time t_max or max_strides is
    reached (RUNNING, period 0). ``td`` (max_strides+1 x 5) receives (t, v, delta) of every
    touchdown (v in units of v_s) and the stance and flight times of the stride that ended
    there. Returns (outcome, reason, strides, period, the failing stride's stance time,
    whether it lifted off). ``scratch = (out, traj, work)``: the stride's result, an empty
    trajectory and its work arrays, from the caller (the loop allocates nothing, so it
    compiles without numba's reference counting).
    """
    vx0, vy0, phi0 = gait
    t_max, max_strides, conv_tol, max_period = stop
    out, traj, work = scratch
    td[0, 0] = 0.0
    td[0, 1], td[0, 2] = speed_direction(vx0, vy0)
    t = 0.0
    vx, vy = vx0, vy0
    prev_step = -1.0
    for k in range(max_strides):
        code = stride(leg, p, vs, (vx, vy, phi0), tol, out, traj, work)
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
        v, period, prev_step = verdict(td, k + 1, conv_tol, max_period, prev_step)
        if v == CONVERGED:
            return PERIODIC, R_CONVERGED, k + 1, 1, 0.0, 0.0
        if v == CYCLE:
            return RUNNING, R_CYCLE, k + 1, period, 0.0, 0.0
        if t >= t_max:
            return RUNNING, R_TIME_SPAN, k + 1, 0, 0.0, 0.0
    return RUNNING, R_STRIDE_COUNT, max_strides, 0, 0.0, 0.0
