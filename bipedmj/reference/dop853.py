"""The Dormand-Prince 8(5,3) step of the reference stance, its dense output and interpolant.

The tableau (:mod:`.tableau`) and error norm are those of ``scipy.integrate.DOP853``; the step
is compiled with numba against the stance right-hand side (:func:`bipedmj.reference.rhs.rhs`).
The dense output is scipy's 7th-order interpolant (3 extra stages), used to locate events
inside a step.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._inner import inner
from . import tableau as _dc
from .layout import W_COLS, W_ROWS
from .rhs import rhs

_A = np.ascontiguousarray(_dc.A[:_dc.N_STAGES, :_dc.N_STAGES])
_B = np.ascontiguousarray(_dc.B)
_C = np.ascontiguousarray(_dc.C[:_dc.N_STAGES])
_E3 = np.ascontiguousarray(_dc.E3)
_E5 = np.ascontiguousarray(_dc.E5)
NS = _dc.N_STAGES  # 12
_AX = np.ascontiguousarray(_dc.A)  # with the 3 extra stages of the dense output
_CX = np.ascontiguousarray(_dc.C)
_D = np.ascontiguousarray(_dc.D)
#: rows of the dense-output coefficient array
DENSE_ROWS = _dc.INTERPOLATOR_POWER
#: order of the error estimate: step-size factors go as err^(-1/ORDER_EXP)
ORDER_EXP = 8.0


@nb.njit(inline="always")
def root8(x):
    """x^(1/ORDER_EXP) = x^(1/8), as three square roots (correctly rounded each, within 2
    ulp of the power): ``pow`` was 4-5 % of a SLIP stride's time, two calls a step."""
    return math.sqrt(math.sqrt(math.sqrt(x)))


def new_work(memory_rows: int = 0) -> np.ndarray:
    """Scratch space of the stance integrator, reused across strides, with ``memory_rows``
    more rows for the leg's memory (its ``memory.work_rows``)."""
    return np.zeros((W_ROWS + memory_rows, W_COLS))


@nb.njit(error_model="numpy", fastmath={"reassoc", "contract"}, _nrt=False, inline="always")
def _combine(coef, m, K, n, out):
    """out[:n] = sum_j<m coef[j] K[j, :n]."""
    for i in range(n):
        out[i] = coef[0] * K[0, i]
    for j in range(1, m):
        c = coef[j]
        for i in range(n):
            out[i] += c * K[j, i]


# no nnan among the fastmath flags: a NaN error norm must stay detectable
@inner(error_model="numpy", fastmath={"reassoc", "contract"}, _nrt=False)
def step(sy, fz, t, y, f0, h, w, tol):
    """One DOP853 step of the system ``sy`` frozen in ``fz`` (:mod:`.rhs`); fills ynew and
    K[12] = f(t+h, ynew) of the work ``w = (K, ynew, tmp, f0)`` (the stage loops run over
    the leg's states, a constant of its record); ``tol = (rtol, atol)``.

    Returns (error norm, leg force [N] at ynew) -- the force of the FSAL evaluation, so the
    accepted step's force is not computed again.
    """
    K, ynew, tmp = w[0], w[1], w[2]
    n = sy[0].n_states
    rtol, atol = tol
    for i in range(n):
        K[0, i] = f0[i]
    # the sums over stages run with the states innermost: the states' sums are independent,
    # so they interleave (a sum per state, stage by stage, is one chain of dependent
    # multiply-adds: the step's cost before)
    for s in range(1, NS):
        _combine(_A[s], s, K, n, tmp)
        for i in range(n):
            tmp[i] = y[i] + h * tmp[i]
        rhs(sy, fz, t + _C[s] * h, tmp, K[s])
    _combine(_B, NS, K, n, ynew)
    for i in range(n):
        ynew[i] = y[i] + h * ynew[i]
    F_end = rhs(sy, fz, t + h, ynew, K[NS])
    # the error estimates; K[NS + 1] is free until dense() fills it from the stages
    e3v = K[NS + 1]
    _combine(_E5, NS + 1, K, n, tmp)
    _combine(_E3, NS + 1, K, n, e3v)
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        e5 += (tmp[i] / sc) ** 2
        e3 += (e3v[i] / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0, F_end
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n), F_end


@inner(error_model="numpy", fastmath={"reassoc", "contract"}, _nrt=False)
def dense(sy, fz, t, y, h, w, F7):
    """Dense-output coefficients F7 of the last step (scipy DOP853's interpolant, 7th
    order), from its stages in the work ``w = (K, ynew, tmp, f0)``."""
    K, ynew, tmp = w[0], w[1], w[2]
    n = sy[0].n_states
    for s in range(NS + 1, 16):
        _combine(_AX[s], s, K, n, tmp)
        for i in range(n):
            tmp[i] = y[i] + h * tmp[i]
        rhs(sy, fz, t + _CX[s] * h, tmp, K[s])
    for i in range(n):
        dy = ynew[i] - y[i]
        F7[0, i] = dy
        F7[1, i] = h * K[0, i] - dy
        F7[2, i] = 2.0 * dy - h * (K[NS, i] + K[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(16):
                acc += _D[r, j] * K[j, i]
            F7[3 + r, i] = h * acc


@inner(cache=True, error_model="numpy", _nrt=False)
def interp(y, F7, x, n, out):
    """State at the fraction x of the last step from its dense output."""
    m = F7.shape[0]
    for i in range(n):
        acc = 0.0
        for k in range(m):
            acc += F7[m - 1 - k, i]
            acc *= x if k % 2 == 0 else 1.0 - x
        out[i] = acc + y[i]
